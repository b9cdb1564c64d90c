#![allow(clippy::needless_range_loop)]
//! Host-side helpers shared by the CLI, the tests and the benchmarks: owned storage for a
//! scene, the executors (a spinning [`Team`] for runs, rayon for comparison), and the analysis
//! of runs.
//!
//! The modules by role (the CLI itself, one module per command, is in `src/cmd/` of the
//! `shearband` binary):
//!
//! - step loops: [`run`] (one process), [`dist`] (split into parts over a [`dist::Comm`]);
//! - what they hand the outputs: [`report`] (the output step's [`report::Record`], how a run
//!   stopped, its summary) and [`fields`] (per-particle snapshot fields);
//! - outputs: [`output`] (CSV, VTU, JSON, plots), [`mcaplog`], [`plot`], [`guard`] (the disk
//!   reserve). They read records and summaries and never name the step loops;
//! - drivers and readers: [`sweep`], [`classify`], [`profile`], [`bench`](mod@bench), [`analysis`],
//!   [`case`] (case files), [`table`], [`units`];
//! - executors: [`team`], [`Rayon`].

pub mod analysis;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod classify;
pub mod dist;
pub mod fields;
pub mod guard;
pub mod mcaplog;
pub mod output;
pub mod plot;
pub mod profile;
pub mod report;
pub mod run;
pub mod summary_file;
pub mod sweep;
pub mod table;
pub mod team;
pub mod units;

pub use team::Team;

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
