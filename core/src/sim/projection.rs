//! The projection ([`Enforcement::Projection`]): the smallest mass-weighted velocity change
//! that meets the constraints, `Δv = M⁻¹ Cᵀ μ` with `(C M⁻¹ Cᵀ) μ = v̄ − C v`, each group's
//! system banded and factored once with the final masses.
//!
//! [`Enforcement::Projection`]: crate::scene::Enforcement::Projection

use super::Sim;
use crate::linalg::{band_factor, band_solve};

/// Most block Gauss-Seidel sweeps of the projection over coupled boundary groups.
pub const MAX_PROJECTION_SWEEPS: u32 = 200;

/// The projection's sweeps stop once a sweep begins with every residual `|v̄ − C v|` below
/// this fraction of the first sweep's largest residual or `|v̄|` (round-off is ~1e-16).
const PROJECTION_TOL: f64 = 1e-13;

impl Sim<'_> {
    /// Factor every group's projection system `A = C M⁻¹ Cᵀ` ([`Enforcement::Projection`]),
    /// banded in the group's row order: `A_{rs} = Σ_I Φ_I(X_s) (Φ_I(X_r) / m_I)`, over the
    /// particles the two rows share (row `r` is spread over a per-particle array first, so
    /// each entry costs one multiply-add per row of the band). `Err(group)` if two rows that
    /// share a particle lie further apart than the band, or if the matrix is not positive
    /// definite (a rank-deficient `C` or a non-positive mass). Uses `dv` as scratch.
    ///
    /// [`Enforcement::Projection`]: crate::scene::Enforcement::Projection
    pub(super) fn factor_projection(&mut self) -> Result<(), u32> {
        let ng = self.scene.spec().boundaries.len();
        self.dv.fill(0.0);
        let mut bad = None;
        for g in 0..ng {
            let (r0, r1) = (
                self.bc_group_row[g] as usize,
                self.bc_group_row[g + 1] as usize,
            );
            let nb = r1 - r0;
            let bw = self.plan.bc_band[g] as usize;
            let wd = 2 * bw + 1;
            let off = self.bc_group_lu[g];
            let rows =
                |r: usize| self.bc_row_off[r0 + r] as usize..self.bc_row_off[r0 + r + 1] as usize;
            // rows sharing a particle must lie within the band (each particle's first row
            // kept in `dv`, NaN until seen)
            self.dv.fill(f64::NAN);
            for r in 0..nb {
                for e in rows(r) {
                    let p = self.bc_particle(r0, e);
                    let first = self.dv[p];
                    if first.is_nan() {
                        self.dv[p] = r as f64;
                    } else if r - first as usize > bw {
                        bad = Some(g as u32);
                    }
                }
            }
            self.dv.fill(0.0);
            if bad.is_some() {
                break;
            }
            for r in 0..nb {
                for e in rows(r) {
                    let p = self.bc_particle(r0, e);
                    self.dv[p] = self.bc_phi[e] / self.mass[p];
                }
                for k in 0..wd {
                    let mut a = 0.0;
                    if let Some(c) = (r + k).checked_sub(bw).filter(|&c| c < nb) {
                        for f in rows(c) {
                            a += self.bc_phi[f] * self.dv[self.bc_particle(r0, f)];
                        }
                    }
                    self.bc_lu[off + r * wd + k] = a;
                }
                for e in rows(r) {
                    let p = self.bc_particle(r0, e);
                    self.dv[p] = 0.0;
                }
            }
            // positive definite: every pivot positive (a non-positive mass shows here)
            let lu = &mut self.bc_lu[off..off + nb * wd];
            if !band_factor(lu, nb, bw) || (0..nb).any(|k| !(lu[k * wd + bw] > 0.0)) {
                bad = Some(g as u32);
                break;
            }
        }
        self.dv.fill(f64::NAN);
        if bad.is_none() {
            self.factor_contact();
        }
        bad.map_or(Ok(()), Err)
    }

    pub(super) fn apply_projection(&mut self, t: f64, dt: f64) {
        let ng = self.scene.spec().boundaries.len();
        let sweeps = self.boundary_sweeps();
        // Coupled groups (rows sharing particles) are solved by block Gauss-Seidel until a
        // sweep starts every group already satisfied: two x groups side by side on one face
        // converge by ~0.45 a sweep, so a fixed 4 sweeps left up to half of v̄ unmet there.
        let mut scale = 0.0f64;
        let contact = self.contact_g();
        // the contact is decided once a step, before the sweeps: a later sweep would see the
        // face already moving with the front and read no push
        let contact_vbar = contact.and_then(|g| self.contact_velocity(g, t));
        for sweep in 0..sweeps {
            let mut worst = 0.0f64;
            for g in 0..ng {
                let b = self.scene.spec().boundaries[g];
                let is_contact = contact == Some(g);
                // the contact face moves with the rod's front while it pushes
                let vbar = if is_contact {
                    contact_vbar
                } else {
                    b.velocity(t)
                };
                let Some(vbar) = vbar else { continue };
                let c = b.component as usize;
                let (r0, r1) = (
                    self.bc_group_row[g] as usize,
                    self.bc_group_row[g + 1] as usize,
                );
                let nb = r1 - r0;
                for r in 0..nb {
                    let mut s = vbar;
                    for e in self.bc_row_off[r0 + r] as usize..self.bc_row_off[r0 + r + 1] as usize
                    {
                        let p = self.bc_particle(r0, e);
                        s -= self.bc_phi[e] * self.vel[p * self.dim + c];
                    }
                    self.bc_rhs[r] = s;
                    worst = worst.max(libm::fabs(s));
                    if sweep == 0 {
                        scale = scale.max(libm::fabs(s)).max(libm::fabs(vbar));
                    }
                }
                let bw = self.plan.bc_band[g] as usize;
                let lu = &self.bc_lu[self.bc_group_lu[g]..self.bc_group_lu[g] + nb * (2 * bw + 1)];
                band_solve(lu, nb, bw, &mut self.bc_rhs[..nb]);
                let (e0, e1) = (self.bc_row_off[r0] as usize, self.bc_row_off[r1] as usize);
                for e in e0..e1 {
                    let p = self.bc_particle(r0, e);
                    self.dv[p] = 0.0;
                }
                for r in 0..nb {
                    let mu = self.bc_rhs[r];
                    for e in self.bc_row_off[r0 + r] as usize..self.bc_row_off[r0 + r + 1] as usize
                    {
                        let p = self.bc_particle(r0, e);
                        self.dv[p] += self.bc_phi[e] * mu / self.mass[p];
                    }
                }
                for e in e0..e1 {
                    let p = self.bc_particle(r0, e);
                    let dv = self.dv[p];
                    if dv.is_nan() {
                        continue;
                    }
                    let i = p * self.dim + c;
                    let old = self.vel[i];
                    let new = old + dv;
                    let before_kick = old - dt * self.acc[i];
                    let dw = self.mass[p] * (new - old) * 0.5 * (new + before_kick);
                    self.w_ext += dw;
                    if is_contact {
                        self.contact.work += dw;
                    }
                    self.vel[i] = new;
                    self.dv[p] = f64::NAN;
                }
            }
            if sweep > 0 && worst <= PROJECTION_TOL * scale {
                break;
            }
        }
    }
}
