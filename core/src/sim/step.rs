//! The step driver: one explicit step as the stages the module doc lists, with the split
//! run's agreement after each stage that can fail.

use super::{PathCounts, Sim};
use crate::error::{Quantity, StepError};
use crate::exec::Executor;

impl Sim<'_> {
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
        self.step_split(exec, agree, &mut |_, _| {})
    }

    /// [`Sim::step_agreed`] for a part of a split run with the regularised band: `share(sums,
    /// width)` receives the averaging cells' sums (`width` words a cell, in the order of
    /// [`Sim::nonlocal_sites`]) and must overwrite those of every cell the part keeps but does
    /// not compute with its owner's; it is called once or twice per step on every part
    /// (twice with cleavage with a length), the same number of times on each.
    pub fn step_split<E: Executor>(
        &mut self,
        exec: &E,
        agree: &mut dyn FnMut(Option<StepError>) -> Option<StepError>,
        share: &mut dyn FnMut(&mut [f64], usize),
    ) -> Result<(), StepError> {
        if self.step == 0 && self.energy_tol > 0.0 && !self.plan.has_maps() {
            let e = self.energy();
            self.start_energy_check(&e);
        }
        // what the last step reported does not carry into this one, whatever stage it ends at
        self.paths = PathCounts::default();
        self.fluid_ratio = 0.0;
        if let Some(e) = agree(self.kick(exec)) {
            return Err(e);
        }
        self.drift(exec);
        self.nonlocal_stage(exec, share);
        let t_new = self.time + self.dt;
        if let Some(e) = agree(self.point_stage(exec, t_new)) {
            return Err(e);
        }
        if let Some(e) = agree(self.forces(exec)) {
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

    /// The error report of a stage of the step being taken.
    pub(super) fn fail(
        &self,
        quantity: Quantity,
        index: u32,
        at: [f64; 3],
        value: f64,
    ) -> StepError {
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
