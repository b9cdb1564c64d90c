//! The run loop's schedule (`shearband_core::Drive`), which every front end steps through:
//! output steps at t = 0, at every output interval and at the end, at synchronised steps
//! only; checkpoints only right after an output step and never at the end; the stop time; the
//! stop when decided; a fixed step budget; and a schedule resumed from the two times a
//! checkpoint saves going on exactly as the one that never stopped.

use shearband_cli::Buffers;
use shearband_core::{Cadence, Drive, Due, Scene, SceneSpec, Sim};
use shearband_tests::cases::{tiny, tiny_multi};

/// What a loop driven by `drive` did: every due with the step count and time it came at.
fn trace(spec: SceneSpec, cadence: Cadence, settled_from: Option<u64>) -> Vec<(Due, u64, f64)> {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let mut drive = Drive::new(&sim, cadence);
    let mut out = Vec::new();
    loop {
        let settled = settled_from.is_some_and(|n| sim.steps() >= n);
        let due = drive.next(&sim, settled);
        out.push((due, sim.steps(), sim.time()));
        match due {
            Due::Step => sim.step().unwrap(),
            Due::Finished | Due::Decided | Due::Halt => break,
            Due::Output | Due::Checkpoint => {}
        }
        assert!(out.len() < 1_000_000, "the schedule does not end");
    }
    out
}

fn short(mut s: SceneSpec, end: f64, every: f64) -> SceneSpec {
    s.end_time = end;
    s.output_interval = every;
    s
}

#[test]
fn output_steps_come_at_zero_every_interval_and_the_end() {
    let spec = short(tiny(), 10e-6, 3e-6);
    let t = trace(spec, Cadence::default(), None);
    let outs: Vec<f64> = t
        .iter()
        .filter(|d| d.0 == Due::Output)
        .map(|d| d.2)
        .collect();
    let dt = {
        let scene = Scene::new_checked(short(tiny(), 10e-6, 3e-6)).unwrap();
        let mut b = Buffers::for_scene(&scene);
        Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap().dt()
    };
    // 0, 3, 6, 9 µs and the end at 10 µs, each at the first step within half a step of it
    let want = [0.0, 3e-6, 6e-6, 9e-6, 10e-6];
    assert_eq!(outs.len(), want.len(), "{outs:?}");
    for (o, w) in outs.iter().zip(want) {
        assert!(
            *o >= w - 0.5 * dt && *o < w + 0.5 * dt,
            "output at {o} for {w} (dt {dt})"
        );
    }
    // the run ends right after the end's output step, on the step that reached the end
    let n = t.len();
    assert_eq!(t[n - 1].0, Due::Finished);
    assert_eq!(t[n - 2].0, Due::Output);
    assert_eq!(t[n - 1].1, t[n - 2].1);
    // one step per Step, and no step is taken without one
    let steps = t.iter().filter(|d| d.0 == Due::Step).count() as u64;
    assert_eq!(steps, t[n - 1].1);
}

#[test]
fn checkpoints_follow_output_steps_and_never_the_end() {
    let spec = short(tiny(), 10e-6, 1e-6);
    let c = Cadence {
        checkpoint_every: 4e-6,
        ..Cadence::default()
    };
    let t = trace(spec, c, None);
    let cks: Vec<usize> = (0..t.len())
        .filter(|&k| t[k].0 == Due::Checkpoint)
        .collect();
    // at 4 and 8 µs (the 12 µs one would be past the end)
    assert_eq!(cks.len(), 2, "{t:?}");
    for &k in &cks {
        assert_eq!(
            t[k - 1].0,
            Due::Output,
            "a checkpoint right after an output step"
        );
        assert_eq!(t[k - 1].1, t[k].1);
    }
    let dt = t.iter().find(|d| d.1 == 1).map(|d| d.2).unwrap();
    for (k, w) in cks.iter().zip([4e-6, 8e-6]) {
        let at = t[*k].2;
        assert!(
            at + 0.5 * dt >= w && at - 0.5 * dt < w,
            "checkpoint at {at} for {w}"
        );
    }
}

#[test]
fn the_stop_time_halts_and_a_decided_run_stops_at_its_output_step() {
    let spec = short(tiny(), 10e-6, 1e-6);
    let c = Cadence {
        stop_at: 2.5e-6,
        ..Cadence::default()
    };
    let t = trace(spec.clone(), c, None);
    let last = t.last().unwrap();
    assert_eq!(last.0, Due::Halt);
    let dt = t[1..].iter().find(|d| d.1 == 1).map(|d| d.2).unwrap();
    assert!(
        last.2 + 0.5 * dt >= 2.5e-6 && last.2 - 0.5 * dt < 2.5e-6,
        "{last:?}"
    );
    // settled from step 10 on: the run stops at the first output step after it, not before
    let c = Cadence {
        stop_when_decided: true,
        ..Cadence::default()
    };
    let t = trace(spec.clone(), c, Some(10));
    let n = t.len();
    assert_eq!(t[n - 1].0, Due::Decided);
    assert_eq!(t[n - 2].0, Due::Output);
    assert!(t[n - 1].1 >= 10);
    assert!(
        !t[..n - 2].iter().any(|d| d.0 == Due::Output && d.1 >= 10),
        "an earlier output step after step 10"
    );
    // without the stop when decided the settled tracker changes nothing
    let plain = trace(spec.clone(), Cadence::default(), None);
    assert_eq!(trace(spec, Cadence::default(), Some(10)), plain);
}

#[test]
fn output_steps_wait_for_the_synchronised_step_under_multi_rate() {
    let spec = short(tiny_multi(), 6e-6, 1e-6);
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let ratio = scene.max_step_ratio() as u64;
    assert!(ratio > 1);
    let t = trace(spec, Cadence::default(), None);
    for d in t
        .iter()
        .filter(|d| matches!(d.0, Due::Output | Due::Finished))
    {
        assert_eq!(d.1 % ratio, 0, "{d:?} at an unsynchronised step");
    }
    assert_eq!(t.iter().filter(|d| d.0 == Due::Output).count(), 7);
}

#[test]
fn a_step_budget_takes_exactly_its_steps_past_the_end() {
    let spec = short(tiny(), 1e-6, 1e-6);
    let c = Cadence {
        step_budget: 500,
        ..Cadence::default()
    };
    let t = trace(spec, c, None);
    assert_eq!(
        t.last().unwrap(),
        &(Due::Finished, 500, t.last().unwrap().2)
    );
    assert!(
        t.last().unwrap().2 > 1e-6,
        "the budget runs past the end time"
    );
}

#[test]
fn a_resumed_schedule_goes_on_as_the_one_that_never_stopped() {
    let spec = short(tiny(), 10e-6, 1e-6);
    let c = Cadence {
        checkpoint_every: 3e-6,
        ..Cadence::default()
    };
    let whole = trace(spec.clone(), c, None);
    // stop at the first checkpoint, keep its two times, and go on in a new drive
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let mut drive = Drive::new(&sim, c);
    let mut got = Vec::new();
    let mut saved = None;
    loop {
        let due = drive.next(&sim, false);
        got.push((due, sim.steps(), sim.time()));
        match due {
            Due::Step => sim.step().unwrap(),
            Due::Checkpoint if saved.is_none() => {
                saved = Some((drive.next_out, drive.next_checkpoint));
                break;
            }
            Due::Finished => break,
            _ => {}
        }
    }
    let (o, k) = saved.unwrap();
    let mut drive = Drive::resume(&sim, c, o, k);
    loop {
        let due = drive.next(&sim, false);
        got.push((due, sim.steps(), sim.time()));
        match due {
            Due::Step => sim.step().unwrap(),
            Due::Finished => break,
            _ => {}
        }
    }
    assert_eq!(got, whole);
}

#[test]
fn asked_again_before_stepping_the_drive_says_step_again() {
    // outputs due faster than the steps come: every step is an output step, and asking again
    // before stepping neither takes a second output at one state nor skips one
    let spec = short(tiny(), 3e-6, 1e-9);
    let scene = Scene::new_checked(spec.clone()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let mut drive = Drive::new(&sim, Cadence::default());
    let mut outputs_at = Vec::new();
    loop {
        match drive.next(&sim, false) {
            Due::Output => outputs_at.push(sim.steps()),
            Due::Step => {
                assert_eq!(drive.next(&sim, false), Due::Step);
                assert_eq!(drive.next(&sim, false), Due::Step);
                sim.step().unwrap();
            }
            Due::Finished => break,
            d => panic!("{d:?}"),
        }
    }
    let n = sim.steps();
    assert_eq!(
        outputs_at,
        (0..=n).collect::<Vec<_>>(),
        "one output at each step"
    );
}

#[test]
fn a_zero_checkpoint_interval_takes_one_checkpoint() {
    let spec = short(tiny(), 5e-6, 1e-6);
    let c = Cadence {
        checkpoint_every: 0.0,
        ..Cadence::default()
    };
    let t = trace(spec, c, None);
    assert_eq!(t.iter().filter(|d| d.0 == Due::Checkpoint).count(), 1);
}
