//! `shearband run`: run a case and write its outputs, in one process or split into parts
//! (`--ranks N`, or the ranks of `mpirun`).

use crate::cmd::case::{load, CaseArgs};
use crate::cmd::on_interrupt;
use crate::cmd::summary::print_summary;
use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
use shearband_cli::case::CaseFile;
use shearband_cli::outputs::{OutputSpec, Outputs};
use shearband_cli::records::{Stop, Summary};
use shearband_cli::run::checkpoint::Ident;
use shearband_cli::run::{run, CheckpointOptions, RunOptions};
use shearband_core::SceneSpec;
use std::path::{Path, PathBuf};

/// The arguments of `run`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub(crate) case: CaseArgs,
    /// Output directory (default runs/<case>-<velocity>).
    #[arg(long)]
    pub(crate) out_dir: Option<PathBuf>,
    /// MCAP log path (default <out-dir>/run.mcap).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Worker threads (0: all cores; one per rank under mpirun). Results are
    /// bit-identical for any count.
    #[arg(long, default_value_t = 0)]
    pub(crate) threads: usize,
    /// Split the run into this many parts, one thread each, in this process: the
    /// distributed code path without MPI (bit-identical to one part). Under `mpirun`
    /// (built with `--features mpi`) the parts are the MPI ranks instead. Split runs write
    /// every output a single process writes (rank 0, from the gathered fields), the VTU
    /// snapshots as per-rank pieces with .pvtu indices.
    #[arg(long, default_value_t = 1)]
    pub(crate) ranks: usize,
    /// Write the end-of-run summary as JSON here too.
    #[arg(long)]
    pub(crate) summary_json: Option<PathBuf>,
    /// ParaView snapshot interval, e.g. 10us (0 for none).
    #[arg(long, default_value = "10us")]
    pub(crate) vtu_every: String,
    /// Do not write the MCAP log.
    #[arg(long)]
    pub(crate) no_mcap: bool,
    /// Do not write CSV histories.
    #[arg(long)]
    pub(crate) no_csv: bool,
    /// Do not draw plots.
    #[arg(long)]
    pub(crate) no_plots: bool,
    /// End the run as soon as the outcome is decided (penetrates or mode-switch).
    #[arg(long)]
    pub(crate) stop_when_decided: bool,
    /// Count band-fluid points as band in the tracker whatever their temperature (on by
    /// itself with --band-width; with the paper's criterion it shows the fluid front beside
    /// the 50 K contour).
    #[arg(long)]
    pub(crate) track_fluid: bool,
    /// No progress line.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Write a checkpoint into the run directory every this much simulated time, e.g.
    /// 10us (at the first output step after it; `shearband resume DIR` continues from the
    /// newest). Ctrl-C and SIGTERM write one before they stop, with or without this.
    #[arg(long)]
    pub(crate) checkpoint_every: Option<String>,
    /// Stop once the simulated time reaches this, e.g. 40us, writing a checkpoint (as an
    /// interruption: exit code 130), to be continued by `shearband resume DIR`.
    #[arg(long)]
    pub(crate) stop_at: Option<String>,
    /// Keep the final checkpoint when the run finishes (it is removed otherwise), so that
    /// `shearband resume DIR --end LATER` can extend the run.
    #[arg(long)]
    pub(crate) keep_checkpoint: bool,
}

/// `run`'s arguments as a command line of their own (what `resume` parses a run's saved
/// arguments with).
#[derive(clap::Parser)]
#[command(name = "shearband run")]
pub struct RunLine {
    #[command(flatten)]
    pub args: Args,
}

/// The files a run writes into its directory, by name (and `snap_*.vtu`, `snap_*.pvtu`).
const OWN_OUTPUTS: [&str; 12] = [
    "history.csv",
    "layers.svg",
    "temperature_surface.png",
    "events.csv",
    "layers.csv",
    "case.toml",
    "summary.json",
    "band.svg",
    "temperature.png",
    "snapshots.pvd",
    "run.mcap",
    "checkpoint.sbc",
];

/// Check the options, then run the case split or in one process.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let (name, scene) = load(&args.case)?;
    let spec = scene.spec();
    let v = spec.impact_velocity();
    let dir = args.out_dir.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{name}-{v}ms{}",
            if spec.dim == 3 { "-3d" } else { "" }
        ))
    });
    let mut opts = run_options(&args);
    let vtu = check_outputs(&args, &dir)?;
    let argv: Vec<String> = std::env::args().skip(2).collect();
    opts.checkpoint = Some(checkpoint_options(&args, spec, &dir, argv)?);
    // (a new run's directory holds no checkpoint of an earlier one)
    remove_checkpoints(&dir);
    let ospec = output_spec(&args, spec, dir, vtu);
    if let Some(code) = split_run(&name, &scene, &opts, args.ranks, &ospec, false)? {
        return Ok(code);
    }
    let mut outputs = Outputs::new(ospec).map_err(|e| Fail::output(e.to_string()))?;
    on_interrupt();
    let s = run(&name, scene, &opts, &mut outputs).map_err(Fail::run)?;
    finish_report(&s, &outputs)
}

/// Remove the checkpoints of an earlier run from `dir` (the single-process one and a split
/// run's parts, with their previous and unfinished ones).
fn remove_checkpoints(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        let base = n
            .strip_suffix(".prev")
            .or_else(|| n.strip_suffix(".tmp"))
            .unwrap_or(&n);
        if base == shearband_cli::run::checkpoint::FILE
            || (base.starts_with("checkpoint_r") && base.ends_with(".sbc"))
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Print a finished single-process run's summary and files: its exit code.
pub fn finish_report(s: &Summary, outputs: &Outputs) -> Result<Exit, Fail> {
    print_summary(s);
    say!("files:");
    for f in outputs.files() {
        say!("  {}", f.display());
    }
    Ok(report_stop(s))
}

/// What a single-process run writes into `dir`.
pub fn output_spec(args: &Args, spec: &SceneSpec, dir: PathBuf, vtu: Option<f64>) -> OutputSpec {
    OutputSpec {
        mcap: if args.no_mcap {
            None
        } else {
            Some(args.out.clone().unwrap_or_else(|| dir.join("run.mcap")))
        },
        dir,
        csv: !args.no_csv,
        vtu_every: vtu,
        plots: !args.no_plots,
        summary_json: args.summary_json.clone(),
        case_toml: CaseFile::from(spec).to_toml(),
        dim3: spec.dim == 3,
    }
}

/// The checkpoint options of a single-process run into `dir` started with the `run`
/// arguments `argv`.
pub fn checkpoint_options(
    args: &Args,
    spec: &SceneSpec,
    dir: &Path,
    argv: Vec<String>,
) -> Result<CheckpointOptions, Fail> {
    let time = |flag: &str, v: &Option<String>| -> Result<Option<f64>, Fail> {
        let Some(v) = v else { return Ok(None) };
        let t = parse(v, Unit::Time).map_err(|e| Fail::input(format!("{flag} {e}")))?;
        if !(t > 0.0 && t.is_finite()) {
            return Err(Fail::input(format!(
                "{flag} {v}: must be a positive time, e.g. 10us"
            )));
        }
        Ok(Some(t))
    };
    Ok(CheckpointOptions {
        dir: dir.to_path_buf(),
        every: time("--checkpoint-every", &args.checkpoint_every)?,
        stop_at: time("--stop-at", &args.stop_at)?,
        ident: Ident {
            argv,
            cwd: std::env::current_dir().unwrap_or_default(),
            case_hash: shearband_cli::run::checkpoint::fnv(
                CaseFile::from(spec).to_toml().as_bytes(),
            ),
        },
        keep_final: args.keep_checkpoint,
    })
}

/// The run's options: the thread count resolved (with a note when it oversubscribes).
pub fn run_options(args: &Args) -> RunOptions {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    // (0: every core, but one per rank under mpirun, whose ranks fill the cores)
    let threads = match args.threads {
        0 if under_mpirun() => 1,
        0 => cores,
        t => t,
    };
    if threads > cores && args.ranks <= 1 && !args.quiet {
        eprintln!(
            "note: --threads {threads} on {cores} cores: the step's threads spin between stages, so more threads than cores run slower, not faster (the results are the same bits)"
        );
    }
    RunOptions {
        threads,
        progress: !args.quiet,
        stop_when_decided: args.stop_when_decided,
        track: shearband_core::TrackParams {
            fluid: args.track_fluid,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Check the output options against each other and against the run's own files in `dir`:
/// the snapshot interval (`None`: no snapshots).
pub fn check_outputs(args: &Args, dir: &Path) -> Result<Option<f64>, Fail> {
    let vtu =
        parse(&args.vtu_every, Unit::Time).map_err(|e| Fail::input(format!("--vtu-every {e}")))?;
    if vtu < 0.0 {
        return Err(Fail::input(format!(
            "--vtu-every {}: must be 0 (no snapshots) or a positive interval",
            args.vtu_every
        )));
    }
    if args.ranks == 0 {
        return Err(Fail::input(
            "--ranks 0: allowed is 1 (one process part) or more",
        ));
    }
    // --out and --summary-json must not overwrite the run's own files (or each other)
    let own = |p: &Path, allowed: &str| {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let in_dir = lexical(p).parent() == Some(lexical(dir).as_path());
        in_dir
            && name != allowed
            && (OWN_OUTPUTS.contains(&name.as_str())
                || (name.starts_with("snap_")
                    && (name.ends_with(".vtu") || name.ends_with(".pvtu"))))
    };
    for (flag, p, allowed) in [
        ("--out", args.out.as_deref(), "run.mcap"),
        (
            "--summary-json",
            args.summary_json.as_deref(),
            "summary.json",
        ),
    ] {
        if let Some(p) = p.filter(|p| own(p, allowed)) {
            return Err(Fail::input(format!(
                "{flag} {}: that is one of the run's own output files; choose another name",
                p.display()
            )));
        }
    }
    let (out, summary_json) = (args.out.as_deref(), args.summary_json.as_deref());
    if out.is_some() && out.map(lexical) == summary_json.map(lexical) {
        return Err(Fail::input("--out and --summary-json name the same file"));
    }
    Ok(if vtu > 0.0 { Some(vtu) } else { None })
}

/// The exit code of a finished single-process run, with its message on stderr.
fn report_stop(s: &Summary) -> Exit {
    match &s.stop {
        Stop::Finished | Stop::Decided => {}
        Stop::Interrupted => eprintln!(
            "interrupted: outputs are complete up to t = {:.2} us",
            s.time * 1e6
        ),
        Stop::Failed(e) => {
            eprintln!("error: {e}\n(outputs are complete up to the last output step)")
        }
        Stop::DiskFull => eprintln!(
            "error: the disk is full: the run stopped at t = {:.2} us; the MCAP log, histories and summary are closed and valid up to that output step (snapshots and plots that did not fit were dropped)",
            s.time * 1e6
        ),
    }
    Exit::of_stop(&s.stop)
}

/// `p` made absolute, with its `.` and `..` components folded away (without touching the
/// file system: the files need not exist yet).
fn lexical(p: &Path) -> PathBuf {
    use std::path::Component;
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c.as_os_str()),
        }
    }
    out
}

/// Whether this process was started by an MPI launcher (Open MPI, MPICH/Hydra, PMIx).
pub fn under_mpirun() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// A split run (`--ranks N > 1`, or any run under `mpirun`) writing `out`: `Some(exit code)`
/// when it ran.
pub fn split_run(
    name: &str,
    scene: &shearband_core::Scene,
    opts: &RunOptions,
    ranks: usize,
    out: &OutputSpec,
    resume: bool,
) -> Result<Option<Exit>, Fail> {
    if under_mpirun() || ranks > 1 {
        on_interrupt();
    }
    let (s, reports) = if under_mpirun() {
        mpi_run(name, scene, opts, out, resume)?
    } else if ranks > 1 {
        let s = if resume {
            shearband_cli::dist::resume_local(name, scene.clone(), opts, ranks, out)
        } else {
            shearband_cli::dist::run_local(name, scene.clone(), opts, ranks, Some(out))
        };
        (s.map_err(Fail::run)?, true)
    } else {
        return Ok(None);
    };
    if !reports {
        // rank 0 reports; the others only exit with the same code
        return Ok(Some(Exit::of_stop(&s.stop)));
    }
    print_summary(&s);
    say!("files:");
    let dir = &out.dir;
    let mut files: Vec<PathBuf> = [
        "history.csv",
        "events.csv",
        "layers.csv",
        "case.toml",
        "band.svg",
        "layers.svg",
        "temperature.png",
        "temperature_surface.png",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect();
    files.extend(out.mcap.clone());
    files.push(
        out.summary_json
            .clone()
            .unwrap_or_else(|| dir.join("summary.json")),
    );
    for f in files.iter().filter(|f| f.exists()) {
        say!("  {}", f.display());
    }
    if out.vtu_every.is_some() {
        say!(
            "  {} (per-rank snap_*_r*.vtu pieces, snap_*.pvtu indices)",
            dir.join("snapshots.pvd").display()
        );
    }
    if let Stop::Failed(e) = &s.stop {
        eprintln!("error: {e}\n(outputs are complete up to the last output step)");
    }
    Ok(Some(Exit::of_stop(&s.stop)))
}

/// Run as one rank of `mpirun`: the summary, and whether this rank reports it (rank 0).
#[cfg(feature = "mpi")]
fn mpi_run(
    name: &str,
    scene: &shearband_core::Scene,
    opts: &RunOptions,
    out: &OutputSpec,
    resume: bool,
) -> Result<(Summary, bool), Fail> {
    use shearband_cli::dist::{self, mpi_comm::MpiComm, Comm};
    // (MPI is finalised when `comm` is dropped, before the report)
    let comm = MpiComm::init().ok_or_else(|| Fail::output("MPI could not be initialised"))?;
    let mut o = opts.clone();
    o.progress &= comm.rank() == 0;
    let s = if resume {
        dist::resume(name, scene.clone(), &o, &comm, out)
    } else {
        dist::run(name, scene.clone(), &o, &comm, Some(out))
    };
    let s = s.map_err(Fail::run)?;
    Ok((s, comm.rank() == 0))
}

/// Started by `mpirun` without the `mpi` feature: bad input.
#[cfg(not(feature = "mpi"))]
fn mpi_run(
    _name: &str,
    _scene: &shearband_core::Scene,
    _opts: &RunOptions,
    _out: &OutputSpec,
    _resume: bool,
) -> Result<(Summary, bool), Fail> {
    Err(Fail::input(
        "started by mpirun, but this shearband was built without MPI: rebuild with `cargo build --release --features mpi` (or run without mpirun; `--ranks N` splits the run in one process)",
    ))
}
