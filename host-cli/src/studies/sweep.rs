//! `shearband sweep`: a set of impact velocities run in parallel (one run per worker), a
//! table of outcomes, an optional bisection for the transition velocity, and one figure with
//! every run's band length and speed history (the paper's Fig. 15).

use crate::case::CaseFile;
use crate::outputs::{OutputSpec, Outputs};
use crate::records::{Stop, Summary};
use crate::run::checkpoint::{self, Ident};
use crate::run::{run, CheckpointOptions, RunOptions};
use shearband_core::{Outcome, SceneSpec};
use std::path::{Path, PathBuf};

/// One finished run of a sweep.
pub struct SweepRow {
    /// Impact velocity (m/s).
    pub velocity: f64,
    /// The run's summary.
    pub summary: Summary,
    /// Band history `[t, length, speed, peak T]`.
    pub series: Vec<[f64; 4]>,
}

/// Parse `20..40/2` (from, to inclusive, step) or `25,33,37`.
pub fn parse_velocities(s: &str) -> Result<Vec<f64>, String> {
    let bad = || {
        format!(
            "--velocities {s}: expected FROM..TO/STEP (e.g. 20..40/2) or a list (25,33,37), in m/s"
        )
    };
    if let Some((range, step)) = s.split_once('/') {
        let (a, b) = range.split_once("..").ok_or_else(bad)?;
        let (a, b, st): (f64, f64, f64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
            step.trim().parse().map_err(|_| bad())?,
        );
        if !(a.is_finite() && b.is_finite() && st > 0.0 && b >= a && (b - a) / st <= 1000.0) {
            return Err(bad());
        }
        let n = ((b - a) / st + 1e-9).floor() as usize;
        return checked(s, (0..=n).map(|i| a + i as f64 * st).collect());
    }
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    let v = v.map_err(|_| bad())?;
    if v.is_empty() {
        return Err(bad());
    }
    checked(s, v)
}

/// Fastest impact a sweep runs (m/s): far beyond the model's range, and each run's
/// directory is named by its velocity.
const SWEEP_MAX_VELOCITY: f64 = 1e4;

/// Each velocity positive, at most [`SWEEP_MAX_VELOCITY`], and listed once (two runs of one
/// velocity would write into one directory).
fn checked(s: &str, v: Vec<f64>) -> Result<Vec<f64>, String> {
    if let Some(x) = v
        .iter()
        .find(|x| !(x.is_finite() && **x > 0.0 && **x <= SWEEP_MAX_VELOCITY))
    {
        return Err(format!(
            "--velocities {s}: {x:.4e} m/s: each velocity must be above 0 and at most {SWEEP_MAX_VELOCITY} m/s"
        ));
    }
    for (i, x) in v.iter().enumerate() {
        if v[..i].contains(x) {
            return Err(format!("--velocities {s}: {x} m/s is listed twice"));
        }
    }
    Ok(v)
}

/// Run velocity `v` into `dir/v<v>`. With `resume`, a run of the same case already there is
/// not run again: one that ended is read back from its final checkpoint (built, restored,
/// not stepped), one that was interrupted continues from its checkpoint; any other is run
/// from the start. Once the sweep is interrupted ([`crate::run::INTERRUPTED`]) no run is
/// started or resumed any more: `None` (setting up each queued run only to checkpoint it at
/// its first step cost a set-up and a checkpoint apiece, hundreds of MB at the finest
/// spacings); `sweep --resume` runs them later.
fn one(
    case: &str,
    spec: &SceneSpec,
    v: f64,
    dir: &Path,
    resume: bool,
) -> Result<Option<SweepRow>, String> {
    let mut s = spec.clone();
    s.set_impact_velocity(v);
    let case_toml = CaseFile::from(&s).to_toml();
    // each velocity is a case of its own, checked once here
    let s = shearband_core::Scene::new_checked(s).map_err(|e| format!("invalid case: {e}"))?;
    let run_dir = dir.join(format!("v{v}"));
    let ospec = OutputSpec {
        dir: run_dir.clone(),
        csv: true,
        vtu_every: None,
        plots: false,
        mcap: None,
        summary_json: None,
        case_toml: case_toml.clone(),
        dim3: s.spec().dim == 3,
    };
    let opts = RunOptions {
        threads: 1,
        // a decided outcome is final: the rest of the run would change no row
        stop_when_decided: true,
        checkpoint: Some(CheckpointOptions {
            dir: run_dir.clone(),
            every: None,
            stop_at: None,
            ident: Ident {
                argv: Vec::new(),
                cwd: PathBuf::new(),
                case_hash: checkpoint::fnv(case_toml.as_bytes()),
            },
            keep_final: true,
        }),
        ..Default::default()
    };
    let ck = checkpoint::read(&run_dir.join(checkpoint::FILE))
        .ok()
        .filter(|ck| resume && ck.ident.case_hash == checkpoint::fnv(case_toml.as_bytes()));
    let stopped = || crate::run::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed);
    if let Some(ck) = ck {
        if ck.looped.ended.is_some() {
            let summary = crate::run::ended_summary(case, s, &opts, &ck)?;
            return Ok(Some(SweepRow {
                velocity: v,
                series: ck.outputs.series.clone(),
                summary,
            }));
        }
        if stopped() {
            return Ok(None);
        }
        let mut open =
            |sim: &shearband_core::Sim<'_>| Outputs::resume(ospec.clone(), &ck.outputs, case, sim);
        let (summary, out) = crate::run::resume(case, s, &opts, &ck, &mut open)?;
        return Ok(Some(SweepRow {
            velocity: v,
            series: out.series().to_vec(),
            summary,
        }));
    }
    if stopped() {
        return Ok(None);
    }
    let mut out = Outputs::new(ospec).map_err(|e| e.to_string())?;
    let summary = run(case, s, &opts, &mut out)?;
    Ok(Some(SweepRow {
        velocity: v,
        series: out.series().to_vec(),
        summary,
    }))
}

/// Run every velocity with `jobs` runs at a time, in the given order of the results (the runs
/// not started after an interrupt left out: see [`one`]).
pub fn sweep(
    case: &str,
    spec: &SceneSpec,
    velocities: &[f64],
    jobs: usize,
    dir: &Path,
    resume: bool,
) -> Result<Vec<SweepRow>, String> {
    let p = crate::pool(jobs);
    use rayon::prelude::*;
    p.install(|| {
        velocities
            .par_iter()
            .map(|&v| one(case, spec, v, dir, resume))
            .collect::<Result<Vec<_>, String>>()
            .map(|rows| rows.into_iter().flatten().collect())
    })
}

/// Run every velocity of every cell (`(directory, case)`), `jobs` runs at a time across all
/// of them: each cell's rows in the order of `velocities`.
pub fn sweep_cells(
    case: &str,
    cells: &[(PathBuf, SceneSpec)],
    velocities: &[f64],
    jobs: usize,
    resume: bool,
) -> Result<Vec<Vec<SweepRow>>, String> {
    let p = crate::pool(jobs);
    use rayon::prelude::*;
    let work: Vec<(usize, f64)> = (0..cells.len())
        .flat_map(|c| velocities.iter().map(move |&v| (c, v)))
        .collect();
    let rows: Vec<Option<(usize, SweepRow)>> = p.install(|| {
        work.par_iter()
            .map(|&(c, v)| {
                one(case, &cells[c].1, v, &cells[c].0, resume).map(|r| r.map(|r| (c, r)))
            })
            .collect::<Result<_, String>>()
    })?;
    let mut out: Vec<Vec<SweepRow>> = cells.iter().map(|_| Vec::new()).collect();
    for (c, r) in rows.into_iter().flatten() {
        out[c].push(r);
    }
    Ok(out)
}

/// The grid's table: a `loading,height_mm` prefix on each cell's [`table_csv`] rows.
pub fn grid_csv(cells: &[(String, f64, Vec<SweepRow>)]) -> String {
    let mut out = String::new();
    for (k, (loading, height, rows)) in cells.iter().enumerate() {
        let t = table_csv(rows);
        for (i, line) in t.lines().enumerate() {
            if i == 0 {
                if k == 0 {
                    out.push_str(&format!("loading,height_mm,{line}\n"));
                }
                continue;
            }
            out.push_str(&format!("{loading},{},{line}\n", height * 1e3));
        }
    }
    out
}

/// A transition bracket (m/s) and the runs made to find it.
pub type Bisection = (Option<(f64, f64)>, Vec<SweepRow>);

/// Where the decided outcomes change along the velocity: each adjacent pair `(v₁, o₁, v₂, o₂)`
/// with `o₁ ≠ o₂`, in increasing velocity, `undecided` runs left out.
pub fn changes(runs: &[(f64, Outcome)]) -> Vec<(f64, Outcome, f64, Outcome)> {
    let mut d: Vec<(f64, Outcome)> = runs
        .iter()
        .copied()
        .filter(|r| r.1 != Outcome::Undecided)
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d.windows(2)
        .filter(|w| w[0].1 != w[1].1)
        .map(|w| (w[0].0, w[0].1, w[1].0, w[1].1))
        .collect()
}

/// Whether the outcomes follow the paper's order: no `penetrates` below a `mode-switch` or
/// `brittle` run. When they do not, a single transition velocity does not describe the sweep.
pub fn monotonic(runs: &[(f64, Outcome)]) -> bool {
    !runs
        .iter()
        .any(|p| p.1 == Outcome::Penetrates && runs.iter().any(|m| stops(m.1) && m.0 > p.0))
}

/// Whether the band did not run through: a `mode-switch` or a `brittle` outcome.
fn stops(o: Outcome) -> bool {
    o == Outcome::ModeSwitch || o == Outcome::Brittle
}

/// The lowest bracket `(v₁, v₂)` where a `mode-switch` (or `brittle`) run is followed by a
/// `penetrates` one in increasing velocity (see [`changes`]).
pub fn bracket(runs: &[(f64, Outcome)]) -> Option<(f64, f64)> {
    changes(runs)
        .into_iter()
        .find(|c| stops(c.1) && c.3 == Outcome::Penetrates)
        .map(|c| (c.0, c.2))
}

/// The velocities and outcomes of `rows`.
pub fn outcomes(rows: &[SweepRow]) -> Vec<(f64, Outcome)> {
    rows.iter()
        .map(|r| (r.velocity, r.summary.band.outcome))
        .collect()
}

/// Bisect the lowest `mode-switch`/`penetrates` bracket of [`bracket`] `steps` times; returns
/// the bracket and the extra runs. For outcomes in the paper's order this is the highest
/// `mode-switch` velocity below the lowest `penetrates` one.
pub fn find_transition(
    case: &str,
    spec: &SceneSpec,
    rows: &[SweepRow],
    steps: u32,
    dir: &Path,
    resume: bool,
) -> Result<Bisection, String> {
    let Some((mut lo, mut hi)) = bracket(&outcomes(rows)) else {
        return Ok((None, Vec::new()));
    };
    let mut extra = Vec::new();
    for _ in 0..steps {
        let mid = 0.5 * (lo + hi);
        let Some(r) = one(case, spec, mid, dir, resume)? else {
            break;
        };
        match r.summary.band.outcome {
            Outcome::Penetrates => hi = mid,
            Outcome::ModeSwitch | Outcome::Brittle => lo = mid,
            Outcome::Undecided => {
                extra.push(r);
                break;
            }
        }
        extra.push(r);
    }
    Ok((Some((lo, hi)), extra))
}

fn opt_us(v: Option<f64>) -> String {
    v.map(|t| format!("{:.1}", t * 1e6))
        .unwrap_or_else(|| "-".into())
}

/// The table as CSV.
pub fn table_csv(rows: &[SweepRow]) -> String {
    let mut s = String::from("velocity_m_s,outcome,decided_us,initiation_us,arrest_us,arrest_length_mm,band_length_mm,peak_band_speed_m_s,peak_temperature_K,first_cleavage_us,crack_start_us,crack_reach_mm,crack_angle_deg,wall_s,stop\n");
    for r in rows {
        let b = &r.summary.band;
        s.push_str(&format!(
            "{},{},{},{},{},{},{:.3},{:.1},{:.1},{},{},{},{},{:.2},{}\n",
            r.velocity,
            b.outcome.name(),
            opt_us(b.decided_at),
            opt_us(b.initiation),
            opt_us(b.arrest.map(|a| a.0)),
            b.arrest
                .map(|a| format!("{:.2}", a.1 * 1e3))
                .unwrap_or_else(|| "-".into()),
            b.length * 1e3,
            b.peak_speed,
            b.peak_temperature,
            opt_us(b.first_cleavage.map(|c| c.0)),
            opt_us(b.deciding_crack.map(|c| c.0)),
            b.crack_far
                .map(|c| format!("{:.2}", c.0 * 1e3))
                .unwrap_or_else(|| "-".into()),
            b.crack_angle()
                .map(|a| format!("{a:.0}"))
                .unwrap_or_else(|| "-".into()),
            r.summary.wall,
            match r.summary.stop {
                Stop::Finished => "finished",
                Stop::Decided => "decided",
                Stop::Interrupted => "interrupted",
                Stop::Failed(_) => "failed",
                Stop::DiskFull => "disk full",
            }
        ));
    }
    s
}

/// The table as JSON: one summary object per run.
pub fn table_json(rows: &[SweepRow], transition: Option<(f64, f64)>) -> String {
    let runs: Vec<String> = rows
        .iter()
        .map(|r| crate::outputs::summary_json(&r.summary))
        .collect();
    let tr = match transition {
        Some((a, b)) => format!(
            "{{\"between_m_s\": [{a}, {b}], \"estimate_m_s\": {}}}",
            0.5 * (a + b)
        ),
        None => "null".into(),
    };
    let oc = outcomes(rows);
    let ch: Vec<String> = changes(&oc)
        .iter()
        .map(|c| {
            format!(
                "{{\"from_m_s\": {}, \"from\": \"{}\", \"to_m_s\": {}, \"to\": \"{}\"}}",
                c.0,
                c.1.name(),
                c.2,
                c.3.name()
            )
        })
        .collect();
    format!(
        "{{\n\"transition\": {tr},\n\"monotonic\": {},\n\"changes\": [{}],\n\"runs\": [\n{}]\n}}\n",
        monotonic(&oc),
        ch.join(", "),
        runs.join(",\n")
    )
}

/// Write `sweep.csv`, `sweep.json` and `sweep.svg` into `dir`.
pub fn write(
    dir: &Path,
    rows: &[SweepRow],
    transition: Option<(f64, f64)>,
) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let files = vec![
        dir.join("sweep.csv"),
        dir.join("sweep.json"),
        dir.join("sweep.svg"),
    ];
    std::fs::write(&files[0], table_csv(rows))?;
    std::fs::write(&files[1], table_json(rows, transition))?;
    let runs: Vec<(String, Vec<[f64; 4]>)> = rows
        .iter()
        .map(|r| {
            (
                format!("{} m/s: {}", r.velocity, r.summary.band.outcome.name()),
                r.series.clone(),
            )
        })
        .collect();
    let v = rows.iter().map(|r| r.velocity);
    let title = format!(
        "sweep of {}, v₀ = {}–{} m/s: {} runs",
        rows.first().map_or("", |r| r.summary.case.as_str()),
        v.clone().fold(f64::INFINITY, f64::min),
        v.fold(f64::NEG_INFINITY, f64::max),
        rows.len()
    );
    std::fs::write(&files[2], crate::plot::band_svg(&title, &runs, None))?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use Outcome::*;

    #[test]
    fn the_paper_order_has_one_bracket() {
        let r = [
            (20.0, ModeSwitch),
            (25.0, ModeSwitch),
            (30.0, Penetrates),
            (35.0, Penetrates),
        ];
        assert!(monotonic(&r));
        assert_eq!(bracket(&r), Some((25.0, 30.0)));
        assert_eq!(changes(&r), vec![(25.0, ModeSwitch, 30.0, Penetrates)]);
    }

    #[test]
    fn undecided_runs_do_not_split_a_bracket() {
        let r = [(30.0, Penetrates), (20.0, ModeSwitch), (25.0, Undecided)];
        assert_eq!(bracket(&r), Some((20.0, 30.0)));
        assert!(monotonic(&r));
    }

    #[test]
    fn a_penetration_below_a_mode_switch_is_reported() {
        // the shape of the 0.125 mm zrr sweep (docs/validation.md)
        let r = [
            (24.0, Penetrates),
            (25.0, ModeSwitch),
            (36.0, ModeSwitch),
            (37.0, Penetrates),
            (40.0, ModeSwitch),
        ];
        assert!(!monotonic(&r));
        assert_eq!(
            bracket(&r),
            Some((36.0, 37.0)),
            "the lowest mode-switch to penetrates step"
        );
        assert_eq!(changes(&r).len(), 3);
        let r = [(24.0, Penetrates), (32.0, ModeSwitch), (40.0, ModeSwitch)];
        assert_eq!(bracket(&r), None);
        assert!(!monotonic(&r));
    }
}
