//! The solver's state as a checkpoint section, and back (see [`crate::checkpoint`]).
//!
//! What is saved is what a step reads that the set-up does not rebuild: time, step count and
//! external work; displacements, velocities and accelerations of every local particle;
//! stress, back stress, ε̄, T, strain rate, plastic work, dissipation, fluid work, the cached
//! flow stress and the phase of every local Gauss point; the undrained event log; the last
//! step's path counts and fluid ratio; the energy check's state and the settings the host
//! set (the tolerance, the quiescent skip, the temperature limit); the point chunks' cost
//! estimates; the projectile's rod and contact. A part of a split run saves its own arrays,
//! halos included. The rest (reference positions, masses, neighbour tables, gradients, the
//! boundary blocks) is rebuilt by [`Sim::new`] from the same scene with the same bits.
//!
//! Not saved: the fusion groups' borders. They are rebuilt at the first step after a
//! restore (from equal chunk counts, then rebalanced from the saved cost estimates at the
//! next rebalancing step); the results do not depend on them, only the work does
//! (`chunks.rs`).

use super::{contact::Contact, PathCounts, Sim};
use crate::checkpoint::{CheckpointError, Field, Reader, Writer};

impl Field for PathCounts {
    fn put(&self, w: &mut Writer<'_>) {
        for v in [
            self.elastic,
            self.viscoplastic,
            self.fluid,
            self.eroded,
            self.quiescent,
            self.fluid_capped,
            self.substeps,
            self.flows,
        ] {
            w.put(&v);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        Ok(PathCounts {
            elastic: r.get()?,
            viscoplastic: r.get()?,
            fluid: r.get()?,
            eroded: r.get()?,
            quiescent: r.get()?,
            // (not written, so checkpoints of single-rate runs keep their format: a count of
            // the last step, read by nothing the next step computes)
            waiting: 0,
            fluid_capped: r.get()?,
            substeps: r.get()?,
            flows: r.get()?,
        })
    }
}

impl Sim<'_> {
    /// Write the state (see the module doc) to `w`.
    pub fn save_state(&self, w: &mut Writer<'_>) {
        w.section(b"SIM1");
        w.put(&(self.dim as u32));
        w.put(&(self.x0.len() as u64 / self.dim as u64));
        w.put(&(self.wq.len() as u64));
        w.put(&self.dt);
        w.put(&self.step);
        w.put(&self.time);
        w.put(&self.w_ext);
        w.f64s(b"DISP", self.disp);
        w.f64s(b"VELO", self.vel);
        w.f64s(b"ACCL", self.acc);
        w.f64s(b"TAU ", self.tau);
        w.f64s(b"ALPH", self.alpha);
        w.f64s(b"EBAR", self.ebar);
        w.f64s(b"TEMP", self.temp);
        w.f64s(b"RATE", self.rate);
        w.f64s(b"WORK", self.work);
        w.f64s(b"DISS", self.dissip);
        w.f64s(b"PWRK", self.pw);
        w.f64s(b"GFLO", self.gflow);
        w.u32s(b"PHAS", self.phase);
        if !self.h_last.is_empty() {
            w.f64s(b"HLST", self.h_last);
            w.u32s(b"QRAT", self.q_ratio);
        }
        w.section(b"EVNT");
        w.put(&self.events);
        w.put(&self.events_dropped);
        w.section(b"STEP");
        w.put(&self.paths);
        w.put(&self.fluid_ratio);
        w.put(&self.energy_tol);
        w.put(&self.ext_peak);
        w.put(&self.bal0);
        w.put(&self.scale0);
        w.put(&self.skip_quiescent);
        w.put(&self.t_limit);
        w.put(&self.chunk_cost);
        w.section(b"ROD ");
        w.put(&self.rod.is_some());
        w.f64s(b"RODU", self.rod_u);
        w.f64s(b"RODV", self.rod_v);
        let c = &self.contact;
        w.section(b"CONT");
        w.put(&c.on);
        w.put(&c.mass);
        w.put(&c.impulse);
        w.put(&c.work);
        w.put(&c.energy0);
        w.put(&c.log);
        w.put(&c.log_dropped);
    }

    /// Read the state written by [`Sim::save_state`] of a solver built from the same scene
    /// (and, for a part of a split run, the same part). On an error the solver is left as
    /// it was only in its scalars; its arrays may be part-overwritten, so the caller must
    /// not step it (the host drops it and reports the error).
    pub fn restore_state(&mut self, r: &mut Reader<'_>) -> Result<(), CheckpointError> {
        r.section(b"SIM1")?;
        let mismatch = |what| Err(CheckpointError::Mismatch { what });
        if r.get::<u32>()? as usize != self.dim {
            return mismatch("dimension");
        }
        if r.get::<u64>()? != self.x0.len() as u64 / self.dim as u64 {
            return mismatch("particle count");
        }
        if r.get::<u64>()? != self.wq.len() as u64 {
            return mismatch("Gauss point count");
        }
        if r.get::<f64>()?.to_bits() != self.dt.to_bits() {
            return mismatch("time step");
        }
        let step: u64 = r.get()?;
        let time: f64 = r.get()?;
        let w_ext: f64 = r.get()?;
        r.f64s_into(b"DISP", self.disp)?;
        r.f64s_into(b"VELO", self.vel)?;
        r.f64s_into(b"ACCL", self.acc)?;
        r.f64s_into(b"TAU ", self.tau)?;
        r.f64s_into(b"ALPH", self.alpha)?;
        r.f64s_into(b"EBAR", self.ebar)?;
        r.f64s_into(b"TEMP", self.temp)?;
        r.f64s_into(b"RATE", self.rate)?;
        r.f64s_into(b"WORK", self.work)?;
        r.f64s_into(b"DISS", self.dissip)?;
        r.f64s_into(b"PWRK", self.pw)?;
        r.f64s_into(b"GFLO", self.gflow)?;
        r.u32s_into(b"PHAS", self.phase)?;
        let mut regather = false;
        if !self.h_last.is_empty() {
            r.f64s_into(b"HLST", self.h_last)?;
            r.u32s_into(b"QRAT", self.q_ratio)?;
        } else if r.next_is(b"HLST") {
            // a multi-rate checkpoint into this single-rate solver: see `switch_to_single_rate`
            self.switch_to_single_rate(r, step)?;
            regather = true;
        }
        r.section(b"EVNT")?;
        let events = r.get()?;
        let events_dropped = r.get()?;
        r.section(b"STEP")?;
        let paths = r.get()?;
        let fluid_ratio = r.get()?;
        let energy_tol = r.get()?;
        let ext_peak = r.get()?;
        let bal0 = r.get()?;
        let scale0 = r.get()?;
        let skip_quiescent = r.get()?;
        let t_limit = r.get()?;
        let chunk_cost: heapless::Vec<u32, { super::QP_CHUNKS }> = r.get()?;
        r.section(b"ROD ")?;
        if r.get::<bool>()? != self.rod.is_some() {
            return mismatch("projectile");
        }
        r.f64s_into(b"RODU", self.rod_u)?;
        r.f64s_into(b"RODV", self.rod_v)?;
        r.section(b"CONT")?;
        let contact = Contact {
            on: r.get()?,
            mass: r.get()?,
            impulse: r.get()?,
            work: r.get()?,
            energy0: r.get()?,
            log: r.get()?,
            log_dropped: r.get()?,
        };
        // the scalars last, once every section has been read
        self.step = step;
        self.time = time;
        self.w_ext = w_ext;
        self.events = events;
        self.events_dropped = events_dropped;
        self.paths = paths;
        self.fluid_ratio = fluid_ratio;
        self.energy_tol = energy_tol;
        self.ext_peak = ext_peak;
        self.bal0 = bal0;
        self.scale0 = scale0;
        self.skip_quiescent = skip_quiescent;
        self.t_limit = t_limit;
        // (cost estimates of another chunking are dropped: the rebalance waits for new ones)
        self.chunk_cost = if chunk_cost.len() + 1 == self.qp_chunks.len() {
            chunk_cost
        } else {
            heapless::Vec::new()
        };
        self.contact = contact;
        // the fusion groups are rebuilt at the next step, from equal chunk counts
        self.fuse_chunk.clear();
        self.fuse_base.clear();
        if regather {
            // the accelerations of the single-rate impulses: every particle gathered (the
            // fusion slots are rebuilt at the next step)
            self.f_slot.fill(super::qp::GATHERED);
            if self.run_forces(&crate::exec::Serial).is_some() {
                return Err(CheckpointError::Mismatch {
                    what: "accelerations (not finite after the switch to single-rate stepping)",
                });
            }
        }
        Ok(())
    }

    /// Read a multi-rate checkpoint's `HLST` and `QRAT` sections into this single-rate solver
    /// of the same scene: the switch from multi-rate to single-rate stepping
    /// (`shearband resume DIR --time-stepping single`).
    ///
    /// At a synchronised step `n` (every point due: `n mod r_q = 0` for each point's ratio)
    /// every point has just been updated, so the stresses, temperatures and phases are those
    /// of one instant, as a single-rate state's are. Only the points' weighted stresses
    /// differ: a point of ratio `r` wrote `r · wP`, the impulse of its next `r` steps
    /// (`update.rs`). They are divided back by `r` (a power of two: exact), and the caller
    /// gathers the accelerations from them. The last displacement gradients are not needed:
    /// single-rate stepping takes `Ḟ` from the velocities. A checkpoint between two
    /// synchronised steps holds points updated at different steps, which no single-rate state
    /// describes: [`CheckpointError::Mismatch`].
    fn switch_to_single_rate(
        &mut self,
        r: &mut Reader<'_>,
        step: u64,
    ) -> Result<(), CheckpointError> {
        if self.plan.has_maps() {
            return Err(CheckpointError::Mismatch {
                what: "time stepping (a part of a split run cannot switch to single-rate)",
            });
        }
        let dd = self.dim * self.dim;
        let q = self.wq.len();
        r.skip_f64s(b"HLST", dd * q)?;
        let mut bad = false;
        let pw = &mut *self.pw;
        r.u32s_each(b"QRAT", q, &mut |i, ratio| {
            if ratio == 0 || !ratio.is_power_of_two() || !step.is_multiple_of(ratio as u64) {
                bad = true;
            } else if ratio > 1 {
                let s = 1.0 / ratio as f64;
                for v in pw[i * dd..(i + 1) * dd].iter_mut() {
                    *v *= s;
                }
            }
        })?;
        if bad {
            return Err(CheckpointError::Mismatch {
                what: "time stepping (the multi-rate checkpoint is between two synchronised steps; switch at an output step)",
            });
        }
        Ok(())
    }
}
