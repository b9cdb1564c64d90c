//! Running a case: the step loop with output steps, histories, the band tracker, the
//! progress line and the end-of-run summary.

use crate::output::Outputs;
use crate::report::Record;
use crate::{Buffers, Team};
use shearband_core::{BandTracker, BuildError, Event, Scene, SceneSpec, Sim, TrackParams};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use crate::report::{FluidStats, Stop, Summary};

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
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            progress: false,
            track: TrackParams::default(),
            stop_when_decided: false,
        }
    }
}

/// Set by the Ctrl-C handler; checked between steps.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Build and run `spec`, feeding output steps to `out`. Output failures stop the run with
/// the error; what was written stays valid (the caller finishes the outputs).
pub fn run(
    case: &str,
    spec: SceneSpec,
    opts: &RunOptions,
    out: &mut Outputs,
) -> Result<Summary, String> {
    let velocity = impact_velocity(&spec);
    let scene = Scene::new_checked(spec).map_err(|e| format!("invalid case: {e}"))?;
    let t_setup = Instant::now();
    let mut buf = Buffers::for_plan(plan_within_memory(&scene)?);
    let bytes = buf.plan.bytes();
    let mut sim = Sim::new(scene, &mut buf.f64s, &mut buf.u32s)
        .map_err(|e: BuildError| format!("set-up failed: {e}"))?;
    let setup_wall = t_setup.elapsed().as_secs_f64();
    let mut tracker = BandTracker::new(&sim, opts.track);
    let ex = Team::new(opts.threads);
    out.begin(case, &sim).map_err(|e| format!("output: {e}"))?;
    let t0 = Instant::now();
    let mut events = Vec::new();
    let (stop, worst, fluid) = step_loop(&mut sim, &mut tracker, out, &ex, opts, &mut events, t0)?;
    // (the digest before draining: it hashes the events not yet drained, as a split run's does)
    let digest = sim.digest();
    // ... but the events of the good steps since the last output are kept and tracked
    if matches!(stop, Stop::Failed(_)) {
        take_events(&mut sim, &mut tracker, &mut events);
        out.record_events(&events)
            .map_err(|e| format!("output: {e}"))?;
        events.clear();
    }
    tracker.finish();
    let wall = t0.elapsed().as_secs_f64();
    let s = Summary {
        case: case.to_string(),
        dim: sim.dim(),
        velocity,
        stop,
        particles: sim.particles(),
        qpoints: sim.qpoints(),
        steps: sim.steps(),
        dt: sim.dt(),
        time: sim.time(),
        wall,
        setup_wall,
        energy: sim.energy(),
        worst_balance: worst,
        bytes,
        events_dropped: sim.events_dropped(),
        band: tracker,
        digest: Some(digest),
        dist: None,
        fluid,
        contact: crate::report::ContactSummary::of(&sim),
    };
    out.finish(&s).map_err(|e| format!("output: {e}"))?;
    Ok(s)
}

/// Step `sim` to the end time, with an output step at t = 0, every output interval and at
/// the end (and one more for an interrupted run): how it stopped, the worst energy balance
/// of the output steps, and the band fluid's step ratio over the steps. `t0` is when
/// stepping started (for the progress line); `events` is the output steps' event buffer.
fn step_loop(
    sim: &mut Sim<'_>,
    tracker: &mut BandTracker,
    out: &mut Outputs,
    ex: &Team,
    opts: &RunOptions,
    events: &mut Vec<Event>,
    t0: Instant,
) -> Result<(Stop, f64, FluidStats), String> {
    let end = sim.scene().spec().end_time;
    let every = sim.scene().spec().output_interval;
    let mut next_out = 0.0;
    let mut worst = 0.0f64;
    let mut last_print = Instant::now();
    let mut fluid = FluidStats::default();
    let stop = loop {
        // output at t = 0, every `every`, and at the end
        if sim.time() + 0.5 * sim.dt() >= next_out || sim.time() >= end - 0.5 * sim.dt() {
            match output_step(sim, tracker, out, events) {
                Ok(w) => worst = worst.max(w),
                // a write that failed after the disk filled up: stop and close what can be
                Err(_) if out.disk_full() => break Stop::DiskFull,
                Err(e) => return Err(e),
            }
            next_out += every;
            if out.disk_full() {
                break Stop::DiskFull;
            }
            if opts.stop_when_decided && tracker.settled() {
                break Stop::Decided;
            }
        }
        if sim.time() >= end - 0.5 * sim.dt() {
            break Stop::Finished;
        }
        if INTERRUPTED.load(Ordering::Relaxed) {
            break Stop::Interrupted;
        }
        // (a team of one thread runs every stage on this one, as `Sim::step` does)
        let r = sim.step_with(ex);
        // the failing step's ratio too: it is the one a runaway is read from
        fluid.add(sim);
        if let Err(e) = r {
            break Stop::Failed(e);
        }
        if opts.progress && last_print.elapsed().as_secs_f64() > 0.5 {
            last_print = Instant::now();
            progress(sim, tracker, end, t0);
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
    Ok((stop, worst, fluid))
}

/// One output step: drain events into the tracker, track the band, record everything. The
/// step's |energy balance| / external work.
fn output_step(
    sim: &mut Sim<'_>,
    tracker: &mut BandTracker,
    out: &mut Outputs,
    events: &mut Vec<Event>,
) -> Result<f64, String> {
    take_events(sim, tracker, events);
    sim.track_band(tracker);
    let e = sim.energy();
    out.record(&Record {
        sim,
        band: tracker,
        events,
        energy: e,
    })
    .map_err(|e| format!("output: {e}"))?;
    events.clear();
    Ok(if e.external.abs() > 0.0 {
        e.balance().abs() / e.external.abs()
    } else {
        0.0
    })
}

/// The progress line on stderr (overwritten in place).
fn progress(sim: &Sim<'_>, tracker: &BandTracker, end: f64, t0: Instant) {
    let el = t0.elapsed().as_secs_f64();
    let rate = sim.steps() as f64 / el;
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

/// The impact velocity of a case: the amplitude of its first loaded boundary (0 if none).
pub fn impact_velocity(spec: &SceneSpec) -> f64 {
    spec.boundaries
        .iter()
        .map(|b| b.amplitude)
        .find(|a| *a != 0.0)
        .unwrap_or(0.0)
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
