//! A team of spinning threads: the step's parallel executor.
//!
//! [`Team`] runs a stage's chunks on `n` threads: the calling thread and `n − 1` helpers
//! that live as long as the team. Worker `w` of `W` always takes the same contiguous block
//! of a stage's items, `[w·n/W, (w+1)·n/W)`, so the particles a thread kicks, the points it
//! updates and the forces it reads stay in that core's cache from stage to stage, and no
//! stage waits for a work-stealing split. Between stages the helpers spin for a while (the
//! `spin` budget) before they sleep: on a virtual machine a sleeping vCPU takes tens of
//! microseconds to milliseconds to wake, and a step has two to four stages
//! (`docs/benchmarks.md`, "A spinning team"). This is what OpenMP runtimes do by default
//! (libgomp's `GOMP_SPINCOUNT`) and what MPI does in its waits.
//!
//! Every item runs exactly once, whatever thread runs it, so the results have the bits of
//! [`shearband_core::Serial`] ([`shearband_core::Executor`]).

use shearband_core::Executor;
use std::any::Any;
use std::cell::UnsafeCell;
use std::hint::spin_loop;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// How long a helper spins for the next stage before it sleeps: longer than the serial
/// work between two stages of a step (about 0.5 ms for the 2D plate at 0.5 mm), short
/// enough that output steps and the end of a run do not burn a core for long.
pub const DEFAULT_SPIN: Duration = Duration::from_millis(5);

/// One published stage: a type-erased pointer to the caller's [`Frame`] and the function
/// that runs worker `w`'s block of it.
#[derive(Clone, Copy)]
struct Job {
    frame: *const (),
    run: unsafe fn(*const (), usize),
}

struct Shared {
    workers: usize,
    spin: Duration,
    /// Incremented by the caller for every stage it publishes.
    epoch: AtomicU64,
    /// The current stage; written by the caller only while no helper runs one.
    job: UnsafeCell<Job>,
    /// Helpers that have not finished the current stage.
    pending: AtomicUsize,
    /// The first panic of a helper's block in this stage (re-raised in the caller).
    panicked: Mutex<Option<Box<dyn Any + Send>>>,
    /// A caller is running a stage: a second call (from inside a block, or from another
    /// thread sharing the team) runs its items serially instead.
    busy: AtomicBool,
    stop: AtomicBool,
    /// Per helper: it may be parked (the caller unparks it after publishing).
    sleeping: Vec<AtomicBool>,
}

// SAFETY: `job` is written only by the one caller holding `busy`, before it publishes a
// stage (the `epoch` increment, which the helpers read with acquire ordering before reading
// `job`) and while `pending` is zero (no helper reads it then); the rest is atomic or locked.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// What a stage hands the helpers: the items and the function, alive until every helper
/// has finished (the caller waits for that before returning).
struct Frame<'a, T> {
    items: *mut T,
    n: usize,
    workers: usize,
    f: &'a (dyn Fn(&mut T) + Sync),
}

/// Run worker `w`'s block of the frame at `p`.
///
/// # Safety
/// `p` points to a live `Frame<T>`, and no other worker runs block `w` of it.
unsafe fn run_block<T>(p: *const (), w: usize) {
    // SAFETY: as the caller promises
    let fr = unsafe { &*(p as *const Frame<'_, T>) };
    let (a, b) = (
        block_start(fr.n, fr.workers, w),
        block_start(fr.n, fr.workers, w + 1),
    );
    for i in a..b {
        // SAFETY: blocks of different workers are disjoint, `i < n`, and `T: Send`
        (fr.f)(unsafe { &mut *fr.items.add(i) });
    }
}

/// Where worker `w` of `workers` starts in `n` items: `⌊w·n/W⌋`, without overflow.
fn block_start(n: usize, workers: usize, w: usize) -> usize {
    let (q, r) = (n / workers, n % workers);
    w * q + (w * r) / workers
}

/// A team of `n` threads (the caller and `n − 1` helpers); see the module docs.
pub struct Team {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
}

impl Team {
    /// A team of `n` threads (at least 1) whose helpers spin [`DEFAULT_SPIN`] between stages.
    pub fn new(n: usize) -> Team {
        Team::with_spin(n, DEFAULT_SPIN)
    }

    /// As [`Team::new`], with the helpers' spin budget.
    pub fn with_spin(n: usize, spin: Duration) -> Team {
        let n = n.max(1);
        let shared = Arc::new(Shared {
            workers: n,
            spin,
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(Job {
                frame: core::ptr::null(),
                run: run_block::<()>,
            }),
            pending: AtomicUsize::new(0),
            panicked: Mutex::new(None),
            busy: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            sleeping: (1..n).map(|_| AtomicBool::new(false)).collect(),
        });
        let mut helpers = Vec::with_capacity(n - 1);
        for w in 1..n {
            let s = shared.clone();
            match thread::Builder::new()
                .name(format!("shearband-{w}"))
                .spawn(move || helper(&s, w))
            {
                Ok(h) => helpers.push(h),
                Err(_) => {
                    // the system will not give us the threads: stop those started and run
                    // on the calling thread alone (same bits; `workers()` says 1)
                    let mut t = Team { shared, helpers };
                    t.shutdown();
                    return Team::with_spin(1, spin);
                }
            }
        }
        Team { shared, helpers }
    }

    fn shutdown(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for h in &self.helpers {
            h.thread().unpark();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }

    fn run<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        let s = &*self.shared;
        let n = items.len();
        if s.workers == 1
            || n <= 1
            || s.busy
                .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
                .is_err()
        {
            for it in items.iter_mut() {
                f(it);
            }
            return;
        }
        let frame = Frame {
            items: items.as_mut_ptr(),
            n,
            workers: s.workers,
            f,
        };
        // SAFETY: no helper runs a stage now (`pending` is zero: the last call waited)
        unsafe {
            *s.job.get() = Job {
                frame: &frame as *const Frame<'_, T> as *const (),
                run: run_block::<T>,
            };
        }
        s.pending.store(s.workers - 1, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        for (k, h) in self.helpers.iter().enumerate() {
            if s.sleeping[k].load(Ordering::SeqCst) {
                h.thread().unpark();
            }
        }
        // SAFETY: `frame` is alive, block 0 is the caller's
        let mine = catch_unwind(AssertUnwindSafe(|| unsafe {
            run_block::<T>(&frame as *const Frame<'_, T> as *const (), 0)
        }));
        // the frame must outlive every helper's block, whatever happened to ours
        let mut spins = 0u32;
        while s.pending.load(Ordering::Acquire) != 0 {
            spin_loop();
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                thread::yield_now();
            }
        }
        let theirs = s.panicked.lock().map(|mut p| p.take()).unwrap_or(None);
        s.busy.store(false, Ordering::Release);
        if let Err(p) = mine {
            resume_unwind(p);
        }
        if let Some(p) = theirs {
            resume_unwind(p);
        }
    }
}

/// A helper's life: wait for a stage (spinning, then parked), run its block, report.
fn helper(s: &Shared, w: usize) {
    let mut seen = 0u64;
    loop {
        let mut since = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if s.stop.load(Ordering::Acquire) {
                return;
            }
            spin_loop();
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(1024) {
                continue;
            }
            // let another thread on this core run (more threads than cores)
            thread::yield_now();
            if since.elapsed() >= s.spin {
                // announce, then look once more: either this sees the new epoch or the
                // caller sees the flag and unparks (both sides use SeqCst)
                s.sleeping[w - 1].store(true, Ordering::SeqCst);
                if s.epoch.load(Ordering::SeqCst) == seen && !s.stop.load(Ordering::SeqCst) {
                    thread::park();
                }
                s.sleeping[w - 1].store(false, Ordering::SeqCst);
                since = Instant::now();
            }
        }
        // SAFETY: the caller wrote `job` before the epoch we acquired and keeps its frame
        // alive until `pending` reaches zero; block `w` is ours alone
        let job = unsafe { *s.job.get() };
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| unsafe { (job.run)(job.frame, w) })) {
            // hand the payload to the caller (dropping it here could itself panic and kill
            // this helper before it reports); the first one wins
            let later = match s.panicked.lock() {
                Ok(mut slot) if slot.is_none() => {
                    *slot = Some(p);
                    None
                }
                _ => Some(p),
            };
            let _ = catch_unwind(AssertUnwindSafe(move || drop(later)));
        }
        s.pending.fetch_sub(1, Ordering::Release);
    }
}

impl Executor for Team {
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        self.run(items, f);
    }

    fn workers(&self) -> usize {
        self.shared.workers
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shutdown();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_runs_once_in_its_block() {
        for n in 1..5 {
            let team = Team::with_spin(n, Duration::from_micros(50));
            for len in [0usize, 1, 2, 3, 7, 64] {
                let mut items: Vec<(u32, Option<thread::ThreadId>)> = vec![(0, None); len];
                team.for_each(&mut items, &|it: &mut (u32, Option<thread::ThreadId>)| {
                    it.0 += 1;
                    it.1 = Some(thread::current().id());
                });
                assert!(items.iter().all(|&(c, _)| c == 1), "n {n} len {len}");
                if len <= 1 {
                    continue;
                }
                // worker w's block is [w·len/n, (w+1)·len/n), on one thread; block 0 on
                // the caller's, the others each on a different helper
                let mut seen = Vec::new();
                for w in 0..n {
                    let (a, b) = (w * len / n, (w + 1) * len / n);
                    if a == b {
                        continue;
                    }
                    let id = items[a].1.unwrap();
                    assert!(
                        items[a..b].iter().all(|it| it.1 == Some(id)),
                        "n {n} len {len}"
                    );
                    assert_eq!(
                        w == 0,
                        id == thread::current().id(),
                        "n {n} len {len} w {w}"
                    );
                    assert!(
                        !seen.contains(&id),
                        "n {n} len {len}: one thread, two blocks"
                    );
                    seen.push(id);
                }
            }
            // after the helpers have gone to sleep
            thread::sleep(Duration::from_millis(2));
            let mut items = vec![0u32; 9];
            team.for_each(&mut items, &|c: &mut u32| *c += 1);
            assert!(items.iter().all(|&c| c == 1));
        }
    }

    #[test]
    fn nested_and_concurrent_calls_run_serially_and_correctly() {
        let team = Team::with_spin(3, Duration::from_micros(200));
        // a stage started from inside a block (the caller's and a helper's)
        let mut outer = vec![[0u32; 4]; 6];
        team.for_each(&mut outer, &|row: &mut [u32; 4]| {
            team.for_each(&mut row[..], &|c: &mut u32| *c += 1);
        });
        assert!(outer.iter().flatten().all(|&c| c == 1));
        // two threads sharing the team
        thread::scope(|sc| {
            for _ in 0..2 {
                sc.spawn(|| {
                    for _ in 0..2000 {
                        let mut items = vec![0u32; 17];
                        team.for_each(&mut items, &|c: &mut u32| *c += 1);
                        assert!(items.iter().all(|&c| c == 1));
                    }
                });
            }
        });
    }

    #[test]
    fn block_starts_split_evenly_without_overflow() {
        for (n, w) in [
            (10usize, 3usize),
            (7, 4),
            (3, 8),
            (usize::MAX, 2),
            (usize::MAX, 7),
        ] {
            assert_eq!(block_start(n, w, 0), 0);
            assert_eq!(block_start(n, w, w), n);
            for k in 0..w {
                let (a, b) = (block_start(n, w, k), block_start(n, w, k + 1));
                assert!(
                    a <= b && b - a >= n / w && b - a <= n / w + 1,
                    "{n} {w} {k}"
                );
                if n < 1 << 32 {
                    assert_eq!(a, k * n / w);
                }
            }
        }
    }

    #[test]
    fn a_panicking_block_panics_the_caller_and_the_team_goes_on() {
        let team = Team::new(2);
        // only the helper's block (items 2 and 3) panics: its own message reaches the caller
        let mut items = vec![1u32, 1, 0, 0];
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.for_each(&mut items, &|c: &mut u32| {
                if *c == 0 {
                    panic!("boom");
                }
            })
        }));
        let msg = r.unwrap_err();
        assert_eq!(msg.downcast_ref::<&str>(), Some(&"boom"));
        // both blocks panic: the caller's payload wins, and nothing is left for the next stage
        let mut items = vec![0u32; 4];
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.for_each(&mut items, &|c: &mut u32| {
                if *c == 0 {
                    panic!("boom");
                }
            })
        }));
        assert!(r.is_err());
        let mut items = vec![1u32; 4];
        team.for_each(&mut items, &|c: &mut u32| *c += 1);
        assert!(items.iter().all(|&c| c == 2));
    }
}
