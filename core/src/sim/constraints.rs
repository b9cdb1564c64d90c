//! The velocity constraints `C v = v̄(t)` of the boundary groups: their collocation rows
//! `Φ_J(X_I)`, whether two groups are coupled, and their enforcement after the kick, by
//! solving the boundary rows for the constrained particles' velocities
//! ([`Enforcement::BoundaryRows`]) or by the projection ([`Enforcement::Projection`], in
//! `projection.rs`).

use super::projection::MAX_PROJECTION_SWEEPS;
use super::setup::Cloud;
use super::{Sim, MAX_WIDTH};
use crate::error::{BuildError, Quantity, StepError};
use crate::linalg::{band_factor, band_solve};
use crate::scene::{Boundary, Enforcement, MAX_BOUNDARIES};

/// Flag marking a boundary-row entry whose particle belongs to the row's own group.
pub(super) const IN_GROUP: u32 = 1 << 31;

/// Particle of boundary-row entry `e` (`nbr` codes, `list` the constrained particles) of the
/// group whose rows start at `r0`: an in-group code is a position in the group's list.
#[inline]
fn entry_particle(nbr: &[u32], list: &[u32], r0: usize, e: usize) -> usize {
    let code = nbr[e];
    if code & IN_GROUP != 0 {
        list[r0 + (code & !IN_GROUP) as usize] as usize
    } else {
        code as usize
    }
}

impl Sim<'_> {
    /// Boundary groups: rows Φ_J(X_I), and the banded LU of the in-group block (boundary
    /// rows) or of C M⁻¹ Cᵀ (projection, [`Sim::factor_projection`]; in a part of a split
    /// run, at the first step, once the host has written the ghost masses).
    pub(super) fn set_boundaries(&mut self, whole: bool) -> Result<(), BuildError> {
        let mut row = 0usize;
        let mut ent = 0usize;
        let mut lu_off = 0usize;
        self.bc_row_off[0] = 0;
        let groups = self.scene.spec().boundaries.clone();
        let project = self.scene.spec().kernel.enforcement == Enforcement::Projection;
        for (g, b) in groups.iter().enumerate() {
            self.bc_group_row[g] = row as u32;
            self.bc_group_lu[g] = lu_off;
            let r0 = row;
            let site_particle = &self.site_particle;
            let bc_list = &mut self.bc_list;
            self.scene.for_boundary_sites(b, |s| {
                bc_list[row] = site_particle[s as usize];
                row += 1;
            });
            let nb = row - r0;
            let bw = self.plan.bc_band[g] as usize;
            let wd = 2 * bw + 1;
            self.bc_lu[lu_off..lu_off + nb * wd].fill(0.0);
            ent = self.group_rows(g, b, nb, ent)?;
            let lu = &mut self.bc_lu[lu_off..lu_off + nb * wd];
            if !project && !band_factor(lu, nb, bw) {
                return Err(BuildError::Boundary { group: g as u32 });
            }
            lu_off += nb * wd;
        }
        let ng = groups.len();
        self.bc_group_row[ng] = row as u32;
        self.bc_group_lu[ng] = lu_off;
        self.bc_shared = self.boundaries_coupled();
        if let Some(g) = self.contact_g() {
            let c = groups[g].component;
            let same = groups.iter().filter(|b| b.component == c).count();
            // a contact face is solved once a step: no other group of its component may
            // share its particles (conservatively: none at all once any groups are coupled)
            if self.bc_shared && same > 1 {
                return Err(BuildError::ContactCoupled { group: g as u32 });
            }
        }
        // a part's ghost masses are partial sums until the host writes them (`masses_mut`)
        if project && whole {
            self.factor_projection()
                .map_err(|g| BuildError::Boundary { group: g })?;
            self.bc_factored = true;
        }
        Ok(())
    }

    /// The `nb` collocation rows of group `g` (boundary `b`), from entry `ent` on: each
    /// row's entries `Φ_J(X_I)` with their particle codes (an in-group particle by its
    /// position in the group's list, written into the group's band block too). Returns the
    /// entry count after the group.
    fn group_rows(
        &mut self,
        g: usize,
        b: &Boundary,
        nb: usize,
        mut ent: usize,
    ) -> Result<usize, BuildError> {
        let r0 = self.bc_group_row[g] as usize;
        let lu_off = self.bc_group_lu[g];
        let bw = self.plan.bc_band[g] as usize;
        let wd = 2 * bw + 1;
        let lu = &mut self.bc_lu[lu_off..lu_off + nb * wd];
        let cloud = Cloud {
            scene: &self.scene,
            site_particle: self.site_particle,
            x0: self.x0,
            particle_site: self.particle_site,
            dim: self.dim,
            basis: self.scene.spec().kernel.basis,
        };
        let mut phi = [0.0f64; MAX_WIDTH];
        let mut ids = [0u32; MAX_WIDTH];
        for r in 0..nb {
            let pi = self.bc_list[r0 + r] as usize;
            let x = cloud.scene.collocation_point(b, cloud.particle_site[pi]);
            let m = cloud.neighbours(&x, &mut ids);
            let mut gscratch = [0.0f64; MAX_WIDTH * 3];
            cloud
                .shape_functions(&x, &ids[..m], &mut phi, &mut gscratch)
                .map_err(|_| BuildError::SingularMoment { at: x })?;
            for j in 0..m {
                let list = &self.bc_list[r0..r0 + nb];
                let code = match list.iter().position(|&p| p == ids[j]) {
                    Some(c) => {
                        if c.abs_diff(r) > bw {
                            return Err(BuildError::Boundary { group: g as u32 });
                        }
                        lu[r * wd + (c + bw - r)] = phi[j];
                        c as u32 | IN_GROUP
                    }
                    None => ids[j],
                };
                self.bc_nbr[ent] = code;
                self.bc_phi[ent] = phi[j];
                ent += 1;
            }
            self.bc_row_off[r0 + r + 1] = ent as u32;
        }
        Ok(ent)
    }

    /// Passes the boundary solve makes per step, at most: 1 when no two groups of one
    /// velocity component are coupled (see `Sim::boundaries_coupled`), else 4 Gauss-Seidel
    /// sweeps of the boundary-rows solve, or up to [`MAX_PROJECTION_SWEEPS`] of the projection
    /// (it stops when converged).
    pub fn boundary_sweeps(&self) -> u32 {
        match (self.bc_shared, self.scene.spec().kernel.enforcement) {
            (false, _) => 1,
            (true, Enforcement::BoundaryRows) => 4,
            (true, Enforcement::Projection) => MAX_PROJECTION_SWEEPS,
        }
    }

    /// The interpolated velocity component `Σ_J Φ_J(X_I) v_J` at every constrained particle
    /// of group `g`, compared with the prescribed value at the last half step: the largest
    /// absolute difference and the prescribed value (`None` if released).
    pub fn boundary_residual(&self, g: usize) -> Option<(f64, f64)> {
        let b = self.scene.spec().boundaries.get(g)?;
        let t = self.time - 0.5 * self.dt;
        let vbar = b.velocity(t)?;
        let c = b.component as usize;
        let (r0, r1) = (
            self.bc_group_row[g] as usize,
            self.bc_group_row[g + 1] as usize,
        );
        let mut worst = 0.0f64;
        for r in r0..r1 {
            let mut s = 0.0;
            for e in self.bc_row_off[r] as usize..self.bc_row_off[r + 1] as usize {
                s += self.bc_phi[e] * self.vel[self.bc_particle(r0, e) * self.dim + c];
            }
            worst = worst.max(libm::fabs(s - vbar));
        }
        Some((worst, vbar))
    }

    /// Whether two boundary groups of the same velocity component are coupled: with
    /// [`Enforcement::Projection`], their collocation rows share a particle; with
    /// [`Enforcement::BoundaryRows`], one holds a particle of the other, or one's collocation
    /// rows reach a particle of the other. Only
    /// then does one group's solve change another's right-hand side, and
    /// [`Sim::apply_boundaries`] iterates; uncoupled groups (the plane wave's opposite roller
    /// faces) are exact after one pass, so further passes would repeat the same numbers.
    /// Uses `scratch` as a per-particle mark (free during set-up).
    /// Every part of a split run holds all rows of every group (their particles are its
    /// ghosts), so it finds what the whole scene finds for the projection, which must be the
    /// same: a second pass moves velocities by round-off. With boundary rows a part keeps
    /// the rule "any two groups of one component" (a repeated pass of that solve reproduces
    /// its bits).
    pub(super) fn boundaries_coupled(&mut self) -> bool {
        let groups = self.scene.spec().boundaries.clone();
        let n = self.mass.len();
        for comp in 0..3u8 {
            let same: heapless::Vec<usize, MAX_BOUNDARIES> = (0..groups.len())
                .filter(|&g| groups[g].component == comp)
                .collect();
            if same.len() < 2 {
                continue;
            }
            if self.scene.spec().kernel.enforcement == Enforcement::Projection {
                // a group's correction moves every particle of its rows, and its residual
                // reads them all: coupled when two groups' rows share a particle
                let mark = &mut self.scratch[..n];
                mark.fill(0);
                for &g in same.iter() {
                    let tag = g as u32 + 1;
                    let (r0, r1) = (
                        self.bc_group_row[g] as usize,
                        self.bc_group_row[g + 1] as usize,
                    );
                    for e in self.bc_row_off[r0] as usize..self.bc_row_off[r1] as usize {
                        let p = entry_particle(self.bc_nbr, self.bc_list, r0, e);
                        if mark[p] != 0 && mark[p] != tag {
                            return true;
                        }
                        mark[p] = tag;
                    }
                }
                continue;
            }
            if self.plan.has_maps() {
                return true;
            }
            let mark = &mut self.scratch[..n];
            mark.fill(0);
            for &g in same.iter() {
                for r in self.bc_group_row[g] as usize..self.bc_group_row[g + 1] as usize {
                    let p = self.bc_list[r] as usize;
                    if mark[p] != 0 {
                        return true;
                    }
                    mark[p] = 1;
                }
            }
            for &g in same.iter() {
                let (r0, r1) = (
                    self.bc_group_row[g] as usize,
                    self.bc_group_row[g + 1] as usize,
                );
                for e in self.bc_row_off[r0] as usize..self.bc_row_off[r1] as usize {
                    let code = self.bc_nbr[e];
                    if code & IN_GROUP == 0 && mark[code as usize] != 0 {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Particle of entry `e` of a boundary row of the group whose rows start at `r0`.
    #[inline]
    pub(super) fn bc_particle(&self, r0: usize, e: usize) -> usize {
        entry_particle(self.bc_nbr, self.bc_list, r0, e)
    }

    /// Enforce the velocity constraints `C v = v̄(t)` at time `t` as the scene's
    /// [`Enforcement`] says.
    pub(super) fn apply_boundaries(&mut self, t: f64, dt: f64) -> Result<(), StepError> {
        if self.scene.spec().kernel.enforcement == Enforcement::BoundaryRows {
            self.apply_rows(t, dt);
            return Ok(());
        }
        if !self.bc_factored {
            if let Err(g) = self.factor_projection() {
                return Err(StepError {
                    step: self.step,
                    time: self.time,
                    quantity: Quantity::Boundary,
                    index: g,
                    at: [0.0; 3],
                    value: f64::NAN,
                });
            }
            self.bc_factored = true;
        }
        self.apply_projection(t, dt);
        Ok(())
    }

    /// [`Enforcement::BoundaryRows`]: for each active group, solve
    /// `Σ_{J∈B} Φ_J(X_I) v_J = v̄(t) − Σ_{J∉B} Φ_J(X_I) v_J` for `v_B`.
    fn apply_rows(&mut self, t: f64, dt: f64) {
        let ng = self.scene.spec().boundaries.len();
        let sweeps = self.boundary_sweeps();
        for _ in 0..sweeps {
            for g in 0..ng {
                let b = self.scene.spec().boundaries[g];
                let Some(vbar) = b.velocity(t) else { continue };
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
                        let code = self.bc_nbr[e];
                        if code & IN_GROUP == 0 {
                            s -= self.bc_phi[e] * self.vel[code as usize * self.dim + c];
                        }
                    }
                    self.bc_rhs[r] = s;
                }
                let bw = self.plan.bc_band[g] as usize;
                let lu = &self.bc_lu[self.bc_group_lu[g]..self.bc_group_lu[g] + nb * (2 * bw + 1)];
                band_solve(lu, nb, bw, &mut self.bc_rhs[..nb]);
                for r in 0..nb {
                    let p = self.bc_list[r0 + r] as usize;
                    let i = p * self.dim + c;
                    let old = self.vel[i];
                    let new = self.bc_rhs[r];
                    // Work of the constraint impulse J = M (new − old) over the step, at the
                    // mean of the velocities before the kick and after the constraint; with
                    // it, kinetic + internal − external is conserved to O(Δt²).
                    let before_kick = old - dt * self.acc[i];
                    self.w_ext += self.mass[p] * (new - old) * 0.5 * (new + before_kick);
                    self.vel[i] = new;
                }
            }
        }
    }
}
