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
fn crack_at_the_tip_of_a_grown_band_is_the_mode_switch() {
    with_tracker(|tr| {
        tr.initiation = Some(15e-6);
        tr.length = 12e-3;
        tr.tip = [62e-3, 49e-3];
        // far from both tips: ignored
        tr.on_event(&cleavage(40e-6, 90e-3, 90e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        // at the tip of the band while it still runs: recorded, not the mode switch
        tr.on_event(&cleavage(50e-6, 62.5e-3, 49.5e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "the band is still running");
        assert_eq!(tr.running_tip_cleavage.unwrap().0, 50e-6);
        // the band arrests; then 1.4 mm from its tip, up and ahead: mode switch, angle
        // atan2(1, 1) = 45°
        tr.arrest = Some((55e-6, 12e-3));
        tr.on_event(&cleavage(60e-6, 63e-3, 50e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(60e-6));
        assert!((tr.cleavage_angle.unwrap() - 45.0).abs() < 1e-9);
        assert_eq!(tr.first_cleavage.unwrap().0, 40e-6);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::ModeSwitch, "a decision is kept");
    });
}

/// The arrest is seen only over the speed window (default 2 µs) after the band stops, so a
/// crack at its tip that starts as it stops arrives first: it becomes the mode switch when the
/// arrest is seen within the window, and stays a running-tip crack when the band ran on.
#[test]
fn a_tip_crack_just_before_the_arrest_is_seen_is_the_mode_switch() {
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
                    if stop_mm == 12.0 {
                        assert_eq!(
                            tr.outcome,
                            Outcome::Undecided,
                            "not yet: the band looked running"
                        );
                    }
                }
                tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
            }
            f(tr);
        })
    };
    // it stops at 52 µs at 12 mm: the crack is the mode switch once the arrest is seen
    run(12.0, 56, &|tr| {
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(52.5 * us));
        assert!(tr.arrest.is_some());
    });
    // it runs on for 8 µs more: not the mode switch
    run(20.0, 64, &|tr| {
        assert_eq!(tr.outcome, Outcome::Undecided, "{:?}", tr.outcome);
        assert_eq!(tr.running_tip_cleavage.map(|c| c.0), Some(52.5 * us));
        assert!(
            tr.arrest.is_some(),
            "the band did arrest, later and crack-free"
        );
    });
}

/// After the mode switch the tip can still move (cells next to it erode and the farthest hot
/// cell changes): the arrest the decision rests on and the deciding crack stay reported.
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
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        // the tip jumps 0.4 mm in one output step (200 m/s over the window)
        tr.advance(61.0 * us, 10, 12.4e-3, [62.4e-3, 49e-3]);
        assert!(tr.speed >= tr.params.arrest_speed, "{}", tr.speed);
        assert_eq!(tr.arrest, Some(arrest), "the arrest is kept");
        assert_eq!(
            tr.deciding_crack,
            Some((60.5 * us, [62.3e-3, 48.6e-3, 0.0]))
        );
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
    });
}

/// After the mode switch the tracker follows the crack through linked cleavage events (within
/// 4 spacings of one already in it; the test plate has 2 mm spacing, so 8 mm) and reports its
/// reach and direction from the band tip; a run stopping when decided waits for the crack to
/// reach `near` (3 mm) or for `settle` (10 µs).
#[test]
fn the_mode_switch_crack_is_followed_until_it_has_grown() {
    let us = 1e-6;
    with_tracker(|tr| {
        mode_switch_at_60us(tr);
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert!(!tr.settled(60.5 * us), "one cell of crack: not yet");
        assert!((tr.crack_far.unwrap().0 - 0.5e-3).abs() < 1e-12);
        // far from the crack: not linked
        tr.on_event(&cleavage(61.0 * us, 90e-3, 90e-3));
        assert!((tr.crack_far.unwrap().0 - 0.5e-3).abs() < 1e-12);
        // 3.6 mm below the first crack cell: linked; 4.03 mm from the tip at atan2(-4, 0.5)
        tr.on_event(&cleavage(62.0 * us, 62.5e-3, 45.0e-3));
        let (d, p) = tr.crack_far.unwrap();
        assert!((d - 0.5e-3f64.hypot(4e-3)).abs() < 1e-12, "{d}");
        assert_eq!(p, [62.5e-3, 45.0e-3]);
        let want = (-4.0f64).atan2(0.5).to_degrees();
        assert!((tr.crack_angle().unwrap() - want).abs() < 1e-9);
        assert!(tr.settled(62.0 * us), "the crack has grown 3 mm");
        assert_eq!(
            tr.decided_at,
            Some(60e-6),
            "the decision time is the crack's start"
        );
    });
    // a crack that does not grow: settled once `settle` has passed
    with_tracker(|tr| {
        mode_switch_at_60us(tr);
        let due = tr.decided_at.unwrap() + tr.params.settle;
        assert!(!tr.settled(due - 0.1 * us));
        assert!(tr.settled(due));
    });
    // other outcomes are settled when decided
    with_tracker(|tr| {
        assert!(!tr.settled(1.0));
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Brittle);
        assert!(tr.settled(20e-6));
    });
}

/// A 12 mm band arrested at (62, 49) mm; a crack 0.5 mm from its tip at 60 µs: the mode switch.
fn mode_switch_at_60us(tr: &mut BandTracker) {
    tr.initiation = Some(15e-6);
    tr.length = 12e-3;
    tr.tip = [62e-3, 49e-3];
    tr.arrest = Some((55e-6, 12e-3));
    tr.on_event(&cleavage(60e-6, 62.3e-3, 48.6e-3));
}
