//! How the stages' independent chunks are run: serially here, in parallel by a host.
//!
//! A stage splits its arrays into chunks of a size fixed by the scene (never by the thread
//! count) and hands them to an [`Executor`]. Each chunk only writes its own slices and reads
//! shared inputs, and per-chunk partial sums are combined in chunk order afterwards, so any
//! executor that runs every chunk exactly once gives the same bits.

/// Runs `f` once on every item, in any order, possibly concurrently.
pub trait Executor {
    /// Apply `f` to each item.
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync));

    /// How many items can run at once (1 for a serial executor). A stage may group its
    /// chunks by it (the force fusion makes one group per worker, so an executor that says 1
    /// gets one item); the results never depend on it.
    fn workers(&self) -> usize;
}

/// Runs chunks one after another on the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        for it in items.iter_mut() {
            f(it);
        }
    }

    fn workers(&self) -> usize {
        1
    }
}

/// Gauss points per chunk (rounded up to a whole background cell).
pub const QP_CHUNK: usize = 2048;
/// Particles per chunk.
pub const PARTICLE_CHUNK: usize = 1024;
/// Most chunks a stage creates; larger scenes get proportionally larger chunks.
pub const MAX_CHUNKS: usize = 256;
/// Most fusion groups of the force stage (see `Sim::fuse_for`).
pub const MAX_GROUPS: usize = 64;
/// Fusion groups per worker. Each group border leaves a band of particles to the gather
/// (at 0.5 mm in 2D: 8 % of the particles for 2 groups, 19 % for 8), and more groups
/// measured slower on two threads (docs/benchmarks.md). The borders follow the work
/// estimate of `crate::load_balance`; borders from measured group times gained nothing.
pub const GROUPS_PER_WORKER: usize = 1;
