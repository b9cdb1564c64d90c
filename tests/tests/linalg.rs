//! The core's small dense algebra (`core/src/linalg.rs`) against independent references:
//! nalgebra's LU solve and inverse, and the row-by-column product written out.

use nalgebra::{DMatrix, DVector, Matrix3};
use shearband_core::linalg::{inverse, lu_factor, lu_solve, mul, transpose, M3};

/// A deterministic stream of numbers in [-1, 1) (64-bit LCG, Knuth's constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn m3(&mut self) -> M3 {
        let mut m = [[0.0; 3]; 3];
        for r in m.iter_mut() {
            for v in r.iter_mut() {
                *v = self.next();
            }
        }
        m
    }
}

/// The product is glam's; its bits must be those of `c[i][j] = (a[i][0] b[0][j] +
/// a[i][1] b[1][j]) + a[i][2] b[2][j]`, the order the core's digests were pinned with.
#[test]
fn the_product_has_the_bits_of_the_row_by_column_sum() {
    let mut g = Lcg(1);
    for _ in 0..10_000 {
        let (a, b) = (g.m3(), g.m3());
        let c = mul(&a, &b);
        for i in 0..3 {
            for j in 0..3 {
                let want = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
                assert_eq!(c[i][j].to_bits(), want.to_bits(), "{a:?} {b:?}");
            }
        }
        let t = transpose(&a);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(t[i][j].to_bits(), a[j][i].to_bits());
            }
        }
    }
}

/// The 3×3 inverse and determinant against nalgebra's (the core's needs det > 0, as a
/// deformation gradient's), on matrices with condition number
/// below 1e3 (a well-conditioned inverse agrees to about cond · ε; 1e-12 relative allows
/// cond · 2.2e-16 ≈ 2e-13 with a margin).
#[test]
fn the_inverse_agrees_with_nalgebra() {
    let mut g = Lcg(2);
    let mut checked = 0;
    for _ in 0..10_000 {
        // near the identity, as a deformation gradient is
        let mut a = g.m3();
        for (i, r) in a.iter_mut().enumerate() {
            r[i] += 2.0;
        }
        let n = Matrix3::from_fn(|i, j| a[i][j]);
        let Some(ni) = n.try_inverse() else { continue };
        let cond = n.norm() * ni.norm();
        if cond > 1e3 {
            continue;
        }
        if n.determinant() <= 0.0 {
            // (a deformation gradient has det F > 0: the core refuses the others)
            assert!(inverse(&a).is_none(), "{a:?}");
            continue;
        }
        let (inv, d) = inverse(&a).expect("invertible");
        assert!((d - n.determinant()).abs() <= 1e-13 * d.abs(), "{a:?}");
        let scale = ni.amax();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (inv[i][j] - ni[(i, j)]).abs() <= 1e-12 * scale,
                    "{a:?}: {} against {}",
                    inv[i][j],
                    ni[(i, j)]
                );
            }
        }
        checked += 1;
    }
    assert!(checked > 9_000, "{checked}");
    // singular: refused
    assert!(inverse(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]).is_none());
}

/// The pivoted LU solve (the reproducing kernel's moment matrices, n ≤ 8) against nalgebra's
/// LU, for n = 1..8 on random matrices with condition number below 1e4 (agreement to
/// 1e-10 relative: cond · ε ≈ 2e-12, with a margin for the two pivot orders).
#[test]
fn the_lu_solve_agrees_with_nalgebra() {
    let mut g = Lcg(3);
    let mut checked = 0;
    for n in 1..=8usize {
        for _ in 0..2_000 {
            let a: Vec<f64> = (0..n * n).map(|_| g.next()).collect();
            let b: Vec<f64> = (0..n).map(|_| g.next()).collect();
            let na = DMatrix::from_row_slice(n, n, &a);
            let Some(ni) = na.clone().try_inverse() else {
                continue;
            };
            if na.norm() * ni.norm() > 1e4 {
                continue;
            }
            let want = na.lu().solve(&DVector::from_column_slice(&b)).unwrap();
            let mut f = a.clone();
            let mut piv = vec![0u32; n];
            assert!(lu_factor(&mut f, n, &mut piv, 1e-14), "n {n}");
            let mut x = b.clone();
            lu_solve(&f, n, &piv, &mut x);
            let scale = want.amax();
            for i in 0..n {
                assert!(
                    (x[i] - want[i]).abs() <= 1e-10 * scale,
                    "n {n}: {} against {}",
                    x[i],
                    want[i]
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 10_000, "{checked}");
    // a singular matrix is refused, not solved
    let mut s = vec![1.0, 2.0, 2.0, 4.0];
    assert!(!lu_factor(&mut s, 2, &mut [0u32; 2], 1e-14));
}
