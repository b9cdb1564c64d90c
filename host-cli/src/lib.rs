#![allow(clippy::needless_range_loop)]
//! Host-side helpers shared by the CLI, the tests and the benchmarks: owned storage for a
//! scene, the executors (a spinning [`Team`] for runs, rayon for comparison), and the analysis
//! of runs.
//!
//! The rooms by role (the CLI itself, one module per command, is in `src/cmd/` of the
//! `shearband` binary):
//!
//! - [`records`]: what a run hands its outputs (an output step's [`records::Record`], how a
//!   run stopped, its summary; [`records::fields`]: per-particle fields);
//! - [`plot`]: the figures (SVG charts, PNG maps), from records;
//! - [`outputs`]: what a run writes (CSV, VTU, JSON, the MCAP log in [`outputs::log`]) from
//!   records, never naming the run loops; [`outputs::guard`] keeps the disk reserve,
//!   [`outputs::state`] says where the outputs stood at a checkpoint;
//! - [`run`]: a single-process run's loop (the core's `Drive` schedules it), its checkpoints
//!   ([`run::checkpoint`]) and the step's thread team ([`run::team`], [`Team`]; [`Rayon`] for
//!   comparison);
//! - [`dist`]: split runs, the plate in parts over a [`dist::Comm`] (threads or MPI);
//! - [`studies`]: what runs many cases or reads finished ones (sweeps, the classifier,
//!   profiles, benchmarks, the plane-wave analysis, the CSV reader);
//! - [`case`]: case files (TOML) and units.
//!
//! Each room depends only on those above it in this list (and on `case`);
//! `python3 tools/imports.py` fails on an import cycle.

pub mod case;
pub mod dist;
pub mod outputs;
pub mod plot;
pub mod records;
pub mod run;
pub mod studies;

pub use run::team::Team;

use shearband_core::{Executor, Plan, Scene};

/// Owned arenas sized for one scene (zeroed allocations: untouched pages cost no memory).
pub struct Buffers {
    /// The `f64` arena.
    pub f64s: Vec<f64>,
    /// The `u32` arena.
    pub u32s: Vec<u32>,
    /// The plan they were sized by.
    pub plan: Plan,
}

impl Buffers {
    /// Allocate what `scene` needs.
    pub fn for_scene(scene: &Scene) -> Buffers {
        Self::for_plan(Plan::new(scene))
    }

    /// Allocate what `plan` (already counted for the scene) says.
    pub fn for_plan(plan: Plan) -> Buffers {
        Buffers {
            f64s: vec![0.0; plan.f64_words()],
            u32s: vec![0; plan.u32_words()],
            plan,
        }
    }
}

/// Runs chunks on a rayon pool; identical bits to [`shearband_core::Serial`].
pub struct Rayon<'p> {
    /// The pool.
    pub pool: &'p rayon::ThreadPool,
}

impl Executor for Rayon<'_> {
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        use rayon::prelude::*;
        self.pool.install(|| items.par_iter_mut().for_each(f));
    }

    fn workers(&self) -> usize {
        self.pool.current_num_threads()
    }
}

/// A rayon pool with `n` threads.
pub fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n.max(1))
        .build()
        .expect("thread pool")
}
