//! Physical checks of the resolved 1D shear layer (`shearband_tests::layer1d`, issue 39), on
//! coarse meshes (each test well under a few seconds).
//!
//! Every tolerance is argued from the scheme or the physics, none taken from the solver.

use shearband_core::material::Material;
use shearband_tests::layer1d::{run, Layer, Setup};

/// `g(ε̄, T)` written out again (independent of the solver's).
fn flow(m: &Material, ebar: f64, temp: f64) -> f64 {
    m.sigma0
        * (1.0 + ebar / m.eps0).powf(m.hardening)
        * (1.0 - m.softening * (((temp - m.t0) / m.softening_temp).exp() - 1.0))
}

/// The 0D adiabatic law at a point sheared at `rate` from rest: classical RK4 on
/// `(τ, ε̄, T)` with `τ̇ = G(γ̇ − √3 ε̄̇)`, `ε̄̇ = ε̇₀(√3τ/g)^m`, `Ṫ = χ√3τε̄̇/(ρc_p)`, at
/// 1/20 of the plastic relaxation time `σ₀/(3G m ε̄̇)` at the nominal `ε̄̇ = γ̇/√3` (RK4 is
/// stable below ~2.8 of it). Returns `(τ, T)` at `t`.
fn point(m: &Material, rate: f64, t: f64) -> (f64, f64) {
    let gm = m.shear_modulus();
    let r3 = 3f64.sqrt();
    let f = |y: [f64; 3]| {
        let e = m.rate_ref * (r3 * y[0].abs() / flow(m, y[1], y[2])).powf(m.rate_exponent);
        [
            gm * (rate - r3 * e),
            e,
            m.taylor_quinney * r3 * y[0] * e / (m.density * m.specific_heat),
        ]
    };
    let tr = m.sigma0 / (3.0 * gm * m.rate_exponent * rate / r3);
    let n = (t / (tr / 20.0)).ceil() as usize;
    let h = t / n as f64;
    let mut y = [0.0, 0.0, m.t0];
    let add =
        |y: [f64; 3], k: [f64; 3], s: f64| [y[0] + s * k[0], y[1] + s * k[1], y[2] + s * k[2]];
    for _ in 0..n {
        let k1 = f(y);
        let k2 = f(add(y, k1, h / 2.0));
        let k3 = f(add(y, k2, h / 2.0));
        let k4 = f(add(y, k3, h));
        for i in 0..3 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    (y[0], y[2])
}

fn run_to(l: &mut Layer, t: f64) {
    while l.t < t - 0.5 * l.dt {
        l.step();
    }
}

/// Without the imperfection the layer stays homogeneous and every cell follows the 0D law,
/// with or without conduction (no gradient to conduct), at the three rates, to γ = 0.05
/// (before the homogeneous layer reaches the fluid criterion, γ ≈ 0.1 at 1e6 /s).
///
/// Tolerances: the solver's backward Euler takes `g` at the start of each step and smears
/// the elastic-plastic transition over a step, so its plastic strain may differ by
/// `γ̇Δt/√3` (≤ 7e-4 at 1e6 /s, Δt = 1.2 ns at 8 µm), i.e. `T` by
/// `χ √3 τ/(ρc_p)` × that ≤ 0.4 K and `τ` by `∂g/∂T` × that/√3 ≤ 1 MPa; with the
/// steady-flow lag `|τ̇|Δt` (< 1 MPa) we allow 0.5 K and 3 MPa (0.2 %).
#[test]
fn homogeneous_layer_follows_the_0d_law() {
    for rate in [1e4, 1e5, 1e6] {
        for cond in [false, true] {
            let mut s = Setup::new(rate, 8e-6, cond);
            s.bump = 0.0;
            let mut l = Layer::new(s);
            let t = 0.05 / rate;
            run_to(&mut l, t);
            let (tau, temp) = point(&s.mat, rate, l.t);
            assert!(temp - s.mat.t0 > 10.0, "not yet plastic: {temp}");
            for c in 0..l.cells() {
                assert!(!l.fluid[c]);
                assert!(
                    (l.tau[c] - tau).abs() < 3e6,
                    "{rate} {cond} cell {c}: τ {} vs 0D {tau}",
                    l.tau[c]
                );
                assert!(
                    (l.temp[c] - temp).abs() < 0.5,
                    "{rate} {cond} cell {c}: T {} vs 0D {temp}",
                    l.temp[c]
                );
            }
        }
    }
}

/// With the 2 K bump, far from it (the face cell) the layer still follows the 0D law before
/// the band forms (γ = 0.05 at 1e4 /s, before the first fluid point at γ ≈ 0.07). Only the
/// band's extra slip, `∫(γ̇ᵖ − γ̇_far) dy` over tens of µm out of a 1 mm half layer, lowers
/// the far-field rate, by well under 1 %, so `τ` by `τ/m` × that ≪ 0.1 %: we allow 0.3 %
/// and the 0.5 K above.
#[test]
fn far_field_follows_the_0d_law_before_the_band() {
    let s = Setup::new(1e4, 4e-6, false);
    let mut l = Layer::new(s);
    run_to(&mut l, 0.05 / s.rate);
    let (tau, temp) = point(&s.mat, s.rate, l.t);
    let n = l.cells();
    assert!(!l.fluid.iter().any(|&f| f));
    assert!(
        (l.tau[n - 1] / tau - 1.0).abs() < 3e-3,
        "{} vs {tau}",
        l.tau[n - 1]
    );
    assert!(
        (l.temp[n - 1] - temp).abs() < 0.5,
        "{} vs {temp}",
        l.temp[n - 1]
    );
    // and the mid-plane is ahead: the imperfection grows
    assert!(l.temp[0] - l.temp[n - 1] > s.bump);
}

/// Energy: the face's work = inelastic work + elastic energy + kinetic change + the elastic
/// energy the cells had when they turned fluid (the fluid stress `μγ̇/2` replaces it).
/// With the face work taken at the step's mid-stress the solid part balances to rounding;
/// the backward-Euler fluid step dissipates `m(Δv)²/2` per step, most when many cells turn
/// fluid together (at 1e6 /s the whole layer, a ~1 GPa stress jump in one step): a loss
/// first order in Δt, `Δt/t_c` ≈ 0.5 % at 4 µm times the fraction of the work released in
/// the jump: 0.5 %. Before any cell turns fluid the conversion term is zero.
#[test]
fn energy_balance() {
    for (rate, h, cond) in [(1e4, 8e-6, false), (1e5, 4e-6, true), (1e6, 4e-6, false)] {
        let s = Setup::new(rate, h, cond);
        let mut l = Layer::new(s);
        let mut checked_solid = false;
        let t_end = 0.4 / rate;
        while l.t < t_end {
            l.step();
            let (wi, el, ke) = l.energies();
            let err = (l.w_ext - wi - el - ke - l.w_conv).abs() / l.w_ext;
            assert!(err < 5e-3, "{rate} at {} s: {err}", l.t);
            if !l.fluid.iter().any(|&f| f) {
                assert_eq!(l.w_conv, 0.0);
                checked_solid = true;
            }
        }
        assert!(checked_solid && l.fluid.iter().any(|&f| f));
    }
}

/// Pure conduction: with the layer at rest the bump diffuses as a Gaussian,
/// `ΔT(0, t) = A w/√(w² + 4κt)`, `κ = k/(ρc_p)`, and the heat `∫ρc_p ΔT dy` is kept (no
/// flux out). At t = w²/κ the peak has dropped to 1/√5. Second-order cells of 2 µm on a
/// w = 20 µm bump: error ~(h/w)²/12 < 0.1 %, backward Euler in time ~κΔt/w² ≪ 0.1 %:
/// 0.3 %.
#[test]
fn conduction_spreads_a_gaussian() {
    let mut s = Setup::new(0.0, 2e-6, true);
    s.bump = 2.0;
    let mut l = Layer::new(s);
    let kappa = s.conductivity / (s.mat.density * s.mat.specific_heat);
    let w = s.bump_width;
    let heat = |l: &Layer| l.dtemp().iter().zip(&l.h).map(|(t, h)| t * h).sum::<f64>();
    let q0 = heat(&l);
    run_to(&mut l, w * w / kappa);
    let exact = s.bump * w / (w * w + 4.0 * kappa * l.t).sqrt();
    assert!(
        (l.dtemp()[0] / exact - 1.0).abs() < 3e-3,
        "{} vs {exact}",
        l.dtemp()[0]
    );
    // (to rounding: T is stored absolute, ulp ≈ 6e-14 K at 295 K, over ~3e4 steps)
    assert!(
        (heat(&l) / q0 - 1.0).abs() < 1e-7,
        "{}",
        heat(&l) / q0 - 1.0
    );
}

/// Without conduction at 1e4 /s the fluid band does not widen once the solid around it has
/// unloaded, and then all of the face velocity is sheared in it: `Σ h_f γ̇_f = V/2` in the
/// half layer with `γ̇_f = 2τ/μ`, so the face stress is `μV/(2w_f)`, `w_f` the full fluid
/// width. The unloaded solid (σ̄/g ≈ 1.1) creeps at `ε̇₀ 1.1^m` ~ 1 /s, 1e-4 of the
/// nominal rate: 1 %.
#[test]
fn fluid_band_holds_its_viscous_stress_without_conduction() {
    let s = Setup::new(1e4, 2e-6, false);
    let mut l = Layer::new(s);
    run_to(&mut l, 0.3 / s.rate);
    let wf = 2.0
        * (0..l.cells())
            .filter(|&c| l.fluid[c])
            .map(|c| l.h[c])
            .sum::<f64>();
    let v = s.rate * s.thickness;
    let tau = s.mat.viscosity * v / (2.0 * wf);
    let face = l.tau[l.cells() - 1];
    assert!(wf > 0.0 && wf < 20e-6, "{wf}");
    assert!((face / tau - 1.0).abs() < 1e-2, "{face} vs {tau}");
    assert!(l.fluid_regions() == 1);
}

/// With conduction at 1e4 /s the ΔT width at collapse is set by `√(κ t_c)` (≈ 9 µm), which
/// 4 and 2 µm cells both resolve (checked): it may then move by the half-max interpolation
/// error `~h²/(8w)` (< 2 %) and by the collapse-time shift `(Δt_c/2t_c)` (≤ 3 %): 10 %.
#[test]
fn conduction_band_width_converges() {
    let kappa = 34.6 / (7830.0 * 448.0);
    let mut w = vec![];
    for h in [4e-6, 2e-6] {
        let m = run(Setup::new(1e4, h, true));
        let tc = m.t_c.expect("collapse");
        assert!((kappa * tc).sqrt() >= 2.0 * m.h_min);
        w.push(m.w_temp);
    }
    assert!((w[0] / w[1] - 1.0).abs() < 0.1, "{w:?}");
}

/// The collapse time converges with conduction: successive differences shrink under each
/// halving (8, 4, 2, 1 µm) and the finest are within 2 % of each other.
#[test]
fn collapse_time_converges() {
    let t: Vec<f64> = [8e-6, 4e-6, 2e-6, 1e-6]
        .iter()
        .map(|&h| run(Setup::new(1e4, h, true)).t_c.expect("collapse"))
        .collect();
    let d: Vec<f64> = t.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    assert!(d[1] < d[0] && d[2] < d[1], "{t:?}");
    assert!(d[2] / t[3] < 2e-2, "{t:?}");
}
