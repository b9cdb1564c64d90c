//! Reproducing-kernel shape functions (Liu, Jun & Zhang 1995; paper eqs. 1-2).
//!
//! The kernel is the tensor product of cubic B-splines,
//! `w_I(x) = Π_d φ((x_d − X_Id)/a_I)`, with
//! `φ(z) = 2/3 − z² + |z|³/2` for `|z| ≤ 1`, `(2 − |z|)³/6` for `1 < |z| ≤ 2`, `0` beyond,
//! so the support of particle `I` is the box `|x_d − X_Id| ≤ 2 a_I` (docs/model.md#shape-functions).
//!
//! The corrected shape function is `Φ_I(x) = p(0)ᵀ M⁻¹(x) p(z_I) w_I(x)` with the moment
//! matrix `M(x) = Σ_I w_I p(z_I) p(z_I)ᵀ`, `z_I = (x − X_I)/h`, and the basis `p` linear
//! `(1, z₁, z₂[, z₃])` or multilinear `(1, z₁, z₂, z₁z₂)` / `(1, z₁, z₂, z₃, z₁z₂, z₂z₃, z₃z₁, z₁z₂z₃)`.
//! It reproduces every polynomial in the span of `p` exactly:
//! `Σ Φ_I = 1`, `Σ Φ_I X_I = x`, `Σ ∇Φ_I = 0`, `Σ ∇Φ_I ⊗ X_I = 1`.
//!
//! Gradients are exact derivatives: with `M b = p(0)`,
//! `∇Φ_I = ∇w_I (b·p_I) + w_I (∇b·p_I + b·∇p_I)` and `∇b = −M⁻¹ (∇M) b`.

use crate::linalg::{lu_factor, lu_solve};

/// The polynomial basis of the reproducing correction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// `(1, z₁, …, z_d)`: linear consistency (the default).
    Linear,
    /// Bilinear in 2D, trilinear in 3D (Li's DYME code uses bilinear, docs/model.md#discretisation-constants).
    Multilinear,
}

impl Basis {
    /// Number of basis terms in `dim` dimensions.
    pub const fn len(self, dim: usize) -> usize {
        match (self, dim) {
            (Basis::Linear, d) => d + 1,
            (Basis::Multilinear, 2) => 4,
            (Basis::Multilinear, _) => 8,
        }
    }
}

/// Largest basis length (trilinear).
pub const MAX_BASIS: usize = 8;

/// Cubic B-spline `φ(z)` and `dφ/dz` on `|z| ≤ 2`.
#[inline]
pub fn bspline3(z: f64) -> (f64, f64) {
    let s = if z < 0.0 { -1.0 } else { 1.0 };
    let r = z * s;
    if r <= 1.0 {
        (
            2.0 / 3.0 - r * r + 0.5 * r * r * r,
            s * (-2.0 * r + 1.5 * r * r),
        )
    } else if r <= 2.0 {
        let q = 2.0 - r;
        (q * q * q / 6.0, -s * 0.5 * q * q)
    } else {
        (0.0, 0.0)
    }
}

/// Tensor-product kernel value and gradient at offset `dx = x − X_I` with per-axis
/// dilation `a`: `w = Π_d φ(dx_d / a_d)`.
#[inline]
pub fn kernel(dx: &[f64; 3], a: &[f64; 3], dim: usize) -> (f64, [f64; 3]) {
    let mut v = [1.0f64; 3];
    let mut g = [0.0f64; 3];
    for d in 0..dim {
        let (f, df) = bspline3(dx[d] / a[d]);
        v[d] = f;
        g[d] = df / a[d];
    }
    let w = v[0] * v[1] * v[2];
    let grad = [g[0] * v[1] * v[2], v[0] * g[1] * v[2], v[0] * v[1] * g[2]];
    (w, grad)
}

/// Basis vector `p(z)` and its derivatives `∂p/∂z_k` (k < dim).
#[inline]
fn basis_eval(
    basis: Basis,
    dim: usize,
    z: &[f64; 3],
    p: &mut [f64; MAX_BASIS],
    dp: &mut [[f64; MAX_BASIS]; 3],
) {
    *p = [0.0; MAX_BASIS];
    *dp = [[0.0; MAX_BASIS]; 3];
    p[0] = 1.0;
    for d in 0..dim {
        p[1 + d] = z[d];
        dp[d][1 + d] = 1.0;
    }
    if basis == Basis::Multilinear {
        if dim == 2 {
            p[3] = z[0] * z[1];
            dp[0][3] = z[1];
            dp[1][3] = z[0];
        } else {
            p[4] = z[0] * z[1];
            p[5] = z[1] * z[2];
            p[6] = z[2] * z[0];
            p[7] = z[0] * z[1] * z[2];
            dp[0][4] = z[1];
            dp[1][4] = z[0];
            dp[1][5] = z[2];
            dp[2][5] = z[1];
            dp[2][6] = z[0];
            dp[0][6] = z[2];
            dp[0][7] = z[1] * z[2];
            dp[1][7] = z[0] * z[2];
            dp[2][7] = z[0] * z[1];
        }
    }
}

/// Why shape functions could not be built at a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RkError {
    /// Fewer neighbours than basis terms, or a singular moment matrix (neighbours collinear).
    SingularMoment,
}

/// Evaluate `Φ_J(x)` and `∇Φ_J(x)` for the given neighbours.
///
/// `pos(j)` gives the position and per-axis dilation of neighbour `j` (0-based within the list of
/// `n` neighbours); `h` scales the basis for conditioning (the local spacing is a good choice).
/// Writes `phi[j]` and `grad[j*dim + d]`. Work is `O(n · len²)` with no allocation.
#[allow(clippy::too_many_arguments)]
pub fn shape_functions(
    x: &[f64; 3],
    dim: usize,
    basis: Basis,
    h: f64,
    n: usize,
    pos: impl Fn(usize) -> ([f64; 3], [f64; 3]),
    phi: &mut [f64],
    grad: &mut [f64],
) -> Result<(), RkError> {
    let nb = basis.len(dim);
    if n < nb {
        return Err(RkError::SingularMoment);
    }
    let mut m = [0.0f64; MAX_BASIS * MAX_BASIS];
    let mut dm = [[0.0f64; MAX_BASIS * MAX_BASIS]; 3];
    let mut p = [0.0; MAX_BASIS];
    let mut dp = [[0.0; MAX_BASIS]; 3];
    // First pass: moment matrix and its gradient.
    for j in 0..n {
        let (xj, a) = pos(j);
        let dx = [x[0] - xj[0], x[1] - xj[1], x[2] - xj[2]];
        let (w, gw) = kernel(&dx, &a, dim);
        let z = [dx[0] / h, dx[1] / h, dx[2] / h];
        basis_eval(basis, dim, &z, &mut p, &mut dp);
        for r in 0..nb {
            for c in 0..nb {
                let pp = p[r] * p[c];
                m[r * nb + c] += w * pp;
                for k in 0..dim {
                    dm[k][r * nb + c] += gw[k] * pp + w * (dp[k][r] * p[c] + p[r] * dp[k][c]) / h;
                }
            }
        }
    }
    let mut piv = [0u32; MAX_BASIS];
    if !lu_factor(&mut m[..nb * nb], nb, &mut piv, 1e-12) {
        return Err(RkError::SingularMoment);
    }
    let mut b = [0.0; MAX_BASIS];
    b[0] = 1.0;
    lu_solve(&m[..nb * nb], nb, &piv, &mut b[..nb]);
    let mut db = [[0.0; MAX_BASIS]; 3];
    for k in 0..dim {
        for r in 0..nb {
            let mut s = 0.0;
            for c in 0..nb {
                s += dm[k][r * nb + c] * b[c];
            }
            db[k][r] = -s;
        }
        lu_solve(&m[..nb * nb], nb, &piv, &mut db[k][..nb]);
    }
    // Second pass: shape functions and gradients.
    for j in 0..n {
        let (xj, a) = pos(j);
        let dx = [x[0] - xj[0], x[1] - xj[1], x[2] - xj[2]];
        let (w, gw) = kernel(&dx, &a, dim);
        let z = [dx[0] / h, dx[1] / h, dx[2] / h];
        basis_eval(basis, dim, &z, &mut p, &mut dp);
        let mut bp = 0.0;
        for r in 0..nb {
            bp += b[r] * p[r];
        }
        phi[j] = w * bp;
        for k in 0..dim {
            let mut dbp = 0.0;
            let mut bdp = 0.0;
            for r in 0..nb {
                dbp += db[k][r] * p[r];
                bdp += b[r] * dp[k][r];
            }
            grad[j * dim + k] = gw[k] * bp + w * (dbp + bdp / h);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bspline_is_c2_and_normalised() {
        // φ integrates to 1 over [-2, 2] (simple midpoint sum).
        let n = 40_000;
        let mut s = 0.0;
        for i in 0..n {
            let z = -2.0 + 4.0 * (i as f64 + 0.5) / n as f64;
            s += bspline3(z).0 * 4.0 / n as f64;
        }
        assert!((s - 1.0).abs() < 1e-8);
        let (a, da) = bspline3(1.0 - 1e-12);
        let (b, db) = bspline3(1.0 + 1e-12);
        assert!((a - b).abs() < 1e-10 && (da - db).abs() < 1e-10);
    }
}
