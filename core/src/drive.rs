//! The run loop's schedule, written once for every front end: when an output step is due,
//! when a checkpoint, when the run ends, stops because its outcome is decided, or halts at
//! a stop time. The command line's runs, split runs, the browser build, the benchmarks, the
//! bare-metal digest and the tests all step through it.
//!
//! A [`Drive`] does not step the solver and writes nothing: each call of [`Drive::next`]
//! says what is due before the next step, and the front end does it (records its outputs,
//! writes a checkpoint, steps with its own executor or halo exchange) and asks again. The
//! order of one round is fixed:
//!
//! ```text
//! output step   at a synchronised step, when the next output time is due or the end reached
//!   decided     right after an output step, if the run stops when decided and it is
//!   checkpoint  right after an output step, when the next checkpoint time is due (not at the end)
//! finished      at the end: the end time reached at a synchronised step (or the step budget used)
//! halt          the stop time is due (the front end writes a checkpoint and stops)
//! step          otherwise
//! ```
//!
//! "Due" and "reached" are [`Sim::due`] and [`Sim::reached`], which hold the half-step margin
//! of the end rule; "synchronised" is [`Sim::synced`] (multi-rate stepping: every point up to
//! date). The two times a checkpoint saves ([`Drive::next_out`], [`Drive::next_checkpoint`])
//! are all a resumed run needs to go on with the same schedule.

use crate::band::BandTracker;
use crate::event::Event;
use crate::exec::Executor;
use crate::sim::Sim;

/// What is due before the next step ([`Drive::next`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Due {
    /// An output step: feed the tracker ([`feed`], or a split run's collective feed) and
    /// record the outputs.
    Output,
    /// The run stops when decided and the output step just taken decided it.
    Decided,
    /// A periodic checkpoint, right after an output step.
    Checkpoint,
    /// The run's end (the end time at a synchronised step, or the step budget spent).
    Finished,
    /// The stop time is due: write a checkpoint and stop, as an interruption.
    Halt,
    /// Take one step.
    Step,
}

/// The schedule's settings that are not part of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cadence {
    /// Periodic checkpoints this many seconds of simulated time apart, at the first output
    /// step at or after each (`INFINITY`: none; zero or negative: one, at the first).
    pub checkpoint_every: f64,
    /// Halt once this simulated time is due (`INFINITY`: never).
    pub stop_at: f64,
    /// End at the output step where the band tracker's outcome is settled.
    pub stop_when_decided: bool,
    /// End after exactly this many steps in all, whatever the end time (`u64::MAX`: at the
    /// end time). For fixed-length digests and benchmarks.
    pub step_budget: u64,
}

impl Default for Cadence {
    /// No checkpoints, no stop time, to the end time.
    fn default() -> Self {
        Self {
            checkpoint_every: f64::INFINITY,
            stop_at: f64::INFINITY,
            stop_when_decided: false,
            step_budget: u64::MAX,
        }
    }
}

/// Where a round of [`Drive::next`] stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Before the output check.
    Head,
    /// Right after an output step.
    AfterOutput,
    /// After the output step's follow-ups: the end, the stop time, the step.
    Tail,
    /// [`Due::Step`] was returned when the solver had taken this many steps: asked again
    /// before it steps, the drive says the same (the output check is not taken twice at one
    /// state).
    Stepping(u64),
}

/// The run loop's schedule ([module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Time of the next output step (s).
    pub next_out: f64,
    /// Time of the next periodic checkpoint (s).
    pub next_checkpoint: f64,
    every: f64,
    end: f64,
    cadence: Cadence,
    phase: Phase,
}

impl Drive {
    /// The schedule of a new run of `sim`'s scene: the first output at t = 0, the first
    /// checkpoint one interval in.
    pub fn new(sim: &Sim<'_>, cadence: Cadence) -> Self {
        Self::resume(sim, cadence, 0.0, cadence.checkpoint_every)
    }

    /// The schedule of a run going on from a checkpoint that saved `next_out` and
    /// `next_checkpoint`.
    pub fn resume(sim: &Sim<'_>, cadence: Cadence, next_out: f64, next_checkpoint: f64) -> Self {
        let spec = sim.scene().spec();
        let budget = cadence.step_budget != u64::MAX;
        Self {
            next_out,
            next_checkpoint,
            every: spec.output_interval,
            end: if budget { f64::INFINITY } else { spec.end_time },
            cadence,
            phase: Phase::Head,
        }
    }

    /// The settings.
    pub fn cadence(&self) -> &Cadence {
        &self.cadence
    }

    /// What is due before `sim`'s next step; `settled` is whether the band tracker's outcome
    /// is decided ([`BandTracker::settled`], read only for [`Cadence::stop_when_decided`]). Call it again after doing what it returned; after
    /// [`Due::Decided`], [`Due::Finished`] and [`Due::Halt`] the run is over and it returns
    /// the same again; after [`Due::Step`] it returns `Step` again until the solver has
    /// stepped (a front end may ask, stop, and take the step later).
    pub fn next(&mut self, sim: &Sim<'_>, settled: bool) -> Due {
        loop {
            match self.phase {
                Phase::Head => {
                    self.phase = Phase::Tail;
                    if sim.synced() && (sim.due(self.next_out) || sim.reached(self.end)) {
                        self.next_out += self.every;
                        self.phase = Phase::AfterOutput;
                        return Due::Output;
                    }
                }
                Phase::AfterOutput => {
                    if self.cadence.stop_when_decided && settled {
                        return Due::Decided;
                    }
                    self.phase = Phase::Tail;
                    // (none at the end: there is nothing left to resume)
                    if sim.due(self.next_checkpoint) && !sim.reached(self.end) {
                        let every = self.cadence.checkpoint_every;
                        while sim.due(self.next_checkpoint) {
                            // (a zero or negative interval: this one checkpoint, then none)
                            self.next_checkpoint = if every > 0.0 {
                                self.next_checkpoint + every
                            } else {
                                f64::INFINITY
                            };
                        }
                        return Due::Checkpoint;
                    }
                }
                Phase::Stepping(n) => {
                    if sim.steps() == n {
                        return Due::Step;
                    }
                    self.phase = Phase::Head;
                }
                Phase::Tail => {
                    let over = match self.cadence.step_budget {
                        u64::MAX => sim.at_end(),
                        n => sim.steps() >= n,
                    };
                    if over {
                        return Due::Finished;
                    }
                    if sim.due(self.cadence.stop_at) {
                        return Due::Halt;
                    }
                    self.phase = Phase::Stepping(sim.steps());
                    return Due::Step;
                }
            }
        }
    }
}

/// The band tracker's feed at an output step of a single-process run: the events since the
/// last one go to the tracker (in log order) and to `sink`, then the band is tracked on the
/// current state.
pub fn feed(sim: &mut Sim<'_>, band: &mut BandTracker, mut sink: impl FnMut(&Event)) {
    sim.drain_events(|e| {
        band.on_event(&e);
        sink(&e)
    });
    sim.track_band(band);
}

/// Step `sim` on `exec` by the schedule of `cadence` where a run needs no outputs (the
/// benchmarks, the digests): output steps and checkpoints are passed over, the run ends at
/// the end (or the step budget, a stop time, a decision never: nothing is tracked), and
/// `after` sees the solver after each step. Stops at the first failing step.
pub fn run_steps<E: Executor>(
    sim: &mut Sim<'_>,
    exec: &E,
    cadence: Cadence,
    mut after: impl FnMut(&Sim<'_>),
) -> Result<(), crate::StepError> {
    let mut d = Drive::new(sim, cadence);
    loop {
        match d.next(sim, false) {
            Due::Step => {
                sim.step_with(exec)?;
                after(sim);
            }
            Due::Finished | Due::Halt | Due::Decided => return Ok(()),
            Due::Output | Due::Checkpoint => {}
        }
    }
}

/// Step `sim` `n` times in all (the steps already taken count), whatever its end time: the
/// fixed-length runs of the digests.
pub fn step_count(sim: &mut Sim<'_>, n: u64) -> Result<(), crate::StepError> {
    let cadence = Cadence {
        step_budget: n,
        ..Cadence::default()
    };
    run_steps(sim, &crate::exec::Serial, cadence, |_| {})
}

/// Step `sim` to time `t` by the end rule (at a synchronised step): what the tests and a
/// host's helpers use where a run needs no outputs. Stops at the first failing step.
pub fn step_to(sim: &mut Sim<'_>, t: f64) -> Result<(), crate::StepError> {
    while !(sim.reached(t) && sim.synced()) {
        sim.step()?;
    }
    Ok(())
}
