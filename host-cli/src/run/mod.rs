//! Running a case: the step loop with output steps, histories, the band tracker, the
//! progress line and the end-of-run summary.

pub mod checkpoint;
pub mod team;

use crate::outputs::Outputs;
use crate::records::Record;
use crate::run::checkpoint::{Checkpoint, Ended, Ident, LoopState};
use crate::{Buffers, Team};
use shearband_core::{
    BandTracker, BuildError, Cadence, Drive, Due, Event, Scene, Sim, TrackParams,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use crate::records::{FluidStats, Stop, Summary};

/// Options of a run that are not part of the case.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads of the step's team (1: every stage on the calling thread).
    pub threads: usize,
    /// Print a progress line to stderr.
    pub progress: bool,
    /// Tracker settings.
    pub track: TrackParams,
    /// End the run at the output step where the outcome is decided.
    pub stop_when_decided: bool,
    /// Checkpoints (a single-process run with an output directory; `None`: none).
    pub checkpoint: Option<CheckpointOptions>,
}

impl RunOptions {
    /// The schedule's settings of these options ([`Drive`]).
    pub fn cadence(&self) -> Cadence {
        let c = self.checkpoint.as_ref();
        Cadence {
            checkpoint_every: c.and_then(|c| c.every).unwrap_or(f64::INFINITY),
            stop_at: c.and_then(|c| c.stop_at).unwrap_or(f64::INFINITY),
            stop_when_decided: self.stop_when_decided,
            ..Cadence::default()
        }
    }

    /// The step loop's state at the start of a new run: the first output at t = 0, the first
    /// checkpoint one interval in (none without `every`).
    pub fn first_loop_state(&self) -> LoopState {
        LoopState {
            next_checkpoint: self
                .checkpoint
                .as_ref()
                .and_then(|c| c.every)
                .unwrap_or(f64::INFINITY),
            ..Default::default()
        }
    }
}

/// When and where a run writes its checkpoints (`crate::run::checkpoint`).
#[derive(Clone, Debug)]
pub struct CheckpointOptions {
    /// The run directory (the checkpoint is `checkpoint.sbc` in it).
    pub dir: PathBuf,
    /// Write one at the first output step at or after every this many seconds of simulated
    /// time (`None`: only when interrupted or stopped by `stop_at`).
    pub every: Option<f64>,
    /// Stop (as an interruption, after writing a checkpoint) once the simulated time
    /// reaches this (s).
    pub stop_at: Option<f64>,
    /// The run's identity, saved in every checkpoint.
    pub ident: Ident,
    /// Keep a final checkpoint when the run ends (finished or decided), marked as ended,
    /// instead of removing the checkpoint: what a resumed sweep reads a finished run from.
    pub keep_final: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            progress: false,
            track: TrackParams::default(),
            stop_when_decided: false,
            checkpoint: None,
        }
    }
}

/// Set by the Ctrl-C handler; checked between steps.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Run the checked `scene`, feeding output steps to `out`. Output failures stop the run with
/// the error; what was written stays valid (the caller finishes the outputs).
pub fn run(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    out: &mut Outputs,
) -> Result<Summary, String> {
    run_from(case, scene, opts, Some(out), None).map(|r| r.0)
}

/// The outputs of a resumed run, opened once its solver is restored.
pub type OpenOutputs<'o> = dyn FnMut(&Sim<'_>) -> std::io::Result<Outputs> + 'o;

/// Build the solver of `scene`, restore the state of checkpoint `ck` into it and run on from there. The
/// checkpoint must be of this case (the caller checks its case hash). The outputs are
/// opened by `open` (with [`Outputs::resume`]) only once the restore has succeeded: a
/// checkpoint that cannot be restored is refused before anything in the run directory
/// changes. The summary and the outputs.
pub fn resume(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    ck: &Checkpoint,
    open: &mut OpenOutputs<'_>,
) -> Result<(Summary, Outputs), String> {
    let (s, out) = run_from(case, scene, opts, None, Some((ck, open)))?;
    Ok((s, out.ok_or("the checkpoint is of a run that ended")?))
}

/// The summary of a run that ended, from its final checkpoint (see
/// [`CheckpointOptions::keep_final`]): the solver is built and restored, not stepped, and no
/// output is written.
pub fn ended_summary(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    ck: &Checkpoint,
) -> Result<Summary, String> {
    if ck.looped.ended.is_none() {
        return Err("the checkpoint is of a run that has not ended".into());
    }
    let mut open = |_: &Sim<'_>| Err(std::io::Error::other("an ended run opens no outputs"));
    run_from(case, scene, opts, None, Some((ck, &mut open))).map(|r| r.0)
}

fn run_from(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    given: Option<&mut Outputs>,
    ck: Option<(&Checkpoint, &mut OpenOutputs<'_>)>,
) -> Result<(Summary, Option<Outputs>), String> {
    let velocity = scene.spec().impact_velocity();
    if let Some(w) = crate::records::length_warning(&scene) {
        eprintln!("warning: {w}");
    }
    let t_setup = Instant::now();
    let mut buf = Buffers::for_plan(plan_within_memory(&scene)?);
    let bytes = buf.plan.bytes();
    let mut sim = Sim::with_plan(scene, buf.plan, &mut buf.f64s, &mut buf.u32s)
        .map_err(|e: BuildError| format!("set-up failed: {e}"))?;
    let setup_wall = t_setup.elapsed().as_secs_f64();
    let mut tracker = BandTracker::new(&sim, opts.track);
    let ex = Team::new(opts.threads);
    let mut opened = None;
    let (out, start) = match (given, ck) {
        (_, Some((ck, open))) => {
            ck.restore(&mut sim, &mut tracker)
                .map_err(|e| format!("invalid case: the checkpoint cannot be restored: {e}"))?;
            if let Some(e) = ck.looped.ended {
                let stop = if e.decided {
                    Stop::Decided
                } else {
                    Stop::Finished
                };
                let (l, digest) = (&ck.looped, sim.digest());
                // (the final checkpoint holds the tracker before its closing classification)
                tracker.finish();
                let mut s = summary(case, velocity, &sim, tracker, stop, l.worst, l.fluid);
                (s.wall, s.setup_wall, s.bytes, s.digest) =
                    (e.wall, e.setup_wall, bytes, Some(digest));
                return Ok((s, None));
            }
            let out = opened.insert(open(&sim).map_err(|e| format!("output: {e}"))?);
            (out, ck.looped.clone())
        }
        (Some(out), None) => {
            out.begin(case, &sim).map_err(|e| format!("output: {e}"))?;
            (out, opts.first_loop_state())
        }
        (None, None) => return Err("no outputs".into()),
    };
    let t0 = Instant::now();
    let steps_before = sim.steps();
    let mut events = Vec::new();
    let (stop, last) = step_loop(
        &mut sim,
        &mut tracker,
        out,
        &ex,
        opts,
        &mut events,
        t0,
        start,
    )?;
    // (the digest before draining: it hashes the events not yet drained, as a split run's does)
    let digest = sim.digest();
    // ... but the events of the good steps since the last output are kept and tracked
    if matches!(stop, Stop::Failed(_)) {
        take_events(&mut sim, &mut tracker, &mut events);
        out.record_events(&events)
            .map_err(|e| format!("output: {e}"))?;
        events.clear();
    }
    // a run that ended keeps its final state, as it stood before the tracker and the outputs
    // were closed, when asked to (a sweep's run, `run --keep-checkpoint`): what a resumed
    // sweep reads its result from, and what `resume --end` extends
    let ended = matches!(stop, Stop::Finished | Stop::Decided);
    let keep = opts.checkpoint.as_ref().filter(|c| c.keep_final && ended);
    let before = match keep {
        Some(_) => Some((
            tracker.clone(),
            out.state().map_err(|e| format!("output: {e}"))?,
        )),
        None => None,
    };
    tracker.finish();
    let (worst, fluid) = (last.worst, last.fluid);
    let mut s = summary(case, velocity, &sim, tracker, stop, worst, fluid);
    s.steps_before = steps_before;
    (s.wall, s.setup_wall, s.bytes, s.digest) =
        (t0.elapsed().as_secs_f64(), setup_wall, bytes, Some(digest));
    out.finish(&s).map_err(|e| format!("output: {e}"))?;
    if let (Some(c), Some((tr, o))) = (keep, before) {
        let st = LoopState {
            next_checkpoint: f64::INFINITY,
            ended: Some(Ended {
                decided: s.stop == Stop::Decided,
                wall: s.wall,
                setup_wall,
            }),
            ..last
        };
        crate::run::checkpoint::write(&c.dir, (0, 1), &c.ident, &st, &o, &sim, &tr)
            .map_err(|e| format!("output: checkpoint: {e}"))?;
    } else if let (Some(c), true) = (&opts.checkpoint, ended) {
        // a run that ended has nothing left to resume (an interrupted or failed one keeps its
        // last good checkpoint)
        let _ = std::fs::remove_file(c.dir.join(crate::run::checkpoint::FILE));
    }
    Ok((s, opened))
}

/// The summary of `sim` and `band` as they stand (the wall times, storage and digest are
/// the caller's to fill in; a split run replaces the sizes and sums with the whole run's).
pub(crate) fn summary(
    case: &str,
    velocity: f64,
    sim: &Sim<'_>,
    band: BandTracker,
    stop: Stop,
    worst: f64,
    fluid: FluidStats,
) -> Summary {
    Summary {
        case: case.to_string(),
        dim: sim.dim(),
        velocity,
        stop,
        particles: sim.particles(),
        qpoints: sim.qpoints(),
        steps: sim.steps(),
        steps_before: 0,
        dt: sim.dt(),
        time: sim.time(),
        wall: 0.0,
        setup_wall: 0.0,
        energy: sim.energy(),
        worst_balance: worst,
        bytes: 0,
        events_dropped: sim.events_dropped(),
        band,
        digest: None,
        dist: None,
        fluid,
        contact: crate::records::ContactSummary::of(sim),
        band_width: sim.material().band_width,
        band_length: sim.material().band_length,
        band_length_over_h: crate::records::length_over_h(sim.scene()),
        nonlocal_m: sim.material().nonlocal_m,
        sigma_cr_nl: sim.material().sigma_cr_nl,
        step_ratio: sim.sync_steps(),
        multi_rate: sim.scene().spec().time_stepping == shearband_core::TimeStepping::Multi,
    }
}

/// Step `sim` to the end time, with an output step at t = 0, every output interval and at
/// the end (and one more for an interrupted run): how it stopped, the worst energy balance
/// of the output steps, and the band fluid's step ratio over the steps. `t0` is when
/// stepping started (for the progress line); `events` is the output steps' event buffer.
#[allow(clippy::too_many_arguments)]
fn step_loop(
    sim: &mut Sim<'_>,
    tracker: &mut BandTracker,
    out: &mut Outputs,
    ex: &Team,
    opts: &RunOptions,
    events: &mut Vec<Event>,
    t0: Instant,
    start: LoopState,
) -> Result<(Stop, LoopState), String> {
    let end = sim.scene().spec().end_time;
    let mut st = start;
    let mut last_print = Instant::now();
    let steps0 = sim.steps();
    let ck = opts.checkpoint.as_ref();
    let mut drive = Drive::resume(sim, opts.cadence(), st.next_out, st.next_checkpoint);
    let stop = loop {
        let due = drive.next(sim, tracker.settled());
        (st.next_out, st.next_checkpoint) = (drive.next_out, drive.next_checkpoint);
        match due {
            Due::Output => {
                match output_step(sim, tracker, out, events) {
                    Ok(w) => st.worst = st.worst.max(w),
                    // a write that failed after the disk filled up: stop and close what can be
                    Err(_) if out.disk_full() => break Stop::DiskFull,
                    Err(e) => return Err(e),
                }
                if out.disk_full() {
                    break Stop::DiskFull;
                }
            }
            Due::Decided => break Stop::Decided,
            // a periodic checkpoint, at an output step (the events just drained)
            Due::Checkpoint => {
                if let Some(c) = ck {
                    checkpoint(c, &st, sim, tracker, out, opts.progress);
                }
            }
            Due::Finished => break Stop::Finished,
            Due::Halt => {
                if let Some(c) = ck {
                    checkpoint(c, &st, sim, tracker, out, opts.progress);
                }
                break Stop::Interrupted;
            }
            Due::Step => {
                if INTERRUPTED.load(Ordering::Relaxed) {
                    // (before the interrupted run's extra output step: a resumed run goes on
                    // as if there had been none)
                    if let Some(c) = ck {
                        checkpoint(c, &st, sim, tracker, out, opts.progress);
                    }
                    break Stop::Interrupted;
                }
                // (a team of one thread runs every stage on this one, as `Sim::step` does)
                let r = sim.step_with(ex);
                // the failing step's ratio too: it is the one a runaway is read from
                st.fluid.add(sim);
                if let Err(e) = r {
                    break Stop::Failed(e);
                }
                if opts.progress && last_print.elapsed().as_secs_f64() > 0.5 {
                    last_print = Instant::now();
                    progress(sim, tracker, end, t0, steps0);
                }
            }
        }
    };
    if opts.progress {
        eprintln!();
    }
    // final record for interrupted runs too (not when the disk is full: that one was just
    // written; not for a failed step, whose state holds the non-finite values it failed on:
    // the outputs end at the last output step before it, as the report says)
    if matches!(stop, Stop::Interrupted) {
        output_step(sim, tracker, out, events)?;
    }
    Ok((stop, st))
}

/// One output step: drain events into the tracker, track the band, record everything. The
/// step's |energy balance| / external work.
fn output_step(
    sim: &mut Sim<'_>,
    tracker: &mut BandTracker,
    out: &mut Outputs,
    events: &mut Vec<Event>,
) -> Result<f64, String> {
    shearband_core::drive::feed(sim, tracker, |e| events.push(*e));
    let e = sim.energy();
    out.record(&Record::of(sim, tracker, events, e))
        .map_err(|e| format!("output: {e}"))?;
    events.clear();
    Ok(if e.external.abs() > 0.0 {
        e.balance().abs() / e.external.abs()
    } else {
        0.0
    })
}

/// Write a checkpoint of the run as it stands (`st` is the loop's state after this point).
/// A checkpoint that cannot be written is reported and the run goes on: the previous one
/// stays in place.
fn checkpoint(
    c: &CheckpointOptions,
    st: &LoopState,
    sim: &Sim<'_>,
    tracker: &BandTracker,
    out: &mut Outputs,
    progress: bool,
) {
    let r = out.state().and_then(|o| {
        crate::run::checkpoint::write(&c.dir, (0, 1), &c.ident, st, &o, sim, tracker)
    });
    match r {
        Ok((bytes, secs)) if progress => eprint!(
            "\r  checkpoint at t = {:.2} us: {:.1} MB in {:.2} s{:30}\n",
            sim.time() * 1e6,
            bytes as f64 / 1e6,
            secs,
            ""
        ),
        Ok(_) => {}
        Err(e) => eprintln!(
            "\nwarning: the checkpoint at t = {:.2} us was not written ({e}); the previous one stays",
            sim.time() * 1e6
        ),
    }
}

/// The progress line on stderr (overwritten in place); `steps0` is the step count when
/// this process started stepping (a resumed run's rate counts its own steps).
fn progress(sim: &Sim<'_>, tracker: &BandTracker, end: f64, t0: Instant, steps0: u64) {
    let el = t0.elapsed().as_secs_f64();
    let rate = (sim.steps() - steps0) as f64 / el;
    let left = ((end - sim.time()) / sim.dt()).max(0.0) / rate;
    eprint!(
        "\r  t = {:7.2} us / {:.1} us  {:6.0} steps/s  ETA {:5.0} s  band {:5.1} mm  {:11}",
        sim.time() * 1e6,
        end * 1e6,
        rate,
        left,
        tracker.length * 1e3,
        tracker.outcome.name()
    );
}

/// Drain the sim's events into `events` and hand them to the tracker.
fn take_events(sim: &mut Sim<'_>, tracker: &mut BandTracker, events: &mut Vec<Event>) {
    sim.drain_events(|e| events.push(e));
    for e in events.iter() {
        tracker.on_event(e);
    }
}

/// The storage plan of `scene`, or an error if the solver would need more than 90 % of the
/// memory available here. A quick estimate from the lattice size comes first, so a huge case
/// is refused without counting its exact plan (which would take long): ~2.4 kB per particle
/// in 2D and ~20 kB in 3D (docs/benchmarks.md).
pub fn plan_within_memory(scene: &Scene) -> Result<shearband_core::Plan, String> {
    let too_much = |need: u64, avail: u64| {
        format!(
            "invalid case: the spacing is too fine for this machine: the solver needs {:.2} GiB, {:.2} GiB are available (coarsen the spacing, or refine only a strip: --refine for the presets, [[refine]] in a case file)",
            need as f64 / (1u64 << 30) as f64,
            avail as f64 / (1u64 << 30) as f64
        )
    };
    let avail = available_memory();
    if let Some(avail) = avail {
        let estimate = storage_estimate(scene);
        if estimate > avail / 10 * 9 {
            return Err(too_much(estimate, avail));
        }
    }
    let plan = shearband_core::Plan::new(scene);
    match avail {
        Some(avail) if plan.bytes() as u64 > avail / 10 * 9 => {
            Err(too_much(plan.bytes() as u64, avail))
        }
        _ => Ok(plan),
    }
}

/// The solver's storage for `scene` estimated from its lattice size alone (bytes): ~2.4 kB
/// per site in 2D and ~20 kB in 3D (docs/benchmarks.md); the exact count is
/// [`shearband_core::Plan::bytes`].
pub fn storage_estimate(scene: &Scene) -> u64 {
    let per_site = if scene.dim() == 3 { 20_000u64 } else { 2_400 };
    scene.sites() as u64 * per_site
}

/// `MemAvailable` from `/proc/meminfo` (bytes), where the system reports it.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
