//! The implicit step of an intact point whose update is stiff: a backward-Euler radial return
//! over the part of the step after the onset of flow (opt-in, [`Material::implicit_above`]).
//!
//! Over the step (constant `D`, `W`):
//!
//! * the trial stress `τ* = Q τ_n Qᵀ + Δt C:D` (the Hughes-Winget rotation of the rate-tangent
//!   step), its deviator `s*` and `σ̄*`;
//! * the onset of flow: along the elastic path `σ̄` rises from `σ̄_n` to `σ̄*`; the flow takes
//!   over where it reaches the steady flow stress at the applied rate,
//!   `σ_on = g_n (ε̇_eq/ε̇₀)^{1/m}`, at the fraction `φ = (σ_on − σ̄_n)/(σ̄* − σ̄_n)` of the
//!   step (0 where the point is already there);
//! * over the rest, `Δt' = (1 − φ) Δt`, backward Euler on the plastic rate:
//!
//! ```text
//! Δε̄ = Δt' ε̇₀ (σ̄/g)^m,   σ̄ = σ̄* − 3G Δε̄,   g = g(ε̄_n + Δε̄, T_n + ΔT),
//! ΔT = χ (σ̄_a + σ̄) Δε̄ / (2 ρ c_p),   σ̄_a = max(σ̄_n, σ_on),
//! ```
//!
//!   solved for `Δε̄` by Newton's method on its log form, kept inside a bracket (every
//!   iteration evaluates `g` and its slopes exactly); the heat is the trapezoid of the
//!   plastic work from where the flow starts;
//! * `s = s* σ̄/σ̄*`, `p = p* − 3K α_T ΔT`, `ε̄̇ = Δε̄/Δt'`.
//!
//! Why the onset: without it the implicit rate is the step's mean `Δε̄/Δt`, lower than the
//! rate after the knee by `1 − φ`, and the stress (`∝ rate^{1/m}`) lower by `(1 − φ)^{1/m}`
//! (1 % at φ = ½, m = 70), an error that does not fall with the step. Why only where the
//! step is stiff: backward Euler is first order, accurate only where the step is many
//! relaxation times `σ̄/(3G m ε̇)` long, which is where the sub-step rule asks for many
//! sub-steps (`n > N` means `Δt > 0.05 N m` relaxation times at the steady stress).

use super::{Material, PointState, RATE_CAP};
use crate::linalg::{cayley, rotate_sym, sym_dev, sym_dot, sym_tr, Sym, M3};

/// Most Newton iterations of one implicit step before it gives up (and the caller
/// sub-steps instead).
pub const MAX_ITERATIONS: u32 = 40;

/// The implicit step of `s` over `dt` where it applies, given what the sub-step rule has
/// already computed: `g_n = g(ε̄_n, T_n)`, `σ̄_n` and `ε̇_eq = √(2/3 D':D')`. Returns the
/// flow-stress evaluations it made, or `None` with `s` untouched where it does not apply: no
/// flow within the step (`σ̄* ≤ σ_on`), a flow stress at or below zero (beyond full
/// softening), a rate beyond [`RATE_CAP`], or no convergence.
#[allow(clippy::too_many_arguments)]
pub(super) fn implicit_step(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    dt: f64,
    g_n: f64,
    sbar_n: f64,
    deq: f64,
) -> Option<u32> {
    if !(g_n > 0.0 && deq > 0.0) {
        return None;
    }
    let s_on = g_n * libm::exp(libm::log(deq / m.rate_ref) / m.rate_exponent);
    let g2 = 2.0 * m.shear_modulus();
    let g3 = 3.0 * m.shear_modulus();
    let lam = m.lame();
    let trd = sym_tr(d);
    let mut tr = rotate_sym(&cayley(w, dt), &s.tau);
    for c in 0..3 {
        tr[c] += dt * (lam * trd + g2 * d[c]);
    }
    for c in 3..6 {
        tr[c] += dt * (g2 * d[c]);
    }
    let p = sym_tr(&tr) / 3.0;
    let sd = sym_dev(&tr);
    let sbar_tr = libm::sqrt(1.5 * sym_dot(&sd, &sd));
    if !(sbar_tr > s_on) {
        return None;
    }
    let phi = if sbar_n >= s_on {
        0.0
    } else {
        (s_on - sbar_n) / (sbar_tr - sbar_n)
    };
    let h = (1.0 - phi) * dt;
    let heat = m.taylor_quinney / (m.density * m.specific_heat);
    let ln_h = libm::log(h * m.rate_ref);
    let mk = m.rate_exponent;
    let sbar_a = if sbar_n > s_on { sbar_n } else { s_on };
    // (the rate-independent start, σ̄ = σ_on; the root lies in (0, σ̄*/3G))
    let (mut lo, mut hi) = (0.0, sbar_tr / g3);
    let mut x = (sbar_tr - s_on) / g3;
    let mut converged = false;
    let mut flows = 0;
    for _ in 0..MAX_ITERATIONS {
        flows += 1;
        let sb = sbar_tr - g3 * x;
        let dtemp = heat * 0.5 * (sbar_a + sb) * x;
        let (g, ge, gt) = m.flow_stress(s.ebar + x, s.temp + dtemp);
        if !(g > 0.0 && sb > 0.0) {
            return None;
        }
        let f = libm::log(x) - ln_h - mk * (libm::log(sb) - libm::log(g));
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let dg = ge + gt * heat * (0.5 * (sbar_a + sb) - 0.5 * g3 * x);
        let fp = 1.0 / x + mk * g3 / sb + mk * dg / g;
        let mut next = x - f / fp;
        if !(fp > 0.0 && next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let done = libm::fabs(next - x) <= 1e-13 * x;
        x = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged || !(x > 0.0) || x > h * RATE_CAP {
        return None;
    }
    let sb = sbar_tr - g3 * x;
    let dtemp = heat * 0.5 * (sbar_a + sb) * x;
    let scale = sb / sbar_tr;
    let pn = p - 3.0 * m.bulk_modulus() * m.expansion * dtemp;
    for c in 0..3 {
        s.tau[c] = sd[c] * scale + pn;
    }
    for c in 3..6 {
        s.tau[c] = sd[c] * scale;
    }
    s.ebar += x;
    s.temp += dtemp;
    s.rate = x / h;
    Some(flows)
}
