//! The failure-mode classifier on synthetic histories (the tracker's rules,
//! docs/model.md#outcomes).

use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{BandTracker, Event, EventKind, Outcome, Scene};

fn cleavage(t: f64, x: f64, y: f64) -> Event {
    Event {
        time: t,
        point: 0,
        kind: EventKind::Cleavage,
        at: [x, y, 0.0],
    }
}

/// A tracker with the default settings on the `zrr` plate at `spacing` (cracks link within
/// 0.5 mm, and at least two spacings).
fn tracker(spacing: f64) -> BandTracker {
    let spec = preset(
        "zrr",
        PresetOptions {
            spacing: Some(spacing),
            ..Default::default()
        },
    )
    .unwrap();
    let t0 = spec.material.t0;
    let tr = BandTracker::for_scene(&Scene::new_checked(spec).unwrap(), t0, Default::default());
    assert_eq!(tr.origin, [50e-3, 50e-3]);
    tr
}

/// On the 2 mm plate (links within 4 mm, two spacings).
fn with_tracker(f: impl FnOnce(&mut BandTracker)) {
    f(&mut tracker(2e-3));
}

/// A 12 mm band from 15 µs, arrested at 55 µs with its tip at (62, 49) mm.
fn arrested_at_12_mm(tr: &mut BandTracker) {
    tr.initiation = Some(15e-6);
    tr.length = 12e-3;
    tr.tip = [62e-3, 49e-3];
    tr.arrest = Some((55e-6, 12e-3));
}

#[test]
fn crack_at_the_notch_with_no_band_is_brittle_once_it_grows() {
    // one notch-root cell is not a crack
    with_tracker(|tr| {
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided, "one cell");
        assert_eq!(tr.notch_cleavage.unwrap().0, 20e-6);
        assert!(tr.notch_crack.is_none());
    });
    // the same cell, then the crack grows 2.2 mm up the notch flank: brittle at the end,
    // decided when it started
    with_tracker(|tr| {
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        tr.on_event(&cleavage(21e-6, 50.5e-3, 52.8e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "decided only at the end");
        assert!((tr.notch_crack.unwrap().growth - 2.2e-3).abs() < 1e-12);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Brittle);
        assert_eq!(tr.decided_at, Some(20e-6));
        // its angle from the notch tip (50, 50) mm to its farthest cell
        let want = 2.8f64.atan2(0.5).to_degrees();
        assert!((tr.cleavage_angle.unwrap() - want).abs() < 1e-9);
    });
}

#[test]
fn crack_at_the_notch_then_a_running_band_is_not_brittle() {
    with_tracker(|tr| {
        tr.on_event(&cleavage(20e-6, 50.5e-3, 50.6e-3));
        tr.on_event(&cleavage(21e-6, 50.5e-3, 52.8e-3));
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
        tr.length = 8e-3;
        tr.tip = [58e-3, 49.5e-3];
        // far from both tips: ignored
        tr.on_event(&cleavage(40e-6, 90e-3, 90e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        // at the tip of the band while it still runs (8 mm): recorded and followed, not
        // pending (it would have to outrun the band)
        tr.on_event(&cleavage(50e-6, 58.5e-3, 49.5e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "the band is still running");
        assert_eq!(tr.running_tip_cleavage.unwrap().0, 50e-6);
        assert!(tr.pending_crack().is_none());
        // the band runs on to 12 mm, past it, and arrests; a crack 1.4 mm from its tip, up and
        // ahead: pending, not decided
        tr.length = 12e-3;
        tr.tip = [62e-3, 49e-3];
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
        // 2.5 mm from its first cell, but straight on along the band's line (the band runs
        // from the notch tip (50, 50) to (62, 49) mm: the crack's +x is 4.8° off it): grown,
        // not the mode switch
        tr.on_event(&cleavage(62e-6, 65.5e-3, 50e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "along the band's line");
        let off = tr.off_line_crack.expect("grown off the kink range");
        let line = (-1.0f64).atan2(12.0).to_degrees();
        assert!((off.kink_deg().unwrap() - (0.0 - line).abs()).abs() < 1e-9);
        // it turns down: 3.5 mm from its first cell at -45°, 40° off the band's line: the mode
        // switch, decided now, on the crack that started at 60 µs; its direction from the band
        // tip to the farthest cell
        tr.on_event(&cleavage(63e-6, 65.5e-3, 47.5e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(63e-6));
        assert_eq!(tr.deciding_crack, Some((60e-6, [63e-3, 50e-3, 0.0])));
        let want_kink = (-2.5f64).atan2(2.5).to_degrees() - line;
        assert!((tr.kink_deg.unwrap() - want_kink.abs()).abs() < 1e-9);
        let want = (-1.5f64).atan2(3.5).to_degrees();
        assert!((tr.cleavage_angle.unwrap() - want).abs() < 1e-9);
        assert!((tr.crack_far.unwrap().0 - 3.5e-3f64.hypot(1.5e-3)).abs() < 1e-12);
        assert!(tr.pending_crack().is_none());
        assert!(tr.settled());
        assert_eq!(tr.first_cleavage.unwrap().0, 40e-6);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::ModeSwitch, "a decision is kept");
    });
}

/// A crack at an arrested tip that never grows leaves the run undecided, and a band that runs
/// `near` (3 mm) past the tip it had passes it (it decides only by outgrowing the band's run);
/// one that pauses and grows again decides.
#[test]
fn a_crack_the_band_runs_past_is_not_the_mode_switch() {
    let us = 1e-6;
    // a 12 mm band arrested at (62, 49) mm from 52 µs, a two-cell crack at its tip at 60.5 µs
    let arrested_with_crack = |tr: &mut BandTracker| {
        tr.initiation = Some(30.0 * us);
        for k in 40..=60u32 {
            let t = k as f64 * us;
            let l = (t / us - 40.0).min(12.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
        }
        assert!(tr.arrest.is_some());
        tr.on_event(&cleavage(60.5 * us, 62.3e-3, 48.6e-3));
        tr.on_event(&cleavage(60.6 * us, 62.5e-3, 48.6e-3));
        let k = tr.pending_crack().expect("pending");
        assert!((k.growth - 0.2e-3).abs() < 1e-12, "{}", k.growth);
    };
    // the band runs on at 1 km/s from 63 µs: 14 mm at 65 µs (pending), 15 mm at 66 (dropped)
    with_tracker(|tr| {
        arrested_with_crack(tr);
        for k in 61..=66u32 {
            let t = k as f64 * us;
            let l = 12e-3 + (t / us - 63.0).max(0.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
            if k == 65 {
                assert!(tr.pending_crack().is_some(), "2 mm past: still pending");
            }
        }
        assert!(tr.pending_crack().is_none(), "15 mm ≥ 12 + 3 mm: passed");
        assert_eq!(tr.passed_cracks, 1);
        assert_eq!(tr.passed_crack.unwrap().start.0, 60.5 * us);
        // 2.6 mm below the dropped crack's cells: kept, this would have grown it 2.6 mm; now
        // it is 4.7 mm from the running tip (65, 49) and starts nothing
        tr.on_event(&cleavage(67.0 * us, 62.4e-3, 46.0e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert!(tr.pending_crack().is_none());
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
    });
    // the band runs on 3 mm past the crack and stops at 15 mm; the passed crack is still
    // followed, and decides once it has grown farther than the band ran since it started
    // (3 mm), not at the 2 mm of a crack the band did not pass
    with_tracker(|tr| {
        arrested_with_crack(tr);
        for k in 61..=80u32 {
            let t = k as f64 * us;
            let l = 12e-3 + (t / us - 63.0).clamp(0.0, 3.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
        }
        assert_eq!(tr.passed_cracks, 1);
        assert!(tr.pending_crack().is_none(), "passed: not pending");
        for (i, y) in [48.2, 47.8, 47.4, 47.0, 46.6, 46.2, 45.8]
            .into_iter()
            .enumerate()
        {
            tr.on_event(&cleavage((81.0 + i as f64) * us, 62.3e-3, y * 1e-3));
        }
        let k = tr.passed_crack.unwrap();
        assert!((k.growth - 2.8e-3).abs() < 1e-9, "{}", k.growth);
        assert_eq!(
            tr.outcome,
            Outcome::Undecided,
            "2.8 mm: grown, but less than the band ran"
        );
        tr.on_event(&cleavage(88.0 * us, 62.3e-3, 45.4e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch, "3.2 mm > 3 mm");
        assert_eq!(tr.deciding_crack.unwrap().0, 60.5 * us);
        assert_eq!(tr.decided_at, Some(88.0 * us));
        assert!((tr.kink_deg.unwrap() - 90.0).abs() < 1e-6);
    });
    // the band stands: a crack that pauses and grows again is the same crack, its growth
    // counted from its first cell
    with_tracker(|tr| {
        arrested_with_crack(tr);
        tr.advance(70.0 * us, 10, 12e-3, [62e-3, 49e-3]);
        assert_eq!(tr.pending_crack().unwrap().start.0, 60.5 * us);
        tr.on_event(&cleavage(71.0 * us, 62.3e-3, 46.8e-3));
        assert_eq!(tr.outcome, Outcome::Undecided, "1.8 mm from its first cell");
        tr.on_event(&cleavage(71.5 * us, 62.3e-3, 46.5e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.deciding_crack.unwrap().0, 60.5 * us);
        assert_eq!(tr.decided_at, Some(71.5 * us));
    });
    // the run ends with the crack pending: undecided, the crack reported
    with_tracker(|tr| {
        arrested_with_crack(tr);
        tr.advance(80.0 * us, 10, 12e-3, [62e-3, 49e-3]);
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert_eq!(tr.pending_crack().unwrap().start.0, 60.5 * us);
        assert!(!tr.settled());
    });
}

/// When the stores are full, a crack that grows or starts takes the room of the pending crack
/// that has grown least.
#[test]
fn a_growing_crack_makes_room_when_the_store_is_full() {
    let us = 1e-6;
    // on the 0.5 mm plate (links within 1 mm)
    let fresh = || {
        let mut tr = tracker(0.5e-3);
        arrested_at_12_mm(&mut tr);
        tr
    };
    // crack A: `m` cells in a 0.75 mm square 1.5 mm behind the tip (it grows ~1 mm, < 2 mm)
    let patch = |tr: &mut BandTracker, m: usize| {
        for i in 0..m {
            let (a, b) = ((i % 16) as f64, (i / 16) as f64);
            tr.on_event(&cleavage(
                60.0 * us + i as f64 * 1e-9,
                60.5e-3 + a * 0.05e-3,
                49e-3 + b * 0.05e-3,
            ));
        }
        assert_eq!(tr.pending_crack().unwrap().start.0, 60.0 * us);
    };
    let n = shearband_core::band::CRACK_CAP;
    // the store full of A: crack B (2.7 mm from the tip, > 1 mm from A's cells) takes A's room;
    // it grows up, 85° off the band's line, in steps of 0.75 mm
    let mut tr = fresh();
    patch(&mut tr, n);
    assert_eq!(tr.evicted_cracks, 0);
    tr.on_event(&cleavage(61.0 * us, 63.0e-3, 51.5e-3));
    assert_eq!(tr.evicted_cracks, 1);
    assert_eq!(tr.pending_crack().unwrap().start.0, 61.0 * us);
    tr.on_event(&cleavage(61.2 * us, 63.0e-3, 52.25e-3));
    tr.on_event(&cleavage(61.3 * us, 63.0e-3, 53.0e-3));
    tr.on_event(&cleavage(61.4 * us, 63.0e-3, 53.75e-3));
    assert_eq!(tr.outcome, Outcome::ModeSwitch);
    assert_eq!(tr.deciding_crack.unwrap().0, 61.0 * us);
    // one cell of room left: B starts in it, and its first growth takes A's room, not its own
    let mut tr = fresh();
    patch(&mut tr, n - 1);
    tr.on_event(&cleavage(61.0 * us, 63.0e-3, 51.5e-3));
    assert_eq!(tr.evicted_cracks, 0, "B fits");
    tr.on_event(&cleavage(61.2 * us, 63.0e-3, 52.25e-3));
    assert_eq!(
        tr.evicted_cracks, 1,
        "B grows: A, which grew least of the others, goes"
    );
    let k = tr.pending_crack().unwrap();
    assert_eq!(k.start.0, 61.0 * us);
    assert!((k.growth - 0.75e-3).abs() < 1e-12);
    tr.on_event(&cleavage(61.3 * us, 63.0e-3, 53.0e-3));
    tr.on_event(&cleavage(61.4 * us, 63.0e-3, 53.75e-3));
    assert_eq!(tr.outcome, Outcome::ModeSwitch);
}

/// Two cracks at one arrested tip: the one that grows decides, and only its cells give the
/// reach and direction. On a 0.5 mm plate, so that cells link within 1 mm (two spacings).
#[test]
fn of_two_cracks_the_one_that_grows_decides() {
    let us = 1e-6;
    let mut tr = tracker(0.5e-3);
    arrested_at_12_mm(&mut tr);
    // crack A, 1.5 mm behind the tip, grows 0.4 mm
    tr.on_event(&cleavage(60.0 * us, 60.5e-3, 49e-3));
    tr.on_event(&cleavage(60.1 * us, 60.5e-3, 49.4e-3));
    // crack B, 1.5 mm ahead of the tip and 3 mm from A's cells: a crack of its own
    tr.on_event(&cleavage(61.0 * us, 63.5e-3, 49e-3));
    let k = tr.pending_crack().unwrap();
    assert_eq!(k.start.0, 60.0 * us, "A has grown more");
    assert!((k.growth - 0.4e-3).abs() < 1e-12);
    // B grows down 1.5 mm, then 2.5 mm (85° off the band's line): the mode switch, on B
    tr.on_event(&cleavage(61.2 * us, 63.5e-3, 48.25e-3));
    tr.on_event(&cleavage(61.3 * us, 63.5e-3, 47.5e-3));
    assert_eq!(tr.outcome, Outcome::Undecided);
    tr.on_event(&cleavage(61.4 * us, 63.5e-3, 47.2e-3));
    tr.on_event(&cleavage(61.5 * us, 63.5e-3, 46.5e-3));
    assert_eq!(tr.outcome, Outcome::ModeSwitch);
    assert_eq!(tr.decided_at, Some(61.5 * us));
    assert_eq!(tr.deciding_crack, Some((61.0 * us, [63.5e-3, 49e-3, 0.0])));
    // the reach over B's cells only, from the tip it started at
    let (d, p) = tr.crack_far.unwrap();
    assert_eq!(p, [63.5e-3, 46.5e-3]);
    assert!((d - 1.5e-3f64.hypot(2.5e-3)).abs() < 1e-12, "{d}");
    // a later cell next to A only is not followed
    tr.on_event(&cleavage(62.0 * us, 60.5e-3, 50.2e-3));
    tr.on_event(&cleavage(62.1 * us, 60.5e-3, 51.0e-3));
    assert_eq!(tr.crack_far.unwrap().1, [63.5e-3, 46.5e-3]);
    // and one next to B is
    tr.on_event(&cleavage(62.2 * us, 63.6e-3, 45.8e-3));
    assert_eq!(tr.crack_far.unwrap().1, [63.6e-3, 45.8e-3]);
}

/// Several cells cleave at the tip while it is still seen running, then the arrest is seen
/// within the speed window: all of them start the crack, from the earliest.
#[test]
fn the_cells_before_the_arrest_is_seen_all_start_the_crack() {
    let us = 1e-6;
    with_tracker(|tr| {
        tr.initiation = Some(30.0 * us);
        // runs at 1 km/s to 12 mm at 52 µs, then stands; the arrest is seen at 54 µs
        for k in 40..=53u32 {
            let t = k as f64 * us;
            let l = (t / us - 40.0).min(12.0) * 1e-3;
            tr.advance(t, 10, l, [50e-3 + l, 49e-3]);
            if k == 52 {
                // three cells at the tip, running down 1.5 mm
                tr.on_event(&cleavage(52.2 * us, 62.2e-3, 48.8e-3));
                tr.on_event(&cleavage(52.6 * us, 62.2e-3, 48.0e-3));
                tr.on_event(&cleavage(53.0 * us, 62.2e-3, 47.3e-3));
            }
        }
        assert!(tr.arrest.is_none() && tr.pending_crack().is_none());
        tr.advance(54.0 * us, 10, 12e-3, [62e-3, 49e-3]);
        assert!(tr.arrest.is_some());
        let k = tr.pending_crack().expect("seeded at the arrest");
        assert_eq!(k.start.0, 52.2 * us, "from the earliest cell");
        assert!((k.growth - 1.5e-3).abs() < 1e-12, "{}", k.growth);
        tr.on_event(&cleavage(54.5 * us, 62.2e-3, 46.7e-3));
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(54.5 * us));
        assert_eq!(tr.deciding_crack.unwrap().0, 52.2 * us);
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
/// the crack is followed through linked events (within 0.5 mm, at least two spacings, of one
/// already in it; the test plate has 2 mm spacing, so 4 mm).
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
        // 3.5 mm below the last crack cell: linked; 6.02 mm from the tip the crack started at
        // ((62, 49) mm), at atan2(-6, 0.5)
        tr.on_event(&cleavage(62.0 * us, 62.5e-3, 43.0e-3));
        let (d, p) = tr.crack_far.unwrap();
        assert!((d - 0.5e-3f64.hypot(6e-3)).abs() < 1e-12, "{d}");
        assert_eq!(p, [62.5e-3, 43.0e-3]);
        let want = (-6.0f64).atan2(0.5).to_degrees();
        assert!((tr.crack_angle().unwrap() - want).abs() < 1e-9);
        assert_eq!(tr.outcome, Outcome::ModeSwitch);
        assert_eq!(tr.decided_at, Some(60.8 * us));
    });
}

/// Dilatational wave speed of the C-300 constants (docs/model.md#wave-speeds).
const C_D: f64 = 5864.0;
/// Shear wave speed (docs/model.md#wave-speeds): no crack runs faster (the Rayleigh speed is
/// below it).
const C_S: f64 = 3134.0;
/// The impact face is held at V until this time and then clamped (docs/model.md#loadings, the
/// paper's loading), which sends a tensile wave into the plate.
const CLAMP_AT: f64 = 47e-6;
/// Allowance for the clamp's velocity ramp (0.5 µs) and the discrete wave front arriving
/// spread out.
const EARLY: f64 = 0.5e-6;

fn replay(name: &str) -> BandTracker {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/classify")
        .join(name);
    shearband_cli::studies::classify::replay(&dir, Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .band
}

/// Recorded 25 m/s runs (history.csv and the cleavage events of `events.csv`, 0.125 mm and
/// 0.0875 mm graded, clamp): the band arrests, and the crack that decides the mode switch
/// starts only once the clamp's tensile wave can have reached the arrested tip, and grows its
/// 2 mm no faster than the shear wave speed. At 0.0875 mm the first-cell rule decided on a
/// two-cell crack at 41.9 µs, 15 µs before that wave could arrive; this replay fails then.
#[test]
fn recorded_25_m_s_runs_mode_switch_on_the_crack_the_clamp_wave_starts() {
    for name in ["zrr-25ms-0125mm", "zrr-25ms-00875mm"] {
        let tr = replay(name);
        assert_eq!(tr.outcome, Outcome::ModeSwitch, "{name}");
        assert!(tr.arrest.is_some(), "{name}");
        let (start, _) = tr.deciding_crack.unwrap();
        let wave = CLAMP_AT + tr.crack_from[0] / C_D;
        assert!(
            start >= wave - EARLY,
            "{name}: crack at {:.1} µs, the clamp's wave reaches the tip at {:.1} µs",
            start * 1e6,
            wave * 1e6
        );
        let t = tr.decided_at.unwrap();
        assert!(
            t - start >= tr.params.grow / C_S,
            "{name}: grew 2 mm in {:.2} µs",
            (t - start) * 1e6
        );
        // the crack the tracker follows runs well beyond the growth that decided it
        assert!(tr.crack_far.unwrap().0 > tr.params.grow, "{name}");
    }
}

/// A recorded 37 m/s run at 0.0875 mm with σ_cr = 7 GPa: a crack forms at the paused tip at
/// 60.8 µs, and the band then runs on from 65 µs, 9 mm past it by 71 µs. The band did not stay
/// arrested, so by docs/model.md#outcomes this is not a mode switch (the first-cell rule said
/// it was).
#[test]
fn a_recorded_band_that_runs_past_its_tip_crack_is_not_a_mode_switch() {
    let tr = replay("zrr-37ms-00875mm-scr7");
    assert_eq!(tr.outcome, Outcome::Undecided);
    assert!(tr.passed_cracks >= 1);
    let k = tr.passed_crack.unwrap();
    assert!(tr.length >= k.length + tr.params.near);
}

/// A recorded 33 m/s run at 0.125 mm with the tied m = 2 band and cleavage with a length at
/// K_c = 100 MPa√m (the fixture's `case.toml`, `shearband run case.toml`; cleavage events only): the band pauses at
/// 4.2 mm, a crack starts at its tip at 58.1 µs as it creeps on at 110-150 m/s (above the
/// arrest speed, so "running"), and runs 12 mm down at about −64° while the band, running and
/// pausing, ends at 11.4 mm. Until 2026-12-24 a crack at a running tip started nothing and
/// the run was undecided; followed, it outgrows the band's run since it started and is the
/// mode switch, decided within 2 µs of its start (as at 0.0625 mm: 59.5 µs).
#[test]
fn a_crack_that_outruns_a_creeping_band_is_the_mode_switch() {
    let tr = replay("zrr-33ms-0125mm-kc100");
    assert_eq!(tr.outcome, Outcome::ModeSwitch);
    let (start, at) = tr.deciding_crack.unwrap();
    let decided = tr.decided_at.unwrap();
    assert!(
        (58e-6..59e-6).contains(&start) && decided - start < 2e-6,
        "{start} {decided}"
    );
    // started at the band's tip (within `near`), then outran the band's whole later run
    let d = (at[0] - tr.crack_from[0]).hypot(at[1] - tr.crack_from[1]);
    assert!(d <= tr.params.near, "{d}");
    let k = tr.kink_deg.unwrap();
    assert!(
        (tr.params.kink_min_deg..=tr.params.kink_max_deg).contains(&k),
        "{k}"
    );
    assert!(tr.crack_far.unwrap().0 > 10e-3, "{:?}", tr.crack_far);
    assert!(tr.length < 12e-3, "the band stopped short: {}", tr.length);
}

/// A crack at an arrested tip that grows back along the band (more than 150° off its line) is
/// not the mode switch: the 1 mm map's 200 mm plate at 25 m/s "mode-switched" on one that grew
/// at +157° from +x toward the notch (docs/validation.md, "The failure-mode map").
#[test]
fn a_crack_that_grows_back_along_the_band_is_not_the_mode_switch() {
    let us = 1e-6;
    with_tracker(|tr| {
        arrested_at_12_mm(tr);
        // 1 mm behind the tip, growing back toward the notch and a little up: 2.6 mm at 170°
        // from +x, 175° off the band's line (from (50, 50) to (62, 49) mm)
        tr.on_event(&cleavage(60.0 * us, 61.0e-3, 49.0e-3));
        tr.on_event(&cleavage(60.5 * us, 59.7e-3, 49.2e-3));
        tr.on_event(&cleavage(61.0 * us, 58.44e-3, 49.45e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        let k = tr.off_line_crack.expect("grown, off the kink range");
        assert!(k.growth >= tr.params.grow);
        assert!(k.kink_deg().unwrap() > tr.params.kink_max_deg);
        assert!(!tr.settled());
        tr.finish();
        assert_eq!(tr.outcome, Outcome::Undecided);
    });
}

/// A band whose tip is nearer than `near` (3 mm) to the far edge starts no tip crack: what is
/// left of the ligament is no longer than "at the tip" (the 0.125 mm 200 mm plate at 25 m/s
/// stopped 1.9 mm short and was counted a mode switch).
#[test]
fn a_crack_ahead_of_a_band_that_all_but_ran_through_starts_nothing() {
    let us = 1e-6;
    with_tracker(|tr| {
        tr.initiation = Some(15e-6);
        tr.length = 48.1e-3;
        tr.tip = [98.1e-3, 49e-3];
        tr.arrest = Some((67e-6, 48.1e-3));
        tr.on_event(&cleavage(68.0 * us, 98.5e-3, 48.0e-3));
        tr.on_event(&cleavage(68.5 * us, 98.5e-3, 46.0e-3));
        tr.on_event(&cleavage(69.0 * us, 98.5e-3, 44.0e-3));
        assert_eq!(tr.outcome, Outcome::Undecided);
        assert!(tr.pending_crack().is_none());
        assert_eq!(tr.edge_tip_cleavage.unwrap().0, 68.0 * us);
    });
}

/// The penetration reach is a length (`edge`, 1 mm), not two spacings: the same tip position
/// decides on the 0.25 mm and the 0.5 mm plate; on the 2 mm plate the reach is one spacing,
/// since no cell centre comes nearer than half a spacing to the edge.
#[test]
fn the_penetration_reach_is_a_length() {
    let us = 1e-6;
    for (spacing, reach) in [(0.25e-3, 1e-3), (0.5e-3, 1e-3), (2e-3, 2e-3)] {
        let mut tr = tracker(spacing);
        tr.initiation = Some(15e-6);
        let x = 100e-3 - reach - 0.05e-3;
        tr.advance(60.0 * us, 10, x - 50e-3, [x, 49e-3]);
        assert_eq!(tr.outcome, Outcome::Undecided, "h {spacing}: 0.05 mm short");
        let x = 100e-3 - reach + 0.05e-3;
        tr.advance(61.0 * us, 10, x - 50e-3, [x, 49e-3]);
        assert_eq!(tr.outcome, Outcome::Penetrates, "h {spacing}");
        assert_eq!(tr.decided_at, Some(61.0 * us));
    }
}

/// The peak band speed is a running tip's: the last `near` (3 mm) of ligament failing at once
/// (a jump of the tip to the far edge within one output step) is not counted, though the
/// tip's speed at that step reads it (docs/model.md#outcomes).
#[test]
fn the_far_edges_collapse_is_not_the_peak_band_speed() {
    let us = 1e-6;
    let mut tr = tracker(0.25e-3);
    // 1 km/s from 15 µs: 1 mm a microsecond, the tip at x = 95 mm at 60 µs (4 mm short of
    // the penetration line at 99 mm)
    for k in 16..=60 {
        let t = k as f64 * us;
        let l = (k - 15) as f64 * 1e-3;
        tr.advance(t, 10 * k as u32, l, [50e-3 + l, 49e-3]);
    }
    assert!((tr.peak_speed - 1000.0).abs() < 1e-6, "{}", tr.peak_speed);
    // then the rest at once: 4.5 mm in one microsecond
    tr.advance(61.0 * us, 700, 49.5e-3, [99.5e-3, 49e-3]);
    assert_eq!(tr.outcome, Outcome::Penetrates);
    assert!(tr.speed > 2500.0, "the step's own speed {}", tr.speed);
    assert!((tr.peak_speed - 1000.0).abs() < 1e-6, "{}", tr.peak_speed);
}
