//! The reference integration of one material point's constitutive ODEs: classical RK4 on
//! `y = (τ, ε̄, T)` with `τ̇ = C:(D − ε̄̇ p − αṪ1) + Wτ − τW`, `ε̄̇ = ε̇₀(σ̄/g)^m`,
//! `Ṫ = χσ̄ε̄̇/(ρc_p)`, at a step of 1/20 of the viscoplastic relaxation time `σ₀/(3G m r)`
//! (RK4 is stable below ~2.8 of it; `tests/tests/material.rs` checks that halving the step
//! changes the result by < 1e-6). Std math throughout: the reference is independent of libm
//! and of the core's update. Shared by the material tests and the `update_study` example.
#![allow(clippy::needless_range_loop)]

use shearband_core::linalg::{spin_terms, von_mises, Sym, M3};
use shearband_core::material::Material;
use shearband_core::material_point::PathKind;

/// The rate of deformation and spin of a path at rate `r`.
pub fn dw(path: PathKind, r: f64) -> (Sym, M3) {
    shearband_core::linalg::split_velocity_gradient(&path.velocity_gradient(r))
}

/// Right-hand side of the constitutive ODEs (std math: the test is independent of libm).
pub fn rhs(m: &Material, d: &Sym, w: &M3, y: &[f64; 8]) -> [f64; 8] {
    let tau: Sym = y[..6].try_into().unwrap();
    let (ebar, temp) = (y[6], y[7]);
    let g2 = 2.0 * m.shear_modulus();
    let lam = m.lame();
    let sbar = von_mises(&tau);
    let g = m.sigma0
        * (1.0 + ebar / m.eps0).powf(m.hardening)
        * (1.0 - m.softening * (((temp - m.t0) / m.softening_temp).exp() - 1.0));
    let rate = if sbar > 0.0 {
        m.rate_ref * (sbar / g).powf(m.rate_exponent)
    } else {
        0.0
    };
    let tdot = m.taylor_quinney * sbar * rate / (m.density * m.specific_heat);
    let p = tau.iter().take(3).sum::<f64>() / 3.0;
    let mut dp = [0.0; 6];
    if sbar > 0.0 {
        for c in 0..6 {
            let dev = if c < 3 { tau[c] - p } else { tau[c] };
            dp[c] = rate * 1.5 * dev / sbar;
        }
    }
    let mut de = [0.0; 6];
    for c in 0..6 {
        de[c] = d[c] - dp[c] - if c < 3 { m.expansion * tdot } else { 0.0 };
    }
    let tr = de[0] + de[1] + de[2];
    let sp = spin_terms(w, &tau);
    let mut out = [0.0; 8];
    for c in 0..6 {
        out[c] = g2 * de[c] + if c < 3 { lam * tr } else { 0.0 } + sp[c];
    }
    out[6] = rate;
    out[7] = tdot;
    out
}

/// Reference states at times `k · dt_out`, k = 0..=n_out.
pub fn reference(
    m: &Material,
    path: PathKind,
    r: f64,
    dt_out: f64,
    n_out: usize,
    refine: usize,
) -> Vec<[f64; 8]> {
    let (d, w) = dw(path, r);
    let relax = m.sigma0 / (3.0 * m.shear_modulus() * m.rate_exponent * r);
    let sub = ((dt_out / (relax / 20.0)).ceil() as usize).max(1) * refine;
    let h = dt_out / sub as f64;
    let mut y = [0.0; 8];
    y[7] = m.t0;
    let mut out = vec![y];
    for _ in 0..n_out {
        for _ in 0..sub {
            let k1 = rhs(m, &d, &w, &y);
            let mut t = y;
            for i in 0..8 {
                t[i] = y[i] + 0.5 * h * k1[i];
            }
            let k2 = rhs(m, &d, &w, &t);
            for i in 0..8 {
                t[i] = y[i] + 0.5 * h * k2[i];
            }
            let k3 = rhs(m, &d, &w, &t);
            for i in 0..8 {
                t[i] = y[i] + h * k3[i];
            }
            let k4 = rhs(m, &d, &w, &t);
            for i in 0..8 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        out.push(y);
    }
    out
}

/// Largest errors of a computed path against the reference: stress, the largest deviation
/// of `τ_xy` (simple shear) or `τ_xx` (otherwise) at the samples relative to the peak of the
/// reference's; ε̄ and ΔT at the end, relative. `sol` holds `(τ, ε̄, T)` at `k · dt`,
/// `k = 0, 1, …`.
pub fn path_errors(
    m: &Material,
    path: PathKind,
    r: f64,
    dt: f64,
    sol: &[(Sym, f64, f64)],
) -> (f64, f64, f64) {
    let refs = reference(m, path, r, dt, sol.len() - 1, 1);
    let comp = if path == PathKind::SimpleShear { 3 } else { 0 };
    let peak = refs.iter().map(|y| y[comp].abs()).fold(0.0, f64::max);
    let mut es = 0.0f64;
    for (s, y) in sol.iter().zip(&refs) {
        es = es.max((s.0[comp] - y[comp]).abs() / peak);
    }
    let (s, y) = (sol.last().unwrap(), refs.last().unwrap());
    let ee = (s.1 - y[6]).abs() / y[6];
    let et = (s.2 - y[7]).abs() / (y[7] - m.t0);
    (es, ee, et)
}

/// The solver's time steps: Δt = 0.5 h/c_d at h = 0.5 mm and 0.25 mm.
pub const SOLVER_DT: [f64; 2] = [4.2633e-8, 2.1316e-8];

/// The material test's table: `(path, until, rate, Δt)` for simple shear to γ = 0.5 and
/// uniaxial strain to ε = 0.3, at 1e3-1e6 /s and the solver's steps, each step shortened
/// where needed to keep at least 8 steps on the path (so the comparison means something).
pub fn solver_cases() -> Vec<(PathKind, f64, f64, f64)> {
    let mut v = Vec::new();
    for (path, until) in [
        (PathKind::SimpleShear, 0.5),
        (PathKind::UniaxialStrain, 0.3),
    ] {
        for r in [1e3, 1e4, 1e5, 1e6] {
            for dt in SOLVER_DT {
                v.push((path, until, r, dt.min(until / r / 8.0)));
            }
        }
    }
    v
}
