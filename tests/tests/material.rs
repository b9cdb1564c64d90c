//! The thermo-elasto-viscoplastic update against an independent reference integration of
//! the same ODEs, plus its identities (energy, objectivity) and failure rules.
//!
//! Reference: classical RK4 on `y = (τ, ε̄, T)` with
//! `τ̇ = C:(D − ε̄̇ p − αṪ1) + Wτ − τW`, `ε̄̇ = ε̇₀(σ̄/g)^m`, `Ṫ = χσ̄ε̄̇/(ρc_p)`, at a step of
//! 1/20 of the viscoplastic relaxation time `σ₀/(3G m r)` (RK4 is stable below ~2.8 of it,
//! and the reference changes by < 1e-6 when its step is halved: checked below).
#![allow(clippy::needless_range_loop)]

use shearband_core::linalg::{sym_dot, von_mises, Sym};
use shearband_core::material::{update, Material, Phase, PointState, Transition};
use shearband_core::material_point::{drive, PathKind, Sample};
use shearband_tests::material_ref::{dw, path_errors, reference, rhs, solver_cases, SOLVER_DT};

fn steel() -> Material {
    let mut m = Material::c300();
    m.band_damage = false;
    m.sigma_cr = f64::INFINITY;
    m
}

fn run(m: &Material, path: PathKind, r: f64, dt: f64, until: f64) -> Vec<Sample> {
    let mut v = Vec::new();
    drive(m, path, r, dt, until, 2, |s| v.push(*s));
    v
}

/// Largest errors along the path (see [`path_errors`]) of the core's update.
fn errors(m: &Material, path: PathKind, r: f64, dt: f64, until: f64) -> (f64, f64, f64) {
    let sol: Vec<_> = run(m, path, r, dt, until)
        .iter()
        .map(|s| (s.tau, s.ebar, s.temp))
        .collect();
    path_errors(m, path, r, dt, &sol)
}

/// The error bound of an update at the solver's steps, 1e3-1e6 /s: stress (largest along the
/// path, over the peak), ε̄ and ΔT at the end. The sub-stepped default's worst is 2.56e-3
/// (simple shear, 1e5 /s, 21.3 ns); the bound is the one issue 41 sets for any cheaper update.
const ACCURACY: f64 = 2.6e-3;

/// The implicit step where the sub-steps would be many (`implicit_above` = 1, 2, 4): within
/// the same bound on every path, and where it runs far closer. It must run: at 1e6 /s it
/// takes every step, so its path must differ from the sub-stepped one.
#[test]
fn the_implicit_step_holds_the_bound_where_it_runs() {
    let base = steel();
    for n in [1u32, 2, 4] {
        let mut m = steel();
        m.implicit_above = n;
        for (path, until, r, dt) in solver_cases() {
            let (es, ee, et) = errors(&m, path, r, dt, until);
            eprintln!("N {n} {path:?} {r:8.0e} {dt:9.3e}  {es:9.2e}  {ee:9.2e}  {et:9.2e}");
            assert!(
                es < ACCURACY && ee < ACCURACY && et < ACCURACY,
                "N {n}, {path:?} at {r}/s, dt {dt}: {es} {ee} {et}"
            );
            if r >= 1e6 {
                // every step is implicit here (the sub-step rule asks for 29-64):
                // the bound of the implicit step alone, a decade inside the default's
                assert!(es < 1e-3 && ee < 1e-3 && et < 1e-3, "{es} {ee} {et}");
                let a = run(&m, path, r, dt, until);
                let b = run(&base, path, r, dt, until);
                let (a, b) = (a.last().unwrap(), b.last().unwrap());
                assert_ne!(
                    a.ebar.to_bits(),
                    b.ebar.to_bits(),
                    "the implicit step did not run"
                );
            }
        }
    }
}

/// Through the transition to the band fluid at 1e5 and 1e6 /s: the implicit step's point
/// turns fluid within one step of the sub-stepped one's (its ε̄ is within 3.2e-4 of the
/// reference, and a step at 1e6 /s adds 0.024 to ε̄ against a critical strain of 0.05), and
/// stays finite in the fluid for the rest of the path.
#[test]
fn the_implicit_step_is_stable_through_the_band_onset() {
    for r in [1e5, 1e6] {
        let mut base = Material::c300();
        base.sigma_cr = f64::INFINITY;
        let mut m = base;
        m.implicit_above = 4;
        let dt = SOLVER_DT[0];
        let onset = |m: &Material| {
            let sol = run(m, PathKind::SimpleShear, r, dt, 0.5);
            for s in &sol {
                assert!(
                    s.tau.iter().all(|v| v.is_finite()) && s.temp.is_finite(),
                    "{s:?}"
                );
            }
            sol.iter().position(|s| s.phase == Phase::Band)
        };
        let (a, b) = (onset(&m), onset(&base));
        eprintln!("{r:.0e} /s: band onset at step {a:?} (implicit), {b:?} (sub-steps)");
        let (a, b) = (
            a.expect("implicit: no band"),
            b.expect("sub-steps: no band"),
        );
        assert!(a.abs_diff(b) <= 1, "{a} vs {b}");
    }
}

#[test]
fn update_matches_reference_at_solver_steps() {
    let m = steel();
    let mut plain = steel();
    plain.substep_tol = 0.0; // the paper's single rate-tangent step per Δt, for the table
    eprintln!("path            rate      dt        stress err  ebar err   dT err   | one step per dt: stress ebar dT");
    for (path, until, r, dt) in solver_cases() {
        let (es, ee, et) = errors(&m, path, r, dt, until);
        let (ps, pe, pt) = errors(&plain, path, r, dt, until);
        eprintln!("{path:?} {r:8.0e} {dt:9.3e}  {es:9.2e}  {ee:9.2e}  {et:9.2e}  | {ps:9.2e} {pe:9.2e} {pt:9.2e}");
        // (the default's accuracy is the bound a cheaper update must hold: issue 41)
        assert!(
            es < ACCURACY && ee < ACCURACY && et < ACCURACY,
            "{path:?} at {r}/s, dt {dt}: {es} {ee} {et}"
        );
    }
}

#[test]
fn reference_is_converged() {
    let m = steel();
    for r in [1e3, 1e6] {
        let dt = 0.5 / r / 100.0;
        let a = reference(&m, PathKind::SimpleShear, r, dt, 100, 1);
        let b = reference(&m, PathKind::SimpleShear, r, dt, 100, 2);
        let (ya, yb) = (a.last().unwrap(), b.last().unwrap());
        assert!(
            (ya[3] - yb[3]).abs() < 1e-6 * yb[3].abs(),
            "{r}: {} vs {}",
            ya[3],
            yb[3]
        );
        assert!((ya[6] - yb[6]).abs() < 1e-6 * yb[6]);
    }
}

#[test]
fn error_falls_with_the_step_and_shows_the_order() {
    // the paper's scheme (one rate-tangent step per Δt), whose order this measures
    let mut m = steel();
    m.substep_tol = 0.0;
    let r = 1e5;
    let until = 0.5;
    let mut prev: Option<f64> = None;
    eprintln!("simple shear at 1e5/s: dt, stress error, observed order");
    for k in 0..5 {
        let dt = 2e-8 / (1 << k) as f64;
        let (es, _, _) = errors(&m, PathKind::SimpleShear, r, dt, until);
        let order = prev.map(|p| (p / es).log2());
        eprintln!("{dt:.3e}  {es:.3e}  {order:?}");
        if let Some(p) = prev {
            assert!(es < p, "error must fall with dt: {es} vs {p}");
        }
        prev = Some(es);
    }
}

/// Forward Euler on the same m = 70 law (ε̄̇ from the state at the start of the step, no
/// rate tangent) at the solver's step: it oscillates or blows up where the rate-tangent
/// update stays bounded.
#[test]
fn rate_tangent_is_stable_where_forward_euler_is_not() {
    let m = steel();
    let r = 1e5;
    let dt = SOLVER_DT[0];
    let (d, w) = dw(PathKind::SimpleShear, r);
    let mut y = [0.0; 8];
    y[7] = m.t0;
    let mut euler_bad = false;
    let n = (0.3 / r / dt) as usize;
    for _ in 0..n {
        let f = rhs(&m, &d, &w, &y);
        for i in 0..8 {
            y[i] += dt * f[i];
        }
        if !y.iter().all(|v| v.is_finite())
            || von_mises(&y[..6].try_into().unwrap()) > 10.0 * m.sigma0
            || y[3] < 0.0
        {
            euler_bad = true;
            break;
        }
    }
    assert!(
        euler_bad,
        "forward Euler stayed bounded: the comparison shows nothing"
    );
    let sol = run(&m, PathKind::SimpleShear, r, dt, 0.3);
    for s in &sol {
        assert!(
            s.sbar.is_finite() && s.sbar < 1.6 * m.sigma0 && s.tau[3] >= 0.0,
            "rate tangent unbounded: {s:?}"
        );
    }
}

/// ΔT = χ/(ρc_p) Σ σ̄_n Δε̄_n along the path, to round-off: the scheme heats with exactly
/// the plastic work it computes.
#[test]
fn temperature_rise_equals_plastic_work() {
    // one rate-tangent step per Δt so every step's σ̄_n and Δε̄ are in the samples (with
    // sub-steps the identity holds per sub-step, which the samples do not show)
    let mut m = steel();
    m.substep_tol = 0.0;
    for (path, r) in [
        (PathKind::SimpleShear, 1e4),
        (PathKind::UniaxialStrain, 1e5),
        (PathKind::PureShear, 1e6),
    ] {
        let sol = run(&m, path, r, 1e-8, 0.3);
        let mut work = 0.0;
        for w in sol.windows(2) {
            work += w[0].sbar * (w[1].ebar - w[0].ebar);
        }
        let dt_pred = m.taylor_quinney * work / (m.density * m.specific_heat);
        let dt_got = sol.last().unwrap().temp - m.t0;
        assert!(dt_got > 10.0, "{path:?}: heated only {dt_got} K");
        assert!(
            (dt_got - dt_pred).abs() < 1e-9 * dt_got,
            "{path:?}: ΔT {dt_got} vs χ/(ρc_p)∫σ̄dε̄ {dt_pred}"
        );
    }
}

/// A rigid rotation of a stressed point rotates the stress and changes no invariant.
#[test]
fn rigid_rotation_is_objective() {
    let m = steel();
    // pre-stress by simple shear into the plastic range, then unload a little so the
    // point is elastic (σ̄ < 0.9 g): a rotation then must change no invariant.
    let mut s = PointState::initial(&m);
    let (d, w) = dw(PathKind::SimpleShear, 1e5);
    for _ in 0..200 {
        update(&m, &mut s, &d, &w, 1.0, 1e-8, 3);
    }
    let (d, w) = dw(PathKind::SimpleShear, -1e5);
    while von_mises(&s.tau) > 0.8 * m.sigma0 {
        update(&m, &mut s, &d, &w, 1.0, 1e-9, 3);
    }
    let (s0, e0, t0) = (von_mises(&s.tau), s.ebar, s.temp);
    assert!(e0 > 0.0 && s0 > 0.5 * m.sigma0);
    let tau0 = s.tau;
    // rotate by 90 degrees about z in 1000 steps
    let omega = 1e6;
    let n = 1000;
    let dt = std::f64::consts::FRAC_PI_2 / omega / n as f64;
    let (_, w) = dw(PathKind::Spin, omega);
    let mut ang = 0.0;
    for _ in 0..n {
        update(&m, &mut s, &[0.0; 6], &w, 1.0, dt, 3);
        ang += 2.0 * (0.5 * dt * omega).atan(); // the Cayley rotation's exact angle per step
    }
    assert!((von_mises(&s.tau) / s0 - 1.0).abs() < 1e-12, "σ̄ changed");
    assert_eq!(s.ebar, e0, "ε̄ changed");
    assert_eq!(s.temp, t0, "T changed");
    // W = skew(L) with L₁₂ = ω: the material turns by −ω t about z.
    let (c, sn) = (ang.cos(), (-ang).sin());
    let rot = [[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]];
    let t0m = shearband_core::linalg::sym_to_m3(&tau0);
    let want = shearband_core::linalg::mul(
        &shearband_core::linalg::mul(&rot, &t0m),
        &shearband_core::linalg::transpose(&rot),
    );
    let got = shearband_core::linalg::sym_to_m3(&s.tau);
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (got[i][j] - want[i][j]).abs() < 1e-9 * s0,
                "τ[{i}][{j}] {} vs {}",
                got[i][j],
                want[i][j]
            );
        }
    }
}

/// Adiabatic simple shear softens: the shear stress peaks and then falls. Where the peak
/// lies against rate is compared with the reference integration at each rate.
#[test]
fn thermal_softening_peak() {
    let m = steel();
    eprintln!("rate     peak strain (solver)  (reference)  peak tau_xy MPa");
    let mut peaks = Vec::new();
    for r in [1e3f64, 1e4, 1e5, 1e6] {
        let dt: f64 = (0.6 / r / 4000.0_f64).min(1e-8);
        let sol = run(&m, PathKind::SimpleShear, r, dt, 0.6);
        let (ip, sp) = sol
            .iter()
            .enumerate()
            .map(|(i, s)| (i, s.tau[3]))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let last = sol.last().unwrap().tau[3];
        assert!(
            last < 0.97 * sp,
            "{r}: no softening (peak {sp}, end {last})"
        );
        assert!(ip > 0 && ip < sol.len() - 1);
        let refs = reference(&m, PathKind::SimpleShear, r, dt * 40.0, sol.len() / 40, 1);
        let (jr, _) = refs
            .iter()
            .enumerate()
            .map(|(i, y)| (i, y[3]))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let g_sol = sol[ip].strain;
        let g_ref = jr as f64 * dt * 40.0 * r;
        eprintln!("{r:7.0e}  {g_sol:.4}  {g_ref:.4}  {:.0}", sp / 1e6);
        assert!(
            (g_sol - g_ref).abs() < 0.01 + 0.05 * g_ref,
            "{r}: peak at {g_sol} vs reference {g_ref}"
        );
        peaks.push(g_sol);
    }
}

#[test]
fn critical_strain_formula() {
    let m = Material::c300();
    // ε_cr = ε₁ + (ε₂ − ε₁) ε̇_r/(ε̇_r + ε̇): limits and the values of
    // docs/model.md#derived-numbers.
    assert!((m.critical_strain(0.0) - m.eps2).abs() < 1e-15);
    assert!((m.critical_strain(1e30) - m.eps1).abs() < 1e-12);
    for (rate, want) in [
        (1e3, 0.294),
        (1e4, 0.248),
        (5e4, 0.156),
        (1e5, 0.114),
        (1e6, 0.050),
        (1e7, 0.041),
    ] {
        assert!(
            (m.critical_strain(rate) - want).abs() < 0.0015,
            "{rate}: {}",
            m.critical_strain(rate)
        );
    }
}

#[test]
fn band_onset_when_strain_reaches_critical() {
    let mut m = Material::c300();
    m.sigma_cr = f64::INFINITY;
    let mut first = None;
    drive(&m, PathKind::SimpleShear, 1e5, 5e-9, 1.0, 2, |s| {
        if first.is_none() && s.phase == Phase::Band {
            first = Some(*s);
        }
    });
    let s = first.expect("band onset");
    // it turned at ε̄ ≥ ε_cr(ε̄̇) of that step, and not one step before
    assert!(s.ebar >= m.critical_strain(s.rate));
    assert!(s.ebar < m.critical_strain(s.rate) + 2.0 * 1e5 * 5e-9);
}

/// The plastic slip `h ε̄` at which a layer of thickness `h`, sheared by the slip rate `v`,
/// turns fluid (simple shear at `v / h`, one point standing for the layer), with the band
/// width `wb` (0: the paper's local criterion).
fn transition_slip(h: f64, wb: f64, v: f64) -> f64 {
    let mut m = Material::c300();
    m.sigma_cr = f64::INFINITY;
    m.band_width = wb;
    let scale = m.band_scale(h);
    let m = m.band_scaled(h).unwrap_or(m);
    let rate = v / h;
    // steps of 1e-4 s of strain: the same fraction of every layer's onset strain (which
    // scales with s), at most 1e-4 / ε₁ = 0.25 % of it
    let dt = 1e-4 * scale / rate;
    let mut first = None;
    drive(&m, PathKind::SimpleShear, rate, dt, 1.0, 2, |s| {
        if first.is_none() && s.phase == Phase::Band {
            first = Some(s.ebar);
        }
    });
    h * first.expect("band onset")
}

/// The crack-band scaling of `Material::band_width`: a band of width `w_b` turns fluid at
/// the slip `w_b ε̄_cr(v / w_b)`, so a layer of any thickness `h ≥ w_b` sheared at the same
/// slip rate must turn at that slip. The steps are the same fraction of every layer's
/// onset strain (at most 0.25 % of it); what the scaling does not map is the elastic part
/// (the elastic strain, τ/G ≈ 0.02, and the elastic unloading of the softening stress, which
/// takes a share of the rate), a small shift of the onset. 1 % admits that, and fails a
/// scaling that leaves out the rate (`ε̇_r s`): at 1 mm the point's rate is 10× lower than
/// the w_b layer's, and ε̄_cr(5.8e3 /s) / ε̄_cr(5.8e4 /s) = 0.267 / 0.146 (eq. 71) would move
/// the slip by +80 %. Without any scaling the slip grows with h (the paper's local
/// criterion: the band of a coarse grid takes more slip to turn, the spacing dependence this
/// option removes).
#[test]
fn band_width_keeps_the_transition_slip() {
    let (wb, v) = (1e-4, 10.0);
    let want = transition_slip(wb, wb, v);
    for h in [2e-4, 5e-4, 1e-3] {
        let got = transition_slip(h, wb, v);
        let local = transition_slip(h, 0.0, v);
        eprintln!(
            "h {:.2} mm: slip {:.3e} m with w_b (w_b's own {want:.3e}); local {local:.3e}",
            h * 1e3,
            got
        );
        assert!((got / want - 1.0).abs() < 0.01, "h {h}: {got} vs {want}");
        assert!(
            local > 1.5 * want,
            "the local criterion's slip should grow with h"
        );
    }
    // at or below w_b the constants are the paper's, bit for bit
    let mut m = Material::c300();
    m.band_width = wb;
    assert!(m.band_scaled(wb).is_none() && m.band_scaled(0.5 * wb).is_none());
    assert_eq!(m.band_scale(wb).to_bits(), 1.0f64.to_bits());
    m.band_width = 0.0;
    assert!(m.band_scaled(1.0).is_none());
}

#[test]
fn cleavage_threshold_just_below_and_just_above() {
    let m = Material::c300();
    // Hydrostatic tension has no deviator (no viscoplastic flow), and its max principal
    // stress is the hydrostat: load to just below σ_cr, check intact, then step across.
    let k3 = 3.0 * m.bulk_modulus();
    let mut s = PointState::initial(&m);
    let below = m.sigma_cr * (1.0 - 1e-6);
    s.tau = [below, below, below, 0.0, 0.0, 0.0];
    let dt = 1e-9;
    let (_, tr) = update(&m, &mut s, &[0.0; 6], &[[0.0; 3]; 3], 1.0, dt, 2);
    assert_eq!(tr, Transition::None);
    assert_eq!(s.phase, Phase::Intact);
    // a volumetric strain increment that raises the hydrostat by 2e-6 σ_cr
    let de = 2e-6 * m.sigma_cr / k3;
    let (_, tr) = update(
        &m,
        &mut s,
        &[de / dt, de / dt, de / dt, 0.0, 0.0, 0.0],
        &[[0.0; 3]; 3],
        1.0,
        dt,
        2,
    );
    assert_eq!(tr, Transition::Cleavage);
    assert_eq!(s.phase, Phase::Cleaved);
    assert_eq!(s.tau, [0.0; 6]);
    assert_eq!(s.temp, m.t0);
    // and eroded material stays eroded, carrying nothing
    let (p, tr) = update(&m, &mut s, &[1e3; 6], &[[0.0; 3]; 3], 1.0, dt, 2);
    assert_eq!(
        (p, tr),
        (shearband_core::material::Path::Eroded, Transition::None)
    );
    assert_eq!(s.tau, [0.0; 6]);
}

#[test]
fn fluid_pressure_sign() {
    let m = Material::c300();
    // compression (J < 1) at T₀: p > 0, so τ = −p1 is compressive
    assert!(m.fluid_pressure(0.99, m.t0) > 0.0);
    // heating at J = 1: p > 0 (thermal expansion constrained), compressive mean stress
    assert!(m.fluid_pressure(1.0, m.t0 + 100.0) > 0.0);
    // expansion: tensile
    assert!(m.fluid_pressure(1.01, m.t0) < 0.0);
    // and the band fluid uses it with the leading minus: τ = −p1 + μD
    let mut s = PointState::initial(&m);
    s.phase = Phase::Band;
    update(&m, &mut s, &[0.0; 6], &[[0.0; 3]; 3], 0.99, 1e-9, 2);
    assert!(s.tau[0] < 0.0 && s.tau[0] == s.tau[1]);
    let p = m.fluid_pressure(0.99, m.t0);
    assert!((s.tau[0] + p).abs() < 1e-9 * p);
    let _ = sym_dot(&s.tau, &s.tau);
}

/// The optional backstress: with b > 0 the stress keeps rising with plastic strain (linear
/// kinematic hardening, Δσ̄_total ≈ (3/2) b Δε̄ for a straight path) and α stays deviatoric.
#[test]
fn backstress_hardens_kinematically() {
    let mut m = steel();
    m.softening = 0.0; // isolate the hardening
    let plain = run(&m, PathKind::SimpleShear, 1e4, 1e-8, 0.3);
    m.backstress = 2e9;
    let kin = run(&m, PathKind::SimpleShear, 1e4, 1e-8, 0.3);
    let (p, k) = (plain.last().unwrap(), kin.last().unwrap());
    let tau_eq = |s: &Sample| von_mises(&s.tau);
    // the extra Mises stress of the total stress is (3/2) b ε̄ minus the little rate effect
    let extra = tau_eq(k) - tau_eq(p);
    let want = 1.5 * m.backstress * k.ebar;
    assert!(
        extra > 0.8 * want && extra < 1.2 * want,
        "extra {extra:.3e} vs (3/2) b ε̄ = {want:.3e}"
    );
    let mut st = PointState::initial(&m);
    let (d, w) = dw(PathKind::SimpleShear, 1e4);
    for _ in 0..20_000 {
        update(&m, &mut st, &d, &w, 1.0, 1e-8, 2);
    }
    assert!(
        st.alpha[3] > 0.0 && (st.alpha[0] + st.alpha[1] + st.alpha[2]).abs() < 1e-6 * st.alpha[3]
    );
}

/// The band fluid's viscous step ratio `r = κ μ Δt ‖F⁻¹‖₂² / (ρ₀ h²)` against closed forms:
/// undeformed (`‖F⁻¹‖₂ = 1`) cubes and a flat 3D cell (`h² = dim / Σ h_d⁻²`), simple shear
/// `γ`, whose `‖F⁻¹‖₂² = σ_max(F)² = (2 + γ² + γ √(γ² + 4))/2` (det F = 1), and a general 3D
/// `F⁻¹` against power iteration on `F⁻¹F⁻ᵀ`. The capped viscosity is `μ` below the cap and
/// `μ cap / r` above it; a cap of 0 is off.
#[test]
fn fluid_step_ratio_closed_forms() {
    use shearband_core::material::{
        fluid_step_ratio, fluid_viscosity, FLUID_KAPPA, FLUID_KAPPA_3D,
    };
    let m = Material::c300();
    let (h, dt) = (0.1e-3, 1e-8);
    let base = FLUID_KAPPA * m.viscosity * dt / (m.density * h * h);
    let k3 = FLUID_KAPPA_3D / FLUID_KAPPA;
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let cube = [h, h, h];
    assert!((fluid_step_ratio(&m, &id, &cube, dt, 2) / base - 1.0).abs() < 1e-12);
    assert!((fluid_step_ratio(&m, &id, &cube, dt, 3) / (k3 * base) - 1.0).abs() < 1e-12);
    // a cell four times thinner in z: h⁻² = (1 + 1 + 16)/3 h⁻² = 6 h⁻²
    let flat = [h, h, 0.25 * h];
    let r = fluid_step_ratio(&m, &id, &flat, dt, 3);
    assert!((r / (6.0 * k3 * base) - 1.0).abs() < 1e-12, "{r}");
    for g in [0.5f64, 3.0, 10.0] {
        // F = [[1, γ], [0, 1]], F⁻¹ = [[1, −γ], [0, 1]]
        let finv = [[1.0, -g, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let exact = (2.0 + g * g + g * (g * g + 4.0).sqrt()) / 2.0;
        for (d, k) in [(2, 1.0), (3, k3)] {
            let r = fluid_step_ratio(&m, &finv, &cube, dt, d);
            assert!(
                (r / (k * base * exact) - 1.0).abs() < 1e-9,
                "γ {g} dim {d}: {r}"
            );
        }
    }
    // general 3D F⁻¹ (every entry non-zero): λ_max(F⁻¹F⁻ᵀ) by power iteration
    let a = [[1.3, -0.4, 0.7], [0.2, 0.9, -1.1], [-0.6, 0.5, 1.7]];
    let mut bb = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            bb[i][j] = (0..3).map(|c| a[i][c] * a[j][c]).sum();
        }
    }
    let mut v = [1.0, 0.3, -0.2];
    let mut lam = 0.0;
    for _ in 0..500 {
        let w: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| bb[i][j] * v[j]).sum())
            .collect();
        let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lam = n / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = [w[0] / n, w[1] / n, w[2] / n];
    }
    let r = fluid_step_ratio(&m, &a, &cube, dt, 3);
    assert!((r / (k3 * base * lam) - 1.0).abs() < 1e-9, "{r} vs λ {lam}");
    let cap = m.fluid_ratio_cap;
    assert_eq!(fluid_viscosity(&m, 0.5 * cap), (m.viscosity, false));
    assert_eq!(fluid_viscosity(&m, 4.0 * cap), (0.25 * m.viscosity, true));
    let mut off = m;
    off.fluid_ratio_cap = 0.0;
    assert_eq!(fluid_viscosity(&off, 1e6), (m.viscosity, false));
}

/// The cheap bound that skips the exact largest principal stress must never say "below" for
/// a tensor whose computed largest principal stress reaches the limit (that would skip a
/// cleavage), and must say it for tensors well below (or it would skip nothing). The cases
/// that can fail put the limit at the computed value and one representable value under it,
/// on tensors where the bound is tight: every 2D tensor (the bound is exact there) and 3D
/// tensors with eigenvalues in the ratio 2 : −1 : −1 plus a mean (`√(⅔ s:s)` is then exact),
/// rotated at random, over magnitudes from 1e-300 to 1e280, with means up to 1e9 times the
/// deviator; and a 2D tensor small enough that its squares underflow.
#[test]
fn principal_bound_never_skips_a_cleavage() {
    use shearband_core::material::{max_principal, principal_below};
    // a fixed xorshift stream: uniform in [-1, 1)
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut uni = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let prev = |v: f64| {
        if v > 0.0 {
            f64::from_bits(v.to_bits() - 1)
        } else if v < 0.0 {
            f64::from_bits(v.to_bits() + 1)
        } else {
            -f64::from_bits(1)
        }
    };
    let mut decided = [0u32; 2];
    for dim in [2usize, 3] {
        for k in 0..20_000i32 {
            let scale = 10f64.powi(k % 59 * 10 - 300);
            let mean = scale * uni() * 10f64.powi(k % 10);
            let mut t: Sym = [0.0; 6];
            if dim == 2 {
                for v in t.iter_mut() {
                    *v = scale * uni();
                }
                t[0] += mean;
                t[1] += mean;
            } else {
                // R diag(2, −1, −1) Rᵀ · scale/2 + mean·1, R from a random unit quaternion
                let (mut q0, mut q1, mut q2, mut q3) = (uni(), uni(), uni(), uni());
                let n = (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3).sqrt().max(1e-3);
                (q0, q1, q2, q3) = (q0 / n, q1 / n, q2 / n, q3 / n);
                let r = [
                    [
                        1.0 - 2.0 * (q2 * q2 + q3 * q3),
                        2.0 * (q1 * q2 - q0 * q3),
                        2.0 * (q1 * q3 + q0 * q2),
                    ],
                    [
                        2.0 * (q1 * q2 + q0 * q3),
                        1.0 - 2.0 * (q1 * q1 + q3 * q3),
                        2.0 * (q2 * q3 - q0 * q1),
                    ],
                    [
                        2.0 * (q1 * q3 - q0 * q2),
                        2.0 * (q2 * q3 + q0 * q1),
                        1.0 - 2.0 * (q1 * q1 + q2 * q2),
                    ],
                ];
                let lam = [1.0, -0.5, -0.5];
                let m = |i: usize, j: usize| {
                    (0..3).map(|k| r[i][k] * lam[k] * r[j][k]).sum::<f64>() * scale
                };
                t = [
                    m(0, 0) + mean,
                    m(1, 1) + mean,
                    m(2, 2) + mean,
                    m(0, 1),
                    m(1, 2),
                    m(2, 0),
                ];
            }
            let s1 = max_principal(&t, dim);
            if !s1.is_finite() {
                continue;
            }
            for limit in [s1, prev(s1), prev(prev(s1))] {
                assert!(
                    !principal_below(&t, dim, limit),
                    "dim {dim}: {t:?} limit {limit:e} s1 {s1:e}"
                );
            }
            // decided by the bound when the limit is well above: for the magnitudes from
            // 1e-130 to 1e150 (29 of the 59 decades sampled: smaller gaps are under the
            // bound's 1e-140 floor, larger squares overflow), so for about half the tensors
            if principal_below(&t, dim, s1 + 0.5 * scale + 1e-9 * mean.abs()) {
                decided[dim - 2] += 1;
            }
        }
    }
    assert!(decided.iter().all(|&n| n > 9_000), "{decided:?}");
    // squares that underflow: a² and b² round to 0 while a, b do not
    let a = 1.57e-162;
    let t: Sym = [a, -a, 0.0, a, 0.0, 0.0];
    assert!(
        !principal_below(&t, 2, 1.58e-162),
        "{:e}",
        max_principal(&t, 2)
    );
    // failure off: every finite-stress point is below, nothing non-finite is
    assert!(principal_below(
        &[1e9, -2e9, 3e8, 4e8, 0.0, 1e7],
        3,
        f64::INFINITY
    ));
    assert!(!principal_below(
        &[1e300, 0.0, 0.0, 0.0, 0.0, 0.0],
        2,
        f64::INFINITY
    ));
    // non-finite input is never skipped
    assert!(!principal_below(
        &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        2,
        1.0
    ));
    assert!(!principal_below(
        &[1.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0],
        3,
        1.0
    ));
}

/// The flow-stress cache changes no bit and saves the evaluations it claims: a point sheared
/// into plasticity, unloaded (elastic once below 0.9 g, with ε̄ > 0) and sheared again takes
/// the same states with the cache as without it, and over its elastic unloading steps the
/// cached update evaluates the flow stress once instead of every step.
#[test]
fn flow_stress_cache_changes_no_bit() {
    use shearband_core::material::update_cached;
    let m = Material::c300();
    let (d, w) = dw(PathKind::SimpleShear, 1e4);
    let neg = |v: &Sym| v.map(|x| -x);
    let (mut a, mut b) = (PointState::initial(&m), PointState::initial(&m));
    let mut cache = f64::NAN;
    let (mut flows_plain, mut flows_cached) = (0u32, 0u32);
    let (mut elastic_unload, mut unload_plain, mut unload_cached) = (0u32, 0u32, 0u32);
    let mut yielded = false;
    // load 3000 steps, unload 300, load again 1000 (Δt = 10 ns at 1e4 /s shear)
    for step in 0..4300 {
        let (dd, ww) = if (3000..3300).contains(&step) {
            (neg(&d), w.map(|r| r.map(|x| -x)))
        } else {
            (d, w)
        };
        // (a fresh NaN each step: no cache)
        let (pa, _, ea) = update_cached(&m, &mut a, &dd, &ww, 1.0, 1e-8, 2, &mut f64::NAN.clone());
        let (pb, _, eb) = update_cached(&m, &mut b, &dd, &ww, 1.0, 1e-8, 2, &mut cache);
        assert_eq!(pa, pb, "step {step}: path");
        assert_eq!(
            (
                a.tau.map(f64::to_bits),
                a.ebar.to_bits(),
                a.temp.to_bits(),
                a.rate.to_bits()
            ),
            (
                b.tau.map(f64::to_bits),
                b.ebar.to_bits(),
                b.temp.to_bits(),
                b.rate.to_bits()
            ),
            "step {step}: state"
        );
        yielded |= a.ebar > 0.0;
        flows_plain += ea.flows;
        flows_cached += eb.flows;
        // (the first unloading steps still start at the flow stress: viscoplastic)
        if (3000..3300).contains(&step) && pa == shearband_core::material::Path::Elastic {
            elastic_unload += 1;
            unload_plain += ea.flows;
            unload_cached += eb.flows;
        }
    }
    assert!(yielded, "the load must yield the point");
    assert!(
        elastic_unload > 200,
        "{elastic_unload} elastic unloading steps"
    );
    assert_eq!(unload_plain, elastic_unload, "plain: one evaluation a step");
    assert_eq!(
        unload_cached, 1,
        "cached: one evaluation over the elastic unloading steps"
    );
    assert!(
        flows_cached + 250 < flows_plain,
        "cached {flows_cached} against plain {flows_plain} evaluations"
    );
}
