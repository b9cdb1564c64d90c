//! Thermo-elasto-viscoplastic C-300 steel with the adiabatic rate-tangent update, cleavage
//! and the shear-band (Newtonian fluid) damage model. Paper §3, eqs. (25)-(72);
//! constants and corrections from docs/model.md#material.
//!
//! Per quadrature point, with Kirchhoff stress `τ`, its deviator `τ'`, backstress `α`,
//! `s = τ' − α`, `σ̄ = √(3/2 s:s)`:
//!
//! * flow stress `g(ε̄, T) = σ₀ (1 + ε̄/ε₀)^N {1 − δ[exp((T − T₀)/κ) − 1]}` (36),
//! * rate `ε̄̇ = ε̇₀ (σ̄/g)^m` (35), direction `p = 3s/(2σ̄)` (48), `P = C:p = 2G p` (60),
//! * `H = 3G + 3b/2 + (σ̄/g) ∂g/∂ε̄ + (σ̄/g) ∂g/∂T · χσ̄/(ρ₀c_p)` (59, with (62)-(64)),
//! * `ξ = θ Δt H m ε̄̇_n/σ̄` (61),
//! * `ε̄̇_θ = ε̄̇_n/(1 + ξ) + ξ/(H(1 + ξ)) P:D` (58),
//! * `τ^∇ = C:D − ε̄̇_θ (P + 3Kα χσ̄/(ρ₀c_p) 1)` — eqs. (65)-(66) regrouped,
//! * `T_{n+1} = T_n + Δt χ σ̄ ε̄̇_θ/(ρ₀c_p)` (67)-(68), `ε̄_{n+1} = ε̄_n + Δt ε̄̇_θ`,
//! * `τ_{n+1} = Q τ_n Qᵀ + Δt τ^∇` with the Hughes-Winget rotation `Q` of the spin: the
//!   objective, second-order form of eqs. (44)-(45) (the paper's `τ_n + Δt(τ^∇ + Wτ − τW)`
//!   changes `|τ|` at `O(Δt²)` per step under pure rotation); `α` likewise with
//!   `α^∇ = b ε̄̇_θ p` (50).
//!
//! `σ̄`, `P` and `H` are taken at `t_n`, as the paper does (its note after eq. 61).
//!
//! Failure, checked after each update in Li's order (docs/model.md#failure):
//! 1. band: `ε̄ ≥ ε̄_cr = ε₁ + (ε₂ − ε₁) ε̇_r/(ε̇_r + ε̄̇)` (71) → Newtonian fluid
//!    `τ = −p 1 + μD`, `p = γE(1 − J + α(T − T₀))/(J(1 − ν))` (72, sign per docs/model.md#the-band-fluid);
//! 2. otherwise cleavage: max principal stress `≥ σ_cr` → eroded (the caller erodes the cell).

mod cleavage;
mod fluid;
mod implicit;
mod solid;

pub use cleavage::{erode, max_principal, principal_below};
pub use fluid::{fluid_step_ratio, fluid_viscosity, update_fluid, FLUID_KAPPA, FLUID_KAPPA_3D};
use solid::solid_update;
pub use solid::MAX_SUBSTEPS;

use crate::linalg::{Sym, M3};

/// Which constitutive law the solid follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Hypoelastic (the elastic limit: `τ^∇ = C:D`).
    Elastic,
    /// The thermo-elasto-viscoplastic law above.
    Viscoplastic,
}

/// Material constants. Defaults are C-300 maraging steel as in Li's DYME-2D code, the
/// "Li's code" column of docs/model.md#material-constants, with `σ_cr = 3σ₀` (paper eq. 69) and
/// `χ = 0.9` (docs/model.md#material-constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Constitutive law.
    pub model: Model,
    /// Young's modulus `E` (Pa). 200 GPa [docs/model.md#material-constants, Li's code].
    pub young: f64,
    /// Poisson's ratio `ν`. 0.30 [docs/model.md#material-constants].
    pub poisson: f64,
    /// Reference density `ρ₀` (kg/m³). 7830 [docs/model.md#material-constants, DYME-2D].
    pub density: f64,
    /// Specific heat `c_p` (J/(kg K)). 448 [docs/model.md#material-constants].
    pub specific_heat: f64,
    /// Taylor-Quinney fraction `χ` of plastic work turned into heat. 0.9 [docs/model.md#material-constants].
    pub taylor_quinney: f64,
    /// Thermal expansion `α` (1/K). 11.2e-6 [docs/model.md#material-constants].
    pub expansion: f64,
    /// Reference flow stress `σ₀` (Pa). 2 GPa [docs/model.md#material-constants].
    pub sigma0: f64,
    /// Reference strain `ε₀`. `σ₀/E = 0.01` [docs/model.md#material-constants].
    pub eps0: f64,
    /// Strain-hardening exponent `N`. 0.01 [docs/model.md#material-constants].
    pub hardening: f64,
    /// Rate exponent `m`. 70 [docs/model.md#material-constants].
    pub rate_exponent: f64,
    /// Reference strain rate `ε̇₀` (1/s). 1e-3 [docs/model.md#material-constants].
    pub rate_ref: f64,
    /// Thermal-softening amplitude `δ`; 0 switches softening off. 0.8 [docs/model.md#material-constants].
    pub softening: f64,
    /// Thermal-softening temperature `κ` (K). 500 [docs/model.md#material-constants].
    pub softening_temp: f64,
    /// Initial and reference temperature `T₀` (K). 293 [docs/model.md#material-constants].
    pub t0: f64,
    /// Rate-tangent integration parameter `θ`. 0.5 [docs/model.md#material-constants].
    pub theta: f64,
    /// Backstress modulus `b` (Pa); 0 (default) disables kinematic hardening [issue 3].
    pub backstress: f64,
    /// Points with `σ̄ < elastic_ratio · g` take the elastic path. Default 0.9: the skipped
    /// viscoplastic rate is below `ε̇₀ 0.9^m = 6.3e-7 /s` (m = 70), i.e. less than 1e-9 of
    /// plastic strain per millisecond of simulated time.
    pub elastic_ratio: f64,
    /// Sub-step tolerance: an intact point near or above its flow stress is updated in
    /// `n = ⌈3G ε̇_eq Δt / (tol · g)⌉` sub-steps (at most [`MAX_SUBSTEPS`]), so one sub-step's
    /// trial stress increment stays below `tol · g`. 0 gives the paper's single rate-tangent
    /// step per Δt. Default 0.05: < 1 % stress error against a converged integration at the
    /// solver's steps for 1e3-1e6 /s (`tests/material.rs`).
    pub substep_tol: f64,
    /// Where the sub-step rule asks for more than this many sub-steps (a step many
    /// relaxation times long), one implicit step instead: backward Euler on the plastic rate
    /// over the part of the step after the onset of flow (`implicit.rs`; it falls back to the
    /// sub-steps where it does not apply). 0 (default): never, the sub-steps everywhere.
    /// Within 3.4e-4 of a converged integration where it runs at 1e5-1e6 /s and the
    /// solver's steps, with N = 1 to 4 (`tests/material.rs`, docs/validation.md "Material").
    pub implicit_above: u32,
    /// Cleavage threshold `σ_cr` on the maximum principal Kirchhoff stress (Pa);
    /// `f64::INFINITY` disables cleavage. `3σ₀ = 6 GPa` [paper eq. 69; docs/model.md#failure-constants].
    pub sigma_cr: f64,
    /// Whether the shear-band damage model is active.
    pub band_damage: bool,
    /// `ε₁`, critical strain at very high rate. `4ε₀ = 0.04` [docs/model.md#failure-constants].
    pub eps1: f64,
    /// `ε₂`, critical strain at low rate. 0.30 [docs/model.md#failure-constants].
    pub eps2: f64,
    /// `ε̇_r`, reference rate of the critical strain (1/s). 4e4 [docs/model.md#failure-constants].
    pub rate_r: f64,
    /// `γ`, bulk-penalty factor of the band fluid. 0.002 [docs/model.md#failure-constants].
    pub gamma: f64,
    /// `μ`, viscosity of the band fluid (Pa s). 500 [docs/model.md#failure-constants].
    pub viscosity: f64,
    /// `r_max`, the largest viscous step ratio `r = κ μ Δt ‖F⁻¹‖₂² / (ρ₀ h²)` a band-fluid
    /// point may reach: above it the point's viscosity is lowered to `μ r_max / r` for the
    /// step (see [`fluid_step_ratio`]); 0 turns the cap off. 0.5, half the measured onset:
    /// on the fluid-forced smoke plate the uncapped step stayed stable with peak `r` = 0.73
    /// and 0.97 and ran away from peaks of 0.91-1.09 (docs/validation.md, test
    /// `band_fluid_viscous_step_limit`). A numerical limit, not in the paper: it acts only
    /// where the explicit step cannot resolve the fluid's viscous relaxation.
    pub fluid_ratio_cap: f64,
    /// `w_b`, the width of the band the damage model's constants describe (m); 0 (the
    /// default) is the paper's local criterion. With `w_b > 0` a point whose cell is wider,
    /// `h > w_b`, uses the crack-band scaling of [`Material::band_scaled`]: its critical
    /// strain `(w_b / h) ε̄_cr` at the rate `(h / w_b) ε̄̇` and its fluid viscosity
    /// `μ h / w_b`, so that the slip a band takes to turn fluid, `w_b ε̄_cr`, and the fluid's
    /// shear traction at a slip rate `δ̇`, `μ δ̇ / w_b`, do not depend on the spacing (the
    /// numerical band spans about one cell: strain `δ / h`). Allowed: 0 or
    /// [`BAND_WIDTH_RANGE`]. Experimental, off in every preset: it does not make the zrr
    /// outcomes independent of the spacing (docs/validation.md, "Band width").
    pub band_width: f64,
    /// `ℓ`, the length of the regularised band (m); 0 (the default) is the paper's local
    /// model. With `ℓ > 0` the softening variables a solid point's update reads are averaged
    /// over the intact material within `ℓ` of it (`crate::sim` computes the averages, see
    /// docs/model.md, "The regularised band"): the temperature of the thermal softening, and
    /// `ε̄` and `ε̄̇` of the band-damage test (71). Cleavage stays local unless
    /// [`Material::sigma_cr_nl`] gives it the same length. Allowed: 0 or
    /// [`BAND_LENGTH_RANGE`]; not together with [`Material::band_width`].
    pub band_length: f64,
    /// `H`, the regularised band's averaging cell (m); 0 (the default): every background cell
    /// averages on its own. With `H > 0` a background cell smaller than `H` along an in-plane
    /// axis is placed, for the averages, at the centre of its box of side `H` on its block's
    /// lattice (from the block's corner), so all the cells of a box pool their points and
    /// read the same averages: the averaged field is resolved at `H` however fine the
    /// particles are (a box that a cut crosses pools the points of its two sides, as a cell
    /// would: choose `H` so that the boxes' edges follow the cuts; the boxes are each block's
    /// own, partial where a block's extent is not a multiple of `H`). A diagnostic that
    /// separates the averages' resolution from the particles' (docs/validation.md, "The
    /// averages' cells or the particles"). Allowed: 0, or
    /// up to [`Material::band_length`] (and `ℓ > 0`); the scene asks each finer cell size to
    /// divide it.
    pub band_cell: f64,
    /// `m`, the over-nonlocal factor of the regularised band: a point reads
    /// `(1 − m) x + m x̃` for each averaged variable `x` (its own value `x`, the average `x̃`).
    /// 1 (the default) is the plain nonlocal average; `m > 1` is the over-nonlocal form, which
    /// limits the width of a softening band where the plain average does not. Allowed: 1 to 4.
    pub nonlocal_m: f64,
    /// `σ_nl`, the averaged strength of cleavage with a length (Pa); 0 (the default) is the
    /// paper's local test on [`Material::sigma_cr`] alone. With `σ_nl > 0` (and `ℓ > 0`: the
    /// test reads the regularised band's averaging lists) a background cell cleaves at the
    /// start of a step when (docs/model.md, "Cleavage with a length"):
    ///
    /// * the largest principal stress of one of its intact points reaches `σ_cr` (the
    ///   paper's test: the stress condition),
    /// * the principal stress averaged over the intact material within `ℓ`, `σ̃₁`, reaches
    ///   `σ_nl` (a toughness condition: see [`Material::cleavage_strength_for`]), and
    /// * no cell of its list (within `ℓ`, visible) that passes both has a larger point stress
    ///   (the lower cell on a tie): one cell of a neighbourhood at a time, the most stressed.
    ///   Under multi-rate stepping only cells whose points are all due take part.
    ///
    /// The chosen cell is updated, then eroded whole (the paper's cell rule).
    pub sigma_cr_nl: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self::c300()
    }
}

/// The band widths (m) [`Material::band_width`] allows besides 0: 1 µm (far below any
/// spacing a run can afford, and keeping `μ / s` finite) to 10 mm.
pub const BAND_WIDTH_RANGE: core::ops::RangeInclusive<f64> = 1e-6..=1e-2;

/// The band lengths (m) [`Material::band_length`] allows besides 0: 10 µm to 10 mm.
pub const BAND_LENGTH_RANGE: core::ops::RangeInclusive<f64> = 1e-5..=1e-2;

/// Largest viscoplastic rate the update evaluates (1/s): `(σ̄/g)^m` is capped here so a
/// point whose flow stress has collapsed (ΔT → 405 K) stays finite. Far above any rate the
/// runs reach (≲ 1e7 /s).
pub const RATE_CAP: f64 = 1e12;

impl Material {
    /// C-300 with the full thermo-viscoplastic law and both failure models.
    pub const fn c300() -> Self {
        Self {
            model: Model::Viscoplastic,
            young: 200e9,
            poisson: 0.3,
            density: 7830.0,
            specific_heat: 448.0,
            taylor_quinney: 0.9,
            expansion: 11.2e-6,
            sigma0: 2e9,
            eps0: 0.01,
            hardening: 0.01,
            rate_exponent: 70.0,
            rate_ref: 1e-3,
            softening: 0.8,
            softening_temp: 500.0,
            t0: 293.0,
            theta: 0.5,
            backstress: 0.0,
            elastic_ratio: 0.9,
            substep_tol: 0.05,
            implicit_above: 0,
            sigma_cr: 6e9,
            band_damage: true,
            eps1: 0.04,
            eps2: 0.30,
            rate_r: 4e4,
            gamma: 0.002,
            viscosity: 500.0,
            fluid_ratio_cap: 0.5,
            band_width: 0.0,
            band_length: 0.0,
            band_cell: 0.0,
            nonlocal_m: 1.0,
            sigma_cr_nl: 0.0,
        }
    }

    /// The same steel, linear (hypo)elastic, no failure.
    pub const fn elastic_steel() -> Self {
        let mut m = Self::c300();
        m.model = Model::Elastic;
        m.sigma_cr = f64::INFINITY;
        m.band_damage = false;
        m
    }

    /// What [`Material::validate`] allows for `field` (for messages).
    pub fn rule(field: &str) -> &'static str {
        match field {
            "poisson" => "must be finite, above -1 and below 0.5",
            "young" | "density" | "specific_heat" | "sigma0" | "eps0" | "rate_exponent"
            | "rate_ref" | "softening_temp" | "t0" | "rate_r" => "must be positive and finite",
            "taylor_quinney" => "must be finite, 0 to 1",
            "theta" => "must be 0 to 1",
            "elastic_ratio" => "must be at least 0 and below 1",
            "sigma_cr" => "must be positive (inf: no cleavage)",
            "band_width" => "must be 0 (the paper's local criterion) or 1 µm to 10 mm",
            "band_length" => {
                "must be 0 (the paper's local model) or 10 µm to 10 mm, and 0 when band_width is set"
            }
            "band_cell" => {
                "must be 0 (each background cell averages on its own) or positive, at most band_length (which must be set), and a whole multiple of every finer in-plane cell size"
            }
            "nonlocal_m" => "must be 1 to 4",
            "sigma_cr_nl" => {
                "must be 0 (the paper's local cleavage test) or positive and finite, and needs band_length > 0"
            }
            _ => "must be finite and at least 0",
        }
    }

    /// Check every constant; the error names the field ([`Material::rule`] says what is
    /// allowed).
    pub fn validate(&self) -> Result<(), &'static str> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.young) {
            return Err("young");
        }
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return Err("poisson");
        }
        if !pos(self.density) {
            return Err("density");
        }
        if !(self.band_width == 0.0 || BAND_WIDTH_RANGE.contains(&self.band_width)) {
            return Err("band_width");
        }
        if !(self.band_length == 0.0 || BAND_LENGTH_RANGE.contains(&self.band_length))
            || (self.band_length > 0.0 && self.band_width > 0.0)
        {
            return Err("band_length");
        }
        if !(self.band_cell == 0.0
            || (self.band_cell > 0.0
                && self.band_length > 0.0
                && self.band_cell <= self.band_length))
        {
            return Err("band_cell");
        }
        if !(1.0..=4.0).contains(&self.nonlocal_m) {
            return Err("nonlocal_m");
        }
        if !(self.sigma_cr_nl == 0.0
            || (self.sigma_cr_nl.is_finite() && self.sigma_cr_nl > 0.0 && self.band_length > 0.0))
        {
            return Err("sigma_cr_nl");
        }
        if self.model == Model::Elastic {
            return Ok(());
        }
        for (v, n) in [
            (self.specific_heat, "specific_heat"),
            (self.sigma0, "sigma0"),
            (self.eps0, "eps0"),
            (self.rate_exponent, "rate_exponent"),
            (self.rate_ref, "rate_ref"),
            (self.softening_temp, "softening_temp"),
            (self.t0, "t0"),
            (self.rate_r, "rate_r"),
        ] {
            if !pos(v) {
                return Err(n);
            }
        }
        for (v, n) in [
            (self.taylor_quinney, "taylor_quinney"),
            (self.expansion, "expansion"),
            (self.hardening, "hardening"),
            (self.softening, "softening"),
            (self.backstress, "backstress"),
            (self.gamma, "gamma"),
            (self.viscosity, "viscosity"),
            (self.fluid_ratio_cap, "fluid_ratio_cap"),
            (self.eps1, "eps1"),
            (self.eps2, "eps2"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(n);
            }
        }
        if !(self.taylor_quinney <= 1.0) {
            return Err("taylor_quinney");
        }
        if !(self.theta.is_finite() && (0.0..=1.0).contains(&self.theta)) {
            return Err("theta");
        }
        if !(self.elastic_ratio.is_finite()
            && self.elastic_ratio >= 0.0
            && self.elastic_ratio < 1.0)
        {
            return Err("elastic_ratio");
        }
        if !(self.substep_tol.is_finite() && self.substep_tol >= 0.0) {
            return Err("substep_tol");
        }
        if self.sigma_cr.is_nan() || self.sigma_cr <= 0.0 {
            return Err("sigma_cr");
        }
        Ok(())
    }

    /// Shear modulus `G`.
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }

    /// Lamé `λ`.
    pub fn lame(&self) -> f64 {
        self.young * self.poisson / ((1.0 + self.poisson) * (1.0 - 2.0 * self.poisson))
    }

    /// Bulk modulus `K`.
    pub fn bulk_modulus(&self) -> f64 {
        self.young / (3.0 * (1.0 - 2.0 * self.poisson))
    }

    /// Dilatational wave speed `c_d = √((λ + 2G)/ρ)`.
    pub fn dilatational_speed(&self) -> f64 {
        libm::sqrt((self.lame() + 2.0 * self.shear_modulus()) / self.density)
    }

    /// Shear wave speed `c_s = √(G/ρ)`.
    pub fn shear_speed(&self) -> f64 {
        libm::sqrt(self.shear_modulus() / self.density)
    }

    /// Flow stress `g(ε̄, T)` and its partial derivatives `(∂g/∂ε̄, ∂g/∂T)`.
    pub fn flow_stress(&self, ebar: f64, temp: f64) -> (f64, f64, f64) {
        let base = 1.0 + ebar / self.eps0;
        let hard = if self.hardening == 0.0 {
            1.0
        } else {
            libm::pow(base, self.hardening)
        };
        let (soft, dsoft) = if self.softening == 0.0 {
            (1.0, 0.0)
        } else {
            let e = libm::exp((temp - self.t0) / self.softening_temp);
            (
                1.0 - self.softening * (e - 1.0),
                -self.softening * e / self.softening_temp,
            )
        };
        let g = self.sigma0 * hard * soft;
        let dg_de = if self.hardening == 0.0 {
            0.0
        } else {
            self.sigma0 * self.hardening * hard / base / self.eps0 * soft
        };
        let dg_dt = self.sigma0 * hard * dsoft;
        (g, dg_de, dg_dt)
    }

    /// The averaged strength [`Material::sigma_cr_nl`] that asks a crack tip for the stress
    /// intensity `k_c` (Pa √m) at this band length `ℓ`: the mode-I field
    /// `σ₁ = K cos(θ/2) (1 + |sin(θ/2)|) / √(2π r)` averaged over a disc of radius `ℓ` about
    /// the tip with the band's weights `(1 − r²/ℓ²)²` is
    ///
    /// ```text
    /// σ̃₁ = K/√(2π) · [∫₀^ℓ r^½ (1 − r²/ℓ²)² dr / ∫₀^ℓ r (1 − r²/ℓ²)² dr] · [mean over θ]
    ///    = K/√(2π) · (384/231)/√ℓ · 3/π = 0.6333 K/√ℓ,
    /// ```
    ///
    /// so `σ_nl = 0.6333 k_c/√ℓ`. The elastic field: it holds where the tip's plastic zone,
    /// `(K/σ₀)²/(3π)` (0.19 mm for C-300 at 85 MPa√m), is small against `ℓ`. 0 without `ℓ`.
    pub fn cleavage_strength_for(&self, k_c: f64) -> f64 {
        if self.band_length <= 0.0 {
            return 0.0;
        }
        let pi = core::f64::consts::PI;
        (384.0 / 231.0) * (3.0 / pi) / libm::sqrt(2.0 * pi) * k_c / libm::sqrt(self.band_length)
    }

    /// The temperature rise at which the thermal softening reaches zero flow stress,
    /// `ΔT_sat = κ ln((1 + δ)/δ)` (405 K for C-300); infinite without softening (`δ = 0`).
    /// The regularised band averages the rise clipped at it: beyond full softening a hotter
    /// neighbour softens no more.
    pub fn softening_limit(&self) -> f64 {
        if self.softening > 0.0 {
            self.softening_temp * libm::log((1.0 + self.softening) / self.softening)
        } else {
            f64::INFINITY
        }
    }

    /// Whether a point at temperature `temp` (K) is at full thermal softening,
    /// `T − T₀ ≥ ΔT_sat` ([`Material::softening_limit`]), where its own flow stress is zero
    /// or below: false without softening. Only a point past the bound
    /// `ΔT_sat = κ ln(1 + 1/δ) > κ/(1 + δ)` evaluates the logarithm.
    pub fn fully_softened(&self, temp: f64) -> bool {
        let rise = temp - self.t0;
        self.softening > 0.0
            && rise > self.softening_temp / (1.0 + self.softening)
            && rise >= self.softening_limit()
    }

    /// Viscoplastic rate `ε̇₀ (σ̄/g)^m`, capped at [`RATE_CAP`]; 0 when `g ≤ 0` and `σ̄ = 0`.
    pub fn plastic_rate(&self, sbar: f64, g: f64) -> f64 {
        self.plastic_rate_below(sbar, g, self.ln_rate_cap())
    }

    /// `ln(σ̄/g)` at which [`Material::plastic_rate`] reaches [`RATE_CAP`]:
    /// `ln(RATE_CAP/ε̇₀)/m`.
    pub fn ln_rate_cap(&self) -> f64 {
        libm::log(RATE_CAP / self.rate_ref) / self.rate_exponent
    }

    /// [`Material::plastic_rate`] with its cap's `ln_cap` ([`Material::ln_rate_cap`])
    /// computed once by the caller (the same bits).
    fn plastic_rate_below(&self, sbar: f64, g: f64, ln_cap: f64) -> f64 {
        if sbar <= 0.0 {
            return 0.0;
        }
        if g <= 0.0 {
            return RATE_CAP;
        }
        let lr = libm::log(sbar / g);
        if lr >= ln_cap {
            RATE_CAP
        } else {
            self.rate_ref * libm::exp(self.rate_exponent * lr)
        }
    }

    /// Critical effective strain of the band model (71).
    pub fn critical_strain(&self, rate: f64) -> f64 {
        self.eps1 + (self.eps2 - self.eps1) * self.rate_r / (self.rate_r + rate)
    }

    /// The band-damage scale of a point in a cell of size `h` (m): `w_b / h` where
    /// `h > w_b > 0`, else exactly 1 (the paper's criterion).
    pub fn band_scale(&self, h: f64) -> f64 {
        if self.band_width > 0.0 && h > self.band_width {
            self.band_width / h
        } else {
            1.0
        }
    }

    /// The constants a point in a cell of size `h` uses under the band width `w_b`
    /// (crack-band scaling), with `s = w_b / h`: a band one cell wide that slips by `δ` at
    /// `δ̇` has strain `δ / h` and rate `δ̇ / h`, a band of width `w_b` has `δ / w_b` and
    /// `δ̇ / w_b`. So the transition `ε̄ ≥ ε̄_cr(ε̄̇)` (71) of the `w_b` band becomes
    /// `ε̄ ≥ s ε̄_cr(ε̄̇ / s)`: `ε₁, ε₂` times `s` and `ε̇_r` times `s`; and the fluid's traction
    /// `μ δ̇ / w_b` needs `μ / s`. `None` where `s = 1`: the constants as they are.
    pub fn band_scaled(&self, h: f64) -> Option<Material> {
        let s = self.band_scale(h);
        if s == 1.0 {
            return None;
        }
        let mut m = *self;
        m.eps1 = self.eps1 * s;
        m.eps2 = self.eps2 * s;
        m.rate_r = self.rate_r * s;
        m.viscosity = self.viscosity / s;
        Some(m)
    }

    /// Pressure of the band fluid, `p = γE(1 − J + α(T − T₀))/(J(1 − ν))`; `τ = −p 1 + μD`.
    pub fn fluid_pressure(&self, j: f64, temp: f64) -> f64 {
        self.gamma * self.young * (1.0 - j + self.expansion * (temp - self.t0))
            / (j * (1.0 - self.poisson))
    }
}

/// Phase of a material point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Phase {
    /// Solid.
    Intact = 0,
    /// Inside a shear band: Newtonian viscous fluid.
    Band = 1,
    /// Eroded by cleavage: carries no stress from now on.
    Cleaved = 2,
}

impl Phase {
    /// From the stored `u32`.
    pub fn from_u32(v: u32) -> Phase {
        match v {
            1 => Phase::Band,
            2 => Phase::Cleaved,
            _ => Phase::Intact,
        }
    }
}

/// The state a point carries between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointState {
    /// Kirchhoff stress `τ` (Pa), `[xx, yy, zz, xy, yz, zx]`.
    pub tau: Sym,
    /// Backstress `α` (Pa); stays zero when `b = 0`.
    pub alpha: Sym,
    /// Effective plastic strain `ε̄`.
    pub ebar: f64,
    /// Temperature `T` (K).
    pub temp: f64,
    /// Effective plastic strain rate over the last step `ε̄̇_θ` (1/s).
    pub rate: f64,
    /// Phase.
    pub phase: Phase,
}

impl PointState {
    /// Stress-free at `T₀`.
    pub fn initial(m: &Material) -> Self {
        Self {
            tau: [0.0; 6],
            alpha: [0.0; 6],
            ebar: 0.0,
            temp: m.t0,
            rate: 0.0,
            phase: Phase::Intact,
        }
    }
}

/// What an update did to the point, for the event log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transition {
    /// Nothing changed phase.
    None,
    /// The point turned into band fluid this step.
    BandOnset,
    /// The point turned into band fluid this step at full thermal softening, its band test
    /// not passed (the regularised band, [`update_nonlocal`]).
    Softened,
    /// The point cleaved this step; the caller erodes its whole cell.
    Cleavage,
}

/// Which path an update took (for the benchmark and the skip statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// Hypoelastic update, viscoplastic rate skipped.
    Elastic,
    /// Full rate-tangent update.
    Viscoplastic,
    /// Band fluid.
    Fluid,
    /// Eroded: nothing computed.
    Eroded,
}

/// Advance one point over `dt` given the rate of deformation `d`, spin `w` and `J = det F`.
/// `dim` selects the cleavage measure. Returns the path taken and any phase change.
pub fn update(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    jac: f64,
    dt: f64,
    dim: usize,
) -> (Path, Transition) {
    let mut unknown = f64::NAN;
    let (p, t, _) = update_cached(m, s, d, w, jac, dt, dim, &mut unknown);
    (p, t)
}

/// How much work an intact point's update took: the rate-tangent sub-steps of a
/// viscoplastic update (0 on the elastic path) and the flow-stress evaluations (a `pow` and
/// an `exp` each). Deterministic, so a host may place work by it (`Sim`'s fusion borders).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Effort {
    /// Sub-steps of a viscoplastic update.
    pub substeps: u32,
    /// Flow-stress evaluations.
    pub flows: u32,
}

/// [`update`] with the point's flow-stress cache `g`, also returning its [`Effort`]: `g(ε̄, T)` of the point's
/// current state, or NaN when not known. The update reads it instead of evaluating the flow
/// stress (a `pow`, an `exp`) when it is known, writes it when it evaluates it at the start
/// state, and sets NaN when the update changes `ε̄` or `T`. So a point that yielded once and
/// is elastic now evaluates it once, not every step. The flow stress is a pure function of
/// `(ε̄, T)`: the same bits with or without the cache.
#[allow(clippy::too_many_arguments)]
pub fn update_cached(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    jac: f64,
    dt: f64,
    dim: usize,
    g_cache: &mut f64,
) -> (Path, Transition, Effort) {
    if let Some(done) = not_solid(m, s, d, jac, dt) {
        return done;
    }
    let mut effort = Effort::default();
    let path = solid_update(m, s, d, w, dt, g_cache, &mut effort);
    if m.model == Model::Elastic {
        return (path, Transition::None, effort);
    }
    let tr = failure(m, s, dim, s.ebar, s.rate, g_cache, false);
    (path, tr, effort)
}

/// The averaged softening variables a point of the regularised band reads
/// ([`Material::band_length`]), taken at the start of the step: the temperature `T̃`, the
/// effective plastic strain `ε̃` and its rate `ε̃̇`, each averaged over the intact material
/// within `ℓ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nonlocal {
    /// `T̃` (K).
    pub temp: f64,
    /// `ε̃`.
    pub ebar: f64,
    /// `ε̃̇` (1/s).
    pub rate: f64,
}

/// [`update_cached`] of the regularised band: the point's own `T`, `ε̄` and `ε̄̇` are
/// replaced, where the softening reads them, by `x + m (x̃ − x)` with the averages `x̃` of
/// `nl` (`m` = [`Material::nonlocal_m`]):
///
/// * the flow stress of the whole step's update is taken at `T + ΔT_nl`,
///   `ΔT_nl = m (T̃ − T_n)` fixed over the step (the heat the update adds still softens the
///   point within the step, through the rate tangent's `∂g/∂T`; the next step's average
///   spreads it), and the point keeps its own temperature `T_{n+1} = T_n + ΔT`;
/// * the band test (71) reads `ε̄_{n+1} + m (ε̃ − ε̄_n) ≥ ε̄_cr(max(0, (1 − m) ε̄̇_{n+1} + m ε̃̇))`;
/// * and a point whose own temperature reaches full softening,
///   `T_{n+1} − T₀ ≥ ΔT_sat` ([`Material::fully_softened`]), turns to the band fluid whatever
///   the test reads. The over-nonlocal form puts `1 − m` on the point's own values: a point
///   far ahead of a neighbourhood that stays cold (its fluid and eroded neighbours are out of
///   the strain average) reads a lower temperature and strain the more it heats and strains.
///   Without this rule such a point hardened as it heated and never passed the test (at
///   0.0625 mm on the zrr band path: `T` = 4714 K read as −3904 K, `ε̄` = 3.83 read as −3.24,
///   carrying 4.9 GPa), though by the material law it has no strength left.
///
/// The flow-stress cache is not used (it holds `g` at the point's own state). Cleavage reads
/// the point's own stress, as in the local model. A zero shift gives the local update's bits.
#[allow(clippy::too_many_arguments)]
pub fn update_nonlocal(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    jac: f64,
    dt: f64,
    dim: usize,
    g_cache: &mut f64,
    nl: &Nonlocal,
) -> (Path, Transition, Effort) {
    if let Some(done) = not_solid(m, s, d, jac, dt) {
        return done;
    }
    let mut effort = Effort::default();
    let k = m.nonlocal_m;
    let (t_n, e_n) = (s.temp, s.ebar);
    let shift = k * (nl.temp - t_n);
    let path = if shift == 0.0 {
        solid_update(m, s, d, w, dt, g_cache, &mut effort)
    } else {
        *g_cache = f64::NAN;
        s.temp = t_n + shift;
        let p = solid_update(m, s, d, w, dt, g_cache, &mut effort);
        // (the heat of this step, added to the shifted temperature, onto the point's own)
        s.temp = t_n + (s.temp - (t_n + shift));
        *g_cache = f64::NAN;
        p
    };
    if m.model == Model::Elastic {
        return (path, Transition::None, effort);
    }
    let ebar = s.ebar + k * (nl.ebar - e_n);
    // (over-nonlocal, `m > 1`, can extrapolate below zero where the point is faster than its
    // neighbourhood: a rate is not negative, and (71) is singular at `ε̄̇ = −ε̇_r`)
    let rate = ((1.0 - k) * s.rate + k * nl.rate).max(0.0);
    let spent = m.fully_softened(s.temp);
    let tr = failure(m, s, dim, ebar, rate, g_cache, spent);
    (path, tr, effort)
}

/// The update of a point that is not solid: nothing for an eroded one, the fluid's for a
/// band-fluid one (with the material's viscosity); `None` for an intact point.
fn not_solid(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    jac: f64,
    dt: f64,
) -> Option<(Path, Transition, Effort)> {
    match s.phase {
        Phase::Cleaved => Some((Path::Eroded, Transition::None, Effort::default())),
        Phase::Band => {
            update_fluid(m, m.viscosity, s, d, jac, dt);
            Some((Path::Fluid, Transition::None, Effort::default()))
        }
        Phase::Intact => None,
    }
}

/// The failure checks after an intact point's update, in Li's order: the band test (71) on
/// the strain `ebar` at the rate `rate` (the point's own in the local model), passed outright
/// when `spent` (the regularised band's fully softened point, see [`update_nonlocal`]), then
/// cleavage on the point's own stress.
fn failure(
    m: &Material,
    s: &mut PointState,
    dim: usize,
    ebar: f64,
    rate: f64,
    g_cache: &mut f64,
    spent: bool,
) -> Transition {
    if m.band_damage && (spent || ebar >= m.critical_strain(rate)) {
        s.phase = Phase::Band;
        return if spent {
            Transition::Softened
        } else {
            Transition::BandOnset
        };
    }
    // (most points are far below the cleavage stress: the bound decides them cheaply; with a
    // length, `crate::sim` decides cleavage per cell at the start of the step)
    if m.sigma_cr_nl == 0.0
        && !principal_below(&s.tau, dim, m.sigma_cr)
        && max_principal(&s.tau, dim) >= m.sigma_cr
    {
        erode(m, s);
        *g_cache = f64::NAN;
        return Transition::Cleavage;
    }
    Transition::None
}
