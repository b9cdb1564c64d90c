//! Cleavage: a point whose largest principal stress reaches `σ_cr` is eroded (its whole
//! background cell with it; the point stage does that). The measure in 2D is the in-plane
//! principal stress, as the paper author's code has it (docs/model.md#cleavage).

use super::{Material, Phase, PointState};
use crate::linalg::{sym_tr, Sym};

/// Largest principal value of a symmetric tensor; in 2D (plane strain) the in-plane one,
/// as Li's code does (docs/model.md#cleavage).
pub fn max_principal(t: &Sym, dim: usize) -> f64 {
    let c = 0.5 * (t[0] + t[1]);
    let r = libm::hypot(0.5 * (t[0] - t[1]), t[3]);
    if dim == 2 {
        return c + r;
    }
    // Closed-form eigenvalues of a symmetric 3×3 (trigonometric method).
    let p1 = t[3] * t[3] + t[4] * t[4] + t[5] * t[5];
    let q = sym_tr(t) / 3.0;
    if p1 == 0.0 {
        return t[0].max(t[1]).max(t[2]);
    }
    let p2 = (t[0] - q) * (t[0] - q) + (t[1] - q) * (t[1] - q) + (t[2] - q) * (t[2] - q) + 2.0 * p1;
    let p = libm::sqrt(p2 / 6.0);
    let b = [
        (t[0] - q) / p,
        (t[1] - q) / p,
        (t[2] - q) / p,
        t[3] / p,
        t[4] / p,
        t[5] / p,
    ];
    let detb = b[0] * (b[1] * b[2] - b[4] * b[4]) - b[3] * (b[3] * b[2] - b[4] * b[5])
        + b[5] * (b[3] * b[4] - b[1] * b[5]);
    let r = (0.5 * detb).clamp(-1.0, 1.0);
    let phi = libm::acos(r) / 3.0;
    q + 2.0 * p * libm::cos(phi)
}

/// Whether [`max_principal`] of `t` is certainly below `limit`, from a bound that needs no
/// square root or trigonometry: the largest eigenvalue is at most the mean plus the radius,
/// `σ₁ ≤ c + √(a² + b²)` in 2D (`c = (t_xx + t_yy)/2`, `a = (t_xx − t_yy)/2`, `b = t_xy`:
/// equality), and `σ₁ ≤ q + √(⅔ s:s)` in 3D (`q` the mean, `s` the deviator: the largest
/// eigenvalue of a traceless symmetric tensor is at most `√(⅔ s:s)`). The comparison keeps a
/// slack of 1e-9 of the magnitudes, far above the rounding of either side, and needs the gap
/// `limit − c` above 1e-140 (so that no square in it underflows), so `true` means the computed
/// `max_principal(t) < limit` too: skipping the exact value changes no decision. An infinite
/// limit (failure off) is below any tensor of magnitude under 1e150. `false` (also for
/// non-finite input) means only "compute it".
pub fn principal_below(t: &Sym, dim: usize, limit: f64) -> bool {
    let (c, r2) = if dim == 2 {
        let a = 0.5 * (t[0] - t[1]);
        (0.5 * (t[0] + t[1]), a * a + t[3] * t[3])
    } else {
        let q = sym_tr(t) / 3.0;
        let p1 = t[3] * t[3] + t[4] * t[4] + t[5] * t[5];
        let ss = (t[0] - q) * (t[0] - q) + (t[1] - q) * (t[1] - q) + (t[2] - q) * (t[2] - q);
        (q, (2.0 / 3.0) * (ss + 2.0 * p1))
    };
    if limit == f64::INFINITY {
        // then `max_principal` is finite (at most |c| + √r2 < 1e151): below
        return libm::fabs(c) < 1e150 && r2 < 1e300;
    }
    let d = limit - c - 1e-9 * (libm::fabs(limit) + libm::fabs(c));
    d > 1e-140 && d * d > r2 * (1.0 + 1e-9)
}

/// Set a point to the eroded state: no stress, `T = T₀` (paper eq. 70).
pub fn erode(m: &Material, s: &mut PointState) {
    s.tau = [0.0; 6];
    s.alpha = [0.0; 6];
    s.temp = m.t0;
    s.rate = 0.0;
    s.phase = Phase::Cleaved;
}
