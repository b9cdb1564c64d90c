//! Surviving a full disk: a reserve file held in the output directory, released the first
//! time a write fails for lack of space, so the run can stop cleanly and still finish its
//! MCAP log (summary and footer), flush its CSV histories and write its JSON summary.
//!
//! Every output file is written through a [`Guarded`] writer. When the filesystem reports
//! `StorageFull` (or an exhausted quota) the guard raises [`DiskGuard::tripped`], which the
//! run loop checks after each output step. A closing writer (log, histories, summary) also
//! gets the reserve deleted and its failed call retried once, so its record is not left
//! half-written; a bulky writer (snapshot, image) just fails and its file is dropped, keeping
//! the reserve. After the trip only the small closing writes are made: no more snapshots,
//! plots or MCAP point clouds. The reserve lives in the output directory, so it protects the
//! files there (an `--out` log on another filesystem is not covered).

use std::fs::File;
use std::io::{ErrorKind, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Size of the reserve: room for the closing writes of a long run (MCAP summary section,
/// CSV buffers, summary.json). An MCAP chunk index is ~100 B per 4 MiB chunk and a
/// statistics record ~50 B per channel, so 4 MiB covers runs of terabytes.
pub const RESERVE_BYTES: usize = 4 << 20;

#[derive(Debug, Default)]
struct State {
    tripped: AtomicBool,
    reserve: Mutex<Option<PathBuf>>,
}

/// The shared guard of one run's outputs.
#[derive(Clone, Debug, Default)]
pub struct DiskGuard(Arc<State>);

impl DiskGuard {
    /// Create the reserve file in `dir`. Fails (with the reason) when `dir` has no room for it.
    pub fn new(dir: &Path) -> std::io::Result<DiskGuard> {
        let p = dir.join(".shearband-reserve");
        let res = File::create(&p).and_then(|mut f| {
            // written, not set_len: a sparse file would reserve nothing
            f.write_all(&vec![0u8; RESERVE_BYTES])?;
            f.sync_all()
        });
        if let Err(e) = res {
            let _ = std::fs::remove_file(&p);
            return Err(std::io::Error::new(
                e.kind(),
                format!(
                    "{}: cannot reserve {} MiB for closing the logs: {e}",
                    dir.display(),
                    RESERVE_BYTES >> 20
                ),
            ));
        }
        Ok(DiskGuard(Arc::new(State {
            tripped: AtomicBool::new(false),
            reserve: Mutex::new(Some(p)),
        })))
    }

    /// A guard without a reserve (for outputs that need none): never trips.
    pub fn none() -> DiskGuard {
        DiskGuard::default()
    }

    /// Whether a write has found the disk full.
    pub fn tripped(&self) -> bool {
        self.0.tripped.load(Ordering::SeqCst)
    }

    /// Delete the reserve; returns whether there was one to delete.
    fn release(&self) -> bool {
        let mut r = self.0.reserve.lock().unwrap_or_else(|e| e.into_inner());
        match r.take() {
            Some(p) => {
                let _ = std::fs::remove_file(p);
                true
            }
            None => false,
        }
    }

    /// Called on a failed write: on a full disk (or an exhausted quota), trips; a closing
    /// write (`release`) also deletes the reserve and is told to retry. A bulky write keeps
    /// the reserve for the closing writes.
    fn on_error(&self, e: &std::io::Error, release: bool) -> bool {
        if is_full(e) {
            self.0.tripped.store(true, Ordering::SeqCst);
            release && self.release()
        } else {
            false
        }
    }

    /// Remove the reserve at the end of a run.
    pub fn close(&self) {
        self.release();
    }

    /// Wrap a writer of a file that must be closed properly (log, histories, summary): on a
    /// full disk the reserve is released and the write retried.
    pub fn wrap<W: Write>(&self, w: W) -> Guarded<W> {
        Guarded {
            w,
            guard: self.clone(),
            retry: true,
        }
    }

    /// Wrap a writer of a bulky file that can be dropped (snapshots, images): on a full disk
    /// the guard trips and the error is returned, so the reserve is kept for the log.
    pub fn wrap_bulk<W: Write>(&self, w: W) -> Guarded<W> {
        Guarded {
            w,
            guard: self.clone(),
            retry: false,
        }
    }
}

/// A writer that releases the reserve (and, for closing writes, retries once) when the
/// disk is full.
#[derive(Debug)]
pub struct Guarded<W: Write> {
    w: W,
    guard: DiskGuard,
    retry: bool,
}

impl<W: Write> Write for Guarded<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.w.write(buf) {
            Err(e) if self.guard.on_error(&e, self.retry) => self.w.write(buf),
            r => r,
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.w.flush() {
            Err(e) if self.guard.on_error(&e, self.retry) => self.w.flush(),
            r => r,
        }
    }
}

impl<W: Write + Seek> Seek for Guarded<W> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.w.seek(pos)
    }
}

/// Whether an I/O error means the disk (or the user's quota) is full.
pub fn is_full(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::StorageFull | ErrorKind::QuotaExceeded)
}

/// `File::create` through the guard: a closing file that cannot be created for lack of space
/// gets the reserve and one retry.
pub fn create(guard: &DiskGuard, p: &Path, closing: bool) -> std::io::Result<File> {
    match File::create(p) {
        Err(e) if guard.on_error(&e, closing) => File::create(p),
        r => r,
    }
}

/// `fs::write` through the guard (a closing write when `closing`, else a bulky one).
pub fn write_file(guard: &DiskGuard, p: &Path, bytes: &[u8], closing: bool) -> std::io::Result<()> {
    let f = create(guard, p, closing)?;
    let mut w = if closing {
        guard.wrap(f)
    } else {
        guard.wrap_bulk(f)
    };
    w.write_all(bytes)?;
    w.flush()
}
