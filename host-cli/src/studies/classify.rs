//! Replaying a recorded run through the failure-mode classifier (`shearband classify`).
//!
//! A run calls the tracker at every output step with what it then writes to `history.csv`
//! (band cells, length and tip) after feeding it the cleavage events drained since the last
//! one (`events.csv`). Replaying those two files through a fresh [`BandTracker`] therefore
//! gives the run's own classification, up to the rounding of the files (0.1 µm in lengths,
//! 1 ps in times), and lets a finished run be classified again with other tracker settings
//! without running it again.

use crate::studies::table::{columns, number};
use shearband_core::{BandTracker, Event, EventKind, Scene, TrackParams};
use std::path::Path;

/// What a replay read, besides the tracker.
#[derive(Debug)]
pub struct Replay {
    /// The tracker after the last history row and [`BandTracker::finish`].
    pub band: BandTracker,
    /// History rows replayed.
    pub rows: usize,
    /// Cleavage events replayed.
    pub cleavages: usize,
    /// Time of the last history row (s).
    pub end: f64,
}

/// Replay the run in `dir` (its `case.toml`, `history.csv` and `events.csv`) with `params`.
pub fn replay(dir: &Path, params: TrackParams) -> Result<Replay, String> {
    let read = |name: &str| {
        let p = dir.join(name);
        std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))
    };
    let case = read("case.toml")?;
    let spec = crate::case::CaseFile::parse(&case)
        .and_then(|c| c.to_spec())
        .map_err(|e| format!("{}: {e}", dir.join("case.toml").display()))?;
    let t0 = spec.material.t0;
    let scene = Scene::new_checked(spec)
        .map_err(|e| format!("{}: invalid case: {e}", dir.join("case.toml").display()))?;
    let mut band = BandTracker::for_scene(&scene, t0, params);

    // the cleavage events, in file order (the order the run fed them)
    let ev_name = dir.join("events.csv").display().to_string();
    let ev_text = read("events.csv")?;
    let mut events = Vec::new();
    let want = ["time_us", "kind", "point", "x_mm", "y_mm", "z_mm"];
    for (line, f) in columns(&ev_name, &ev_text, &want)? {
        if f[1] != "cleavage" {
            continue;
        }
        let n = |k: usize| number(&ev_name, line, f[k]);
        events.push(Event {
            time: n(0)? * 1e-6,
            point: n(2)? as u32,
            kind: EventKind::Cleavage,
            at: [n(3)? * 1e-3, n(4)? * 1e-3, n(5)? * 1e-3],
        });
    }

    let h_name = dir.join("history.csv").display().to_string();
    let h_text = read("history.csv")?;
    let want = [
        "time_us",
        "band_cells",
        "band_length_mm",
        "tip_x_mm",
        "tip_y_mm",
        "peak_temperature_K",
    ];
    let rows = columns(&h_name, &h_text, &want).map_err(|e| {
        format!("{e} (classify reads the history of a single-process run; a split run's differs)")
    })?;
    let mut next = 0usize;
    for (i, (line, f)) in rows.iter().enumerate() {
        let n = |k: usize| number(&h_name, *line, f[k]);
        let t = n(0)? * 1e-6;
        // the events drained at this output step: all up to its time (both rounded to 1 ps);
        // at the last row all that are left (a failed step's events carry the time it would
        // have reached; a failed run writes them to events.csv without a history row)
        let last = i + 1 == rows.len();
        while next < events.len() && (last || events[next].time <= t + 1e-12) {
            band.on_event(&events[next]);
            next += 1;
        }
        band.peak_temperature = n(5)?;
        let cells = n(1)?;
        if cells < 0.0 || cells > u32::MAX as f64 {
            return Err(format!("{h_name}:{line}: band_cells out of range"));
        }
        band.advance(t, cells as u32, n(2)? * 1e-3, [n(3)? * 1e-3, n(4)? * 1e-3]);
    }
    let Some((line, f)) = rows.last() else {
        return Err(format!("{h_name}: no rows"));
    };
    band.finish();
    Ok(Replay {
        band,
        rows: rows.len(),
        cleavages: next,
        end: number(&h_name, *line, f[0])? * 1e-6,
    })
}
