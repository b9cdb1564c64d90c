//! The regularised band (`Material::band_length` ℓ > 0): its averages are the weighted means
//! its definition states (recomputed here from the state and the scene's geometry), the notch
//! hides its faces from each other, and the new model keeps every digest property the local
//! one has: the same bits for any thread count or executor, for any number of parts of a
//! split run, and across a checkpoint; the cross-target checks are in `wasm.rs` (wasm32) and `determinism.rs` (bare metal).

use shearband_cli::{pool, Buffers, Rayon, Team};
use shearband_core::checkpoint::{Reader, Writer};
use shearband_core::sim::NeedMarking;
use shearband_core::{Executor, Material, Scene, SceneSpec, Sim};
use shearband_tests::cases::{cleaving_zrr, digest_on, regularised_zrr};

const STEPS: u64 = 400;

fn run<E: Executor>(spec: SceneSpec, steps: u64, ex: Option<&E>) -> (u64, u64) {
    digest_on(spec, steps, ex)
}

/// The serial digest of `spec` after [`STEPS`] steps, asserted equal on 1, 2 and 3 threads and
/// a rayon pool.
fn same_bits_on_every_executor(spec: &SceneSpec) -> (u64, u64) {
    let d0 = run(spec.clone(), STEPS, None::<&Team>);
    for t in [1, 2, 3] {
        assert_eq!(
            run(spec.clone(), STEPS, Some(&Team::new(t))),
            d0,
            "{t} threads"
        );
    }
    let p = pool(2);
    assert_eq!(
        run(spec.clone(), STEPS, Some(&Rayon { pool: &p })),
        d0,
        "rayon"
    );
    d0
}

/// The digest of `spec` after [`STEPS`] serial steps with the skip of cold neighbourhoods on
/// or off ([`Sim::set_nonlocal_skip`]).
fn digest_with_skip(spec: &SceneSpec, skip: bool) -> (u64, u64) {
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    sim.set_nonlocal_skip(skip);
    for _ in 0..STEPS {
        sim.step().unwrap();
    }
    sim.digest()
}

/// The digest of `spec` after [`STEPS`] steps on `threads` threads with the skip of cold
/// neighbourhoods on and the cells to average found by `how` ([`Sim::set_need_marking`]).
fn digest_with_marking(spec: &SceneSpec, how: NeedMarking, threads: usize) -> (u64, u64) {
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    sim.set_need_marking(how);
    let team = Team::new(threads);
    for _ in 0..STEPS {
        sim.step_with(&team).unwrap();
    }
    sim.digest()
}

/// The digest of `spec` after [`STEPS`] steps, the state saved after `at` of them and
/// restored into a new solver that takes the rest.
fn digest_through_restart(spec: &SceneSpec, at: u64) -> (u64, u64) {
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene.clone(), &mut b.f64s, &mut b.u32s).unwrap();
    for _ in 0..at {
        sim.step().unwrap();
    }
    let mut bytes = Vec::new();
    let mut sink = |x: &[u8]| bytes.extend_from_slice(x);
    sim.save_state(&mut Writer::new(&mut sink));
    drop(sim);
    let mut b2 = Buffers::for_scene(&scene);
    let mut again = Sim::new(scene, &mut b2.f64s, &mut b2.u32s).unwrap();
    again.restore_state(&mut Reader::new(&bytes)).unwrap();
    for _ in at..STEPS {
        again.step().unwrap();
    }
    again.digest()
}

/// Whether the segment p-q crosses the segment a-b (strictly on a-b's line, inclusive at
/// its ends): the notch's centre line hides what lies across it.
fn crosses(p: [f64; 2], q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let o = |u: [f64; 2], v: [f64; 2], w: [f64; 2]| {
        (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    };
    let (d1, d2) = (o(a, b, p), o(a, b, q));
    let (d3, d4) = (o(p, q, a), o(p, q, b));
    d1 * d2 < 0.0 && d3 * d4 <= 0.0
}

/// After the band onset, every point's averages are `T₀ + Σ K S_T / Σ K W` over the material
/// not eroded (the rise clipped at full softening, `κ ln((1 + δ)/δ)`) and `Σ K S_ε / Σ K W_s`
/// over the intact material for ε̄ and ε̄̇, over the cells with a Gauss point whose centres lie
/// within ℓ and are visible, `K = (1 − r²/ℓ²)²`: recomputed here from the point state, the
/// cells' centres in the scene and the notch's centre line. The sums run in another order here, so they agree to
/// rounding: 1e-12 relative (about 5000 ulps of a sum of a few hundred terms).
#[test]
fn averages_are_the_weighted_means_of_the_visible_intact_material() {
    check_averages(regularised_zrr());
}

/// `spec` run past its first band fluid: every checked point's averages are the weighted
/// means of the definition over the cells at the averaging centres within `ℓ` of its own
/// cell's (`Scene::averaging_centre`: the cell centre without an averaging cell), not
/// across the notch.
fn check_averages(spec: SceneSpec) {
    let slots = spec.slots.clone();
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    // past the first band fluid (whose temperature enters the averages, its strain not)
    let fluid = |sim: &Sim<'_>| sim.phases().iter().filter(|&&p| p == 1).count();
    while sim.steps() < STEPS || (fluid(&sim) == 0 && sim.steps() < 4000) {
        sim.step().unwrap();
    }
    assert!(fluid(&sim) > 0, "no band fluid by step {}", sim.steps());
    sim.refresh_nonlocal();
    let m = *sim.material();
    let ell = m.band_length;
    let nq = sim.qpoints();
    let cells = sim.qp_cells().to_vec();
    // each cell's first point and its sums: the volume and the temperature rise (clipped at
    // full softening) of its points not eroded, the volume, ε̄ and ε̄̇ of its intact points
    let sat = m.softening_temp * ((1.0 + m.softening) / m.softening).ln();
    let mut first: Vec<usize> = Vec::new();
    let mut sums: Vec<[f64; 5]> = Vec::new();
    let mut cell_of = vec![0usize; nq];
    for q in 0..nq {
        if q == 0 || cells[q] != cells[q - 1] {
            first.push(q);
            sums.push([0.0; 5]);
        }
        let c = first.len() - 1;
        cell_of[q] = c;
        let (p, w) = (sim.phases()[q], sim.qp_weights()[q]);
        let s = &mut sums[c];
        if p != 2 {
            s[0] += w;
            s[1] += w * (sim.temperature()[q] - m.t0).min(sat);
        }
        if p == 0 {
            s[2] += w;
            s[3] += w * sim.eff_strain()[q];
            s[4] += w * sim.strain_rate()[q];
        }
    }
    let centre: Vec<[f64; 3]> = first
        .iter()
        .map(|&q| sim.scene().averaging_centre(cells[q]))
        .collect();
    let hot: Vec<usize> = (0..nq)
        .filter(|&q| sim.temperature()[q] > m.t0 + 5.0)
        .collect();
    assert!(
        hot.len() > 20,
        "the case has no band yet: {} hot points",
        hot.len()
    );
    let mut checked = 0;
    let mut across = 0;
    for q in (0..nq).step_by(29).chain(hot.iter().copied()) {
        let i = cell_of[q];
        if sums[i][2] == 0.0 {
            continue;
        }
        let ci = centre[i];
        let mut acc = [0.0f64; 5];
        // the largest cell mean of each variable over the list: a pair exactly ℓ apart on
        // the lattice has K of rounding size (1e-30), computed differently here and there
        let mut scale = [0.0f64; 5];
        let mut seen: Vec<u32> = Vec::new();
        for (j, cj) in centre.iter().enumerate() {
            let r2 = (cj[0] - ci[0]).powi(2) + (cj[1] - ci[1]).powi(2) + (cj[2] - ci[2]).powi(2);
            if r2 >= ell * ell {
                continue;
            }
            let hidden = slots
                .iter()
                .any(|s| crosses([ci[0], ci[1]], [cj[0], cj[1]], s.a, s.b));
            if hidden {
                across += 1;
                continue;
            }
            seen.push(first[j] as u32);
            let k = (1.0 - r2 / (ell * ell)).powi(2);
            for (a, s) in acc.iter_mut().zip(sums[j]) {
                *a += k * s;
            }
            for (v, wv) in [(1, 0), (3, 2), (4, 2)] {
                if sums[j][wv] > 0.0 {
                    scale[v] = scale[v].max((sums[j][v] / sums[j][wv]).abs());
                }
            }
        }
        let mut listed: Vec<u32> = sim.nonlocal_cells(q).collect();
        listed.sort_unstable();
        assert_eq!(listed, seen, "point {q}: the cells its average runs over");
        let got = sim.nonlocal_average(q).unwrap();
        let want = [m.t0 + acc[1] / acc[0], acc[3] / acc[2], acc[4] / acc[2]];
        for ((g, w), v) in [got.temp, got.ebar, got.rate]
            .into_iter()
            .zip(want)
            .zip([1, 3, 4])
        {
            assert!(
                (g - w).abs() <= 1e-12 * w.abs().max(scale[v]),
                "point {q}: average {g} against {w}"
            );
        }
        checked += 1;
    }
    assert!(checked > 500, "{checked} points checked");
    eprintln!(
        "step {}: {checked} points checked, {} band-fluid points, {across} pairs hidden",
        sim.steps(),
        fluid(&sim)
    );
    assert!(
        across > 0,
        "no pair was hidden by the notch: the case does not test it"
    );
}

/// [`regularised_zrr`] (band path at 0.5 mm, the level above at 1 mm) with its averages on
/// cells of 1 mm (`Material::band_cell`).
fn boxed_zrr() -> SceneSpec {
    let mut spec = regularised_zrr();
    spec.material.band_cell = 1e-3;
    spec
}

/// With an averaging cell `H` equal to the next coarser level's cell size, each finer cell
/// averages at the centre of the coarser lattice's cell that holds it (the block's corner lies
/// on that lattice, so its boxes are the coarser cells), the cells of one box read the same
/// averages to the bit, and those averages are the weighted means of the definition over the
/// box centres (the averages of a grid of the coarser cells, whatever the particles' spacing).
#[test]
fn an_averaging_cell_puts_the_finer_cells_on_the_coarser_grid() {
    let spec = boxed_zrr();
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let blocks = scene.blocks().to_vec();
    let (fine, parent) = (&blocks[2], &blocks[1]);
    assert_eq!(
        (fine.h[0], parent.h[0]),
        (0.5e-3, 1e-3),
        "the levels the test reads"
    );
    let mut at: std::collections::BTreeMap<[u64; 2], Vec<u32>> = Default::default();
    let mut fine_cells = 0;
    for s in 0..scene.sites() {
        if !scene.has_gauss(s) {
            continue;
        }
        let (bi, _) = scene.locate(s);
        let (c, a) = (scene.cell_centre(s), scene.averaging_centre(s));
        if bi != 2 {
            assert_eq!(a, c, "a cell at least 1 mm wide averages at its own centre");
            continue;
        }
        fine_cells += 1;
        // (to 1e-12 m: rounding is of order 1e-17 m here, a wrong box 0.25 mm off)
        for d in 0..2 {
            let k = ((c[d] - parent.origin[d]) / parent.h[d]).floor();
            let want = parent.origin[d] + (k + 0.5) * parent.h[d];
            assert!(
                (a[d] - want).abs() <= 1e-12,
                "cell {s} at {c:?}: averaging centre {a:?}, its parent's {want} on axis {d}"
            );
        }
        at.entry([a[0].to_bits(), a[1].to_bits()])
            .or_default()
            .push(s);
    }
    // four fine cells a box (the level spans whole 1 mm cells, and the notch's line runs along
    // their edges)
    assert!(fine_cells > 3000, "{fine_cells} fine cells");
    assert!(at.values().all(|v| v.len() == 4));
    assert_eq!(at.len() * 4, fine_cells);
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    for _ in 0..STEPS {
        sim.step().unwrap();
    }
    sim.refresh_nonlocal();
    let cells = sim.qp_cells().to_vec();
    let mut first_of = std::collections::BTreeMap::new();
    for (q, &c) in cells.iter().enumerate() {
        first_of.entry(c).or_insert(q);
    }
    let bits = |q: usize| {
        let v = sim.nonlocal_average(q).unwrap();
        [v.temp.to_bits(), v.ebar.to_bits(), v.rate.to_bits()]
    };
    let mut heated = 0;
    for sites in at.values() {
        let qs: Vec<usize> = sites.iter().map(|s| first_of[s]).collect();
        assert!(
            qs.iter().all(|&q| bits(q) == bits(qs[0])),
            "the cells {sites:?} of one box read different averages"
        );
        heated += (sim.nonlocal_average(qs[0]).unwrap().temp > sim.material().t0) as usize;
    }
    assert!(
        heated > 10,
        "only {heated} boxes have heated: the test reads nothing"
    );
    drop(sim);
    check_averages(spec);
}

/// The averaging cell keeps the bits on every executor, on a split run's parts and across a
/// restart, and changes the run (the averages act on the coarser cells).
#[test]
fn an_averaging_cell_keeps_every_digest_property() {
    let spec = boxed_zrr();
    let d0 = same_bits_on_every_executor(&spec);
    assert_ne!(run(regularised_zrr(), STEPS, None::<&Team>), d0);
    assert_eq!(digest_through_restart(&spec, STEPS / 2), d0);
    assert_eq!(split_digest(&spec, STEPS, 2, true), d0, "2 parts");
}

/// An averaging cell wider than `ℓ`, without `ℓ`, not positive and finite, or not a whole
/// multiple of a finer cell size is refused, naming `band_cell`.
#[test]
fn bad_averaging_cells_are_refused() {
    for (l, hb) in [
        (1e-3, 2e-3),
        (0.0, 1e-4),
        (1e-3, -1e-4),
        (1e-3, f64::NAN),
        (1e-3, f64::INFINITY),
    ] {
        let mut m = Material::c300();
        (m.band_length, m.band_cell) = (l, hb);
        assert_eq!(m.validate(), Err("band_cell"), "ℓ {l}, H {hb}");
    }
    let mut spec = regularised_zrr();
    spec.material.band_cell = 0.75e-3;
    assert!(matches!(
        Scene::new_checked(spec),
        Err(shearband_core::SpecError::Material("band_cell"))
    ));
    // (2 mm is twice the 1 mm level's cells and four times the 0.5 mm level's)
    let mut spec = regularised_zrr();
    spec.material.band_cell = 2e-3;
    assert!(Scene::new_checked(spec).is_ok());
}

/// Thread counts, a work-stealing pool and the serial executor give the same bits, and the
/// regularised run's bits are not the local model's (the averages act).
#[test]
fn regularised_runs_are_thread_count_independent() {
    let spec = regularised_zrr();
    let d0 = same_bits_on_every_executor(&spec);
    let mut local = spec;
    local.material.band_length = 0.0;
    assert_ne!(
        run(local, STEPS, None::<&Team>),
        d0,
        "ℓ = 2 mm changes the run"
    );
}

/// Skipping the averages of cells whose neighbourhood has zero sums changes no bit.
#[test]
fn skipping_cold_neighbourhoods_keeps_the_bits() {
    let spec = regularised_zrr();
    assert_eq!(
        digest_with_skip(&spec, true),
        digest_with_skip(&spec, false)
    );
}

/// Marking the lists of the cells with nonzero sums and searching each cell's own list find
/// the same cells to average (the lists are symmetric), with and without cleavage with a
/// length (whose stressed cells are marked too, and whose point stage reads the flags the
/// search borrows): each gives the bits of averaging every cell.
#[test]
fn both_ways_of_finding_the_cells_to_average_keep_the_bits() {
    for spec in [regularised_zrr(), cleaving_zrr(1e9, 1e9)] {
        let all = digest_with_skip(&spec, false);
        for how in [NeedMarking::Lists, NeedMarking::Search, NeedMarking::Auto] {
            for threads in [1, 2] {
                assert_eq!(
                    digest_with_marking(&spec, how, threads),
                    all,
                    "{how:?} on {threads} threads"
                );
            }
        }
    }
}

/// A state saved mid-run and restored into a new solver goes on to the same bits: the
/// averages are derived from the saved point state at each step's start.
#[test]
fn a_regularised_run_restarts_to_the_same_bits() {
    let spec = regularised_zrr();
    assert_eq!(
        digest_through_restart(&spec, STEPS / 2),
        run(spec, STEPS, None::<&Team>)
    );
}

/// The model's inputs are checked at the boundary: ℓ out of range, ℓ with the crack-band
/// width, `m` out of range, and a split run of a regularised scene.
#[test]
fn bad_regularisation_inputs_are_refused() {
    let ok = Material::c300();
    for (l, w, m, field) in [
        (5e-6, 0.0, 1.0, "band_length"),
        (2e-2, 0.0, 1.0, "band_length"),
        (1e-3, 1e-4, 1.0, "band_length"),
        (f64::NAN, 0.0, 1.0, "band_length"),
        (1e-3, 0.0, 0.5, "nonlocal_m"),
        (1e-3, 0.0, f64::NAN, "nonlocal_m"),
    ] {
        let mut bad = ok;
        bad.band_length = l;
        bad.band_width = w;
        bad.nonlocal_m = m;
        assert_eq!(bad.validate(), Err(field), "ℓ {l}, w {w}, m {m}");
    }
}

/// The 2D shear layer (`shearband_tests::layer2d`: a strip in simple shear at 1e5 /s with a
/// 20 K temperature bump at mid-height): with ℓ = 1 mm the stress collapses at the same time
/// at h = ℓ/4 and ℓ/8 (3 %: the measured difference is 0.3 %, the output resolution of `t_c`
/// is one step, 0.5 % of it at ℓ/4), while the local model's collapse moves earlier with
/// every halving of the spacing (the band is one cell wide: 2.49 → 2.11 µs measured, so more
/// than 10 % apart).
#[test]
fn a_regularised_shear_layer_collapses_at_a_time_the_spacing_does_not_set() {
    use shearband_tests::layer2d::{run, Setup};
    let ell = 1e-3;
    let t = |h: f64, l: f64| run(Setup::new(1e5, h, l)).collapse.expect("collapse");
    let (a, b) = (t(ell / 4.0, ell), t(ell / 8.0, ell));
    let (la, lb) = (t(ell / 4.0, 0.0), t(ell / 8.0, 0.0));
    eprintln!("t_c regularised {a:e} {b:e}, local {la:e} {lb:e}");
    assert!((a - b).abs() < 0.03 * b, "regularised: {a:e} vs {b:e}");
    assert!((la - lb).abs() > 0.10 * lb, "local: {la:e} vs {lb:e}");
}

/// Under multi-rate stepping the averages are taken each step from the points' last states
/// (a coarse point updated every 4 steps keeps its values between): the same bits for any
/// thread count, and not the single-rate bits.
#[test]
fn regularised_multi_rate_runs_are_thread_count_independent() {
    let mut spec = regularised_zrr();
    spec.time_stepping = shearband_core::TimeStepping::Multi;
    assert!(Scene::new_checked(spec.clone()).unwrap().max_step_ratio() > 1);
    let d0 = run(spec.clone(), STEPS, None::<&Team>);
    for t in [1, 2] {
        assert_eq!(
            run(spec.clone(), STEPS, Some(&Team::new(t))),
            d0,
            "{t} threads"
        );
    }
    assert_ne!(run(regularised_zrr(), STEPS, None::<&Team>), d0);
}

/// The regularised solid band (the layer's plastic strain-rate profile when its first point
/// turns fluid, before the one-cell fluid core forms) has a width the spacing does not set:
/// at 1e4 /s with ℓ = 1 mm its FWHM is 0.452 mm at h = ℓ/8 and 0.448 mm at ℓ/16 (measured;
/// asserted within 5 %), while the local band's narrows with h (0.182 → 0.143 mm: more than
/// 15 % apart). About 50 s in release.
#[test]
fn the_regularised_solid_band_has_a_width_the_spacing_does_not_set() {
    use shearband_tests::layer2d::{run, Setup};
    let ell = 1e-3;
    let w = |h: f64, l: f64| {
        let m = run(Setup::new(1e4, h, l));
        assert!(m.first_fluid.is_some(), "no fluid at h = {h:e}, ℓ = {l:e}");
        m.fluid_width_rate
    };
    let (a, b) = (w(ell / 8.0, ell), w(ell / 16.0, ell));
    let (la, lb) = (w(ell / 8.0, 0.0), w(ell / 16.0, 0.0));
    eprintln!("solid band width: regularised {a:e} {b:e}, local {la:e} {lb:e}");
    assert!((a - b).abs() < 0.05 * b, "regularised: {a:e} vs {b:e}");
    assert!((la - lb).abs() > 0.15 * lb, "local: {la:e} vs {lb:e}");
}

/// The tie of ℓ to the steel (docs/validation.md, "Against the 1D reference"): with the fluid
/// transition's critical strains scaled by k = 0.38 at ℓ = 1 mm, the 2D layer's work per unit
/// band area up to collapse is the resolved 1D band's at the layer's set-up (1e4 /s, H = 8 mm,
/// V = 80 m/s, conduction on in 1D): 415 against 432 kJ/m² measured at h = ℓ/4 and 4 µm,
/// asserted within 10 % (the 1D value itself moves 5 % between 4 and 2 µm), while the
/// paper's constants (k = 1) do 1.8× the work. And the tie holds at that slip velocity only:
/// at H = 4 mm (V = 40 m/s) the same k does twice the steel's work (303 against 137 kJ/m²;
/// asserted above 1.5×), which is why the tie is stated as one at 80 m/s. About 2 s.
#[test]
fn the_tied_band_does_the_steels_work_at_the_velocity_it_was_tied_at() {
    let layer = |k: f64, height: f64| layer_work(1e-3, 1.0, k, height);
    let (tied, paper, reference) = (layer(0.38, 8e-3), layer(1.0, 8e-3), steel_work(8e-3));
    eprintln!("V = 80 m/s: tied {tied:e}, paper's constants {paper:e}, steel {reference:e} J/m^2");
    assert!(
        (tied / reference - 1.0).abs() < 0.10,
        "{tied:e} vs {reference:e}"
    );
    assert!(paper > 1.5 * reference, "{paper:e} vs {reference:e}");
    let (tied40, reference40) = (layer(0.38, 4e-3), steel_work(4e-3));
    eprintln!("V = 40 m/s: tied {tied40:e}, steel {reference40:e} J/m^2");
    assert!(tied40 > 1.5 * reference40, "{tied40:e} vs {reference40:e}");
}

/// Work per unit band area to collapse of the 2D layer at 1e4 /s (`shearband_tests::layer2d`),
/// band length `ell` at h = ℓ/4, over-nonlocal factor `m`, the critical strains times `k`,
/// height `height` (so V = 1e4 /s × height).
fn layer_work(ell: f64, m: f64, k: f64, height: f64) -> f64 {
    let mut s = shearband_tests::layer2d::Setup::new(1e4, ell / 4.0, ell);
    s.mat.nonlocal_m = m;
    s.mat.eps1 *= k;
    s.mat.eps2 *= k;
    s.height = height;
    shearband_tests::layer2d::run(s).work
}

/// The resolved 1D band's work at the same set-up (`shearband_tests::layer1d`, 4 µm at the
/// band, conduction on, the layer's 20 K bump of 0.5 mm).
fn steel_work(height: f64) -> f64 {
    let mut s = shearband_tests::layer1d::Setup::new(1e4, 4e-6, true);
    s.thickness = height;
    s.bump = 20.0;
    s.bump_width = 0.5e-3;
    shearband_tests::layer1d::run(s).gamma
}

/// The over-nonlocal band's ties at the three lengths of the sensitivity study
/// (docs/validation.md, "The transition's sensitivity to ℓ"): with m = 2 the critical strains
/// scaled by k = 0.42, 0.34 (the named model's, `presets::REGULARISED`) and 0.36 at ℓ = 0.5,
/// 1 and 2 mm make the 2D layer (h = ℓ/4, the set-up above) do the resolved 1D band's work,
/// within the 10 % of the test above (413-414 against 432 kJ/m² measured); and the paper's
/// constants (k = 1) do more than 1.3× it at every length (1.53× at 0.5 mm, 3.75× at 2 mm),
/// so each tie is a cut its length needs, not a no-op. About 10 s.
#[test]
fn the_over_nonlocal_ties_do_the_steels_work_at_each_length() {
    let named = shearband_core::presets::REGULARISED;
    let k1 = named.eps1 / Material::c300().eps1;
    let steel = steel_work(8e-3);
    for (ell, k) in [(0.5e-3, 0.42), (named.band_length, k1), (2e-3, 0.36)] {
        let (tied, paper) = (
            layer_work(ell, named.nonlocal_m, k, 8e-3),
            layer_work(ell, named.nonlocal_m, 1.0, 8e-3),
        );
        eprintln!(
            "l = {ell:e} m, m = 2: tied (k = {k}) {tied:e}, k = 1 {paper:e}, steel {steel:e} J/m^2"
        );
        assert!(
            (tied / steel - 1.0).abs() < 0.10,
            "l = {ell:e}: {tied:e} vs {steel:e}"
        );
        assert!(paper > 1.3 * steel, "l = {ell:e}: {paper:e} vs {steel:e}");
    }
}

/// The cleavage events of each step of `spec` over `steps` steps: (step, position), and the
/// events dropped from a full log.
fn cleavages_dropped(spec: SceneSpec, steps: u64) -> (Vec<(u64, [f64; 3])>, u64) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let mut out = Vec::new();
    for k in 0..steps {
        sim.step().unwrap();
        sim.drain_events(|e| {
            if e.kind == shearband_core::EventKind::Cleavage {
                out.push((k, e.at));
            }
        });
    }
    (out, sim.events_dropped())
}

/// [`cleavages_dropped`] of a run that drops none.
fn cleavages(spec: SceneSpec, steps: u64) -> Vec<(u64, [f64; 3])> {
    let (ev, dropped) = cleavages_dropped(spec, steps);
    assert_eq!(dropped, 0);
    ev
}

/// The size of the cell holding `p`: the finest block that contains it.
fn cell_size(scene: &Scene, p: [f64; 3]) -> f64 {
    scene
        .blocks()
        .iter()
        .filter(|b| {
            (0..2).all(|a| p[a] >= b.origin[a] && p[a] <= b.origin[a] + b.cells[a] as f64 * b.h[a])
        })
        .map(|b| b.h[0])
        .fold(f64::INFINITY, f64::min)
}

/// Cleavage with a length keeps every digest property: thread counts, a work-stealing pool,
/// the skip of cold neighbourhoods and a checkpoint mid-run give the same bits. At 1 GPa (both
/// strengths) the notch root cleaves within the 400 steps (28 cells measured; the test asks
/// for at least one, or the rule would not be exercised), and the run's bits differ from the
/// same scene without it.
#[test]
fn cleavage_with_a_length_keeps_the_bits_for_any_executor_and_across_a_restart() {
    let spec = cleaving_zrr(1e9, 1e9);
    assert!(
        !cleavages(spec.clone(), STEPS).is_empty(),
        "the rule must act"
    );
    let d0 = same_bits_on_every_executor(&spec);
    assert_ne!(run(cleaving_zrr(0.0, 1e9), STEPS, None::<&Team>), d0);
    assert_eq!(digest_with_skip(&spec, false), d0, "without the skip");
    // (mid-way through the notch root's cleavage, which starts near step 270)
    assert_eq!(digest_through_restart(&spec, 300), d0, "restarted");
}

/// A crack with a length grows one cell of a neighbourhood at a time: no two cleavage events
/// of one step lie closer than `ℓ` less their half cell diagonals (the events are at points,
/// the rule compares the cells' centres), unless the notch lies between them. The plain average with
/// the paper's cell rule (erode every cell whose average passes) eroded regions about `ℓ` wide
/// at once (docs/validation.md), so this can fail.
#[test]
fn cleavage_with_a_length_erodes_one_cell_of_a_neighbourhood_a_step() {
    let spec = cleaving_zrr(0.5e9, 0.5e9);
    let ell = spec.material.band_length;
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let notch = spec.slots[0];
    let ev = cleavages(spec, STEPS);
    let steps: std::collections::BTreeSet<u64> = ev.iter().map(|e| e.0).collect();
    // (at 0.5 GPa: 417 events measured, in many steps with several)
    assert!(ev.len() > steps.len(), "some step has two or more events");
    let mut pairs = 0;
    for (k, a) in ev.iter().enumerate() {
        for b in &ev[k + 1..] {
            if a.0 != b.0 {
                continue;
            }
            pairs += 1;
            let (pa, pb) = ([a.1[0], a.1[1]], [b.1[0], b.1[1]]);
            let r = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt();
            let hidden = crosses(pa, pb, [notch.a[0], notch.a[1]], [notch.b[0], notch.b[1]]);
            let slack =
                (cell_size(&scene, a.1) + cell_size(&scene, b.1)) / std::f64::consts::SQRT_2;
            assert!(
                hidden || r >= ell - slack,
                "step {}: events {:?} and {:?} are {r:e} m apart (ℓ {ell:e}, slack {slack:e})",
                a.0,
                a.1,
                b.1
            );
        }
    }
    assert!(pairs > 0);
}

/// With a length the paper's point test is not enough: a point strength of 0.1 GPa, which
/// cleaves the notch root at once without the option, cleaves nothing when the averaged
/// strength is out of reach (1 TPa); and the point test still holds the averaged one back (an
/// averaged strength of 0.5 GPa cleaves fewer cells under a point strength of 1 GPa than
/// under 0.5 GPa: 173 and 417 measured).
#[test]
fn cleavage_with_a_length_asks_both_tests() {
    let (ev, dropped) = cleavages_dropped(cleaving_zrr(0.0, 1e8), STEPS);
    assert!(ev.len() as u64 + dropped > 0);
    assert!(cleavages(cleaving_zrr(1e12, 1e8), STEPS).is_empty());
    let both = cleavages(cleaving_zrr(0.5e9, 1e9), STEPS).len();
    assert!(both > 0 && both < cleavages(cleaving_zrr(0.5e9, 0.5e9), STEPS).len());
}

/// The averaged strength for a toughness, `0.6333 K_c/√ℓ`, is the band's weighted average of
/// the mode-I tip field `K cos(θ/2)(1 + |sin(θ/2)|)/√(2π r)` over the disc of radius `ℓ`:
/// integrated here by quadrature (`r = u²` removes the singularity; midpoint rules of 2000 ×
/// 2000 points, whose error is far below the 1e-6 asked).
#[test]
fn the_averaged_strength_for_a_toughness_is_the_tip_fields_average() {
    let mut m = Material::c300();
    m.band_length = 1e-3;
    let (ell, k) = (m.band_length, 85e6);
    let n = 2000;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        let u = (i as f64 + 0.5) / n as f64 * ell.sqrt();
        let r = u * u;
        let w = (1.0 - r * r / (ell * ell)).powi(2) * r * 2.0 * u; // K(r) r dr, dr = 2u du
        for j in 0..n {
            let th =
                -std::f64::consts::PI + (j as f64 + 0.5) / n as f64 * 2.0 * std::f64::consts::PI;
            let s1 = k * (th / 2.0).cos() * (1.0 + (th / 2.0).sin().abs())
                / (2.0 * std::f64::consts::PI * r).sqrt();
            num += w * s1;
            den += w;
        }
    }
    let avg = num / den;
    let got = m.cleavage_strength_for(k);
    assert!((got / avg - 1.0).abs() < 1e-6, "{got:e} against {avg:e}");
    assert!((got - 1.702e9).abs() < 1e6, "{got:e}");
    m.band_length = 0.0;
    assert_eq!(m.cleavage_strength_for(k), 0.0);
}

/// Its strength is checked at the boundary: 0 or positive and finite, and only with ℓ > 0.
#[test]
fn bad_cleavage_lengths_are_refused() {
    let mut m = Material::c300();
    m.band_length = 1e-3;
    for bad in [-1e9, f64::NAN, f64::INFINITY] {
        m.sigma_cr_nl = bad;
        assert_eq!(m.validate(), Err("sigma_cr_nl"), "{bad}");
    }
    m.sigma_cr_nl = 3e9;
    assert_eq!(m.validate(), Ok(()));
    m.band_length = 0.0;
    assert_eq!(m.validate(), Err("sigma_cr_nl"), "without ℓ");
}

/// The cells that cleave in a step are the ones the rule names, recomputed here from the state
/// at the step's start: each cell's largest point stress `max σ₁` (intact points), its average
/// `σ̃₁ = Σ_j K Σ_q w σ₁ / Σ_j K Σ_q w` over the solver's list (checked against the geometry
/// in `averages_are_the_weighted_means_of_the_visible_intact_material`), in the solver's
/// order so that the comparison with the thresholds is exact, and the winner of each
/// neighbourhood. Over every step of the run that has cleavage (σ_cr 1 GPa, σ_nl 0.5 GPa).
#[test]
fn the_cells_that_cleave_are_the_ones_the_rule_names() {
    let spec = cleaving_zrr(0.5e9, 1e9);
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let m = *sim.material();
    let (sp, sc) = (m.sigma_cr, m.sigma_cr_nl);
    let inv_l2 = 1.0 / (m.band_length * m.band_length);
    let nq = sim.qpoints();
    let cells = sim.qp_cells().to_vec();
    let mut first: Vec<usize> = Vec::new();
    let mut cell_of = vec![0usize; nq];
    for q in 0..nq {
        if q == 0 || cells[q] != cells[q - 1] {
            first.push(q);
        }
        cell_of[q] = first.len() - 1;
    }
    let nc = first.len();
    let ends: Vec<usize> = (0..nc)
        .map(|i| first.get(i + 1).copied().unwrap_or(nq))
        .collect();
    let centre: Vec<[f64; 3]> = first
        .iter()
        .map(|&q| sim.scene().cell_centre(cells[q]))
        .collect();
    let index_of: std::collections::HashMap<u32, usize> = first
        .iter()
        .enumerate()
        .map(|(i, &q)| (q as u32, i))
        .collect();
    let list: Vec<Vec<usize>> = first
        .iter()
        .map(|&q| sim.nonlocal_cells(q).map(|f| index_of[&f]).collect())
        .collect();
    let (mut steps_with, mut chosen_total) = (0, 0);
    for _ in 0..STEPS {
        // the rule, from the state at the start of the step
        let intact = |q: usize| sim.phases()[q] == 0;
        let smax: Vec<f64> = (0..nc)
            .map(|i| {
                (first[i]..ends[i])
                    .filter(|&q| intact(q))
                    .map(|q| sim.max_principal(q))
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut want = std::collections::BTreeSet::new();
        let passes: Vec<bool> = (0..nc)
            .map(|i| {
                if smax[i] < sp {
                    return false;
                }
                let (mut ss, mut w) = (0.0, 0.0);
                for &j in &list[i] {
                    let (mut sj, mut wj) = (0.0, 0.0);
                    for q in (first[j]..ends[j]).filter(|&q| intact(q)) {
                        wj += sim.qp_weights()[q];
                        sj += sim.qp_weights()[q] * sim.max_principal(q);
                    }
                    let d: Vec<f64> = (0..3).map(|a| centre[j][a] - centre[i][a]).collect();
                    let u = 1.0 - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * inv_l2;
                    ss += u * u * sj;
                    w += u * u * wj;
                }
                ss / w >= sc
            })
            .collect();
        for i in (0..nc).filter(|&i| passes[i]) {
            let beaten = list[i].iter().any(|&j| {
                j != i && passes[j] && (smax[j] > smax[i] || (smax[j] == smax[i] && j < i))
            });
            if !beaten {
                want.insert(i);
            }
        }
        sim.step().unwrap();
        let mut got = std::collections::BTreeSet::new();
        sim.drain_events(|e| {
            if e.kind == shearband_core::EventKind::Cleavage {
                got.insert(cell_of[e.point as usize]);
            }
        });
        assert_eq!(got, want, "step {}", sim.steps());
        if !want.is_empty() {
            steps_with += 1;
            chosen_total += want.len();
        }
    }
    // (measured: 173 cells over 93 steps)
    assert!(
        steps_with > 10 && chosen_total > steps_with,
        "{steps_with} steps, {chosen_total} cells"
    );
}

/// Under multi-rate stepping a cell cleaves only at a step where all its points are updated
/// (as the paper's test, which runs in the update): every cleavage event's cell has step
/// ratios dividing the step, some of them coarse; and the bits are the same on 1 and 2
/// threads.
#[test]
fn cleavage_with_a_length_under_multi_rate_waits_for_the_cells_update() {
    let mut spec = cleaving_zrr(0.5e9, 0.5e9);
    spec.time_stepping = shearband_core::TimeStepping::Multi;
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let cells = sim.qp_cells().to_vec();
    let (mut events, mut coarse) = (0, 0);
    for _ in 0..STEPS {
        let ratios = sim.step_ratios().to_vec();
        sim.step().unwrap();
        let n = sim.steps();
        let mut evs = Vec::new();
        sim.drain_events(|e| {
            if e.kind == shearband_core::EventKind::Cleavage {
                evs.push(e.point as usize);
            }
        });
        for q in evs {
            events += 1;
            let c = cells[q];
            let (mut a, mut z) = (q, q);
            while a > 0 && cells[a - 1] == c {
                a -= 1;
            }
            while z + 1 < cells.len() && cells[z + 1] == c {
                z += 1;
            }
            for (p, &r) in ratios.iter().enumerate().take(z + 1).skip(a) {
                assert!(
                    n.is_multiple_of(r as u64),
                    "step {n}: point {p} of ratio {r}"
                );
            }
            if ratios[q] > 1 {
                coarse += 1;
            }
        }
    }
    assert!(
        events > 0 && coarse > 0,
        "{events} events, {coarse} on coarse cells"
    );
    let d1 = run(spec.clone(), STEPS, Some(&Team::new(1)));
    assert_eq!(run(spec, STEPS, Some(&Team::new(2))), d1);
}

/// The digest after `steps` steps of `spec` split into `n` parts (ranks as threads), with the
/// cell halo's exchange of the averaging sums, or without it (`exchange = false`: each part's
/// cells it does not compute keep zero sums, as if nothing there had heated, strained or been
/// stressed: the control showing the exchange is needed).
fn split_digest(spec: &SceneSpec, steps: u64, n: usize, exchange: bool) -> (u64, u64) {
    use shearband_cli::dist::{self, Comm};
    let d = dist::on_local_ranks(n, |comm: &dyn Comm| {
        let scene = Scene::new_checked(spec.clone()).unwrap();
        let part = shearband_core::Part {
            rank: comm.rank() as u32,
            ranks: n as u32,
        };
        let mut scratch = vec![0u32; 2 * scene.sites() as usize];
        let plan = shearband_core::Plan::new_part(&scene, part, &mut scratch).unwrap();
        let mut f64s = vec![0.0f64; plan.f64_words()];
        let mut u32s = vec![0u32; plan.u32_words()];
        let mut sim = Sim::with_plan(scene, plan, &mut f64s, &mut u32s).unwrap();
        // (the parts keep cells they do not compute: what the exchange is for)
        assert!(sim.nonlocal_sites().any(|(_, computed)| !computed));
        let mut h = dist::halo(&sim, comm);
        dist::exchange_field(sim.masses_mut(), 1, &mut h, comm);
        let mut cells = dist::cell_halo(&sim, comm).unwrap();
        for _ in 0..steps {
            sim.step_split(
                &shearband_core::Serial,
                &mut |e| dist::agree(e, comm),
                &mut |sums, w| {
                    if exchange {
                        dist::exchange_field(sums, w, &mut cells, comm)
                    }
                },
            )
            .unwrap();
            let dim = sim.dim();
            dist::exchange_field(sim.accelerations_mut(), dim, &mut h, comm);
        }
        let pending = dist::events(&mut sim, comm);
        dist::digest(&sim, &pending, comm)
    });
    d[0].expect("rank 0")
}

/// A split run of the regularised band gives the single-process bits on 2 and 3 parts: the
/// averages, cleavage with a length (its winner rule reaches two lists away), and both under
/// multi-rate stepping (a cell is due when its points are, which its owner sends). Without
/// the exchange of the cells' sums the bits differ, so the parts do read what they keep.
#[test]
fn regularised_split_runs_give_the_single_process_bits() {
    let mut multi = cleaving_zrr(0.5e9, 0.5e9);
    multi.time_stepping = shearband_core::TimeStepping::Multi;
    for (name, spec) in [
        ("band", regularised_zrr()),
        ("cleavage with a length", cleaving_zrr(1e9, 1e9)),
        ("multi-rate cleavage with a length", multi),
    ] {
        let d0 = run(spec.clone(), STEPS, None::<&Team>);
        for n in [2, 3] {
            assert_eq!(split_digest(&spec, STEPS, n, true), d0, "{name}, {n} parts");
        }
        assert_ne!(
            split_digest(&spec, STEPS, 2, false),
            d0,
            "{name}: without the exchange"
        );
    }
}

/// `presets::REGULARISED` holds what docs/model.md says it does: the paper's critical strains
/// times 0.34 and the averaged strength of a crack tip of toughness 85 MPa√m at its ℓ.
#[test]
fn the_named_regularised_model_is_its_documented_derivation() {
    let r = shearband_core::presets::REGULARISED;
    let paper = Material::c300();
    assert!((r.eps1 / (0.34 * paper.eps1) - 1.0).abs() < 1e-12, "{r:?}");
    assert!((r.eps2 / (0.34 * paper.eps2) - 1.0).abs() < 1e-12, "{r:?}");
    let mut m = Material::c300();
    r.apply(&mut m);
    assert_eq!((m.band_length, m.nonlocal_m), (1e-3, 2.0));
    // 1.702 GPa is the 85 MPa√m strength rounded to four figures
    let k85 = m.cleavage_strength_for(85e6);
    assert!(
        (m.sigma_cr_nl / k85 - 1.0).abs() < 5e-4,
        "{} vs {k85}",
        m.sigma_cr_nl
    );
    assert_eq!(m.validate(), Ok(()));
}

/// A point far ahead of its neighbourhood, with the averages held: at 0.0625 mm on the zrr
/// band path (37 m/s) a solid point of the band's core, whose fluid and eroded neighbours are
/// out of the strain average, read `T + m (T̃ − T)` = −3904 K and `ε̄ + m (ε̃ − ε̄)` = −3.24
/// at T = 4714 K and ε̄ = 3.83: it hardened as it heated (the over-nonlocal factor puts
/// `1 − m = −1` on its own values) and its band test could never pass. By the material law
/// a point at full thermal softening, `T − T₀ ≥ ΔT_sat`, has no flow stress left: no intact
/// point may be that hot, so the update turns it to the band fluid.
#[test]
fn no_intact_point_of_the_regularised_band_outlives_full_softening() {
    use shearband_core::material::{update_nonlocal, Nonlocal, Phase, PointState, Transition};
    let mut m = Material::c300();
    shearband_core::presets::REGULARISED.apply(&mut m);
    let sat = m.softening_limit();
    // (a cold, barely strained neighbourhood, held: the point's own band test reads
    // `2 ε̃ − ε̄ ≤ 0.06`, below the critical strain at any rate the point reaches)
    let nl = Nonlocal {
        temp: m.t0 + 30.0,
        ebar: 0.03,
        rate: 1e3,
    };
    let rate = 1e5; // shear rate 2 d_xy (1/s)
    let d = [0.0, 0.0, 0.0, rate / 2.0, 0.0, 0.0];
    let w = [[0.0, rate / 2.0, 0.0], [-rate / 2.0, 0.0, 0.0], [0.0; 3]];
    let dt = 2e-9;
    let mut s = PointState::initial(&m);
    let mut g = f64::NAN;
    let mut hottest_intact = 0.0f64;
    let mut onset = None;
    for step in 0..20_000u32 {
        let (_, tr, _) = update_nonlocal(&m, &mut s, &d, &w, 1.0, dt, 2, &mut g, &nl);
        assert!(s.temp.is_finite() && s.ebar.is_finite(), "step {step}");
        if s.phase == Phase::Intact {
            hottest_intact = hottest_intact.max(s.temp - m.t0);
        } else {
            assert_eq!(tr, Transition::Softened, "step {step}: {:?}", s.phase);
            onset = Some((step, s.temp - m.t0, s.ebar));
            break;
        }
    }
    assert!(
        hottest_intact < sat,
        "an intact point at {hottest_intact:.0} K above T0, past full softening at {sat:.0} K"
    );
    // (heating goes on at 40 µs of 1e5 /s shear: ε̄ ≈ 2.3, far past full softening)
    let (step, dtemp, ebar) = onset.expect("the point never turned fluid");
    // it turns at full softening (within one step's heat), not before: its band test alone
    // never passes here
    assert!(
        dtemp >= sat && dtemp < sat + 5.0,
        "step {step}: ΔT {dtemp}, ε̄ {ebar}"
    );
}
