//! Small dense linear algebra on fixed arrays: 3×3 tensors and an LU solve for the
//! reproducing-kernel moment matrix (n ≤ 8) and the boundary-condition matrices.
//!
//! Everything here is plain `+ − × ÷` and `libm::sqrt`, so results are bit-identical on
//! every IEEE-754 target (no fused multiply-add, no reassociation).

/// A 3×3 matrix, row major: `m[i][j]` is row `i`, column `j`.
pub type M3 = [[f64; 3]; 3];

/// The identity.
pub const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `a · b`, through glam's `DMat3`: `c[i][j] = (a[i][0] b[0][j] + a[i][1] b[1][j]) + a[i][2] b[2][j]`.
///
/// glam stores columns, so the row-major `a` read as columns is `aᵀ`, and `bᵀ aᵀ = (a b)ᵀ`,
/// whose columns are the rows of `a b`. glam's product forms each column as
/// `(x_axis r.x + y_axis r.y) + z_axis r.z` (plain `×` and `+`, no fused multiply-add), the
/// order above term by term (a product's two factors commute exactly), so the bits are those
/// of the hand-written loop this replaced; the pinned digests check it on every target.
#[inline]
pub fn mul(a: &M3, b: &M3) -> M3 {
    let (ga, gb) = (
        glam::DMat3::from_cols_array_2d(a),
        glam::DMat3::from_cols_array_2d(b),
    );
    (gb * ga).to_cols_array_2d()
}

/// Transpose (glam's, a copy of entries).
#[inline]
pub fn transpose(a: &M3) -> M3 {
    glam::DMat3::from_cols_array_2d(a)
        .transpose()
        .to_cols_array_2d()
}

/// Determinant.
#[inline]
pub fn det(a: &M3) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Inverse and determinant; `None` when `|det| ≤ tiny` or not finite.
#[inline]
pub fn inverse(a: &M3) -> Option<(M3, f64)> {
    let c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    let c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    let c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    let d = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    if !(d.is_finite() && d > 1e-12) {
        return None;
    }
    let r = 1.0 / d;
    let inv = [
        [
            c00 * r,
            (a[0][2] * a[2][1] - a[0][1] * a[2][2]) * r,
            (a[0][1] * a[1][2] - a[0][2] * a[1][1]) * r,
        ],
        [
            c01 * r,
            (a[0][0] * a[2][2] - a[0][2] * a[2][0]) * r,
            (a[0][2] * a[1][0] - a[0][0] * a[1][2]) * r,
        ],
        [
            c02 * r,
            (a[0][1] * a[2][0] - a[0][0] * a[2][1]) * r,
            (a[0][0] * a[1][1] - a[0][1] * a[1][0]) * r,
        ],
    ];
    Some((inv, d))
}

/// Symmetric tensor in the order `[xx, yy, zz, xy, yz, zx]`.
pub type Sym = [f64; 6];

/// Unpack a symmetric tensor into a full matrix.
#[inline]
pub fn sym_to_m3(s: &Sym) -> M3 {
    [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]]
}

/// `a : b` for symmetric tensors (shear terms counted twice).
#[inline]
pub fn sym_dot(a: &Sym, b: &Sym) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
}

/// Trace.
#[inline]
pub fn sym_tr(a: &Sym) -> f64 {
    a[0] + a[1] + a[2]
}

/// Deviatoric part.
#[inline]
pub fn sym_dev(a: &Sym) -> Sym {
    let p = sym_tr(a) / 3.0;
    [a[0] - p, a[1] - p, a[2] - p, a[3], a[4], a[5]]
}

/// Von Mises equivalent `√(3/2 s:s)` of a symmetric tensor.
#[inline]
pub fn von_mises(a: &Sym) -> f64 {
    let s = sym_dev(a);
    libm::sqrt(1.5 * sym_dot(&s, &s))
}

/// Rate of deformation `D = sym L` and spin `W = skew L` of a velocity gradient.
#[inline]
pub fn split_velocity_gradient(l: &M3) -> (Sym, M3) {
    let d = [
        l[0][0],
        l[1][1],
        l[2][2],
        0.5 * (l[0][1] + l[1][0]),
        0.5 * (l[1][2] + l[2][1]),
        0.5 * (l[2][0] + l[0][2]),
    ];
    let mut w = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            w[a][b] = 0.5 * (l[a][b] - l[b][a]);
        }
    }
    (d, w)
}

/// `W τ − τ W` for a skew `W` (given as a full matrix) and symmetric `τ`: the rotation terms
/// of the Jaumann rate, `τ̇ = τ^∇ + Wτ − τW`. The result is symmetric.
#[inline]
pub fn spin_terms(w: &M3, t: &Sym) -> Sym {
    let tm = sym_to_m3(t);
    let wt = mul(w, &tm);
    // τW = (Wᵀτ)ᵀ = −(Wτ)ᵀ for skew W, so Wτ − τW = Wτ + (Wτ)ᵀ.
    [
        2.0 * wt[0][0],
        2.0 * wt[1][1],
        2.0 * wt[2][2],
        wt[0][1] + wt[1][0],
        wt[1][2] + wt[2][1],
        wt[2][0] + wt[0][2],
    ]
}

/// The incremental rotation of Hughes & Winget (1980): `Q = (1 − ½ΔtW)⁻¹(1 + ½ΔtW)`, the
/// Cayley transform of the spin. For the skew `A = ½ΔtW` with axial vector `a`,
/// `Q = 1 + 2/(1 + |a|²) (A + A²)`. `Q` is orthogonal to round-off, so `Q τ Qᵀ` rotates a
/// stress without changing its invariants: an objective, second-order form of
/// `τ̇ = Wτ − τW` over one step.
#[inline]
pub fn cayley(w: &M3, dt: f64) -> M3 {
    let h = 0.5 * dt;
    let a = [
        [0.0, h * w[0][1], h * w[0][2]],
        [h * w[1][0], 0.0, h * w[1][2]],
        [h * w[2][0], h * w[2][1], 0.0],
    ];
    let a2 = mul(&a, &a);
    let n2 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let k = 2.0 / (1.0 + n2);
    let mut q = I3;
    for i in 0..3 {
        for j in 0..3 {
            q[i][j] += k * (a[i][j] + a2[i][j]);
        }
    }
    q
}

/// `Q t Qᵀ` for a symmetric `t`.
#[inline]
pub fn rotate_sym(q: &M3, t: &Sym) -> Sym {
    let tm = sym_to_m3(t);
    let r = mul(&mul(q, &tm), &transpose(q));
    [
        r[0][0],
        r[1][1],
        r[2][2],
        0.5 * (r[0][1] + r[1][0]),
        0.5 * (r[1][2] + r[2][1]),
        0.5 * (r[2][0] + r[0][2]),
    ]
}

/// LU factorisation with partial pivoting of the leading `n×n` block of `a` (row major, row
/// stride `n`), in place. `piv[i]` receives the row swapped into position `i`.
/// Returns `false` when a pivot is below `tol · max|a|` (singular to working precision).
pub fn lu_factor(a: &mut [f64], n: usize, piv: &mut [u32], tol: f64) -> bool {
    let mut amax = 0.0f64;
    for v in a[..n * n].iter() {
        let x = libm::fabs(*v);
        if x > amax {
            amax = x;
        }
    }
    if !(amax.is_finite() && amax > 0.0) {
        return false;
    }
    for k in 0..n {
        let mut p = k;
        let mut best = libm::fabs(a[k * n + k]);
        for i in (k + 1)..n {
            let v = libm::fabs(a[i * n + k]);
            if v > best {
                best = v;
                p = i;
            }
        }
        if best <= tol * amax {
            return false;
        }
        piv[k] = p as u32;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let d = a[k * n + k];
        for i in (k + 1)..n {
            let f = a[i * n + k] / d;
            a[i * n + k] = f;
            if f != 0.0 {
                for j in (k + 1)..n {
                    a[i * n + j] -= f * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solve `A x = b` in place with the factors from [`lu_factor`].
pub fn lu_solve(a: &[f64], n: usize, piv: &[u32], b: &mut [f64]) {
    for k in 0..n {
        let p = piv[k] as usize;
        if p != k {
            b.swap(k, p);
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in (i + 1)..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
}

/// LU factorisation without pivoting of a banded `n×n` matrix stored row by row as
/// `a[r·(2b+1) + (c − r + b)]` (half-bandwidth `b`), in place. No fill leaves the band
/// without pivoting. Used for the boundary blocks, which are close to symmetric positive
/// definite (tensor products of B-spline collocation matrices). Returns `false` on a pivot
/// below `1e-10` of its row's largest entry.
pub fn band_factor(a: &mut [f64], n: usize, b: usize) -> bool {
    let w = 2 * b + 1;
    for k in 0..n {
        let piv = a[k * w + b];
        let mut rmax = 0.0f64;
        for j in 0..w {
            rmax = rmax.max(libm::fabs(a[k * w + j]));
        }
        if !(piv.is_finite() && libm::fabs(piv) > 1e-10 * rmax) {
            return false;
        }
        let iend = (k + b).min(n - 1);
        for i in (k + 1)..=iend {
            let f = a[i * w + (k + b - i)] / piv;
            a[i * w + (k + b - i)] = f;
            if f != 0.0 {
                let jend = (k + b).min(n - 1);
                for j in (k + 1)..=jend {
                    a[i * w + (j + b - i)] -= f * a[k * w + (j + b - k)];
                }
            }
        }
    }
    true
}

/// Solve with the factors of [`band_factor`], in place.
pub fn band_solve(a: &[f64], n: usize, b: usize, x: &mut [f64]) {
    let w = 2 * b + 1;
    for i in 0..n {
        let mut s = x[i];
        for k in i.saturating_sub(b)..i {
            s -= a[i * w + (k + b - i)] * x[k];
        }
        x[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for j in (i + 1)..(i + b + 1).min(n) {
            s -= a[i * w + (j + b - i)] * x[j];
        }
        x[i] = s / a[i * w + b];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_small_system() {
        let mut a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 2.0, 5.0];
        let orig = a;
        let mut piv = [0u32; 3];
        assert!(lu_factor(&mut a, 3, &mut piv, 1e-14));
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += orig[i * 3 + j] * x[j];
            }
        }
        lu_solve(&a, 3, &piv, &mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn band_lu_matches_dense() {
        // Pentadiagonal, diagonally dominant: x = A⁻¹(A x₀) returns x₀.
        let n: usize = 7;
        let b: usize = 2;
        let w = 2 * b + 1;
        let mut band = [0.0; 7 * 5];
        let mut dense = [0.0; 49];
        for i in 0..n {
            for j in i.saturating_sub(b)..(i + b + 1).min(n) {
                let v = if i == j {
                    4.0
                } else {
                    0.3 + 0.1 * (i as f64) - 0.05 * (j as f64)
                };
                band[i * w + (j + b - i)] = v;
                dense[i * n + j] = v;
            }
        }
        let x0 = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0, 2.5];
        let mut y = [0.0; 7];
        for i in 0..n {
            for j in 0..n {
                y[i] += dense[i * n + j] * x0[j];
            }
        }
        assert!(band_factor(&mut band, n, b));
        band_solve(&band, n, b, &mut y);
        for i in 0..n {
            assert!((y[i] - x0[i]).abs() < 1e-13, "{i}: {} vs {}", y[i], x0[i]);
        }
    }

    #[test]
    fn inverse_of_rotation_is_transpose() {
        let (s, c) = (0.6, 0.8);
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let (inv, d) = inverse(&r).unwrap();
        assert!((d - 1.0).abs() < 1e-15);
        let rt = transpose(&r);
        for i in 0..3 {
            for j in 0..3 {
                assert!((inv[i][j] - rt[i][j]).abs() < 1e-15);
            }
        }
    }
}
