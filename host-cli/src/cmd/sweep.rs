//! `shearband sweep`: a set of impact velocities, their outcomes, and optionally the
//! transition velocity.

use crate::cmd::case::{load, CaseArgs};
use crate::cmd::on_interrupt;
use crate::exit::{Exit, Fail};
use shearband_cli::studies::sweep;
use std::path::PathBuf;

/// The arguments of `sweep`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// FROM..TO/STEP (m/s), e.g. 20..40/2, or a list 25,33,37.
    #[arg(long, default_value = "25,33,37")]
    velocities: String,
    /// Runs at a time (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Bisect between mode-switch and penetrates this many times.
    #[arg(long)]
    find_transition: Option<u32>,
    /// Output directory (default runs/sweep-<case>).
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Continue an interrupted sweep in its output directory: velocities whose runs ended
    /// are not run again (read back from their final checkpoints), interrupted runs continue
    /// from their checkpoints, the rest run from the start. Runs of another case are run
    /// again.
    #[arg(long)]
    resume: bool,
    /// Plate heights of the zrr presets, e.g. 100mm,150mm,200mm: with --loadings, a grid
    /// sweep (every height × loading × velocity, one directory per height and loading, a
    /// `grid.csv` table and the failure-mode map `map.svg`).
    #[arg(long)]
    heights: Option<String>,
    /// Loadings of the notched presets, e.g. clamp,projectile (see `run --loading`).
    #[arg(long)]
    loadings: Option<String>,
}

/// Run the sweep, print its table and write its files.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let (name, scene) = load(&args.case)?;
    let spec = scene.spec().clone();
    let vs = sweep::parse_velocities(&args.velocities).map_err(Fail::input)?;
    let jobs = if args.jobs == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        args.jobs
    };
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/sweep-{name}")));
    if args.heights.is_some() || args.loadings.is_some() {
        return grid(&args, &name, &vs, jobs, &dir);
    }
    on_interrupt();
    eprintln!("sweep {name}: {} velocities, {jobs} at a time", vs.len());
    let mut rows =
        sweep::sweep(&name, &spec, &vs, jobs, &dir, args.resume).map_err(Fail::output)?;
    let mut transition = None;
    let skipped = not_started(&vs, &rows);
    if let Some(n) = args.find_transition.filter(|_| skipped.is_empty()) {
        let (t, extra) = sweep::find_transition(&name, &spec, &rows, n, &dir, args.resume)
            .map_err(Fail::output)?;
        transition = t;
        rows.extend(extra);
    }
    rows.sort_by(|a, b| a.velocity.total_cmp(&b.velocity));
    say_not_started("", &skipped);
    say_raw!("{}", sweep::table_csv(&rows).replace(',', "\t"));
    let oc = sweep::outcomes(&rows);
    for c in sweep::changes(&oc) {
        say!(
            "outcome changes between {} m/s ({}) and {} m/s ({})",
            c.0,
            c.1.name(),
            c.2,
            c.3.name()
        );
    }
    if !sweep::monotonic(&oc) {
        say!("the outcomes are not in the paper's order (a penetration below a mode switch): one transition velocity does not describe this sweep");
    }
    match transition {
        Some((a, b)) => say!("transition between {a:.2} and {b:.2} m/s (estimate {:.2}); experiment (C-300): about 29.6 m/s", 0.5 * (a + b)),
        None if args.find_transition.is_some() => say!("no mode-switch/penetrates bracket in this sweep: no transition estimate"),
        None => {}
    }
    let files = sweep::write(&dir, &rows, transition).map_err(|e| Fail::output(e.to_string()))?;
    for f in files {
        say!("  {}", f.display());
    }
    if interrupted_sweep(&rows) {
        eprintln!(
            "interrupted: the same command with --resume continues the sweep (runs that ended are not run again)"
        );
        return Ok(Exit::Interrupted);
    }
    Ok(Exit::Done)
}

/// A grid sweep: every plate height × loading × velocity, all runs `jobs` at a time; each
/// cell's table and figure in its own directory, the grid's table and map at the top.
fn grid(
    args: &Args,
    name: &str,
    vs: &[f64],
    jobs: usize,
    dir: &std::path::Path,
) -> Result<Exit, Fail> {
    let list = |v: &Option<String>| -> Vec<Option<String>> {
        match v {
            Some(t) => t.split(',').map(|x| Some(x.trim().to_string())).collect(),
            None => vec![None],
        }
    };
    let (heights, loadings) = (list(&args.heights), list(&args.loadings));
    for l in loadings.iter().flatten() {
        if !["clamp", "release", "projectile"].contains(&l.as_str()) {
            return Err(Fail::input(format!(
                "--loadings {l}: allowed are clamp, release and projectile"
            )));
        }
    }
    let mut cells = Vec::new();
    let mut keys = Vec::new();
    for h in &heights {
        for l in &loadings {
            let c = args.case.with_cell(h.as_deref(), l.as_deref());
            let (_, scene) = load(&c)?;
            let spec = scene.spec().clone();
            let label = l.clone().unwrap_or_else(|| "default".into());
            let sub = format!("h{}-{label}", (spec.size[1] * 1e3 * 1e6).round() / 1e6);
            keys.push((label, spec.size[1]));
            cells.push((dir.join(sub), spec));
        }
    }
    on_interrupt();
    eprintln!(
        "sweep {name}: {} heights x {} loadings x {} velocities = {} runs, {jobs} at a time",
        heights.len(),
        loadings.len(),
        vs.len(),
        cells.len() * vs.len()
    );
    let rows = sweep::sweep_cells(name, &cells, vs, jobs, args.resume).map_err(Fail::output)?;
    let mut table = Vec::new();
    let mut points = Vec::new();
    let mut interrupted = false;
    for ((cdir, spec), (mut rs, (label, height))) in cells.iter().zip(rows.into_iter().zip(keys)) {
        let mut transition = None;
        let skipped = not_started(vs, &rs);
        if let Some(n) = args.find_transition.filter(|_| skipped.is_empty()) {
            let (t, extra) = sweep::find_transition(name, spec, &rs, n, cdir, args.resume)
                .map_err(Fail::output)?;
            transition = t;
            rs.extend(extra);
        }
        rs.sort_by(|a, b| a.velocity.total_cmp(&b.velocity));
        say_not_started(&format!("{label}, height {} mm: ", height * 1e3), &skipped);
        if !rs.is_empty() {
            sweep::write(cdir, &rs, transition).map_err(|e| Fail::output(e.to_string()))?;
        }
        let oc = sweep::outcomes(&rs);
        let line: Vec<String> = oc
            .iter()
            .map(|(v, o)| format!("{v} {}", o.name()))
            .collect();
        say!("{label}, height {} mm: {}", height * 1e3, line.join(", "));
        if let Some((a, b)) = transition {
            say!("  transition between {a:.2} and {b:.2} m/s");
        }
        interrupted |= interrupted_sweep(&rs);
        points.extend(oc.iter().map(|&(v, o)| shearband_cli::plot::MapPoint {
            loading: label.clone(),
            height,
            velocity: v,
            outcome: o,
        }));
        table.push((label, height, rs));
    }
    std::fs::create_dir_all(dir).map_err(|e| Fail::output(format!("{}: {e}", dir.display())))?;
    let csv = dir.join("grid.csv");
    std::fs::write(&csv, sweep::grid_csv(&table))
        .map_err(|e| Fail::output(format!("{}: {e}", csv.display())))?;
    let map = dir.join("map.svg");
    let title = format!("failure-mode map of {name}");
    std::fs::write(&map, shearband_cli::plot::outcome_map_svg(&title, &points))
        .map_err(|e| Fail::output(format!("{}: {e}", map.display())))?;
    say!("  {}", csv.display());
    say!("  {}", map.display());
    if interrupted {
        eprintln!(
            "interrupted: the same command with --resume continues the sweep (runs that ended are not run again)"
        );
        return Ok(Exit::Interrupted);
    }
    Ok(Exit::Done)
}

/// Whether the sweep was cut short: a run stopped by the interrupt, or the interrupt came
/// before some runs started (they are left out of `rows`; `--resume` runs them).
fn interrupted_sweep(rows: &[sweep::SweepRow]) -> bool {
    shearband_cli::run::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed)
        || rows
            .iter()
            .any(|r| r.summary.stop == shearband_cli::records::Stop::Interrupted)
}

/// The velocities of `vs` with no row: the runs an interrupt left unstarted (see
/// `sweep::sweep`). The tables and figures of an interrupted sweep leave them out, and its
/// bisection is not started.
fn not_started(vs: &[f64], rows: &[sweep::SweepRow]) -> Vec<f64> {
    vs.iter()
        .copied()
        .filter(|v| !rows.iter().any(|r| r.velocity == *v))
        .collect()
}

/// Say which velocities were not started (none: nothing).
fn say_not_started(cell: &str, skipped: &[f64]) {
    if !skipped.is_empty() {
        let list: Vec<String> = skipped.iter().map(|v| v.to_string()).collect();
        eprintln!(
            "{cell}not started (interrupted), left out of the tables: {} m/s",
            list.join(", ")
        );
    }
}
