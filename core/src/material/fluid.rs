//! The band fluid: a point past the band's critical strain carries a Newtonian viscous stress
//! and a pressure, `τ = −p 1 + μD`, heated by its viscous work; and the step ratio of its
//! viscous term with the cap that keeps the explicit step stable.

use super::cleavage::max_principal;
use super::{Material, PointState};
use crate::linalg::{sym_dot, Sym, M3};

/// `κ` of [`fluid_step_ratio`] in 2D: the mean of `h² Σ_I |∇N_I|²` over the Gauss points
/// with the cubic B-spline kernel (0.47-0.60 measured on 2D plates at 0.0625-0.25 mm).
pub const FLUID_KAPPA: f64 = 0.5;

/// `κ` in 3D (0.66 measured on a 3 mm plate of 0.5 mm cubes, 1.19 with 1 mm cubes in three
/// layers, where most points sit near a free face; the larger value rounded down).
pub const FLUID_KAPPA_3D: f64 = 1.0;

/// The band fluid's viscous step ratio at a point: `r = κ μ Δt ‖F⁻¹‖₂² / (ρ₀ h²)`.
///
/// The viscous stress `μD` is a diffusion term: its stiffness on a particle is
/// `~ μ w Σ |∇ₓN|²` with the current-configuration gradients `∇ₓN = F⁻ᵀ ∇_X N`, so an
/// explicit step is stable only while `μ Δt |∇ₓN|² / ρ₀` stays below a constant of order
/// one. `|∇ₓN|² ≤ ‖F⁻¹‖₂² |∇_X N|²`, and sheared band fluid has a large `‖F⁻¹‖₂²`
/// (≈ γ² under simple shear γ): the limit that is 16-32× away at small strain closes as the
/// band material keeps shearing (at 0.0625 mm on the zrr plate `r` passes 1 at 24 µs, and the
/// uncapped run runs away at 28 µs; docs/validation.md). `h` holds the cell's sides, combined
/// as `h² = dim / Σ_d h_d⁻²` (the cell size for a cube; the short side dominates a flat
/// cell), `κ` is [`FLUID_KAPPA`] or [`FLUID_KAPPA_3D`], `finv` is `F⁻¹`; in 2D only the
/// in-plane block counts.
pub fn fluid_step_ratio(m: &Material, finv: &M3, h: &[f64; 3], dt: f64, dim: usize) -> f64 {
    // B = F⁻¹ F⁻ᵀ; ‖F⁻¹‖₂² = λ_max(B)
    let mut b = [0.0; 6];
    let idx = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0)];
    for (k, &(i, j)) in idx.iter().enumerate() {
        let mut acc = 0.0;
        for c in 0..dim {
            acc += finv[i][c] * finv[j][c];
        }
        b[k] = acc;
    }
    let lam = max_principal(&b, dim);
    // h² = dim / Σ_d h_d⁻²: the cell's stiffest direction dominates
    let mut inv = 0.0;
    for hd in h.iter().take(dim) {
        inv += 1.0 / (hd * hd);
    }
    let kappa = if dim == 2 {
        FLUID_KAPPA
    } else {
        FLUID_KAPPA_3D
    };
    kappa * m.viscosity * dt * lam * inv / (dim as f64 * m.density)
}

/// The viscosity a band-fluid point with step ratio `r` uses, and whether it was capped:
/// `μ` while `r ≤ r_max` (`fluid_ratio_cap`), else `μ r_max / r`, which holds it at the
/// stable ratio.
pub fn fluid_viscosity(m: &Material, r: f64) -> (f64, bool) {
    if m.fluid_ratio_cap > 0.0 && r > m.fluid_ratio_cap {
        (m.viscosity * (m.fluid_ratio_cap / r), true)
    } else {
        (m.viscosity, false)
    }
}

/// Band fluid with viscosity `mu` (the material's, or the capped one of
/// [`fluid_viscosity`]): `τ = −p 1 + μD` (not incremental), heated by the viscous work
/// `μ D:D`; `ε̄` keeps growing at `√(2/3 D:D)` (Li's code has 3/2, a slip; docs/model.md#departures-from-the-paper).
pub fn update_fluid(m: &Material, mu: f64, s: &mut PointState, d: &Sym, jac: f64, dt: f64) {
    let p = m.fluid_pressure(jac, s.temp);
    s.tau = [
        -p + mu * d[0],
        -p + mu * d[1],
        -p + mu * d[2],
        mu * d[3],
        mu * d[4],
        mu * d[5],
    ];
    let dd = sym_dot(d, d);
    s.temp += dt * m.taylor_quinney * mu * dd / (m.density * m.specific_heat);
    let r = libm::sqrt(2.0 / 3.0 * dd);
    s.ebar += dt * r;
    s.rate = r;
}
