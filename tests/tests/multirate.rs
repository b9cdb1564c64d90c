//! Multi-rate stepping (`TimeStepping::Multi`) against the single-rate step and 1D wave theory.
//!
//! * A plane wave (the uniaxial-strain strip, 10 m/s piston) crossing a level interface at
//!   X = 40 mm into cells 2 and 4 times finer: the wave reflected back into the coarse cells
//!   and the plateau transmitted into the fine ones. An interface between equal materials
//!   reflects nothing in the continuum; what it reflects here is the discretisation's, and
//!   the issue asks for below 1 % of the incident wave, a transmitted plateau within 0.5 % of
//!   `ρ c_d V`, and multi-rate within the single-rate run's own error of it.
//! * The strip hit by a rod (the projectile test's `Z_p / Z_t = 0.86` case) under multi-rate:
//!   rod plus plate x-momentum conserved to round-off, as in a single-rate step (every point
//!   gives all its neighbours its impulse in the same step, and the impulses of one point sum
//!   to zero by the reproducing conditions).

use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Projectile, Refine, Scene, SceneSpec, Shape, Sim, TimeStepping};

const MM: f64 = 1e-3;

/// The 2D strip at 1 mm, its cells from X = 20 mm on finer by `levels` (each entry a level's
/// factor over the previous: `[2]` is one 1:2 jump, `[4]` one 1:4 jump, `[2, 2]` a graded
/// 1:4 with the second level from X = 30 mm), to 12 µs. A level stops 3 mm (the second
/// 5 mm) short of each roller face: a refinement level must not hold constrained particles.
/// The piston ramps up over 2 µs (12 mm of travel) so that the plateau behind the front
/// settles within the strip's 100 mm.
fn strip(levels: &[u32], ts: TimeStepping) -> SceneSpec {
    let mut s = preset(
        "plane-wave",
        PresetOptions {
            dim: 2,
            spacing: Some(1.0 * MM),
            end_time: Some(12e-6),
            ..Default::default()
        },
    )
    .unwrap();
    for (k, &f) in levels.iter().enumerate() {
        let (x0, y0) = if k == 0 { (20.0, 3.0) } else { (30.0, 5.0) };
        let _ = s.refine.push(Refine::new(
            [x0 * MM, y0 * MM],
            [100.0 * MM, (20.0 - y0) * MM],
            f,
        ));
    }
    s.boundaries[0].shape = Shape::RampHold { ramp: 2e-6 };
    s.time_stepping = ts;
    s
}

/// zrr at 2 mm with its band-path strip refined 4× (graded: step ratios 4, 2 and 1), 37 m/s.
fn graded_zrr() -> SceneSpec {
    preset(
        "zrr",
        PresetOptions {
            spacing: Some(2.0 * MM),
            refine: Some(4),
            velocity: Some(37.0),
            ..Default::default()
        },
    )
    .unwrap()
}

/// Mean `σ_xx` of the Gauss points in `[x0, x1] × [6, 14] mm` (the middle of the strip).
fn window(sim: &Sim<'_>, x0: f64, x1: f64) -> f64 {
    let (xq, t) = (sim.qp_positions(), sim.stress());
    let (mut s, mut n) = (0.0, 0usize);
    for q in 0..sim.qpoints() {
        let (x, y) = (xq[3 * q], xq[3 * q + 1]);
        if (x0..=x1).contains(&x) && (6.0 * MM..=14.0 * MM).contains(&y) {
            s += t[6 * q];
            n += 1;
        }
    }
    s / n as f64
}

/// Mean `σ_xx` over the coarse cells behind the interface (4-16 mm; the reflection from it
/// has crossed them, and come back from the piston) and over the finest ones behind the front
/// (35-50 mm), in the middle of the strip, at 12 µs; `ρ c_d V`; and the updates of points
/// done.
fn plateaus(spec: SceneSpec) -> (f64, f64, f64, u64) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let m = *sim.material();
    let exact = -m.density * m.dilatational_speed() * 10.0;
    let end = sim.scene().spec().end_time;
    let mut updates = 0u64;
    while !(sim.reached(end) && sim.synced()) {
        sim.step().unwrap();
        let p = sim.path_counts();
        updates += p.elastic + p.viscoplastic + p.fluid;
    }
    let coarse = window(&sim, 4.0 * MM, 16.0 * MM);
    let fine = window(&sim, 35.0 * MM, 50.0 * MM);
    let e = sim.energy();
    assert!(
        e.balance().abs() < 0.01 * e.external,
        "energy balance {:.3e} of {:.3e}",
        e.balance(),
        e.external
    );
    (coarse, fine, exact, updates)
}

#[test]
fn plane_wave_crosses_a_level_interface() {
    let (uniform, uf, exact, _) = plateaus(strip(&[], TimeStepping::Single));
    eprintln!(
        "uniform 1 mm: coarse window {:+.4} %, fine window {:+.4} %",
        100.0 * (uniform / exact - 1.0),
        100.0 * (uf / exact - 1.0)
    );
    for levels in [&[2u32][..], &[2, 2], &[4]] {
        let (c_s, f_s, _, n_s) = plateaus(strip(levels, TimeStepping::Single));
        let (c_m, f_m, _, n_m) = plateaus(strip(levels, TimeStepping::Multi));
        // the reflection: the coarse plateau's change from the strip without the interface
        let refl_s = (c_s - uniform) / exact;
        let refl_m = (c_m - uniform) / exact;
        let trans_s = f_s / exact - 1.0;
        let trans_m = f_m / exact - 1.0;
        eprintln!(
            "levels {levels:?}: reflected {:+.4} % single, {:+.4} % multi; transmitted {:+.4} % single, {:+.4} % multi; point updates {n_s} single, {n_m} multi ({:.2}x fewer)",
            100.0 * refl_s,
            100.0 * refl_m,
            100.0 * trans_s,
            100.0 * trans_m,
            n_s as f64 / n_m as f64
        );
        // multi against single: within the single-rate run's own error of the exact plateau
        // (at least 0.05 %: the window means' scatter between two resolutions)
        let own = trans_s.abs().max(5e-4);
        assert!(
            (f_m - f_s).abs() <= own * exact.abs(),
            "{levels:?}: transmitted multi {f_m} vs single {f_s} (own error {own})"
        );
        let own_c = (c_s / exact - 1.0).abs().max(5e-4);
        assert!(
            (c_m - c_s).abs() <= own_c * exact.abs(),
            "{levels:?}: coarse plateau multi {c_m} vs single {c_s} (own error {own_c})"
        );
        // and the coarse cells did step less often
        assert!(n_m < n_s, "{levels:?}: {n_m} updates, single {n_s}");
        // the bounds, on the graded layouts the presets use (a single 1:4 jump
        // reflects about 1 % and overshoots by 0.7 % in single-rate stepping too: a
        // property of the spacing jump, which is why the presets grade by factors of 2)
        if levels != [4] {
            assert!(refl_m.abs() < 0.01, "{levels:?}: reflected {refl_m}");
            assert!(trans_m.abs() < 0.005, "{levels:?}: transmitted {trans_m}");
        }
    }
}

#[test]
fn rod_and_plate_momentum_is_conserved_under_multi_rate() {
    let mut s = strip(&[2, 2], TimeStepping::Multi);
    s.end_time = 10e-6;
    s.boundaries[0].shape = Shape::Contact;
    let face = s.size[1] * s.size[2];
    let mut p = Projectile::of(&s.material, 10.0);
    p.length = 40.0 * MM;
    p.diameter = (4.0 * 0.862 * face / core::f64::consts::PI).sqrt();
    s.projectile = Some(p);
    let scene = Scene::new_checked(s).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let p0 = sim.projectile_state().unwrap().momentum;
    let mut worst = 0.0f64;
    while sim.time() < sim.scene().spec().end_time {
        sim.step().unwrap();
        let (m, v) = (sim.masses(), sim.velocities());
        let mut plate = 0.0;
        for i in 0..m.len() {
            plate += m[i] * v[2 * i];
        }
        let total = sim.projectile_state().unwrap().momentum + plate;
        worst = worst.max((total - p0).abs());
    }
    eprintln!(
        "rod + plate momentum drift {:.2e} of the rod's {:.3e}",
        worst / p0,
        p0
    );
    assert!(worst <= 1e-9 * p0.abs(), "drift {worst} of {p0}");
}

/// A graded zrr plate (2 mm, strip refined 4×: ratios 4, 2, 1) at 37 m/s to 40 µs, through
/// the band's onset (23 µs) and the first cleavage at the notch root (38 µs), under both
/// steppings with the full driver. Multi-rate must keep the energy balance the single-rate
/// check holds a run to (`ENERGY_TOL`; the run would stop otherwise), within 1 % of the
/// external work from 5 µs on (the plane-wave test's bound; before that the external work is
/// small and the coarse points' `4Δt` step errs as a single-rate run at 2 mm does: 1.6 % at
/// 1 µs at 1 mm, docs/validation.md), and the band's onset and the first cleavage within one
/// output interval (1 µs) of the single-rate run's.
#[test]
fn zrr_keeps_its_balance_band_and_cleavage_under_multi_rate() {
    use shearband_cli::run::{self, RunOptions};
    let mut spec = graded_zrr();
    spec.end_time = 40e-6;
    let dir = std::env::temp_dir().join(format!("sb-multirate-{}", std::process::id()));
    let mut res = Vec::new();
    for ts in [TimeStepping::Single, TimeStepping::Multi] {
        spec.time_stepping = ts;
        let d = dir.join(format!("{ts:?}"));
        let mut out = shearband_cli::outputs::Outputs::new(shearband_cli::outputs::OutputSpec {
            dir: d.clone(),
            csv: true,
            vtu_every: None,
            plots: false,
            mcap: None,
            summary_json: None,
            case_toml: String::new(),
            dim3: false,
        })
        .unwrap();
        let s = run::run(
            "zrr",
            shearband_core::Scene::new_checked(spec.clone()).unwrap(),
            &RunOptions::default(),
            &mut out,
        )
        .unwrap();
        assert_eq!(s.stop, run::Stop::Finished, "{ts:?}");
        let hist = std::fs::read_to_string(d.join("history.csv")).unwrap();
        let mut worst = 0.0f64;
        for line in hist.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (t, bal): (f64, f64) = (f[0].parse().unwrap(), f[6].parse().unwrap());
            if t >= 5.0 {
                worst = worst.max(bal.abs());
            }
        }
        eprintln!(
            "{ts:?}: {} steps, band from {:?} s, first cleavage {:?}, worst balance from 5 us {worst:.2e}, at the end {:.2e}",
            s.steps,
            s.band.initiation,
            s.band.first_cleavage.map(|c| c.0),
            s.energy.balance() / s.energy.external
        );
        assert!(worst < 0.01, "{ts:?}: balance {worst}");
        res.push(s);
    }
    let (a, b) = (&res[0], &res[1]);
    let onset = |s: &run::Summary| s.band.initiation.expect("the band starts");
    let cleave = |s: &run::Summary| s.band.first_cleavage.expect("a point cleaves").0;
    assert!((onset(a) - onset(b)).abs() <= 1.01e-6, "band onsets");
    assert!((cleave(a) - cleave(b)).abs() <= 1.01e-6, "first cleavages");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The step ratios: set from the geometry (a point reaching a finer level's particle takes
/// that level's ratio), 1 for a point once it is band fluid, and no ratio arrays at all for a
/// plate of one spacing (whose multi-rate bits are the single-rate ones).
#[test]
fn step_ratios_follow_the_levels_and_the_band_fluid() {
    let mut spec = graded_zrr();
    spec.time_stepping = TimeStepping::Multi;
    // a critical strain reached under the impact face (coarse cells) within a few µs
    spec.material.eps1 = 0.002;
    spec.material.eps2 = 0.002;
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let count = |sim: &Sim<'_>, r: u32| sim.step_ratios().iter().filter(|&&x| x == r).count();
    let (r1, r2, r4) = (count(&sim, 1), count(&sim, 2), count(&sim, 4));
    assert_eq!(r1 + r2 + r4, sim.qpoints(), "ratios 1, 2 and 4 only");
    assert!(r1 > 0 && r2 > 0 && r4 > 0, "{r1} {r2} {r4}");
    let band = shearband_core::Phase::Band as u32;
    let mut coarse_fluid = 0;
    while sim.time() < 20e-6 {
        let before: Vec<u32> = sim.step_ratios().to_vec();
        sim.step().unwrap();
        for (q, (&p, &r)) in sim.phases().iter().zip(sim.step_ratios()).enumerate() {
            if p == band && before[q] > 1 && sim.synced() {
                coarse_fluid += 1;
            }
            // a fluid point is at ratio 1 once it has been updated as fluid
            if p == band && r > 1 {
                assert!(
                    !sim.synced(),
                    "point {q}: fluid at ratio {r} after a synchronised step"
                );
            }
        }
    }
    assert!(coarse_fluid > 0, "no coarse point turned fluid");
    // one spacing: no ratio arrays, the single-rate bits
    let mut one = preset(
        "zrr",
        PresetOptions {
            spacing: Some(2.0 * MM),
            ..Default::default()
        },
    )
    .unwrap();
    let single = {
        let scene = Scene::new_checked(one.clone()).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        for _ in 0..50 {
            sim.step().unwrap();
        }
        sim.digest()
    };
    one.time_stepping = TimeStepping::Multi;
    let scene = Scene::new_checked(one).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    assert!(sim.step_ratios().is_empty());
    for _ in 0..50 {
        sim.step().unwrap();
    }
    assert_eq!(sim.digest(), single);
}

/// The switch from multi-rate to single-rate stepping (`resume --time-stepping single`): a
/// multi-rate state at a synchronised step, restored into a single-rate solver of the same
/// scene, keeps every displacement, velocity and stress, and its accelerations are those of
/// single-rate impulses. A particle whose points all step at one ratio `r` got `r` times its
/// single-rate force from the multi-rate step (each point wrote `r · wP`); scaling by a power
/// of two commutes with every rounding, so there its multi-rate acceleration is exactly `r`
/// times the switched one, bit for bit. The switched solver then steps on single-rate. A
/// state between two synchronised steps (points updated at different steps) is refused.
#[test]
fn a_synchronised_multi_rate_state_switches_to_single_rate() {
    use shearband_core::checkpoint::{Reader, Writer};
    let mut spec = graded_zrr();
    spec.time_stepping = TimeStepping::Multi;
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut multi = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    assert!(multi.sync_steps() > 1);
    // past the band onset at the notch root (about 18 µs at this spacing)
    while multi.time() < 22e-6 || !multi.synced() {
        multi.step().unwrap();
    }
    let save = |sim: &Sim<'_>| {
        let mut bytes = Vec::new();
        let mut sink = |b: &[u8]| bytes.extend_from_slice(b);
        sim.save_state(&mut Writer::new(&mut sink));
        bytes
    };
    let at_sync = save(&multi);
    spec.time_stepping = TimeStepping::Single;
    let scene = Scene::new_checked(spec).unwrap();
    let mut b1 = Buffers::for_scene(&scene);
    let mut single = Sim::new(scene.clone(), &mut b1.f64s, &mut b1.u32s).unwrap();
    single
        .restore_state(&mut Reader::new(&at_sync))
        .expect("a synchronised multi-rate state restores into a single-rate solver");
    assert_eq!(single.steps(), multi.steps());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(single.displacements()), bits(multi.displacements()));
    assert_eq!(bits(single.velocities()), bits(multi.velocities()));
    assert_eq!(bits(single.stress()), bits(multi.stress()));
    // each particle's ratios, from the points that reach it
    let np = multi.particles();
    let (mut lo, mut hi) = (vec![u32::MAX; np], vec![0u32; np]);
    for q in 0..multi.qpoints() {
        let r = multi.step_ratios()[q];
        for &p in multi.neighbours(q) {
            lo[p as usize] = lo[p as usize].min(r);
            hi[p as usize] = hi[p as usize].max(r);
        }
    }
    let d = multi.dim();
    let (am, a1) = (multi.accelerations(), single.accelerations());
    let mut checked = [0usize; 3];
    let mut mixed_differ = 0usize;
    for p in 0..np {
        if lo[p] == u32::MAX {
            continue;
        }
        if lo[p] == hi[p] {
            let r = lo[p] as f64;
            for i in 0..d {
                assert_eq!(
                    (a1[d * p + i] * r).to_bits(),
                    am[d * p + i].to_bits(),
                    "particle {p} (ratio {r}), component {i}"
                );
            }
            checked[lo[p].trailing_zeros() as usize] += 1;
        } else if (0..d).any(|i| a1[d * p + i] != am[d * p + i]) {
            mixed_differ += 1;
        }
    }
    eprintln!(
        "step {}: particles of ratio 1 / 2 / 4 checked {checked:?}; of mixed ratios, {mixed_differ} with a new acceleration",
        multi.steps()
    );
    assert!(checked.iter().all(|&n| n > 20), "{checked:?}");
    // the switched solver steps on, single-rate
    for _ in 0..200 {
        single.step().unwrap();
    }
    assert!(single.step_ratios().is_empty());
    // a state between two synchronised steps has no single-rate equivalent
    multi.step().unwrap();
    assert!(!multi.synced());
    let between = save(&multi);
    let mut b2 = Buffers::for_scene(&scene);
    let mut other = Sim::new(scene, &mut b2.f64s, &mut b2.u32s).unwrap();
    let e = other
        .restore_state(&mut Reader::new(&between))
        .expect_err("between synchronised steps");
    assert!(e.to_string().contains("synchronised"), "{e}");
}
