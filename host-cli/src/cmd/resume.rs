//! `shearband resume RUN_DIR`: continue an interrupted run from its newest checkpoint, with
//! the run's own case and options, to the same bits and summary as a run that never stopped.

use crate::cmd::case::{checked, load};
use crate::cmd::on_interrupt;
use crate::cmd::run::{
    check_outputs, checkpoint_options, finish_report, output_spec, run_options, split_run,
    under_mpirun, RunLine,
};
use crate::exit::{Exit, Fail};
use clap::Parser as _;
use shearband_cli::case::CaseFile;
use shearband_cli::outputs::Outputs;
use shearband_cli::run::checkpoint::{self, fnv};
use shearband_core::TimeStepping;
use std::path::PathBuf;

/// The arguments of `resume`.
#[derive(clap::Args)]
pub struct Args {
    /// The run directory (it holds `checkpoint.sbc`, written by `run --checkpoint-every`,
    /// by Ctrl-C or SIGTERM, or by `--stop-at`).
    dir: PathBuf,
    /// Worker threads (0: all cores); the results are the same bits for any count. Default:
    /// the run's own setting.
    #[arg(long)]
    threads: Option<usize>,
    /// Stop again once the simulated time reaches this, e.g. 80us, with a checkpoint (the
    /// run's own `--stop-at` is not repeated).
    #[arg(long)]
    stop_at: Option<String>,
    /// Extend the run to this end time, e.g. 160us: an interrupted run, or one that finished
    /// with `run --keep-checkpoint` (not one stopped because its outcome was decided). The
    /// extended run is the run to the new end when the old end fell on an output step; its
    /// case.toml gets the new end.
    #[arg(long)]
    end: Option<String>,
    /// Go on single-rate from a multi-rate run's checkpoint (`single`; the checkpoint must
    /// be at a synchronised step, as those written at output steps are). The run's case.toml
    /// and later checkpoints get the new stepping. The other way round is refused: a
    /// single-rate state has no record of the points' last displacement gradients.
    #[arg(long, value_parser = ["single", "multi"])]
    time_stepping: Option<String>,
    /// No progress line.
    #[arg(long, short)]
    quiet: bool,
}

/// Check the checkpoint against the run directory, then run on from it. Every refusal
/// (exit code 2) comes before anything in the directory changes.
pub fn exec(a: Args) -> Result<Exit, Fail> {
    let dir = std::path::absolute(&a.dir)
        .map_err(|e| Fail::input(format!("{}: {e}", a.dir.display())))?;
    let p = dir.join(checkpoint::FILE);
    if !p.exists() {
        return Err(Fail::input(format!(
            "{}: no checkpoint here (a run writes one with --checkpoint-every or --stop-at, and when Ctrl-C or SIGTERM stops it)",
            dir.display()
        )));
    }
    let refused = |e: String| Fail::input(format!("{e}; the run directory is unchanged"));
    let mut ck = checkpoint::read(&p).map_err(refused)?;
    if ck.part != 0 {
        return Err(refused(format!(
            "{}: the checkpoint of part {} of a split run where part 0's is due",
            p.display(),
            ck.part
        )));
    }
    let argv = std::iter::once("shearband run".to_string()).chain(ck.ident.argv.iter().cloned());
    let mut line = RunLine::try_parse_from(argv).map_err(|e| {
        refused(format!(
            "{}: the run's saved arguments do not parse with this shearband: {}",
            p.display(),
            e.to_string().lines().next().unwrap_or("")
        ))
    })?;
    // relative paths of the run's command line are from where it was started
    if ck.ident.cwd.is_dir() {
        std::env::set_current_dir(&ck.ident.cwd)
            .map_err(|e| refused(format!("{}: {e}", ck.ident.cwd.display())))?;
    }
    let args = &mut line.args;
    args.out_dir = Some(dir.clone());
    args.stop_at = a.stop_at.clone();
    args.quiet |= a.quiet;
    if let Some(t) = a.threads {
        args.threads = t;
    }
    let (name, scene) = load(&args.case).map_err(|f| refused(f.msg))?;
    let mut spec = scene.spec().clone();
    if fnv(CaseFile::from(&spec).to_toml().as_bytes()) != ck.ident.case_hash {
        return Err(refused(format!(
            "the case `{}` no longer loads as it did when the run started (its case file changed?), so the checkpoint does not fit it",
            args.case.case
        )));
    }
    let on_disk = std::fs::read(dir.join("case.toml")).unwrap_or_default();
    if fnv(&on_disk) != ck.ident.case_hash {
        return Err(refused(format!(
            "{}: the checkpoint is not this run's (its case differs from {})",
            p.display(),
            dir.join("case.toml").display()
        )));
    }
    let mut argv = ck.ident.argv.clone();
    let switch = match a.time_stepping.as_deref() {
        Some("single") => spec.time_stepping == TimeStepping::Multi,
        Some(_) if spec.time_stepping == TimeStepping::Single => {
            return Err(refused(format!(
                "--time-stepping multi: the run is single-rate, and a single-rate checkpoint has no record of the points' last displacement gradients that multi-rate stepping needs; start a multi-rate run instead ({})",
                p.display()
            )));
        }
        _ => false,
    };
    if switch {
        if ck.parts > 1 {
            return Err(refused(format!(
                "--time-stepping single: {} is a checkpoint of a run split into {} parts; only a single-process run switches its stepping",
                p.display(),
                ck.parts
            )));
        }
        // (every point must have been updated at the checkpoint's step: a multiple of the
        // largest step ratio, as every output step of a multi-rate run is)
        let sync = scene.max_step_ratio() as u64;
        if !ck.step.is_multiple_of(sync) {
            return Err(refused(format!(
                "--time-stepping single: {} is at step {} (t = {:.3} us), between two synchronised steps of the multi-rate run (every {sync} steps), where its points were updated at different steps; switch from a checkpoint written at an output step (--checkpoint-every or --keep-checkpoint; Ctrl-C and --stop-at stop at any step)",
                p.display(),
                ck.step,
                ck.time * 1e6
            )));
        }
        spec.time_stepping = TimeStepping::Single;
        ck.switch_stepping = true;
        argv = with_option(argv, "--time-stepping", "single");
    }
    if let Some(e) = &a.end {
        argv = extend_to(e, &mut ck, &mut spec, argv).map_err(refused)?;
    } else if ck.looped.ended.is_some() {
        return Err(refused(format!(
            "{}: the run ended (t = {:.3} us); `--end LATER` extends it",
            p.display(),
            ck.time * 1e6
        )));
    }
    if ck.time >= spec.end_time {
        return Err(refused(format!(
            "{}: the checkpoint is at the end of the run (t = {:.3} us); nothing to resume",
            p.display(),
            ck.time * 1e6
        )));
    }
    let vtu = check_outputs(args, &dir)?;
    let mut opts = run_options(args);
    opts.checkpoint = Some(checkpoint_options(args, &spec, &dir, argv)?);
    // the new case (a later end, another stepping) goes into case.toml once the checkpoint
    // has been restored into it, so a failed restore leaves the directory as it was
    let new_case = (a.end.is_some() || switch).then(|| CaseFile::from(&spec).to_toml());
    let case_path = dir.join("case.toml");
    // the loaded case was checked; a changed one (a later end, single-rate) is a new case
    let scene = if &spec == scene.spec() {
        scene
    } else {
        checked(&args.case, spec.clone()).map_err(|f| refused(f.msg))?
    };
    if ck.parts > 1 {
        // a split run: every part reads its own checkpoint (and checks it) before anything
        // in the directory changes
        if ck.parts as usize != args.ranks && !under_mpirun() {
            return Err(refused(format!(
                "{}: a run split into {} parts under mpirun: resume it with `mpirun -n {} shearband resume DIR`",
                p.display(),
                ck.parts,
                ck.parts
            )));
        }
        if let Some(t) = &new_case {
            // (each part restores its own checkpoint in its own thread or rank: the later
            // end is written before they start)
            std::fs::write(&case_path, t)
                .map_err(|e| Fail::output(format!("{}: {e}", case_path.display())))?;
        }
        if !args.quiet {
            eprintln!(
                "resuming {} ({} parts) from t = {:.3} us (step {})",
                dir.display(),
                ck.parts,
                ck.time * 1e6,
                ck.step
            );
        }
        on_interrupt();
        let ospec = output_spec(args, &spec, dir.clone(), vtu);
        let code = split_run(&name, &scene, &opts, ck.parts as usize, &ospec, true)?;
        return Ok(code.unwrap_or(Exit::Done));
    }
    let ospec = output_spec(args, &spec, dir.clone(), vtu);
    let state = ck.outputs.clone();
    let case = name.clone();
    let mut open = move |sim: &shearband_core::Sim<'_>| {
        if let Some(t) = &new_case {
            std::fs::write(&case_path, t)?;
        }
        Outputs::resume(ospec.clone(), &state, &case, sim)
    };
    if !args.quiet {
        eprintln!(
            "resuming {} from t = {:.3} us (step {})",
            dir.display(),
            ck.time * 1e6,
            ck.step
        );
    }
    on_interrupt();
    let (s, outputs) =
        shearband_cli::run::resume(&name, scene, &opts, &ck, &mut open).map_err(Fail::run)?;
    finish_report(&s, &outputs)
}

/// Set `spec` and the checkpoint up to run on to the later end time `e` (`--end`): the
/// run's saved command line with its `--end` replaced, or why it cannot be extended.
fn extend_to(
    e: &str,
    ck: &mut checkpoint::Checkpoint,
    spec: &mut shearband_core::SceneSpec,
    argv: Vec<String>,
) -> Result<Vec<String>, String> {
    let t = shearband_cli::case::units::parse(e, shearband_cli::case::units::Unit::Time)
        .map_err(|m| format!("--end {m}"))?;
    if !(t > ck.time && t.is_finite()) {
        return Err(format!(
            "--end {e}: the run is already at t = {:.3} us; give a later end",
            ck.time * 1e6
        ));
    }
    if ck.looped.ended.is_some_and(|x| x.decided) {
        return Err("--end: the run stopped because its outcome was decided; there is nothing to extend (run it again without --stop-when-decided)".into());
    }
    spec.end_time = t;
    ck.looped.ended = None;
    // the saved command line gets the new end, for the checkpoints to come
    Ok(with_option(argv, "--end", e))
}

/// The saved command line `argv` with option `opt` set to `value` (any earlier setting,
/// `opt VALUE` or `opt=VALUE`, dropped).
fn with_option(argv: Vec<String>, opt: &str, value: &str) -> Vec<String> {
    let mut kept = Vec::new();
    let mut args = argv.into_iter();
    let eq = format!("{opt}=");
    while let Some(x) = args.next() {
        if x == opt {
            args.next();
        } else if !x.starts_with(&eq) {
            kept.push(x);
        }
    }
    kept.push(opt.into());
    kept.push(value.to_string());
    kept
}
