//! The failure-mode classifier on synthetic histories (the tracker's rules, physics.md §10).

use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{BandTracker, Event, EventKind, Outcome, Scene, Sim};
use shearband_host::Buffers;

fn cleavage(t: f64, x: f64, y: f64) -> Event {
    Event {
        time: t,
        point: 0,
        kind: EventKind::Cleavage,
        at: [x, y, 0.0],
    }
}

fn with_tracker(f: impl FnOnce(&mut BandTracker)) {
    let scene = Scene::new_checked(
        preset(
            "zrr",
            PresetOptions {
                spacing: Some(2e-3),
                ..Default::default()
            },
        )
        .unwrap(),
    )
    .unwrap();
    let mut b = Buffers::for_scene(&scene);
    let sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let mut tr = BandTracker::new(&sim, Default::default());
    assert_eq!(tr.origin, [50e-3, 50e-3]);
    f(&mut tr);
}

#[test]
fn crack_at_the_notch_with_no_band_is_brittle() {
    with_tracker(|tr| {
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "decided only at the end");
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Brittle);
        assert_eq!(tr.decided_at, Some(20e-6));
    });
}

#[test]
fn crack_at_the_notch_then_a_running_band_is_not_brittle() {
    with_tracker(|tr| {
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        tr.initiation = Some(22e-6);
        tr.length = 20e-3;
        tr.tip = [70e-3, 48e-3];
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
    });
}

#[test]
fn a_crack_at_an_arrested_tip_that_grows_is_the_mode_switch() {
    with_tracker(|tr| {
        tr.initiation = Some(15e-6);
        tr.length = 12e-3;
        tr.tip = [62e-3, 49e-3];
        // far from both tips: ignored
        tr.on_event(&cleavage(40e-6, 90e-3, 90e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        // at the tip of the band while it still runs: recorded, starts nothing
        tr.on_event(&cleavage(50e-6, 62.5e-3, 49.5e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "the band is still running");
        assert_eq!(tr.running_tip_cleavage.unwrap().0, 50e-6);
        assert!(tr.pending_crack().is_none());
        // the band arrests; a crack 1.4 mm from its tip, up and ahead: pending, not decided
        tr.arrest = Some((55e-6, 12e-3));
        tr.on_event(&cleavage(60e-6, 63e-3, 50e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "one cell: pending");
        let k = tr.pending_crack().expect("pending");
        assert_eq!(k.start, (60e-6, [63e-3, 50e-3, 0.0]));
        assert_eq!(k.growth, 0.0);
        assert!(!tr.settled());
        // it grows 1.5 mm: still pending (the default `grow` is 2 mm)
        tr.on_event(&cleavage(61e-6, 64.5e-3, 50e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert!((tr.pending_crack().unwrap().growth - 1.5e-3).abs() < 1e-12);
        // 2.5 mm from its first cell: the mode switch, decided now, on the crack that started
        // at 60 µs; its direction from the band tip to the farthest cell, atan2(1, 3.5) up-ahead
        tr.on_event(&cleavage(62e-6, 65.5e-3, 50e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(62e-6));
        assert_eq!(tr.deciding_crack, Some((60e-6, [63e-3, 50e-3, 0.0])));
        let want = 1.0f64.atan2(3.5).to_degrees();
        assert!((tr.cleavage_angle.unwrap() - want).abs() < 1e-9);
        assert!((tr.crack_far.unwrap().0 - 3.5e-3f64.hypot(1e-3)).abs() < 1e-12);
        assert!(tr.pending_crack().is_none());
        assert!(tr.settled());
        assert_eq!(tr.first_cleavage.unwrap().0, 40e-6);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::ModeSwitch, "a decision is kept");
    });
}

/// A crack at an arrested tip that never grows leaves the run undecided (it is reported as
/// pending); a band that then runs `near` (3 mm) past the tip it had drops it.
#[test]
fn a_crack_the_band_runs_past_is_not_the_mode_switch() {
    let us = 1e-6;
    with_tracker(|tr| {
        tr.initiation = Some(30.0 * us);
        // runs at 1 km/s to 12 mm (52 µs), stands to 70 µs, then runs on at 1 km/s
        let l = |t: f64| {
            let t = t / us;
            (t - 40.0).min(12.0) * 1e-3 + (t - 70.0).max(0.0) * 1e-3
        };
        let at = |t_us: u32, tr: &mut BandTracker| {
            let t = t_us as f64 * us;
            tr.advance(t, 10, l(t), [50e-3 + l(t), 49e-3]);
        };
        for k in 40..=60 {
            at(k, tr);
        }
        assert!(tr.arrest.is_some());
        // a two-cell crack at the arrested tip
        tr.on_event(&cleavage(60.5 * us, 62.3e-3, 48.6e-3));
        tr.on_event(&cleavage(60.6 * us, 62.5e-3, 48.6e-3));
        for k in 61..=72 {
            at(k, tr);
        }
        let k = tr
            .pending_crack()
            .expect("still pending: the band ran on only 2 mm");
        assert!((k.growth - 0.2e-3).abs() < 1e-12, "{}", k.growth);
        assert!((tr.length - 14e-3).abs() < 1e-12);
        at(73, tr);
        assert!(tr.pending_crack().is_none(), "15 mm ≥ 12 + 3 mm: dropped");
        assert_eq!(tr.passed_cracks, 1);
        assert_eq!(tr.passed_crack.unwrap().start.0, 60.5 * us);
        // an event next to the dropped crack starts nothing (the band is running)
        tr.on_event(&cleavage(74.0 * us, 62.4e-3, 46.0e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
    });
    // the same crack, and the band never runs on: undecided at the end, the crack pending
    with_tracker(|tr| {
        tr.initiation = Some(30.0 * us);
        for k in 0..=20u32 {
            let t = (40 + k) as f64 * us;
            let l = (t / us - 40.0).min(12.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
        }
        tr.on_event(&cleavage(60.5 * us, 62.3e-3, 48.6e-3));
        tr.advance(80.0 * us, 10, 12e-3, [62e-3, 49e-3]);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert_eq!(tr.pending_crack().unwrap().start.0, 60.5 * us);
        assert!(!tr.settled());
    });
}

/// The arrest is seen only over the speed window (default 2 µs) after the band stops, so a
/// crack at its tip that starts as it stops arrives first: it becomes a pending crack at the
/// arrested tip when the arrest is seen within the window, and stays a running-tip crack when
/// the band ran on.
#[test]
fn a_tip_crack_just_before_the_arrest_is_seen_starts_a_crack() {
    let us = 1e-6;
    // the band runs at 1 km/s from 40 µs up to `stop_mm`, output every µs to `end_us`; a crack
    // at its tip at 52.5 µs (fed before the 53 µs output, as the run loop does)
    let run = |stop_mm: f64, end_us: u32, f: &dyn Fn(&mut BandTracker)| {
        with_tracker(|tr| {
            tr.initiation = Some(30.0 * us);
            for k in 0..=end_us - 40 {
                let t = (40 + k) as f64 * us;
                let l = (t / us - 40.0).min(stop_mm) * 1e-3;
                if k == 13 {
                    tr.on_event(&cleavage(52.5 * us, 62.4e-3, 49.3e-3));
                    assert!(
                        tr.pending_crack().is_none(),
                        "not yet: the band looked running"
                    );
                }
                tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
            }
            f(tr);
        })
    };
    // it stops at 52 µs at 12 mm: the crack is pending once the arrest is seen, and becomes
    // the mode switch when it grows
    run(12.0, 56, &|tr| {
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert_eq!(tr.pending_crack().unwrap().start.0, 52.5 * us);
        assert!(tr.arrest.is_some());
        tr.on_event(&cleavage(56.5 * us, 62.4e-3, 47.0e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(56.5 * us));
        assert_eq!(tr.deciding_crack.unwrap().0, 52.5 * us);
    });
    // it runs on for 8 µs more: no crack at an arrested tip
    run(20.0, 64, &|tr| {
        assert_eq!(tr.outcome, Outcome::Undecided, "{:?}", tr.outcome);
        assert_eq!(tr.running_tip_cleavage.map(|c| c.0), Some(52.5 * us));
        assert!(tr.pending_crack().is_none());
        assert!(
            tr.arrest.is_some(),
            "the band did arrest, later and crack-free"
        );
    });
}

/// After the mode switch the tip can still move (cells next to it erode and the farthest hot
/// cell changes): the arrest the decision rests on and the deciding crack stay reported, and
/// the crack is followed through linked events (within 4 spacings of one already in it; the
/// test plate has 2 mm spacing, so 8 mm).
#[test]
fn the_arrest_and_the_deciding_crack_are_kept_after_a_mode_switch() {
    let us = 1e-6;
    with_tracker(|tr| {
        tr.initiation = Some(30.0 * us);
        // runs at 1 km/s to 12 mm (52 µs), then stands
        for k in 0..=20u32 {
            let t = (40 + k) as f64 * us;
            let l = (t / us - 40.0).min(12.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
        }
        let arrest = tr.arrest.expect("arrested");
        tr.on_event(&cleavage(60.5 * us, 62.3e-3, 48.6e-3));
        tr.on_event(&cleavage(60.8 * us, 62.3e-3, 46.5e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        // the tip jumps 0.4 mm in one output step (200 m/s over the window)
        tr.advance(61.0 * us, 10, 12.4e-3, [62.4e-3, 49e-3]);
        assert!(tr.speed >= tr.params.arrest_speed, "{}", tr.speed);
        assert_eq!(tr.arrest, Some(arrest), "the arrest is kept");
        assert_eq!(
            tr.deciding_crack,
            Some((60.5 * us, [62.3e-3, 48.6e-3, 0.0]))
        );
        // far from the crack: not linked
        tr.on_event(&cleavage(61.5 * us, 90e-3, 90e-3));
        // 5.5 mm below the last crack cell: linked; 8.03 mm from the tip the crack started at
        // ((62, 49) mm), at atan2(-8, 0.5)
        tr.on_event(&cleavage(62.0 * us, 62.5e-3, 41.0e-3));
        let (d, p) = tr.crack_far.unwrap();
        assert!((d - 0.5e-3f64.hypot(8e-3)).abs() < 1e-12, "{d}");
        assert_eq!(p, [62.5e-3, 41.0e-3]);
        let want = (-8.0f64).atan2(0.5).to_degrees();
        assert!((tr.crack_angle().unwrap() - want).abs() < 1e-9);
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(60.8 * us));
    });
}
