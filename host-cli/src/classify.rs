//! Replaying a recorded run through the failure-mode classifier (`shearband classify`).
//!
//! A run calls the tracker at every output step with what it then writes to `history.csv`
//! (band cells, length and tip) after feeding it the cleavage events drained since the last
//! one (`events.csv`). Replaying those two files through a fresh [`BandTracker`] therefore
//! gives the run's own classification, up to the rounding of the files (0.1 µm in lengths,
//! 1 ps in times), and lets a finished run be classified again with other tracker settings
//! without running it again.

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

/// Columns of a CSV header, by name.
fn columns<'a>(file: &str, header: &'a str, want: &[&str]) -> Result<Vec<usize>, String> {
    let names: Vec<&'a str> = header.trim_end().split(',').collect();
    want.iter()
        .map(|w| {
            names
                .iter()
                .position(|n| n == w)
                .ok_or_else(|| format!("{file}: no column `{w}` in its header"))
        })
        .collect()
}

fn num(file: &str, line: usize, field: &str) -> Result<f64, String> {
    let v: f64 = field
        .trim()
        .parse()
        .map_err(|_| format!("{file}:{line}: `{field}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{file}:{line}: `{field}` is not finite"))
    }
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
    let mut ev_lines = ev_text.lines();
    let head = ev_lines.next().ok_or(format!("{ev_name}: empty"))?;
    let c = columns(
        &ev_name,
        head,
        &["time_us", "kind", "point", "x_mm", "y_mm", "z_mm"],
    )?;
    let mut events = Vec::new();
    for (i, l) in ev_lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() <= *c.iter().max().unwrap_or(&0) {
            return Err(format!("{ev_name}:{}: too few fields", i + 2));
        }
        if f[c[1]] != "cleavage" {
            continue;
        }
        let n = |k: usize| num(&ev_name, i + 2, f[c[k]]);
        events.push(Event {
            time: n(0)? * 1e-6,
            point: n(2)? as u32,
            kind: EventKind::Cleavage,
            at: [n(3)? * 1e-3, n(4)? * 1e-3, n(5)? * 1e-3],
        });
    }

    let h_name = dir.join("history.csv").display().to_string();
    let h_text = read("history.csv")?;
    let mut h_lines = h_text.lines();
    let head = h_lines.next().ok_or(format!("{h_name}: empty"))?;
    let c = columns(
        &h_name,
        head,
        &[
            "time_us",
            "band_cells",
            "band_length_mm",
            "tip_x_mm",
            "tip_y_mm",
            "peak_temperature_K",
        ],
    )
    .map_err(|e| {
        format!("{e} (classify reads the history of a single-process run; a split run's differs)")
    })?;
    let (mut next, mut rows, mut end) = (0usize, 0usize, 0.0);
    let lines: Vec<&str> = h_lines.collect();
    for (i, l) in lines.iter().enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() <= *c.iter().max().unwrap_or(&0) {
            return Err(format!("{h_name}:{}: too few fields", i + 2));
        }
        let n = |k: usize| num(&h_name, i + 2, f[c[k]]);
        let t = n(0)? * 1e-6;
        // the events drained at this output step: all up to its time (both rounded to 1 ps);
        // at the last row all that are left (a failed step's events carry the time it would
        // have reached, and the run's final record drains them too)
        let last = i + 1 == lines.len();
        while next < events.len() && (last || events[next].time <= t + 1e-12) {
            band.on_event(&events[next]);
            next += 1;
        }
        band.peak_temperature = n(5)?;
        let cells = n(1)?;
        if cells < 0.0 || cells > u32::MAX as f64 {
            return Err(format!("{h_name}:{}: band_cells out of range", i + 2));
        }
        band.advance(t, cells as u32, n(2)? * 1e-3, [n(3)? * 1e-3, n(4)? * 1e-3]);
        rows += 1;
        end = t;
    }
    if rows == 0 {
        return Err(format!("{h_name}: no rows"));
    }
    band.finish();
    Ok(Replay {
        band,
        rows,
        cleavages: next,
        end,
    })
}
