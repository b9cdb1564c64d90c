//! Numerical stability: the time-step limit, irregular layouts, zero-energy modes, extreme
//! loading. Each run either gives a sound answer or stops with a typed error.

use shearband_cli::{studies::analysis, Buffers};
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Quantity, Scene, SceneSpec, Sim, StepError};

fn run_to(spec: SceneSpec, t_end: f64) -> (Result<(), StepError>, f64, f64, u64) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let m = *sim.material();
    let exact = -m.density * m.dilatational_speed() * 10.0;
    let mut r = Ok(());
    let mut worst_bal = 0.0f64;
    while !sim.reached(t_end) {
        if let Err(e) = sim.step() {
            r = Err(e);
            break;
        }
        if sim.steps().is_multiple_of(20) {
            let e = sim.energy();
            if e.external > 0.0 {
                worst_bal = worst_bal.max(e.balance().abs() / e.external);
            }
        }
    }
    let (sx, _) = analysis::plateau(&sim, 0.010, 0.050);
    (r, sx / exact - 1.0, worst_bal, sim.steps())
}

/// Δt = c · h/c_d: stable with a bounded energy error up to c = 1.2 (the default is 0.5);
/// at c = 1.5 the run is stopped by the step's checks within 200 steps, naming the step, the
/// point and the quantity.
#[test]
fn time_step_limit() {
    eprintln!("dt_safety  plateau err  worst balance  steps");
    let mut prev_err: Option<f64> = None;
    for c in [0.1, 0.25, 0.5, 0.8, 1.0, 1.2] {
        let mut s = preset("plane-wave", PresetOptions::default()).unwrap();
        s.dt_safety = c;
        let (r, err, bal, n) = run_to(s, 12e-6);
        eprintln!("{c:9.2}  {:+10.4} %  {bal:12.3e}  {n}", 100.0 * err);
        assert!(r.is_ok(), "c = {c}: {r:?}");
        // stable: the energy balance stays within 3 % of the work done
        assert!(bal < 0.03, "c = {c}: energy balance {bal}");
        if c <= 0.5 {
            if let Some(p) = prev_err {
                // converged in time: below the default step the plateau moves by less than
                // 0.2 % (the dispersive ripple behind the front depends a little on Δt)
                assert!((err - p).abs() < 2e-3, "c = {c}: plateau {err} vs {p}");
            }
            prev_err = Some(err);
        }
    }
    let mut s = preset("plane-wave", PresetOptions::default()).unwrap();
    s.dt_safety = 1.5;
    let (r, _, _, n) = run_to(s, 60e-6);
    let e = r.expect_err("c = 1.5 must be detected as unstable");
    eprintln!("c = 1.5: {e}");
    assert!(n < 200, "detected only after {n} steps");
    assert!(matches!(
        e.quantity,
        Quantity::Velocity
            | Quantity::Acceleration
            | Quantity::Jacobian
            | Quantity::Stress
            | Quantity::Energy
    ));
    assert!(e.to_string().contains("step") && e.at.iter().all(|v| v.is_finite()));
}

/// The plane-wave settings of docs/benchmarks.md ("Solver settings for waves": dilation 0.9,
/// `dt_safety` 0.8, b₁ = 0.12, so Δt = 0.71 h/c_d; a smaller support and a longer step than the
/// defaults) keep a margin to the step limit. At 2 mm they run 800 µs, about fifty transits of
/// the strip with the wave reflecting off the free end and the piston, and nothing grows after
/// the first 200 µs: neither the worst energy balance (relative to the work done, and in J) nor
/// the largest stored energy (kinetic + internal) exceeds its value at 200 µs by 10 % (measured:
/// the same to four digits; the balance, 2.7e-2 of the work, is its own time-discretisation
/// error: 1.2e-2 at `dt_safety` 0.5 and 6.4e-3 at 0.3 with this kernel). A growing mode would
/// raise all three. At `dt_safety` 1.5 the same kernel is stopped by the step's checks.
#[test]
fn wave_settings_keep_a_margin_to_the_step_limit() {
    let wave = |c: f64| {
        let mut s = preset(
            "plane-wave",
            PresetOptions {
                spacing: Some(2e-3),
                ..Default::default()
            },
        )
        .unwrap();
        s.kernel.dilation = 0.9;
        s.bulk_viscosity = 0.12;
        s.dt_safety = c;
        s
    };
    // one 800 µs run: the worst balance relative to the work done so far, and the worst
    // absolute balance and stored energy (kinetic + internal), by 200 µs and overall
    let scene = Scene::new_checked(wave(0.8)).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let (mut rel, mut abs, mut stored) = (0.0f64, 0.0f64, 0.0f64);
    let mut early = None;
    while sim.time() < 800e-6 {
        sim.step().expect("stable");
        if sim.steps().is_multiple_of(20) {
            let e = sim.energy();
            if e.external > 0.0 {
                rel = rel.max(e.balance().abs() / e.external);
            }
            abs = abs.max(e.balance().abs());
            stored = stored.max(e.kinetic + e.internal);
        }
        if early.is_none() && sim.time() >= 200e-6 {
            early = Some((rel, abs, stored));
        }
    }
    let (rel0, abs0, stored0) = early.unwrap();
    eprintln!(
        "wave settings, by 200 us / by 800 us ({} steps): balance {rel0:.3e} / {rel:.3e} of the work, {abs0:.3e} / {abs:.3e} J; stored {stored0:.3e} / {stored:.3e} J",
        sim.steps()
    );
    assert!(rel < 0.05, "energy balance {rel}");
    assert!(
        rel <= 1.1 * rel0,
        "the relative balance grew: {rel0} to {rel}"
    );
    assert!(abs <= 1.1 * abs0, "the balance grew: {abs0} J to {abs} J");
    assert!(
        stored <= 1.1 * stored0,
        "the stored energy grew: {stored0} J to {stored} J"
    );
    let (r, _, _, n) = run_to(wave(1.5), 60e-6);
    let e = r.expect_err("c = 1.5 must be detected as unstable");
    eprintln!("c = 1.5: {e}");
    assert!(n < 200, "detected only after {n} steps");
}

/// The coarse viscoplastic `zrr` plate (2 mm, 33 m/s) at `dt_safety` `c`, stepped to `end`:
/// its step count and energy, or the step's error.
fn zrr_2mm(c: f64, end: f64) -> Result<(u64, shearband_core::Energy), StepError> {
    let mut s = preset(
        "zrr",
        PresetOptions {
            spacing: Some(2e-3),
            ..Default::default()
        },
    )
    .unwrap();
    s.dt_safety = c;
    s.end_time = end;
    let scene = Scene::new_checked(s).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    shearband_core::drive::step_to(&mut sim, end)?;
    Ok((sim.steps(), sim.energy()))
}

/// The same sweep on the coarse viscoplastic `zrr` plate (2 mm, 33 m/s, to 30 µs): stable to
/// c = 1.2 with the kinetic and dissipated energies converging as Δt shrinks; at c = 1.5
/// the instability grows only at a few points that the cleavage criterion erodes before any
/// velocity bound is hit, so it is the energy-balance check that stops it (within 64 steps).
#[test]
fn time_step_limit_viscoplastic_plate() {
    let run = |c: f64| zrr_2mm(c, 30e-6).map(|(_, e)| e);
    let reference = run(0.1).unwrap();
    let mut prev = 0.0;
    eprintln!("c      kinetic err  dissipated err");
    for c in [0.25, 0.5, 0.8, 1.0, 1.2] {
        let e = run(c).unwrap_or_else(|e| panic!("c = {c}: {e}"));
        let ek = (e.kinetic / reference.kinetic - 1.0).abs();
        let ed = (e.dissipated / reference.dissipated - 1.0).abs();
        eprintln!("{c:4.2}  {ek:11.2e}  {ed:11.2e}");
        // below the default step the energies agree with the finest run to 1 %, and the
        // difference shrinks with Δt (c = 0.25 closer than c = 0.5)
        if c <= 0.5 {
            assert!(ek < 1e-2 && ed < 1e-2, "c = {c}: {ek} {ed}");
            assert!(ek > prev, "c = {c}: not converging ({ek} vs {prev})");
        }
        // above it, still stable and within 3 %
        assert!(ek < 3e-2 && ed < 3e-2, "c = {c}: {ek} {ed}");
        prev = ek;
        assert_eq!(e.eroded, 0.0, "c = {c}: spurious erosion");
    }
    let e = run(1.5).expect_err("c = 1.5 must be detected as unstable");
    eprintln!("c = 1.5: {e}");
    assert_eq!(e.quantity, Quantity::Energy);
    assert!(e.step <= 64, "detected only at step {}", e.step);
}

/// A run too short for the energy check's grace period (32 steps) is still checked once, at
/// its end: the 2 mm zrr plate at `dt_safety` 1.9 (beyond the c = 1.5 that the test above
/// shows unstable) reaches 20 µs in 31 steps with its balance off by several times the
/// external work, and used to finish as if sound. And a sound short run still finishes: the
/// same plate at the default step to 4 µs (23 steps).
#[test]
fn a_short_unstable_run_is_stopped_at_its_end() {
    let e = zrr_2mm(1.9, 20e-6).expect_err("c = 1.9 must be detected as unstable");
    eprintln!("c = 1.9: {e}");
    assert!(
        e.step < 32,
        "the case must end inside the grace period: step {}",
        e.step
    );
    assert!(matches!(
        e.quantity,
        Quantity::Energy | Quantity::Velocity | Quantity::Acceleration | Quantity::Stress
    ));
    let (n, _) = zrr_2mm(0.5, 4e-6).expect("the default step is stable");
    assert!((16..32).contains(&n), "{n} steps: not a short run");
}

/// Jittered particles (up to 30 % of the spacing) stay stable; the plane-wave error grows
/// smoothly with the jitter.
#[test]
fn jittered_layouts() {
    eprintln!("jitter  plateau err  worst balance");
    let mut errs = Vec::new();
    for j in [0.0, 0.1, 0.2, 0.3] {
        let mut s = preset("plane-wave", PresetOptions::default()).unwrap();
        s.jitter = j;
        let (r, err, bal, _) = run_to(s, 12e-6);
        eprintln!("{j:6.2}  {:+10.4} %  {bal:12.3e}", 100.0 * err);
        assert!(r.is_ok(), "jitter {j}: {r:?}");
        assert!(
            err.abs() < 0.03 && bal < 0.03,
            "jitter {j}: plateau {err}, balance {bal}"
        );
        errs.push(err.abs());
    }
    // smooth: no jump larger than 1 % between neighbouring jitter levels
    for w in errs.windows(2) {
        assert!((w[1] - w[0]).abs() < 0.01, "{errs:?}");
    }
}

/// A checkerboard velocity field in a free, unloaded plate (the pattern that excites
/// zero-energy modes of under-integrated schemes) does not grow: the energy stays at its
/// initial value and the velocities stay bounded over 4000 steps.
#[test]
fn checkerboard_does_not_grow() {
    let mut s = preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(1e-3),
            ..Default::default()
        },
    )
    .unwrap();
    s.size = [20e-3, 20e-3, 1.0];
    s.boundaries.clear();
    let scene = Scene::new_checked(s).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let x0: Vec<f64> = sim.reference_positions().to_vec();
    let n = sim.particles();
    for i in 0..n {
        let (ix, iy) = ((x0[3 * i] / 1e-3) as i64, (x0[3 * i + 1] / 1e-3) as i64);
        let sgn = if (ix + iy) % 2 == 0 { 1.0 } else { -1.0 };
        sim.velocities_mut()[2 * i] = 0.1 * sgn;
        sim.velocities_mut()[2 * i + 1] = -0.1 * sgn;
    }
    let e0 = sim.energy();
    let e0 = e0.kinetic + e0.internal;
    let mut vmax = 0.0f64;
    for _ in 0..4000 {
        sim.step().unwrap();
        vmax = sim.velocities().iter().fold(vmax, |m, v| m.max(v.abs()));
    }
    let e = sim.energy();
    let e1 = e.kinetic + e.internal;
    eprintln!("checkerboard: E0 {e0:.4e}, E(4000 steps) {e1:.4e}, max |v| {vmax:.3e} m/s");
    assert!((e1 / e0 - 1.0).abs() < 0.05, "energy {e0} -> {e1}");
    assert!(vmax < 0.5, "velocities grew to {vmax}");
}

/// 1 to 150 m/s on a coarse plate: every run ends finite and classified, or with a typed error.
#[test]
fn extreme_impacts() {
    for v in [1.0, 50.0, 150.0] {
        let s = preset(
            "zrr",
            PresetOptions {
                spacing: Some(2e-3),
                velocity: Some(v),
                end_time: Some(60e-6),
                ..Default::default()
            },
        )
        .unwrap();
        let scene = Scene::new_checked(s).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let mut tr = shearband_core::BandTracker::new(&sim, Default::default());
        let mut res = Ok(());
        while !sim.reached(60e-6) {
            if let Err(e) = sim.step() {
                res = Err(e);
                break;
            }
            if sim.steps().is_multiple_of(10) {
                sim.drain_events(|e| tr.on_event(&e));
                sim.track_band(&mut tr);
            }
        }
        match res {
            Ok(()) => {
                let finite = sim
                    .velocities()
                    .iter()
                    .chain(sim.stress())
                    .chain(sim.temperature())
                    .all(|x| x.is_finite());
                eprintln!(
                    "{v} m/s: {} (band {:.1} mm, peak T {:.0} K)",
                    tr.outcome.name(),
                    tr.length * 1e3,
                    tr.peak_temperature
                );
                assert!(finite, "{v} m/s: non-finite state without an error");
            }
            Err(e) => eprintln!("{v} m/s: stopped with a typed error: {e}"),
        }
    }
}

/// Ten times the paper's duration (1 ms) on the coarse zrr plate (2 mm, 33 m/s), without and
/// with cleavage (σ_cr lowered to 2.5 GPa so that ~1500 points erode). The balance
/// `K + W_int − W_ext`, relative to the largest external work, is recorded every 20 steps.
///
/// Bounds: central differences conserve a shadow energy to O(Δt²); measured 1.2e-4 for
/// c·Δt/h = 0.5 here, so without erosion we assert 1e-3 overall and no secular drift (the
/// balance at 1 ms within 2e-4 of that at 0.1 ms, i.e. under a tenth of the bound per
/// paper-duration). With erosion, a point's stored energy leaves with it: counted as
/// `eroded`, the balance stays within 5e-3 (measured 2.2e-3: the release transient of an
/// eroded cell); not counted, it is off by the eroded share (~10 %), which we check too so
/// that the accounting is shown to matter.
#[test]
fn ten_paper_durations_keep_the_energy_balance() {
    for sigma_cr in [None, Some(2.5e9)] {
        let mut spec = preset(
            "zrr",
            PresetOptions {
                spacing: Some(2e-3),
                ..Default::default()
            },
        )
        .unwrap();
        if let Some(s) = sigma_cr {
            spec.material.sigma_cr = s;
        }
        // the face released after the contact time: the no-erosion case must stay crack-free
        // for 1 ms (the preset's clamp sends a tensile wave that cleaves the 2 mm plate)
        for bc in spec.boundaries.iter_mut() {
            bc.after = shearband_core::After::Release;
        }
        let scene = Scene::new_checked(spec).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let (mut ext_max, mut worst, mut worst_uncounted) = (0.0f64, 0.0f64, 0.0f64);
        let mut bal_at_100us = None;
        let mut samples = Vec::new();
        while sim.time() < 1.0e-3 {
            sim.step().expect("stable");
            if sim.steps().is_multiple_of(20) {
                samples.push(sim.energy());
            }
            if bal_at_100us.is_none() && sim.time() >= 1.0e-4 {
                bal_at_100us = Some(sim.energy().balance());
            }
        }
        for e in &samples {
            ext_max = ext_max.max(e.external.abs());
        }
        for e in &samples {
            worst = worst.max(e.balance().abs() / ext_max);
            worst_uncounted = worst_uncounted.max((e.balance() - e.eroded).abs() / ext_max);
        }
        let end = sim.energy();
        let drift = (end.balance() - bal_at_100us.unwrap()).abs() / ext_max;
        eprintln!(
            "sigma_cr {sigma_cr:?}: worst {worst:.2e}, uncounted {worst_uncounted:.2e}, drift {drift:.2e}, eroded {:.3e} J, {} steps",
            end.eroded,
            sim.steps()
        );
        match sigma_cr {
            None => {
                assert!(worst < 1e-3, "balance {worst}");
                assert!(drift < 2e-4, "drift {drift}");
                assert_eq!(end.eroded, 0.0);
            }
            Some(_) => {
                assert!(
                    end.eroded > 0.02 * ext_max,
                    "erosion happened: {}",
                    end.eroded
                );
                assert!(worst < 5e-3, "balance with erosion counted {worst}");
                assert!(
                    worst_uncounted > 0.02,
                    "accounting matters: {worst_uncounted}"
                );
            }
        }
    }
}

/// Heavy erosion that cuts particles loose: zrr at 2 mm and 150 m/s with σ_cr lowered to
/// 2 GPa, to 60 µs. Particles whose own cell and every adjacent cell are eroded have no
/// stress left to feel: they must keep a finite velocity below the runaway bound (no NaN
/// from a zero-force particle, no growth), and the run must not stop with an error.
#[test]
fn isolated_particles_after_erosion_stay_finite() {
    let mut s = preset(
        "zrr",
        PresetOptions {
            spacing: Some(2e-3),
            velocity: Some(150.0),
            ..Default::default()
        },
    )
    .unwrap();
    s.material.sigma_cr = 2e9;
    let scene = Scene::new_checked(s).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    while sim.time() < 60e-6 {
        sim.step().expect("no error with heavy erosion");
    }
    let sc = sim.scene().clone();
    let mut eroded_site = vec![true; sc.sites() as usize];
    let mut has_qp = vec![false; sc.sites() as usize];
    for (q, &cell) in sim.qp_cells().iter().enumerate() {
        has_qp[cell as usize] = true;
        if sim.phases()[q] != shearband_core::Phase::Cleaved as u32 {
            eroded_site[cell as usize] = false;
        }
    }
    let dead = |s: u32| !has_qp[s as usize] || eroded_site[s as usize];
    let dim = sim.dim();
    let c_d = sim.material().dilatational_speed();
    let mut isolated = 0;
    for p in 0..sim.particles() {
        let s = sim.site_of_particle(p);
        let mut all = has_qp[s as usize] && eroded_site[s as usize];
        sc.for_adjacent(s, |t| all &= dead(t));
        if all {
            isolated += 1;
            let v = &sim.velocities()[dim * p..dim * (p + 1)];
            let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(
                speed.is_finite() && speed < 0.5 * c_d,
                "particle {p}: {speed} m/s"
            );
        }
    }
    eprintln!("{isolated} isolated particles");
    assert!(
        isolated > 0,
        "the case must isolate particles to test anything"
    );
    assert!(sim.velocities().iter().all(|v| v.is_finite()));
}

/// A Gauss point hotter than the limit stops the step with the point and the temperature
/// (the check that catches a local thermal runaway the global energy balance misses). With
/// the limit lowered to 300 K the plastic heating at the notch tip of the coarse zrr plate
/// crosses it; with the default (5000 K) the same run goes on.
#[test]
fn temperature_limit_stops_a_runaway() {
    let spec = preset(
        "zrr",
        PresetOptions {
            spacing: Some(2e-3),
            ..Default::default()
        },
    )
    .unwrap();
    let run = |limit: Option<f64>| {
        let scene = Scene::new_checked(spec.clone()).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        if let Some(t) = limit {
            sim.set_temperature_limit(t);
        }
        while sim.time() < 30e-6 {
            sim.step()?;
        }
        Ok::<f64, StepError>(sim.temperature().iter().fold(0.0f64, |a, &b| a.max(b)))
    };
    let peak = run(None).expect("the default limit is far above this run");
    assert!(peak > 300.0 && peak < 5000.0, "peak {peak}");
    let e = run(Some(300.0)).expect_err("the lowered limit must stop the run");
    assert_eq!(e.quantity, Quantity::Temperature);
    assert!(
        e.value > 300.0 && e.to_string().contains("temperature"),
        "{e}"
    );
    // the point named is hot and at the notch tip's side of the plate
    assert!(e.at[0] > 0.04 && e.at[0] < 0.06, "{e}");
}

/// The band fluid's viscous stress `μD` has an explicit stability limit of its own,
/// `Δt ≲ C ρ h² / μ` (a diffusion limit, unlike the wave limit `Δt ∝ h`): past it the fluid
/// points run away thermally while the global balance barely moves, and the temperature limit
/// stops the run. Measured on the notched `smoke` plate at 0.125 mm, forced into band fluid early
/// (ε₁ = 0.005, ε₂ = 0.01), 60 m/s, without the cap: at Δt = 0.5 h/c_d the run is stable for
/// μ = 8000 Pa s and runs away for 16 000; at half the step 16 000 is stable (C ≈ 0.7-1.4;
/// docs/validation.md). The step ratio `r` of `material::fluid_step_ratio` measures the
/// distance to that limit: the stable runs peak below 1, and the runaway starts near 1.
/// With the default cap (`r ≤ 0.5`) the runs that ran away are stable; at the default
/// μ = 500 the cap never acts, so it leaves the run's bits unchanged.
#[test]
fn band_fluid_viscous_step_limit() {
    let run = |mu: f64, c: f64, cap: f64| {
        let mut s = preset(
            "smoke",
            PresetOptions {
                spacing: Some(0.125e-3),
                velocity: Some(60.0),
                ..Default::default()
            },
        )
        .unwrap();
        s.material.eps1 = 0.005;
        s.material.eps2 = 0.01;
        s.material.viscosity = mu;
        s.material.fluid_ratio_cap = cap;
        s.dt_safety = c;
        for b in s.boundaries.iter_mut() {
            b.hold_until = 6e-6;
        }
        let scene = Scene::new_checked(s).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let (mut fluid, mut capped, mut ratio) = (0u64, 0u64, 0.0f64);
        while sim.time() < 4e-6 {
            let r = sim.step();
            ratio = ratio.max(sim.fluid_ratio());
            r.map_err(|e| (e, ratio))?;
            fluid = fluid.max(sim.path_counts().fluid);
            capped += sim.path_counts().fluid_capped;
        }
        Ok::<_, (StepError, f64)>((fluid, capped, ratio, sim.digest()))
    };
    let (f, capped, r, _) = run(8000.0, 0.5, 0.0).expect("μ = 8000 is inside the limit");
    assert!(f > 100, "the case makes band fluid ({f} points)");
    assert_eq!(capped, 0);
    assert!(r > 0.5 && r < 1.2, "stable run's peak ratio {r}");
    let (e, r) = run(16000.0, 0.5, 0.0).expect_err("μ = 16 000 is past the limit");
    assert_eq!(e.quantity, Quantity::Temperature, "{e}");
    assert!(r > 0.8, "the runaway started near r = 1 ({r})");
    run(16000.0, 0.25, 0.0).expect("half the step is inside the limit again");
    // the cap (default 0.5) holds every point at a stable ratio
    let (_, capped, r, _) = run(16000.0, 0.5, 0.5).expect("capped: stable");
    assert!(
        capped > 0 && r > 0.5,
        "the cap acted ({capped} updates, peak {r})"
    );
    // at the default viscosity the cap is never reached and changes no bit
    let (_, capped, r, d_cap) = run(500.0, 0.5, 0.5).unwrap();
    assert!(capped == 0 && r < 0.25, "peak {r}");
    let (_, _, _, d_off) = run(500.0, 0.5, 0.0).unwrap();
    assert_eq!(d_cap, d_off);
}
