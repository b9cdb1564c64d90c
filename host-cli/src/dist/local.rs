//! Ranks as threads of one process, talking over channels (`--ranks N`, and the tests).

use super::Comm;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::Duration;

/// One rank's end.
pub struct LocalComm {
    rank: usize,
    size: usize,
    to: Vec<Sender<(usize, Vec<f64>)>>,
    from: Receiver<(usize, Vec<f64>)>,
    /// Messages that arrived ahead of the one awaited (per-sender order is kept).
    early: RefCell<Vec<(usize, Vec<f64>)>>,
    /// Per rank: set when its end is dropped (its thread returned or panicked), so a rank
    /// waiting for a message it will never get stops instead of waiting for ever.
    left: Arc<Vec<AtomicBool>>,
    /// The machine's cores (a wait spins only if every rank has one).
    cores: usize,
}

impl Drop for LocalComm {
    fn drop(&mut self) {
        self.left[self.rank].store(true, Ordering::SeqCst);
    }
}

/// `n` connected ranks.
pub fn world(n: usize) -> Vec<LocalComm> {
    let (txs, rxs): (Vec<_>, Vec<_>) = (0..n).map(|_| channel()).unzip();
    let left = Arc::new((0..n).map(|_| AtomicBool::new(false)).collect::<Vec<_>>());
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    rxs.into_iter()
        .enumerate()
        .map(|(rank, from)| LocalComm {
            rank,
            size: n,
            to: txs.clone(),
            from,
            early: RefCell::new(Vec::new()),
            left: left.clone(),
            cores,
        })
        .collect()
}

impl LocalComm {
    fn send(&self, to: usize, v: Vec<f64>) {
        // a closed receiver means that rank has already failed; its error is reported
        let _ = self.to[to].send((self.rank, v));
    }

    fn recv(&self, from: usize) -> Vec<f64> {
        let mut early = self.early.borrow_mut();
        if let Some(k) = early.iter().position(|(f, _)| *f == from) {
            return early.remove(k).1;
        }
        // spin first, as MPI does in its waits (and the step's team between stages): a
        // blocked thread's vCPU can take milliseconds to wake on a virtual machine
        // (not with more ranks than cores: the rank awaited may need this core)
        let t0 = std::time::Instant::now();
        while self.size <= self.cores && t0.elapsed() < crate::run::team::DEFAULT_SPIN {
            for _ in 0..256 {
                match self.from.try_recv() {
                    Ok((f, v)) if f == from => return v,
                    Ok(m) => early.push(m),
                    Err(_) => std::hint::spin_loop(),
                }
            }
            std::thread::yield_now();
        }
        // `from` may leave right after its last send: look once more after seeing it gone
        let mut gone = false;
        loop {
            match self.from.recv_timeout(Duration::from_millis(50)) {
                Ok((f, v)) if f == from => return v,
                Ok(m) => early.push(m),
                Err(RecvTimeoutError::Timeout) if !gone => {
                    gone = self.left[from].load(Ordering::SeqCst);
                }
                // a rank has left while this one waits for it: the run cannot go on (the
                // leaving rank's own error is what the caller reports)
                Err(_) => panic!("rank {from} left the run while rank {} waited", self.rank),
            }
        }
    }
}

impl Comm for LocalComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn local_ranks(&self) -> usize {
        self.size
    }
    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
        for (to, v) in sends {
            self.send(*to, v.to_vec());
        }
        for (from, buf) in recvs.iter_mut() {
            let v = self.recv(*from);
            let n = v.len().min(buf.len());
            buf[..n].copy_from_slice(&v[..n]);
        }
    }
    fn allgather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
        for r in (0..self.size).filter(|&r| r != self.rank) {
            self.send(r, mine.to_vec());
        }
        (0..self.size)
            .map(|r| {
                if r == self.rank {
                    mine.to_vec()
                } else {
                    self.recv(r)
                }
            })
            .collect()
    }
    fn gather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
        if self.rank != 0 {
            self.send(0, mine.to_vec());
            return Vec::new();
        }
        (0..self.size)
            .map(|r| if r == 0 { mine.to_vec() } else { self.recv(r) })
            .collect()
    }
}
