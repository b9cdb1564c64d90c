#![allow(clippy::needless_range_loop)]
//! Elastodynamics against exact solutions (docs/model.md#checks-against-exact-solutions).
//!
//! * Plane wave (uniaxial strain): behind the front `σ_xx = −ρ c_d V`, `σ_yy = ν/(1−ν) σ_xx`,
//!   the front (half amplitude) moving at `c_d`. 2 % tolerances as the issue states; the
//!   finite-strain departure of the hypoelastic law is ~ε/4 ≈ 0.04 % (docs/benchmarks.md), so they test
//!   the discretisation, not the kinematics.
//! * Smooth pulse: `σ_xx(X, t) = −ρ c_d v(t − X/c_d)` (d'Alembert); the error must fall with
//!   refinement.
//! * Free vibration: kinetic + internal energy conserved within 0.5 % over 10⁴ steps.

use shearband_cli::{studies::analysis, Buffers};
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Scene, SceneSpec, Shape, Sim};

fn run<R>(spec: SceneSpec, f: impl FnOnce(&mut Sim<'_>) -> R) -> R {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    f(&mut sim)
}

fn run_until(sim: &mut Sim<'_>, t: f64) {
    shearband_core::drive::step_to(sim, t).unwrap();
}

#[test]
fn plane_wave_front_plateau_and_lateral_ratio() {
    for dim in [2u8, 3] {
        let spec = preset(
            "plane-wave",
            PresetOptions {
                dim,
                ..Default::default()
            },
        )
        .unwrap();
        run(spec, |sim| {
            let m = *sim.material();
            let cd = m.dilatational_speed();
            let v = 10.0;
            let exact = -m.density * cd * v;
            run_until(sim, 6e-6);
            let f1 = analysis::front(&analysis::profile_xx(sim), 0.5 * exact).unwrap();
            let t1 = sim.time();
            run_until(sim, 12e-6);
            let f2 = analysis::front(&analysis::profile_xx(sim), 0.5 * exact).unwrap();
            let speed = (f2 - f1) / (sim.time() - t1);
            assert!(
                (speed / cd - 1.0).abs() < 0.02,
                "dim {dim}: front speed {speed} vs c_d {cd}"
            );
            let (sx, sy) = analysis::plateau(sim, 0.010, 0.050);
            eprintln!(
                "dim {dim}: front speed {speed:.1} m/s ({:+.3} %), plateau {:+.3} %, lateral ratio {:.4} ({:+.3} %)",
                100.0 * (speed / cd - 1.0),
                100.0 * (sx / exact - 1.0),
                sy / sx,
                100.0 * (sy / sx / (m.poisson / (1.0 - m.poisson)) - 1.0)
            );
            assert!(
                (sx / exact - 1.0).abs() < 0.02,
                "dim {dim}: plateau {sx} vs {exact}"
            );
            let ratio = m.poisson / (1.0 - m.poisson);
            assert!(
                (sy / sx / ratio - 1.0).abs() < 0.02,
                "dim {dim}: lateral ratio {} vs {ratio}",
                sy / sx
            );
            // Energy: what the piston did went into kinetic + stored energy.
            let e = sim.energy();
            assert!(
                e.balance().abs() < 0.01 * e.external,
                "dim {dim}: balance {e:?}"
            );
            // The piston and the rollers are reproduced at their collocation points.
            for g in 0..sim.scene().spec().boundaries.len() {
                let (res, vbar) = sim.boundary_residual(g).unwrap();
                let scale = if vbar != 0.0 { vbar.abs() } else { v };
                assert!(res <= 1e-10 * scale, "group {g}: residual {res} of {vbar}");
            }
        });
    }
}

/// Mean `τ_xx` over `10 ≤ X ≤ 50 mm` of the Gauss points in the first cell row next to the
/// bottom roller and of those in the middle of the strip (`8 ≤ Y ≤ 12 mm`), at 12 µs.
fn roller_layer(spec: SceneSpec) -> (f64, f64) {
    run(spec, |sim| {
        run_until(sim, 12e-6);
        let h = sim.scene().spec().spacing;
        let (xq, t) = (sim.qp_positions(), sim.stress());
        let (mut wall, mut nw, mut mid, mut nm) = (0.0, 0, 0.0, 0);
        for q in 0..sim.qpoints() {
            let (x, y) = (xq[3 * q], xq[3 * q + 1]);
            if !(0.010..=0.050).contains(&x) {
                continue;
            }
            if y < h {
                wall += t[6 * q];
                nw += 1;
            } else if (0.008..=0.012).contains(&y) {
                mid += t[6 * q];
                nm += 1;
            }
        }
        (wall / nw as f64, mid / nm as f64)
    })
}

/// Uniaxial strain does not depend on Y, so the cells next to a roller must carry the same
/// `τ_xx` as the middle of the strip. The lumped-mass projection (the default enforcement)
/// gives the second-layer particles, whose shape functions reach the face, their share of the
/// roller's reaction, and the first cell row matches the middle to 0.2 % at 1 mm (the rows
/// share the same dispersive ringing along X, so their means differ by far less than its
/// ±5 %). The 1 % tolerance separates it from the first-layer-only solve, whose second layer
/// drifts sideways and leaves that row 8 % low; the test checks that it still does, so it
/// cannot pass by accident.
#[test]
fn roller_faces_hold_uniaxial_strain_to_the_wall() {
    let spec = preset("plane-wave", PresetOptions::default()).unwrap();
    let (wall, mid) = roller_layer(spec.clone());
    eprintln!(
        "projection: wall row {wall:.4e}, middle {mid:.4e} ({:+.3} %)",
        100.0 * (wall / mid - 1.0)
    );
    assert!(
        (wall / mid - 1.0).abs() < 0.01,
        "wall row {wall} vs middle {mid}"
    );
    let mut rows = spec;
    rows.kernel.enforcement = shearband_core::Enforcement::BoundaryRows;
    let (wall, mid) = roller_layer(rows);
    eprintln!(
        "boundary rows: wall row {wall:.4e}, middle {mid:.4e} ({:+.3} %)",
        100.0 * (wall / mid - 1.0)
    );
    assert!(
        wall / mid - 1.0 < -0.05,
        "boundary-rows wall row {wall} vs middle {mid}"
    );
}

/// Standard deviation along X of the y-averaged `τ_xx` over `10 ≤ X ≤ 50 mm` at 12 µs,
/// relative to its mean, and the energy balance relative to the external work.
fn ringing(spec: SceneSpec) -> (f64, f64) {
    run(spec, |sim| {
        run_until(sim, 12e-6);
        let ringing = analysis::ringing(&analysis::profile_xx(sim), 0.010, 0.050);
        let e = sim.energy();
        (ringing, e.balance().abs() / e.external)
    })
}

/// The bulk viscosity damps the dispersive ringing behind the plane wave's front: without it
/// the plateau rings by ±5 % along X at 1 mm (an undamped scheme's response to a steep load,
/// docs/benchmarks.md), with `b₁ = 0.24` by 0.3 %. The 1 % bound sits between the two. Its
/// work is internal work: the energy balance stays within 1 % of the external work (the
/// viscous work is 2.5 % of it here: left out, the balance is 2.6 %).
#[test]
fn bulk_viscosity_damps_the_ringing_and_keeps_the_energy_balance() {
    let spec = preset("plane-wave", PresetOptions::default()).unwrap();
    let (plain, _) = ringing(spec.clone());
    let mut damped = spec;
    damped.bulk_viscosity = 0.24;
    let (std, balance) = ringing(damped);
    eprintln!(
        "ringing: {:.3} % undamped, {:.3} % with b1 = 0.24 (balance {balance:.2e})",
        100.0 * plain,
        100.0 * std
    );
    assert!(plain > 0.03, "undamped ringing {plain}");
    assert!(std < 0.01, "damped ringing {std}");
    assert!(balance < 0.01, "energy balance {balance}");
}

/// Error of the y-averaged σ_xx against the d'Alembert solution for a sin² velocity pulse,
/// in the L2 norm over 0 ≤ X ≤ 90 mm, relative to the pulse amplitude.
fn pulse_error(dx: f64) -> (f64, usize, u64) {
    let mut spec = preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(dx),
            ..Default::default()
        },
    )
    .unwrap();
    let dur = 4e-6;
    spec.boundaries[0].shape = Shape::SinSquared { duration: dur };
    spec.boundaries[0].amplitude = 1.0;
    run(spec, |sim| {
        let m = *sim.material();
        let cd = m.dilatational_speed();
        run_until(sim, 12e-6);
        let t = sim.time();
        let amp = m.density * cd;
        let exact = |x: f64| {
            let s = t - x / cd;
            if s > 0.0 && s < dur {
                let q = (std::f64::consts::PI * s / dur).sin();
                -amp * q * q
            } else {
                0.0
            }
        };
        let prof = analysis::profile_xx(sim);
        let (mut e2, mut n) = (0.0, 0);
        for (x, s) in prof.iter().filter(|p| p.0 <= 0.090) {
            e2 += (s - exact(*x)).powi(2);
            n += 1;
        }
        ((e2 / n as f64).sqrt() / amp, sim.particles(), sim.steps())
    })
}

#[test]
fn smooth_pulse_converges() {
    let dxs = [2e-3, 1e-3, 0.5e-3];
    let errs: Vec<_> = dxs.iter().map(|&dx| pulse_error(dx)).collect();
    for (dx, (e, n, s)) in dxs.iter().zip(&errs) {
        eprintln!(
            "dx {:.2} mm: rel L2 error {e:.4e} ({n} particles, {s} steps)",
            dx * 1e3
        );
    }
    for w in errs.windows(2) {
        let order = (w[0].0 / w[1].0).log2();
        eprintln!("observed order {order:.2}");
        // Each halving must cut the error by at least 2^0.8: a first-order method or better.
        assert!(order > 0.8, "errors {:?}", errs);
    }
}

#[test]
fn free_vibration_conserves_energy() {
    // A free 40 × 10 mm plate (no constraints), elastic, given the smooth velocity
    // v_x = v0 cos(π X / L): the lowest axial mode, ω Δt ≈ 0.04.
    let mut spec = preset("plane-wave", PresetOptions::default()).unwrap();
    spec.size = [40e-3, 10e-3, 1.0];
    spec.boundaries.clear();
    run(spec, |sim| {
        let n = sim.particles();
        let x0: Vec<f64> = sim.reference_positions().to_vec();
        for i in 0..n {
            sim.velocities_mut()[2 * i] = 5.0 * (std::f64::consts::PI * x0[3 * i] / 40e-3).cos();
        }
        let e0 = sim.energy().kinetic;
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            sim.step().unwrap();
            let e = sim.energy();
            worst = worst.max(((e.kinetic + e.internal) / e0 - 1.0).abs());
        }
        let e = sim.energy();
        eprintln!("after 1e4 steps: {e:?}, worst relative drift {worst:.3e}");
        assert!(worst < 0.005, "energy drift {worst}");
        // the plate did vibrate: energy moved between kinetic and internal
        assert!(e.internal.abs() > 1e-3 * e0 || e.kinetic < 0.999 * e0);
    });
}

/// The plane wave at spacing `dx`.
fn plane_wave(dim: u8, dx: f64) -> SceneSpec {
    preset(
        "plane-wave",
        PresetOptions {
            dim,
            spacing: Some(dx),
            ..Default::default()
        },
    )
    .unwrap()
}

/// Step `spec` `steps` times, checking after each step that every group meets its
/// prescribed velocity at its collocation points to round-off (1e-10 of `|v̄|`, of the
/// piston's 10 m/s for a roller).
fn constraints_hold_every_step(spec: SceneSpec, steps: u32) {
    run(spec, |sim| {
        for _ in 0..steps {
            sim.step().unwrap();
            for g in 0..sim.scene().spec().boundaries.len() {
                let (res, vbar) = sim.boundary_residual(g).unwrap();
                let scale = if vbar != 0.0 { vbar.abs() } else { 10.0 };
                assert!(res <= 1e-10 * scale, "group {g}: residual {res} of {vbar}");
            }
        }
    });
}

/// With `Collocation::Particles` the constraint reproduces the prescribed velocity at the
/// constrained particles themselves (the wording), to round-off.
#[test]
fn boundary_velocity_reproduced_at_the_particles() {
    let mut spec = plane_wave(2, 2e-3);
    spec.kernel.collocation = shearband_core::Collocation::Particles;
    constraints_hold_every_step(spec, 40);
}

/// The boundary solve iterates only when two groups of one velocity component are coupled
/// (one's collocation rows reach the other's particles). The plane wave's opposite roller
/// faces are 20 mm apart, far beyond a kernel support (about 2.2 spacings), so one pass is
/// exact (the residual checks above hold with it). Holding the bottom face in x as well as
/// pushing the left face in x couples the two x groups at the corner: the bottom rows next to
/// the corner reach the piston's particles, and then the solve must sweep.
#[test]
fn boundary_solve_sweeps_only_for_coupled_groups() {
    for dim in [2u8, 3] {
        run(plane_wave(dim, 2e-3), |sim| {
            assert_eq!(sim.boundary_sweeps(), 1, "dim {dim}")
        });
    }
    let mut spec = plane_wave(2, 2e-3);
    // the bottom face (boundaries[1]) held in x, leaving out the corner particle at x = 1 mm
    // (two groups may not constrain one component of the same particle)
    spec.boundaries[1].component = 0;
    spec.boundaries[1].range = [2e-3, 1.0];
    run(spec, |sim| {
        assert_eq!(
            sim.boundary_sweeps(),
            shearband_core::sim::MAX_PROJECTION_SWEEPS
        )
    });
}

/// Two groups of one component side by side on one face share most of their rows'
/// particles, so the projection's block Gauss-Seidel needs many sweeps (~0.45 a sweep); it
/// must still meet both prescribed velocities, here 10 and 0 m/s on the two halves of the
/// piston face, to round-off at every step (a fixed 4 sweeps left 0.044 m/s unmet here).
#[test]
fn adjacent_groups_of_one_component_both_hold() {
    let mut spec = plane_wave(2, 2e-3);
    let mut lower = spec.boundaries[0];
    lower.range = [0.0, 10e-3];
    let mut upper = lower;
    upper.range = [10.1e-3, 1.0];
    upper.amplitude = 0.0;
    spec.boundaries[0] = lower;
    let _ = spec.boundaries.push(upper);
    constraints_hold_every_step(spec, 60);
}
