#![allow(clippy::needless_range_loop)]
//! Reproducing-kernel shape functions: partition of unity, linear consistency and the
//! patch test, on regular, jittered and random clouds, near free edges and next to cuts.
//!
//! Tolerances: the conditions are identities of the construction, so they hold to
//! round-off. With `O(10)`-`O(100)` neighbours, entries of size `O(1)` and gradients of size
//! `O(1/h)`, a sum accumulates about `n ε ≈ 1e-14` relative error; conditioning of the moment
//! matrix near a corner adds up to two orders. We assert 1e-10 (relative to the natural
//! scale: 1 for Σ N, h for Σ N X, 1/h for Σ ∇N), far above round-off and far below any real
//! defect (a missing neighbour or a wrong gradient term gives O(1e-2) or more).

use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::rk::{shape_functions, Basis};
use shearband_core::scene::hash_unit;
use shearband_core::{Refine, Scene, SceneSpec, Sim, Slot};

fn check_point(x: &[f64; 3], pts: &[([f64; 3], [f64; 3])], dim: usize, basis: Basis, h: f64) {
    let n = pts.len();
    let mut phi = vec![0.0; n];
    let mut grad = vec![0.0; n * dim];
    shape_functions(x, dim, basis, h, n, |j| pts[j], &mut phi, &mut grad).expect("moment matrix");
    let s: f64 = phi.iter().sum();
    assert!((s - 1.0).abs() < 1e-10, "partition of unity: {s}");
    for d in 0..dim {
        let sx: f64 = (0..n).map(|j| phi[j] * pts[j].0[d]).sum();
        assert!(
            (sx - x[d]).abs() < 1e-10 * h,
            "Σ N X_{d} = {sx} vs {}",
            x[d]
        );
        let sg: f64 = (0..n).map(|j| grad[j * dim + d]).sum();
        assert!(sg.abs() < 1e-10 / h, "Σ ∂N/∂x_{d} = {sg}");
        for e in 0..dim {
            let sgx: f64 = (0..n).map(|j| grad[j * dim + d] * pts[j].0[e]).sum();
            let want = if d == e { 1.0 } else { 0.0 };
            assert!((sgx - want).abs() < 1e-10, "Σ ∂N/∂x_{d} X_{e} = {sgx}");
        }
    }
}

/// Random clouds: uniformly random particles in a box, evaluated at random points,
/// including points near the edges of the cloud (one-sided neighbourhoods).
#[test]
fn consistency_on_random_clouds() {
    let mut clouds = 0;
    for seed in 0..300u32 {
        let dim = if seed % 3 == 0 { 3 } else { 2 };
        let basis = if seed % 2 == 0 {
            Basis::Linear
        } else {
            Basis::Multilinear
        };
        let h = 1.0e-3;
        let side = 6usize;
        let npts = side.pow(dim as u32);
        // generous support for random (non-lattice) clouds; every other 3D cloud has a
        // longer support through the thickness (the coarse-through-thickness kernel)
        let az = if dim == 3 && seed % 2 == 0 {
            2.2 * h
        } else {
            1.6 * h
        };
        let a = [1.6 * h, 1.6 * h, az];
        let mut pts = Vec::with_capacity(npts);
        for i in 0..npts {
            let mut p = [0.0; 3];
            for (d, v) in p.iter_mut().enumerate().take(dim) {
                *v = hash_unit(seed, i as u32, d as u32) * side as f64 * h;
            }
            pts.push((p, a));
        }
        for t in 0..8u32 {
            let mut x = [0.0; 3];
            for (d, v) in x.iter_mut().enumerate().take(dim) {
                // interior and near-edge points alike: anywhere in [0.5h, (side − 0.5)h]
                *v = (0.5 + hash_unit(seed ^ 0xABCD, t, d as u32) * (side as f64 - 1.0)) * h;
            }
            let near: Vec<_> = pts
                .iter()
                .copied()
                .filter(|(p, a)| (0..dim).all(|d| (x[d] - p[d]).abs() < 2.0 * a[d]))
                .collect();
            // Skip the rare draw with too few neighbours to span the basis.
            if near.len() < 3 * basis.len(dim) {
                continue;
            }
            check_point(&x, &near, dim, basis, h);
            clouds += 1;
        }
    }
    assert!(clouds > 1500, "only {clouds} points checked");
}

fn notched_scene(dim: u8, jitter: f64, seed: u32) -> SceneSpec {
    let mut s = preset(
        "smoke",
        PresetOptions {
            dim,
            ..Default::default()
        },
    )
    .unwrap();
    s.jitter = jitter;
    s.seed = seed;
    // add a sharp crack too, off the lattice lines
    let _ = s.slots.push(Slot {
        a: [6.0e-3, 2.3e-3],
        b: [9.0e-3, 2.3e-3],
        width: 0.0,
    });
    s
}

/// `notched_scene` with nested refinement: in 2D two graded levels of factor 2 around the
/// notch tip (interfaces crossing the notch flank and the crack); in 3D one level refined
/// in-plane only, on a coarse plate with fewer layers than the spacing gives (h_z = 1.5 h).
fn refined_scene(dim: u8, jitter: f64, seed: u32) -> SceneSpec {
    let mut s = notched_scene(dim, jitter, seed);
    let mm = 1e-3;
    if dim == 2 {
        let _ = s
            .refine
            .push(Refine::new([3.0 * mm, 2.0 * mm], [10.0 * mm, 8.0 * mm], 2));
        let _ = s
            .refine
            .push(Refine::new([4.0 * mm, 3.5 * mm], [10.0 * mm, 6.5 * mm], 2));
    } else {
        s.layers = 2;
        let mut r = Refine::new([3.0 * mm, 2.0 * mm], [10.0 * mm, 8.0 * mm], 2);
        r.factor_z = 1;
        let _ = s.refine.push(r);
    }
    s
}

/// `notched_scene` with disc levels about the notch tip (a cylinder through the thickness in
/// 3D): in 2D a rectangle of factor 2, then two nested discs of factor 2 (2 and 1.5 mm) down
/// to 0.125 mm, whose staircase rims cross the notch and the crack; in 3D one disc of factor
/// 2 in-plane only.
fn disc_scene(dim: u8, jitter: f64, seed: u32) -> SceneSpec {
    let mut s = notched_scene(dim, jitter, seed);
    let mm = 1e-3;
    let tip = [5.0 * mm, 5.0 * mm];
    if dim == 2 {
        let _ = s
            .refine
            .push(Refine::new([2.0 * mm, 2.0 * mm], [10.0 * mm, 8.0 * mm], 2));
        let _ = s.refine.push(Refine::disc(tip, 2.0 * mm, 2));
        let _ = s.refine.push(Refine::disc(tip, 1.5 * mm, 2));
    } else {
        s.layers = 2;
        let mut r = Refine::disc(tip, 2.0 * mm, 2);
        r.factor_z = 1;
        let _ = s.refine.push(r);
    }
    s
}

/// The scene of layout `k`: 0 plain, 1 nested rectangles, 2 discs.
fn layout(k: u8, dim: u8, jitter: f64, seed: u32) -> SceneSpec {
    match k {
        0 => notched_scene(dim, jitter, seed),
        1 => refined_scene(dim, jitter, seed),
        _ => disc_scene(dim, jitter, seed),
    }
}

/// Disc levels replace whole parent cells, never one twice nor none: on the plate without its
/// cuts the Gauss weights add up to its area (volume in 3D), and the layout has the levels
/// it was given, each with cells.
#[test]
fn disc_levels_cover_the_plate_once() {
    for (dim, jitter) in [(2u8, 0.0), (2, 0.3), (3, 0.2)] {
        let mut spec = disc_scene(dim, jitter, 3);
        spec.slots.clear();
        let scene = Scene::new_checked(spec.clone()).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let w: f64 = sim.qp_weights().iter().sum();
        let want = spec.size[0] * spec.size[1] * if dim == 3 { spec.size[2] } else { 1.0 };
        assert!(
            (w / want - 1.0).abs() < 1e-12,
            "dim {dim}: Σ w = {w}, plate {want}"
        );
        // every level holds particles, and the finest ones lie within their disc
        let sc = sim.scene();
        assert_eq!(sc.blocks().len(), spec.refine.len() + 1);
        let finest = sc.blocks().last().unwrap().h[0];
        let dc = spec.refine.last().unwrap().disc.unwrap();
        let x0 = sim.reference_positions();
        let mut fine = 0;
        for p in 0..sim.particles() {
            let x = [x0[3 * p], x0[3 * p + 1], x0[3 * p + 2]];
            if sc.h_at(&x) <= finest * (1.0 + 1e-12) {
                fine += 1;
                let r = (x[0] - dc.centre[0]).hypot(x[1] - dc.centre[1]);
                assert!(
                    r <= dc.radius + 2.0 * finest,
                    "dim {dim}: fine particle at r = {r}"
                );
            }
        }
        assert!(fine > 50, "dim {dim}: {fine} particles at the finest level");
    }
}

/// The tables the solver uses (regular and jittered layouts, free edges, corners, a notch
/// slot and a sharp crack): Σ ∇N = 0 and Σ ∇N ⊗ X = 1 at every Gauss point.
#[test]
fn gradient_consistency_at_every_gauss_point() {
    for (dim, jitter, seed, kind) in [
        (2u8, 0.0, 1u32, 0u8),
        (2, 0.3, 7, 0),
        (2, 0.3, 8, 0),
        (3, 0.0, 1, 0),
        (3, 0.25, 3, 0),
        (2, 0.0, 1, 1),
        (2, 0.3, 2, 1),
        (3, 0.0, 1, 1),
        (3, 0.2, 4, 1),
        (2, 0.0, 1, 2),
        (2, 0.3, 2, 2),
        (3, 0.2, 4, 2),
    ] {
        let spec = layout(kind, dim, jitter, seed);
        let scene = Scene::new_checked(spec).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let h = sim.scene().h_min();
        let d = dim as usize;
        let x0 = sim.reference_positions();
        for q in 0..sim.qpoints() {
            let ids = sim.neighbours(q);
            let g = sim.gradients(q);
            for a in 0..d {
                let s: f64 = (0..ids.len()).map(|j| g[j * d + a]).sum();
                assert!(
                    s.abs() < 1e-10 / h,
                    "dim {dim} jitter {jitter} q {q}: Σ∇N = {s}"
                );
                for e in 0..d {
                    let s: f64 = (0..ids.len())
                        .map(|j| g[j * d + a] * x0[3 * ids[j] as usize + e])
                        .sum();
                    let want = if a == e { 1.0 } else { 0.0 };
                    assert!(
                        (s - want).abs() < 1e-10,
                        "dim {dim} jitter {jitter} q {q} at {:?}: Σ∇N⊗X = {s}",
                        &sim.qp_positions()[3 * q..3 * q + 3]
                    );
                }
            }
        }
    }
}

/// Σ N = 1 and Σ N X = x at points next to the notch and the crack, with the visibility
/// criterion applied (neighbours from the scene's own search).
#[test]
fn partition_of_unity_next_to_cuts() {
    for (dim, jitter, seed) in [(2u8, 0.0, 4u32), (2, 0.3, 5), (2, 0.0, 7), (3, 0.2, 5)] {
        let scene = Scene::new_checked(notched_scene(dim, jitter, seed)).unwrap();
        let h = scene.h_min();
        let mut checked = 0;
        for t in 0..400u32 {
            let x = [
                hash_unit(11, t, 0) * 10e-3,
                if t % 2 == 0 {
                    5.0e-3 + (hash_unit(11, t, 1) - 0.5) * 2e-3
                } else {
                    2.3e-3 + (hash_unit(11, t, 1) - 0.5) * 1e-3
                },
                if dim == 3 {
                    hash_unit(11, t, 2) * 3e-3
                } else {
                    0.0
                },
            ];
            if scene.in_slot(&x) {
                continue;
            }
            let mut pts = Vec::new();
            scene.for_neighbours(&x, |s, p| pts.push((p, scene.dilation_of(s))));
            check_point(&x, &pts, dim as usize, scene.spec().kernel.basis, h);
            checked += 1;
        }
        assert!(checked > 300);
    }
}

/// Patch test: a linear displacement field `d_I = A X_I + c` gives `F = 1 + A` at every
/// Gauss point to round-off (|A| = 1e-3, so 1e-12 is ~1e4 ε on F).
#[test]
fn patch_test_linear_field_gives_constant_f() {
    for (dim, jitter, seed, kind) in [
        (2u8, 0.0, 8u32, 0u8),
        (2, 0.3, 9, 0),
        (3, 0.2, 9, 0),
        (2, 0.3, 9, 1),
        (3, 0.2, 9, 1),
        (2, 0.3, 9, 2),
        (3, 0.2, 9, 2),
    ] {
        let refined = kind == 1;
        let spec = layout(kind, dim, jitter, seed);
        let scene = Scene::new_checked(spec).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        if refined {
            // the refined layouts really have their levels: more particles than the plain one
            let plain = Scene::new_checked(notched_scene(dim, jitter, seed)).unwrap();
            let mut pb = Buffers::for_scene(&plain);
            let p = Sim::new(plain, &mut pb.f64s, &mut pb.u32s)
                .unwrap()
                .particles();
            assert!(sim.particles() > p, "{} vs {p}", sim.particles());
            assert_eq!(sim.scene().blocks().len(), if dim == 2 { 3 } else { 2 });
        }
        let d = dim as usize;
        let a = [
            [1.0e-3, -0.4e-3, 0.2e-3],
            [0.7e-3, -0.9e-3, 0.3e-3],
            [0.1e-3, 0.5e-3, -0.6e-3],
        ];
        let c = [2e-6, -1e-6, 3e-6];
        let x0: Vec<f64> = sim.reference_positions().to_vec();
        let n = sim.particles();
        {
            let disp = sim.displacements_mut();
            for i in 0..n {
                for r in 0..d {
                    let mut v = c[r];
                    for s in 0..d {
                        v += a[r][s] * x0[3 * i + s];
                    }
                    disp[i * d + r] = v;
                }
            }
        }
        for q in 0..sim.qpoints() {
            let f = sim.deformation_gradient(q);
            for r in 0..d {
                for s in 0..d {
                    let want = if r == s { 1.0 } else { 0.0 } + a[r][s];
                    assert!(
                        (f[r][s] - want).abs() < 1e-12,
                        "q {q}: F[{r}][{s}] = {} want {want}",
                        f[r][s]
                    );
                }
            }
        }
    }
}
