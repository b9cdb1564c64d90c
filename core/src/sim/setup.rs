//! The set-up, once, in the reference configuration: particles numbered in site order, the
//! Gauss points with their neighbour tables and shape-function gradients, the row-sum lumped
//! masses `M_I = Σ_q ρ₀ w_q Φ_I(X_q)` (eq. 11) with their floor, the force gather's lists, and
//! the initial state. The boundary rows (`constraints.rs`) and the executor chunks
//! (`chunks.rs`) are set up last.

use super::{Sim, MASS_FLOOR, MAX_WIDTH};
use crate::error::BuildError;
use crate::material::{Phase, PointState};
use crate::part::{self, Share, CELL, LOCAL};
use crate::rk::{shape_functions, Basis, RkError};
use crate::scene::Scene;

/// The reference particle cloud the shape functions are built over.
pub(super) struct Cloud<'s> {
    pub(super) scene: &'s Scene,
    /// The particle at each lattice site (`u32::MAX`: none).
    pub(super) site_particle: &'s [u32],
    pub(super) x0: &'s [f64],
    pub(super) particle_site: &'s [u32],
    pub(super) dim: usize,
    pub(super) basis: Basis,
}

impl Cloud<'_> {
    /// The particles whose supports cover `x`, into `ids`; returns how many.
    pub(super) fn neighbours(&self, x: &[f64; 3], ids: &mut [u32; MAX_WIDTH]) -> usize {
        let mut m = 0usize;
        self.scene.for_neighbours(x, |site, _| {
            ids[m] = self.site_particle[site as usize];
            m += 1;
        });
        m
    }

    /// The shape functions `Φ_j(x)` of the particles `ids` (into `phi`) and their gradients
    /// (`dim` each, into `grad`).
    pub(super) fn shape_functions(
        &self,
        x: &[f64; 3],
        ids: &[u32],
        phi: &mut [f64],
        grad: &mut [f64],
    ) -> Result<(), RkError> {
        let x0 = self.x0;
        let psite = self.particle_site;
        let scene = self.scene;
        shape_functions(
            x,
            self.dim,
            self.basis,
            scene.h_at(x),
            ids.len(),
            |j| {
                let p = ids[j] as usize;
                (
                    [x0[3 * p], x0[3 * p + 1], x0[3 * p + 2]],
                    scene.dilation_of(psite[p]),
                )
            },
            phi,
            grad,
        )
    }
}

impl Sim<'_> {
    /// Build everything the step reads from the reference configuration, stage by stage.
    pub(super) fn setup(&mut self) -> Result<(), BuildError> {
        let whole = !self.plan.has_maps();
        if !whole {
            // gid and flags of every site (the scratch is free until the first band track)
            let sites = self.scene.sites() as usize;
            let (gid, flags) = self.scratch.split_at_mut(sites);
            part::mark(&self.scene, &self.plan.share, gid, flags);
        }
        let np = self.number_particles(whole);
        let (qi, off) = self.gauss_points(whole)?;
        self.floor_masses()?;
        self.gather_lists(np, qi, off);
        self.initial_state();
        self.init_rod();
        self.set_boundaries(whole)?;
        self.set_chunks(qi);
        self.set_nonlocal(qi)?;
        Ok(())
    }

    /// Particles, numbered in site order (a part: its own and ghost particles, still in
    /// global order, so every gather below sees its entries in the single-process order),
    /// with zero masses, displacements, velocities and accelerations. Returns their count.
    fn number_particles(&mut self, whole: bool) -> usize {
        let scene = &self.scene;
        let sh: Share = self.plan.share;
        let sites = scene.sites() as usize;
        let mut np = 0usize;
        let mut below = 0u32; // kept particles before the own ones
        for s in 0..scene.sites() {
            let keep = whole || self.scratch[sites + s as usize] & LOCAL != 0;
            match scene.particle_at(s).filter(|_| keep) {
                Some(x) => {
                    self.site_particle[s as usize] = np as u32;
                    self.particle_site[np] = s;
                    self.x0[3 * np..3 * np + 3].copy_from_slice(&x);
                    if !whole {
                        let g = self.scratch[s as usize];
                        self.p_global[np] = g;
                        if g < sh.particles.0 {
                            below += 1;
                        }
                    }
                    np += 1;
                }
                None => self.site_particle[s as usize] = u32::MAX,
            }
        }
        self.own_p = (below, below + (sh.particles.1 - sh.particles.0));
        self.mass.fill(0.0);
        self.disp.fill(0.0);
        self.vel.fill(0.0);
        self.acc.fill(0.0);
        np
    }

    /// Gauss points, neighbour tables, shape-function gradients, and the row sums of the
    /// lumped mass; each particle's own-cell volume (the mass floor's) is kept in the
    /// acceleration array until the masses are final. Returns the point and entry counts.
    fn gauss_points(&mut self, whole: bool) -> Result<(usize, usize), BuildError> {
        let dim = self.dim;
        let sh: Share = self.plan.share;
        let sites = self.scene.sites() as usize;
        let rho = self.mat.density;
        let mut qi = 0usize;
        let mut off = 0usize;
        self.qoff[0] = 0;
        let mut phi = [0.0f64; MAX_WIDTH];
        let mut ids = [0u32; MAX_WIDTH];
        let mut err: Option<BuildError> = None;
        let mut gq = 0u32; // global index of the next point
        let mut q_below = 0u32; // kept points before the own ones
        let cloud = Cloud {
            scene: &self.scene,
            site_particle: self.site_particle,
            x0: self.x0,
            particle_site: self.particle_site,
            dim,
            basis: self.scene.spec().kernel.basis,
        };
        let scene = cloud.scene;
        for s in 0..scene.sites() {
            if !whole && self.scratch[sites + s as usize] & CELL == 0 {
                scene.for_cell_gauss(s, |_, _| gq += 1);
                continue;
            }
            let q_global = &mut *self.q_global;
            scene.for_cell_gauss(s, |x, w| {
                if !whole {
                    q_global[qi] = gq;
                    if gq < sh.qpoints.0 {
                        q_below += 1;
                    }
                }
                gq += 1;
                if err.is_some() {
                    return;
                }
                let m = cloud.neighbours(&x, &mut ids);
                let base = off;
                let g = &mut self.grad[base * dim..(base + m) * dim];
                let r = cloud.shape_functions(&x, &ids[..m], &mut phi, g);
                // (finite gradients: the force scatter relies on `g · 0 = ±0`)
                if r.is_err() || !g.iter().all(|g| g.is_finite()) {
                    err = Some(BuildError::SingularMoment { at: x });
                    return;
                }
                self.nbr[base..base + m].copy_from_slice(&ids[..m]);
                for j in 0..m {
                    self.mass[ids[j] as usize] += rho * w * phi[j];
                }
                // Own-cell volume of the site's particle (the fallback mass below), kept in
                // the acceleration array until the masses are final.
                let own = cloud.site_particle[s as usize];
                if own != u32::MAX {
                    self.acc[own as usize * dim] += w;
                }
                off += m;
                self.qoff[qi + 1] = off as u32;
                self.xq[3 * qi..3 * qi + 3].copy_from_slice(&x);
                self.wq[qi] = w;
                self.qp_cell[qi] = s;
                self.phase[qi] = Phase::Intact as u32;
                qi += 1;
            });
            if let Some(e) = err {
                return Err(e);
            }
        }
        self.own_q = (q_below, q_below + (sh.qpoints.1 - sh.qpoints.0));
        Ok((qi, off))
    }

    /// Row-sum masses can turn small or negative where the corrected shape functions
    /// are negative (a particle just across a cut from most of its support). There the
    /// particle gets its own cell's mass ρ V_cell instead; the count is reported. (A
    /// part's ghosts have partial sums here: their owners send the masses,
    /// [`Sim::masses_mut`].)
    fn floor_masses(&mut self) -> Result<(), BuildError> {
        let dim = self.dim;
        let rho = self.mat.density;
        self.mass_fallbacks = 0;
        for i in self.own_p.0 as usize..self.own_p.1 as usize {
            let cell_mass = rho * self.acc[i * dim];
            if !(self.mass[i] >= MASS_FLOOR * cell_mass) {
                self.mass[i] = cell_mass;
                self.mass_fallbacks += 1;
            }
            if !(self.mass[i] > 0.0 && self.mass[i].is_finite()) {
                return Err(BuildError::Mass {
                    particle: self.global_particle(i),
                });
            }
        }
        self.acc.fill(0.0);
        Ok(())
    }

    /// Gather lists of the `np` particles over the `qi` points and their `off` entries: for
    /// each particle, its (point, slot) entries in point order.
    fn gather_lists(&mut self, np: usize, qi: usize, off: usize) {
        let dim = self.dim;
        self.p2q_off.fill(0);
        for e in 0..off {
            self.p2q_off[self.nbr[e] as usize + 1] += 1;
        }
        for i in 0..np {
            self.p2q_off[i + 1] += self.p2q_off[i];
        }
        // Shift the starts up by one so p2q_off[i + 1] is particle i's write cursor; after
        // the fill it equals the start of particle i + 1 again.
        for i in (0..np).rev() {
            self.p2q_off[i + 1] = self.p2q_off[i];
        }
        // now p2q_off[i+1] = start of particle i; used as the write cursor.
        for qp in 0..qi {
            for e in self.qoff[qp] as usize..self.qoff[qp + 1] as usize {
                let p = self.nbr[e] as usize;
                let c = self.p2q_off[p + 1] as usize;
                if self.p2q.is_empty() {
                    self.grad_p[c * dim..(c + 1) * dim]
                        .copy_from_slice(&self.grad[e * dim..(e + 1) * dim]);
                } else {
                    self.p2q[c] = e as u32;
                }
                self.pair_q[c] = qp as u32;
                self.p2q_off[p + 1] += 1;
            }
        }
        self.p2q_off[0] = 0;
    }

    /// The state before the first step: unstressed, at the initial temperature, no flow
    /// stress cached, no projection correction.
    fn initial_state(&mut self) {
        let st = PointState::initial(&self.mat);
        self.tau.fill(0.0);
        self.alpha.fill(0.0);
        self.ebar.fill(0.0);
        self.temp.fill(st.temp);
        self.rate.fill(0.0);
        self.work.fill(0.0);
        self.dissip.fill(0.0);
        self.pw.fill(0.0);
        self.gflow.fill(f64::NAN);
        self.dv.fill(f64::NAN);
        self.h_last.fill(0.0);
        self.set_step_ratios();
    }

    /// Each Gauss point's step ratio under multi-rate stepping: the smallest
    /// [`Scene::step_ratio`](crate::Scene::step_ratio) of its neighbours' blocks, so a point
    /// that reaches a particle of a finer level steps at that level's rate (its stiffness
    /// acts on that particle's smaller mass).
    fn set_step_ratios(&mut self) {
        if self.q_ratio.is_empty() {
            return;
        }
        let mut ratio: heapless::Vec<u32, { crate::scene::MAX_LEVELS + 1 }> = heapless::Vec::new();
        for b in 0..self.scene.blocks().len() {
            let _ = ratio.push(self.scene.step_ratio(b));
        }
        for q in 0..self.q_ratio.len() {
            let (a, b) = (self.qoff[q] as usize, self.qoff[q + 1] as usize);
            let mut r = u32::MAX;
            for &p in &self.nbr[a..b] {
                let site = self.particle_site[p as usize];
                r = r.min(ratio[self.scene.locate(site).0]);
            }
            self.q_ratio[q] = if r == u32::MAX { 1 } else { r };
        }
    }
}
