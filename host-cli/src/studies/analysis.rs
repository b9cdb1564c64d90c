//! Post-processing of runs: plane-wave profiles and errors against the exact solution.

use shearband_core::{Material, Sim};

/// Mean of `σ_xx` (Kirchhoff) over Gauss points with `x0 ≤ X ≤ x1`, and the mean of `σ_yy`.
pub fn plateau(sim: &Sim<'_>, x0: f64, x1: f64) -> (f64, f64) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let xq = sim.qp_positions();
    let t = sim.stress();
    for q in 0..sim.qpoints() {
        let x = xq[3 * q];
        if x >= x0 && x <= x1 {
            sx += t[6 * q];
            sy += t[6 * q + 1];
            n += 1;
        }
    }
    (sx / n as f64, sy / n as f64)
}

/// The `σ_xx` profile averaged over y (and z) per Gauss-point column, sorted by X:
/// `(X, σ_xx)` pairs.
pub fn profile_xx(sim: &Sim<'_>) -> Vec<(f64, f64)> {
    let xq = sim.qp_positions();
    let t = sim.stress();
    let mut cols: Vec<(f64, f64, usize)> = Vec::new();
    let mut idx: Vec<usize> = (0..sim.qpoints()).collect();
    idx.sort_by(|&a, &b| xq[3 * a].total_cmp(&xq[3 * b]));
    for q in idx {
        let x = xq[3 * q];
        match cols.last_mut() {
            Some(c) if (c.0 - x).abs() < 1e-12 => {
                c.1 += t[6 * q];
                c.2 += 1;
            }
            _ => cols.push((x, t[6 * q], 1)),
        }
    }
    cols.into_iter()
        .map(|(x, s, n)| (x, s / n as f64))
        .collect()
}

/// Ringing of a profile over `x0 ≤ X ≤ x1`: the standard deviation of its values there
/// relative to the magnitude of their mean (the LAMMPS peer's "plateau std", docs/benchmarks.md). NaN if the
/// window holds no column.
pub fn ringing(profile: &[(f64, f64)], x0: f64, x1: f64) -> f64 {
    let w: Vec<f64> = profile
        .iter()
        .filter(|p| (x0..=x1).contains(&p.0))
        .map(|p| p.1)
        .collect();
    let n = w.len() as f64;
    let mean = w.iter().sum::<f64>() / n;
    let var = w.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    var.sqrt() / mean.abs()
}

/// The rightmost X where the profile crosses `level` (linear interpolation), scanning from
/// the right; `None` if it never does.
pub fn front(profile: &[(f64, f64)], level: f64) -> Option<f64> {
    for w in profile.windows(2).rev() {
        let (a, b) = (w[0], w[1]);
        let (fa, fb) = (a.1 - level, b.1 - level);
        if (fa <= 0.0) != (fb <= 0.0) {
            let s = fa / (fa - fb);
            return Some(a.0 + s * (b.0 - a.0));
        }
    }
    None
}

/// The plane wave's state behind the front in this model at finite strain.
#[derive(Clone, Copy, Debug)]
pub struct Shock {
    /// Stretch `F_xx = J` behind the front (below 1 in compression).
    pub stretch: f64,
    /// Kirchhoff `τ_xx` behind the front (Pa).
    pub tau_xx: f64,
    /// Kirchhoff `τ_yy` (and `τ_zz`) behind the front (Pa).
    pub tau_yy: f64,
    /// Front speed in the reference configuration (m/s).
    pub speed: f64,
}

/// The exact uniaxial-strain wave of the elastic model (Jaumann rate of Kirchhoff stress,
/// `τ̇ = C : D`) driven by a piston at speed `v`, without the small-strain approximation.
///
/// In uniaxial strain `D_xx = d(ln F)/dt` and the spin is zero, so `τ_xx = (λ + 2G) ln F`,
/// `τ_yy = λ ln F` and the nominal stress is `P = τ_xx / F`. Its tangent `dP/dF` grows with
/// compression, so the front is a shock, and the jump conditions across one moving at `U`
/// into material at rest, `v = U (1 − F)` and `P = −ρ₀ U v`, give
/// `v² = −(λ + 2G) ln F (1 − F) / (ρ₀ F)`, solved here for `F` by bisection. To first order in
/// `ε = v / c_d` this is `τ_xx = −ρ₀ c_d v (1 − ε/4)` and `U = c_d (1 + 3ε/4)`: at 10 m/s in
/// steel the linear `−ρ₀ c_d v` is 0.043 % too large in magnitude, and the front runs 0.13 %
/// faster than `c_d`.
pub fn plane_wave_shock(m: &Material, v: f64) -> Shock {
    let k = m.lame() + 2.0 * m.shear_modulus();
    let rho = m.density;
    let g = |x: f64| {
        let f = 1.0 - x;
        -k * (-x).ln_1p() * x / (rho * f) - v * v
    };
    // g rises from −v² at x = 0; bracket the root, then halve to the last bit
    let (mut lo, mut hi) = (0.0f64, 1e-6f64);
    while g(hi) < 0.0 && hi < 0.5 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let x = 0.5 * (lo + hi);
    let f = 1.0 - x;
    let ln_f = (-x).ln_1p();
    Shock {
        stretch: f,
        tau_xx: k * ln_f,
        tau_yy: m.lame() * ln_f,
        speed: if x > 0.0 {
            v / x
        } else {
            m.dilatational_speed()
        },
    }
}

/// The exact `τ_xx(X, t)` of the plane wave whose piston speed ramps linearly from 0 to its
/// final value over `rise` (s): `τ_xx = shock.tau_xx · r((t − X / U) / rise)`, with
/// `r(s) = min(max(s, 0), 1)` and `U = shock.speed` (a step for `rise = 0`).
///
/// This is the linear solution (each part of the ramp runs at one speed) with the finite-strain
/// plateau and front speed. The finite-strain ramp steepens as it runs (its tail is faster by
/// about `(3/4) ε c_d`): at 10 m/s in steel the ramp's width shrinks by 0.09 mm in 12 µs,
/// against a width of `c_d · rise` = 2.9 mm for the presets' 0.5 µs.
pub fn ramped_wave(shock: &Shock, rise: f64, t: f64, x: f64) -> f64 {
    let arrived = t - x / shock.speed;
    let s = if rise > 0.0 {
        (arrived / rise).clamp(0.0, 1.0)
    } else if arrived >= 0.0 {
        1.0
    } else {
        0.0
    };
    shock.tau_xx * s
}

/// The L1 error of a profile over `x0 ≤ X ≤ x1` against `exact`, relative to `|scale|`: the
/// mean of `|p(X) − exact(X)|` over the profile's columns in the window, over `|scale|`.
///
/// For Gauss-point columns of a 2-point rule (equal weights) and for evenly spaced particle
/// columns the plain mean is the quadrature of `∫ |p − exact| dX / (x1 − x0)` (NaN if no column
/// falls in the window). One number for
/// every way a computed wave departs from the exact one: a front that lags by δ adds
/// `δ / (x1 − x0)`, a rise smeared over w adds about `w / (4 (x1 − x0))`, and ringing and a
/// biased plateau add their mean magnitude.
pub fn profile_l1(
    profile: &[(f64, f64)],
    exact: impl Fn(f64) -> f64,
    x0: f64,
    x1: f64,
    scale: f64,
) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for &(x, p) in profile.iter().filter(|p| (x0..=x1).contains(&p.0)) {
        sum += (p - exact(x)).abs();
        n += 1;
    }
    if n == 0 {
        return f64::NAN;
    }
    sum / (n as f64 * scale.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shock_meets_its_jump_conditions_and_the_small_strain_limit() {
        let m = Material::c300();
        let (k, cd) = (m.lame() + 2.0 * m.shear_modulus(), m.dilatational_speed());
        for v in [0.01, 1.0, 10.0, 50.0] {
            let s = plane_wave_shock(&m, v);
            let x = 1.0 - s.stretch;
            // mass (v = U (1 − F)) and momentum (P = −ρ₀ U v, P = τ_xx / F)
            // (1 − F recomputed from F loses ~1e-16 / ε of its digits)
            assert!((s.speed * x / v - 1.0).abs() < 1e-9, "{v}: mass {s:?}");
            let p = s.tau_xx / s.stretch;
            assert!(
                (p / (-m.density * s.speed * v) - 1.0).abs() < 1e-9,
                "{v}: momentum"
            );
            // the first-order expansion, to its O(ε²) remainder
            let eps = v / cd;
            let lin = -m.density * cd * v;
            let tol = 2.0 * eps * eps + 1e-9;
            assert!(
                (s.tau_xx / lin - (1.0 - 0.25 * eps)).abs() < tol,
                "{v}: {s:?}"
            );
            assert!(
                (s.speed / cd - (1.0 + 0.75 * eps)).abs() < tol,
                "{v}: {s:?}"
            );
            assert!((s.tau_yy / s.tau_xx - m.lame() / k).abs() < 1e-15);
        }
    }

    #[test]
    fn profile_l1_of_a_lagging_front_is_its_lag_over_the_window() {
        // ∫ |r(s) − r(s − δ)| ds = δ for a ramp from 0 to 1, so a wave that lags by δ has an
        // L1 error of δ / (x1 − x0) however wide its ramp
        let s = plane_wave_shock(&Material::c300(), 10.0);
        let (t, rise, x1) = (12e-6, 0.5e-6, 0.1);
        let cols: Vec<f64> = (0..20_000)
            .map(|i| (i as f64 + 0.5) * x1 / 20_000.0)
            .collect();
        let exact = |x: f64| ramped_wave(&s, rise, t, x);
        let same: Vec<(f64, f64)> = cols.iter().map(|&x| (x, exact(x))).collect();
        assert_eq!(profile_l1(&same, exact, 0.0, x1, s.tau_xx), 0.0);
        // no rise: a step at X = U t
        let at = s.speed * t;
        assert_eq!(ramped_wave(&s, 0.0, t, 0.99 * at), s.tau_xx);
        assert_eq!(ramped_wave(&s, 0.0, t, 1.01 * at), 0.0);
        for lag in [0.2e-3, 1e-3, 5e-3] {
            let late: Vec<(f64, f64)> = cols.iter().map(|&x| (x, exact(x + lag))).collect();
            let e = profile_l1(&late, exact, 0.0, x1, s.tau_xx);
            // the midpoint rule on 5 µm columns across the two kinks: well under 1e-3 of δ
            assert!((e / (lag / x1) - 1.0).abs() < 1e-3, "{lag}: {e}");
        }
    }
}
