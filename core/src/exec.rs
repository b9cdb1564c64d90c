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

    /// Whether the items run one after another in order on the calling thread; a serial
    /// step may then fuse stages (the same bits, less memory traffic).
    fn is_serial(&self) -> bool {
        false
    }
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

    fn is_serial(&self) -> bool {
        true
    }
}

/// Gauss points per chunk (rounded up to a whole background cell).
pub const QP_CHUNK: usize = 2048;
/// Particles per chunk.
pub const PARTICLE_CHUNK: usize = 1024;
/// Most chunks a stage creates; larger scenes get proportionally larger chunks.
pub const MAX_CHUNKS: usize = 256;
