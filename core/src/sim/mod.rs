//! The solver: state in caller-owned arenas, set-up in the reference configuration, and the
//! explicit step.
//!
//! Time integration is central difference (leapfrog; the paper's θ = 1/2 predictor, eq. 39):
//!
//! ```text
//! v^{n+½} = v^{n−½} + Δt a^n            (then the velocity constraints at t^{n+½})
//! d^{n+1} = d^n + Δt v^{n+½}
//! F^{n+1} = 1 + Σ_I d_I ⊗ ∇_X Φ_I,   Ḟ = Σ_I v_I^{n+½} ⊗ ∇_X Φ_I
//! L = Ḟ (F^{n+½})⁻¹,  F^{n+½} = F^{n+1} − ½Δt Ḟ,  D = sym L,  W = skew L     (eqs. 41-43)
//! τ^{n+1} from the material update;  P = (F^{n+1})⁻¹ τ^{n+1}  (nominal stress)
//! f_I = Σ_q w_q ∇_X Φ_I(X_q) · P_q,  a_I^{n+1} = −f_I / M_I                    (eq. 13)
//! ```
//!
//! with the row-sum lumped mass `M_I = Σ_q ρ₀ w_q Φ_I(X_q)` (eq. 11). Each particle's internal
//! force sums its points' terms in increasing point index: added by the point stage as each
//! cell finishes (the fused sums, [`Sim::fuse_for`]) or gathered from its own (point, slot)
//! list, with the same bits.

use crate::error::{Quantity, StepError};
use crate::event::{Event, CHUNK_EVENTS, EVENT_LOG};
use crate::exec::{Executor, MAX_CHUNKS, MAX_GROUPS};
use crate::material::Material;
use crate::plan::Plan;
use crate::scene::{Scene, MAX_BOUNDARIES};

mod access;
mod build;
mod chunks;
mod constraints;
mod digest;
mod energy;
mod forces;
mod integrate;
mod points;
mod projection;
mod setup;
mod update;

use chunks::{FuseGroup, GATHERED, QP_CHUNKS};
use constraints::IN_GROUP;
use forces::{scatter_point, Scatter};
use integrate::advance;
use points::{qp_stage, qp_stage_with, QpChunk, QpCtx};

pub use energy::{Energy, ENERGY_EVERY, ENERGY_GRACE, ENERGY_TOL};
pub use points::PathCounts;
pub use projection::MAX_PROJECTION_SWEEPS;
pub use update::T_LIMIT;

/// Widest neighbour table the set-up supports (the per-point scratch is on the stack).
pub const MAX_WIDTH: usize = 512;
/// Row-sum masses below this fraction of the particle's own cell mass are replaced by it.
pub const MASS_FLOOR: f64 = 0.25;

/// The solver over caller-owned storage.
pub struct Sim<'a> {
    pub(crate) scene: Scene,
    pub(crate) plan: Plan,
    pub(crate) mat: Material,
    pub(crate) dim: usize,
    pub(crate) dt: f64,
    pub(crate) time: f64,
    pub(crate) step: u64,
    pub(crate) w_ext: f64,
    // particles
    pub(crate) x0: &'a mut [f64],
    pub(crate) mass: &'a mut [f64],
    pub(crate) disp: &'a mut [f64],
    pub(crate) vel: &'a mut [f64],
    pub(crate) acc: &'a mut [f64],
    /// Velocity corrections of the boundary projection (NaN between uses).
    pub(crate) dv: &'a mut [f64],
    /// Internal forces summed by the fused point stage before they become `acc` (so a step
    /// that fails in the point stage leaves `acc` as it was, as the gather does), at the
    /// particles' slots `f_slot`.
    pub(crate) fsum: &'a mut [f64],
    // Gauss points
    pub(crate) xq: &'a mut [f64],
    pub(crate) wq: &'a mut [f64],
    pub(crate) grad: &'a mut [f64],
    /// In 3D ([`Plan::gather_copy`]), the same gradients again in the force gather's order
    /// (the order of `pair_q`), so the gather streams them; empty in 2D.
    pub(crate) grad_p: &'a mut [f64],
    pub(crate) tau: &'a mut [f64],
    pub(crate) alpha: &'a mut [f64],
    pub(crate) ebar: &'a mut [f64],
    pub(crate) temp: &'a mut [f64],
    pub(crate) rate: &'a mut [f64],
    pub(crate) work: &'a mut [f64],
    pub(crate) dissip: &'a mut [f64],
    pub(crate) pw: &'a mut [f64],
    /// Each point's flow stress `g(ε̄, T)` at its current state, or NaN when not known
    /// (`material::update_cached`): derived, not state, so the digest leaves it out.
    pub(crate) gflow: &'a mut [f64],
    // boundary blocks
    pub(crate) bc_phi: &'a mut [f64],
    pub(crate) bc_lu: &'a mut [f64],
    pub(crate) bc_rhs: &'a mut [f64],
    // indices
    pub(crate) site_particle: &'a mut [u32],
    pub(crate) particle_site: &'a mut [u32],
    /// Neighbour particles of every Gauss point, point-major (CSR, offsets in `qoff`).
    pub(crate) nbr: &'a mut [u32],
    /// Start of point `q`'s entries in `nbr` and `grad` (`Q + 1` offsets).
    pub(crate) qoff: &'a mut [u32],
    /// The Gauss point of each entry of the force gather (particle-major, in point order
    /// within a particle; offsets in `p2q_off`), stored in the gather's order.
    pub(crate) pair_q: &'a mut [u32],
    pub(crate) qp_cell: &'a mut [u32],
    pub(crate) phase: &'a mut [u32],
    pub(crate) scratch: &'a mut [u32],
    pub(crate) p2q_off: &'a mut [u32],
    /// In 2D, the slot in `grad` of each entry of the force gather; empty in 3D, which reads
    /// `grad_p` instead.
    pub(crate) p2q: &'a mut [u32],
    /// The slot in `fsum` of each particle whose points all lie in one fusion group (see
    /// [`Sim::fuse_for`]), or [`GATHERED`]; empty in a part of a split run, which gathers.
    pub(crate) f_slot: &'a mut [u32],
    /// The fusion groups `f_slot` is built for: group `k` runs the point chunks
    /// `[fuse_chunk[k], fuse_chunk[k + 1])` and owns the slots `[fuse_base[k], fuse_base[k + 1])`.
    pub(crate) fuse_chunk: heapless::Vec<u32, { MAX_GROUPS + 1 }>,
    pub(crate) fuse_base: heapless::Vec<u32, { MAX_GROUPS + 1 }>,
    /// [`PathCounts::cost`] of each point chunk in the last step (empty before the first).
    pub(crate) chunk_cost: heapless::Vec<u32, QP_CHUNKS>,
    /// 1 for a particle at rest after this step's drift (every displacement and velocity
    /// component `±0`), else 0: what the quiescent test reads (see [`advance`]). Derived each
    /// step, not state.
    pub(crate) still: &'a mut [u32],
    pub(crate) bc_list: &'a mut [u32],
    pub(crate) bc_nbr: &'a mut [u32],
    pub(crate) bc_row_off: &'a mut [u32],
    pub(crate) bc_group_row: [u32; MAX_BOUNDARIES + 1],
    pub(crate) bc_group_lu: [usize; MAX_BOUNDARIES + 1],
    pub(crate) bc_shared: bool,
    /// Whether the projection systems `C M⁻¹ Cᵀ` of the boundary groups are factored with the
    /// final masses ([`Enforcement::Projection`]; a split run's ghosts get theirs after set-up).
    ///
    /// [`Enforcement::Projection`]: crate::scene::Enforcement::Projection
    bc_factored: bool,
    pub(crate) qp_chunks: heapless::Vec<u32, { QP_CHUNKS + 1 }>,
    /// The chunks of `qp_chunks` with the part's own points, `[first, end)` (all of them in
    /// a single-process run); the others are halo points.
    pub(crate) qp_own_chunks: (u32, u32),
    pub(crate) p_chunks: heapless::Vec<u32, { MAX_CHUNKS + 1 }>,
    /// Global index of each local particle and Gauss point (empty in a single-process run,
    /// where they are the identity).
    pub(crate) p_global: &'a mut [u32],
    pub(crate) q_global: &'a mut [u32],
    /// Local ranges of the own particles and points.
    pub(crate) own_p: (u32, u32),
    pub(crate) own_q: (u32, u32),
    pub(crate) events: heapless::Deque<Event, EVENT_LOG>,
    pub(crate) events_dropped: u64,
    pub(crate) paths: PathCounts,
    /// Largest band-fluid step ratio of the last step's own points (before any cap).
    pub(crate) fluid_ratio: f64,
    pub(crate) v_limit: f64,
    /// Energy-balance check: stop when `|K + W_int − W_ext| > energy_tol · max W_ext`
    /// (0 disables). See [`Sim::set_energy_check`].
    energy_tol: f64,
    /// Largest `|W_ext|` seen by the check.
    ext_peak: f64,
    /// Balance and total energy `K + |W_int|` before the first step (nonzero when the caller
    /// set initial velocities or displacements): the check measures the change from it.
    bal0: f64,
    scale0: f64,
    /// Skip Gauss points that are exactly at rest (bit-identical either way).
    skip_quiescent: bool,
    /// See [`T_LIMIT`].
    t_limit: f64,
    pub(crate) mass_fallbacks: u32,
}

impl<'a> Sim<'a> {
    /// Advance one step with the serial executor.
    pub fn step(&mut self) -> Result<(), StepError> {
        self.step_with(&crate::exec::Serial)
    }

    /// Advance one step; the two heavy stages run their chunks on `exec`.
    pub fn step_with<E: Executor>(&mut self, exec: &E) -> Result<(), StepError> {
        self.step_agreed(exec, &mut |e| e)
    }

    /// Advance one step, letting the parts of a split run agree after each stage that can
    /// fail: `agree` is called exactly three times per step on every part (after the
    /// velocity check, the Gauss-point stage and the force gather), with this part's first
    /// error of that stage, and returns the error all parts agreed on (the one the
    /// single-process step would meet first), or `None` to go on. So every part stops at the
    /// same stage with the same report, as the single process does. [`Sim::step_with`] passes
    /// the identity.
    pub fn step_agreed<E: Executor>(
        &mut self,
        exec: &E,
        agree: &mut dyn FnMut(Option<StepError>) -> Option<StepError>,
    ) -> Result<(), StepError> {
        let dt = self.dt;
        let dim = self.dim;
        if self.step == 0 && self.energy_tol > 0.0 && !self.plan.has_maps() {
            let e = self.energy();
            self.start_energy_check(&e);
        }
        // what the last step reported does not carry into this one, whatever stage it ends at
        self.paths = PathCounts::default();
        self.fluid_ratio = 0.0;
        // 1. kick and velocity check
        advance(exec, dim, self.vel, self.acc, dt, &mut []);
        let mut bad_v = self.apply_boundaries(self.time + 0.5 * dt, dt).err();
        for i in 0..self.vel.len() {
            if bad_v.is_some() {
                break;
            }
            let v = self.vel[i];
            if !(libm::fabs(v) <= self.v_limit) {
                let p = i / dim;
                bad_v = Some(self.fail(
                    Quantity::Velocity,
                    self.global_particle(p),
                    [self.x0[3 * p], self.x0[3 * p + 1], self.x0[3 * p + 2]],
                    v,
                ));
                break;
            }
        }
        if let Some(e) = agree(bad_v) {
            return Err(e);
        }
        // 2. drift, marking the particles at rest
        advance(exec, dim, self.disp, self.vel, dt, self.still);
        // 3. Gauss points
        self.fuse_for(exec.workers());
        let t_new = self.time + dt;
        let ctx = QpCtx {
            dim,
            dt,
            t_limit: self.t_limit,
            skip: self.skip_quiescent,
            time: t_new,
            mat: &self.mat,
            grad: self.grad,
            nbr: self.nbr,
            qoff: self.qoff,
            wq: self.wq,
            xq: self.xq,
            qp_cell: self.qp_cell,
            scene: &self.scene,
            disp: self.disp,
            vel: self.vel,
            still: self.still,
            bulk: self.mat.density
                * self.scene.spec().bulk_viscosity
                * self.mat.dilatational_speed(),
        };
        let mut chunks: heapless::Vec<QpChunk<'_>, QP_CHUNKS> = heapless::Vec::new();
        {
            let mut tau = &mut *self.tau;
            let mut alpha = &mut *self.alpha;
            let mut ebar = &mut *self.ebar;
            let mut temp = &mut *self.temp;
            let mut rate = &mut *self.rate;
            let mut work = &mut *self.work;
            let mut dissip = &mut *self.dissip;
            let mut pw = &mut *self.pw;
            let mut phase = &mut *self.phase;
            let mut gflow = &mut *self.gflow;
            let has_alpha = !alpha.is_empty();
            for w in self.qp_chunks.windows(2) {
                let (s, e) = (w[0] as usize, w[1] as usize);
                let m = e - s;
                let (a, b) = core::mem::take(&mut tau).split_at_mut(6 * m);
                tau = b;
                let (al, alr) =
                    core::mem::take(&mut alpha).split_at_mut(if has_alpha { 6 * m } else { 0 });
                alpha = alr;
                let (eb, ebr) = core::mem::take(&mut ebar).split_at_mut(m);
                ebar = ebr;
                let (tp, tpr) = core::mem::take(&mut temp).split_at_mut(m);
                temp = tpr;
                let (rt, rtr) = core::mem::take(&mut rate).split_at_mut(m);
                rate = rtr;
                let (wk, wkr) = core::mem::take(&mut work).split_at_mut(m);
                work = wkr;
                let (ds, dsr) = core::mem::take(&mut dissip).split_at_mut(m);
                dissip = dsr;
                let (p, pr) = core::mem::take(&mut pw).split_at_mut(dim * dim * m);
                pw = pr;
                let (ph, phr) = core::mem::take(&mut phase).split_at_mut(m);
                phase = phr;
                let (gf, gfr) = core::mem::take(&mut gflow).split_at_mut(m);
                gflow = gfr;
                let _ = chunks.push(QpChunk {
                    start: s,
                    tau: a,
                    alpha: al,
                    ebar: eb,
                    temp: tp,
                    rate: rt,
                    work: wk,
                    dissip: ds,
                    pw: p,
                    phase: ph,
                    gflow: gf,
                    events: heapless::Vec::new(),
                    dropped: 0,
                    error: None,
                    paths: PathCounts::default(),
                    fluid_ratio: 0.0,
                });
            }
        }
        // A single-process step adds each point's forces to its particles right after the
        // point's cell is done, while its gradients are still in cache. The chunks run in
        // fusion groups of consecutive chunks, each group in point order, and a group adds
        // only to the particles whose points are all its own: each of those then gets its
        // terms in the order the gather would (see `scatter_point`), and no two groups write
        // the same slot. The other particles, and every particle of a part, are gathered.
        let fused = !self.f_slot.is_empty();
        if fused {
            let mut groups: heapless::Vec<FuseGroup<'_, '_>, MAX_GROUPS> = heapless::Vec::new();
            let mut rest = &mut chunks[..];
            let mut fs = &mut *self.fsum;
            let slot = &*self.f_slot;
            for k in 0..self.fuse_chunk.len() - 1 {
                let nc = (self.fuse_chunk[k + 1] - self.fuse_chunk[k]) as usize;
                let base = self.fuse_base[k];
                let ns = (self.fuse_base[k + 1] - base) as usize;
                let (c, cr) = core::mem::take(&mut rest).split_at_mut(nc);
                rest = cr;
                let (f, fr) = core::mem::take(&mut fs).split_at_mut(dim * ns);
                fs = fr;
                let _ = groups.push(FuseGroup {
                    chunks: c,
                    to: Scatter { slot, base, fs: f },
                });
            }
            let f: &(dyn Fn(&mut FuseGroup<'_, '_>) + Sync) = &|g| {
                g.to.fs.fill(0.0);
                for c in g.chunks.iter_mut() {
                    qp_stage_with(&ctx, c, Some(&mut g.to));
                }
            };
            exec.for_each(&mut groups, f);
        } else {
            let f: &(dyn Fn(&mut QpChunk<'_>) + Sync) = &|c| qp_stage(&ctx, c);
            exec.for_each(&mut chunks, f);
        }
        let mut paths = PathCounts::default();
        let mut fluid_ratio = 0.0f64;
        let mut first_err: Option<(Quantity, u32, f64)> = None;
        let mut new_events: heapless::Vec<Event, { CHUNK_EVENTS * 4 }> = heapless::Vec::new();
        let mut dropped = 0u64;
        let (own0, own1) = (self.qp_own_chunks.0 as usize, self.qp_own_chunks.1 as usize);
        self.chunk_cost.clear();
        for (k, c) in chunks.iter().enumerate() {
            let _ = self
                .chunk_cost
                .push(u32::try_from(c.paths.cost()).unwrap_or(u32::MAX));
            // the error at the lowest point (the first in chunk order; halo chunks too, whose
            // errors their owners see as well)
            if let Some(e) = c.error {
                if first_err.is_none_or(|f| e.1 < f.1) {
                    first_err = Some(e);
                }
            }
            if k < own0 || k >= own1 {
                continue;
            }
            paths.elastic += c.paths.elastic;
            paths.viscoplastic += c.paths.viscoplastic;
            paths.fluid += c.paths.fluid;
            paths.eroded += c.paths.eroded;
            paths.quiescent += c.paths.quiescent;
            paths.fluid_capped += c.paths.fluid_capped;
            paths.substeps += c.paths.substeps;
            paths.flows += c.paths.flows;
            if c.fluid_ratio > fluid_ratio {
                fluid_ratio = c.fluid_ratio;
            }
            dropped += c.dropped as u64;
            for e in c.events.iter() {
                let mut e = *e;
                if !self.q_global.is_empty() {
                    e.point = self.q_global[e.point as usize];
                }
                if new_events.push(e).is_err() {
                    dropped += 1;
                }
            }
        }
        drop(chunks);
        self.paths = paths;
        self.fluid_ratio = fluid_ratio;
        for e in new_events {
            if self.events.push_back(e).is_err() {
                dropped += 1;
            }
        }
        self.events_dropped += dropped;
        let qp_err = first_err.map(|(qty, q, v)| {
            let at = [
                self.xq[3 * q as usize],
                self.xq[3 * q as usize + 1],
                self.xq[3 * q as usize + 2],
            ];
            self.fail(qty, self.global_qpoint(q as usize), at, v)
        });
        if let Some(e) = agree(qp_err) {
            return Err(e);
        }
        // 4. forces: read from the fused sums, or gathered
        let bad = self.forces(exec);
        let f_err = bad.map(|(p, v)| {
            let at = [
                self.x0[3 * p as usize],
                self.x0[3 * p as usize + 1],
                self.x0[3 * p as usize + 2],
            ];
            self.fail(
                Quantity::Acceleration,
                self.global_particle(p as usize),
                at,
                v,
            )
        });
        if let Some(e) = agree(f_err) {
            return Err(e);
        }
        self.time = t_new;
        self.step += 1;
        // (a part cannot judge the global balance alone: its host checks the reduced
        // energies with `check_energy_with`)
        if !self.plan.has_maps() && self.energy_check_due() {
            self.check_energy()?;
        }
        Ok(())
    }

    fn fail(&self, quantity: Quantity, index: u32, at: [f64; 3], value: f64) -> StepError {
        StepError {
            step: self.step + 1,
            time: self.time,
            quantity,
            index,
            at,
            value,
        }
    }
}
