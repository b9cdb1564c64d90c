//! `shearband`: run plate cases, inspect presets and logs, benchmark.
//!
//! Exit codes: 0 success; 1 the run stopped on a numerical failure (outputs are complete up
//! to it); 2 bad input (case file, option, unknown preset); 3 an output could not be
//! written, or the disk filled up during the run (the log, histories and summary are still
//! closed properly, from a reserve held for that); 130 interrupted by Ctrl-C (outputs
//! finished); 141 stdout was closed (e.g. by `| head`).

/// `println!` that ends the program quietly (exit code 141, as a shell reports a process
/// ended by SIGPIPE) when stdout has been closed, e.g. by `| head`, instead of panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(141);
        }
    }};
}

/// `print!` with the same handling as [`say!`].
macro_rules! say_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(141);
        }
    }};
}

use clap::{Parser, Subcommand};
use shearband_core::presets::{self, PresetOptions};
use shearband_core::SceneSpec;
use shearband_host::case::CaseFile;
use shearband_host::output::{OutputSpec, Outputs};
use shearband_host::run::{run, RunOptions, Stop, Summary, INTERRUPTED};
use shearband_host::units::{parse, Unit};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shearband",
    version,
    about = "Dynamic shear band propagation and failure-mode transition in impact-loaded notched plates (RKPM)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Args, Clone)]
struct CaseArgs {
    /// A preset (zrr, zrr-fatigue, kalthoff, plane-wave, smoke) or a case file (.toml).
    case: String,
    /// Impact velocity, e.g. 33 or 33m/s.
    #[arg(long)]
    velocity: Option<String>,
    /// Particle spacing, e.g. 0.5mm (a bare number is mm).
    #[arg(long)]
    spacing: Option<String>,
    /// End time, e.g. 100us (a bare number is µs).
    #[arg(long)]
    end: Option<String>,
    /// 2 (plane strain) or 3 [default: 2; a case file sets its own]
    #[arg(long)]
    dim: Option<u8>,
    /// Refine the band-path strip of the notched presets by this total factor; a power of
    /// two is graded (nested levels of 2), any other factor is one jump.
    #[arg(long)]
    refine: Option<u32>,
    /// Particle layers through the thickness of the coarse plate (3D presets).
    #[arg(long)]
    layers: Option<u32>,
    /// Plate height along the impacted edge of the zrr presets, e.g. 200mm (default 100 mm;
    /// the notch stays at mid-height, the impact on the 50 mm below it).
    #[arg(long)]
    height: Option<String>,
    /// Prescribe V/2 on the impact face (the elastic equal-impedance estimate, physics.md §6)
    /// instead of V.
    #[arg(long)]
    half_velocity: bool,
    /// Hold the impact face at zero velocity after the contact time (the notched presets'
    /// default: the paper's loading).
    #[arg(long, conflicts_with = "release")]
    clamp: bool,
    /// Release the impact face (traction-free) after the contact time instead of clamping it:
    /// the projectile separating, physics.md §10.
    #[arg(long)]
    release: bool,
    /// How the velocity constraints correct the velocities: `projection` (the default, a
    /// lumped-mass Lagrange multiplier) or `boundary-rows` (only the first particle layer is
    /// corrected: the solve before 2026-12-16, for reproducing older runs).
    #[arg(long, value_parser = ["projection", "boundary-rows"])]
    enforcement: Option<String>,
    /// Linear bulk viscosity coefficient b1, 0 to 1 (default 0: off, as in the paper's model;
    /// 0.06 is LS-DYNA's default): damps the ringing behind steep fronts, shortens the step.
    #[arg(long)]
    bulk_viscosity: Option<f64>,
    /// Kernel dilation a / spacing, 0.8 to 2 (the support radius is 2a; default 1.1, Li's
    /// inputs used 1.0-1.12).
    #[arg(long)]
    dilation: Option<f64>,
    /// Time step as a fraction of h_min / c_d, above 0 and at most 2 (default 0.5).
    #[arg(long)]
    dt_safety: Option<f64>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case and write its logs, histories, snapshots and plots.
    Run {
        #[command(flatten)]
        case: CaseArgs,
        /// Output directory (default runs/<case>-<velocity>).
        #[arg(long)]
        out_dir: Option<PathBuf>,
        /// MCAP log path (default <out-dir>/run.mcap).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (0: all cores; one per rank under mpirun). Results are
        /// bit-identical for any count.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Split the run into this many parts, one thread each, in this process: the
        /// distributed code path without MPI (bit-identical to one part). Under `mpirun`
        /// (built with `--features mpi`) the parts are the MPI ranks instead. Split runs write
        /// summary.json, history.csv, events.csv and per-rank VTU pieces with .pvtu indices (no
        /// MCAP log or plots yet).
        #[arg(long, default_value_t = 1)]
        ranks: usize,
        /// Write the end-of-run summary as JSON here too.
        #[arg(long)]
        summary_json: Option<PathBuf>,
        /// ParaView snapshot interval, e.g. 10us (0 for none).
        #[arg(long, default_value = "10us")]
        vtu_every: String,
        /// Do not write the MCAP log.
        #[arg(long)]
        no_mcap: bool,
        /// Do not write CSV histories.
        #[arg(long)]
        no_csv: bool,
        /// Do not draw plots.
        #[arg(long)]
        no_plots: bool,
        /// End the run as soon as the outcome is decided (penetrates or mode-switch).
        #[arg(long)]
        stop_when_decided: bool,
        /// No progress line.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run a set of impact velocities (in parallel across runs), tabulate the outcomes,
    /// optionally bisect for the transition velocity, and plot all band histories.
    Sweep {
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
    },
    /// Print a preset as a TOML case file to start from.
    Preset {
        /// The preset and the options to apply (as for `run`).
        #[command(flatten)]
        case: CaseArgs,
    },
    /// Print benchmark tables (plane wave at three spacings, material paths, zrr throughput).
    Bench {
        /// Thread counts to run, comma-separated.
        #[arg(long, default_value = "1,2")]
        threads: String,
        /// Quick: the two coarser plane-wave spacings only.
        #[arg(long)]
        quick: bool,
        /// Run each throughput case this many times and report the shortest wall time (the
        /// usual guard against a noisy machine; every run gives the same bits).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Write the work-precision charts (plateau, front and profile error against wall
        /// time) as SVG files into this directory.
        #[arg(long)]
        svg_dir: Option<PathBuf>,
        /// Only the 2D plane wave at this spacing, one thread, printed as one line
        /// `particles steps wall_s plateau_err_% front_err_mm profile_l1_% plateau_own_%`
        /// (for benches/peers/run.sh; the first three errors against the linear wave,
        /// `−ρ c_d V` at `c_d`, as the script measures the peer's; the last against this
        /// model's finite-strain plateau).
        #[arg(long)]
        peer_case: Option<String>,
        /// The bulk viscosity b1 of the plane-wave variant table (default 0.12) and of a
        /// `--peer-case` run (default 0), 0 to 1.
        #[arg(long)]
        bulk_viscosity: Option<f64>,
        /// The kernel dilation of the variant table (default 0.9) and of a `--peer-case` run
        /// (default the preset's 1.1), 0.8 to 2.
        #[arg(long)]
        dilation: Option<f64>,
        /// The time-step fraction of the variant table (default 0.8) and of a `--peer-case`
        /// run (default the preset's 0.5), above 0 and at most 2.
        #[arg(long)]
        dt_safety: Option<f64>,
    },
    /// Drive one material point along a homogeneous path and print/write its history.
    Point {
        /// uniaxial-strain, simple-shear, pure-shear.
        #[arg(long, default_value = "simple-shear")]
        path: String,
        /// Rate, e.g. 1e4/s.
        #[arg(long, default_value = "1e4/s")]
        rate: String,
        /// Nominal strain to reach.
        #[arg(long, default_value_t = 0.5)]
        until: f64,
        /// Step, e.g. 20ns (default: the solver's step at 0.5 mm).
        #[arg(long, default_value = "42.6ns")]
        dt: String,
        /// Write the history as CSV here (default: print every 50th row).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Switch off band damage and cleavage (pure constitutive response).
        #[arg(long)]
        no_failure: bool,
    },
    /// Classify a finished run again from its history.csv and events.csv (the tracker's
    /// rules replayed, optionally with other settings), without running it again; for
    /// single-process runs.
    Classify {
        /// The run's output directory (with case.toml, history.csv and events.csv).
        dir: PathBuf,
        /// How far a crack at an arrested band tip must grow to be the mode switch, e.g. 2mm.
        #[arg(long)]
        grow: Option<String>,
        /// Distance within which cleavage counts as at a tip, e.g. 3mm.
        #[arg(long)]
        near: Option<String>,
        /// Tip speed below which a grown band counts as arrested, e.g. 100 (m/s).
        #[arg(long)]
        arrest_speed: Option<f64>,
    },
    /// Strain-rate profiles ahead of the band tip, in a frame moving with the tip, from a
    /// run's snapshots (writes profile.csv and profile.svg into the run directory).
    Profile {
        /// The run's output directory (with history.csv and snapshots.pvd).
        dir: PathBuf,
        /// Snapshot times, comma-separated, e.g. 90us,100us,110us (default: three snapshots
        /// where the band runs).
        #[arg(long)]
        times: Option<String>,
        /// Half-width of the strip about the tip's y that is averaged, e.g. 0.25mm.
        #[arg(long, default_value = "0.25mm")]
        half_width: String,
        /// Half-length of the window about the tip, e.g. 8mm.
        #[arg(long, default_value = "8mm")]
        window: String,
        /// Bin length along the path, e.g. 0.25mm.
        #[arg(long, default_value = "0.25mm")]
        bin: String,
    },
    /// Compare a field of two runs' snapshots at the same time, e.g. a 3D run's mid-plane
    /// with the 2D plane-strain run (nearest particle in x-y).
    Compare {
        /// The run directory compared (e.g. the 3D run).
        a: PathBuf,
        /// The reference run directory (e.g. the 2D run).
        b: PathBuf,
        /// Snapshot time, e.g. 60us (the nearest snapshot of each run).
        #[arg(long)]
        time: String,
        /// Point field: temperature_rise, eff_plastic_strain, strain_rate, von_mises.
        #[arg(long, default_value = "temperature_rise")]
        field: String,
        /// Window `x0,y0,x1,y1` in mm (default: the whole plate).
        #[arg(long)]
        window: Option<String>,
        /// Take `a`'s particles within this distance of its mid-plane z only (3D `a`), e.g.
        /// 0.3mm; 0 for all.
        #[arg(long, default_value = "0.3mm")]
        mid_plane: String,
        /// Pair a particle of `b` with the nearest of `a` within this distance in x-y (about
        /// half the finest spacing), e.g. 0.2mm.
        #[arg(long, default_value = "0.2mm")]
        tol: String,
    },
    /// Redraw a 3D run's layers.svg (mid-plane vs free-surface band front) from its layers.csv.
    Layers {
        /// The run directory.
        dir: PathBuf,
    },
    /// Summarise an MCAP log: case, channels, duration, outcome.
    Info {
        /// The .mcap file.
        file: PathBuf,
    },
    /// Validate a case without running it.
    Check {
        #[command(flatten)]
        case: CaseArgs,
    },
}

/// A user-facing error with its exit code.
struct Fail(u8, String);

/// Stop cleanly on Ctrl-C (SIGINT) and SIGTERM: set [`INTERRUPTED`], which the step loops
/// read. ctrlc's handler also takes SIGHUP, which would end a run started under `nohup`
/// (which ignores SIGHUP so that closing the terminal does not end it) when the terminal
/// closes: an ignored SIGHUP is put back to ignored.
fn on_interrupt() {
    let nohup = sighup_ignored();
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst));
    if nohup {
        // SAFETY: `signal` with `SIG_IGN` installs no handler code; it only sets the
        // disposition of SIGHUP back to what it was when the process started.
        #[allow(unsafe_code)]
        unsafe {
            libc::signal(libc::SIGHUP, libc::SIG_IGN);
        }
    }
}

/// Whether SIGHUP is ignored, from the `SigIgn` mask in `/proc/self/status` (Linux; false
/// where it cannot be read).
fn sighup_ignored() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            let l = t.lines().find(|l| l.starts_with("SigIgn:"))?;
            u64::from_str_radix(l.split_whitespace().nth(1)?, 16).ok()
        })
        .is_some_and(|mask| mask & (1 << (libc::SIGHUP - 1)) != 0)
}

/// `p` made absolute, with its `.` and `..` components folded away (without touching the
/// file system: the files need not exist yet).
fn lexical(p: &std::path::Path) -> PathBuf {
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

/// The files a run writes into its directory, by name (and `snap_*.vtu`, `snap_*.pvtu`).
const OWN_OUTPUTS: [&str; 11] = [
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
];

/// Most steps of the `point` driver (its history is kept in memory; the default is ~1200).
const POINT_MAX_STEPS: f64 = 1e6;
/// Largest strain increment of one `point` step (the default is 4.3e-4; inside a band the
/// solver's own steps reach ~0.4, which the update sub-steps).
const POINT_MAX_INCREMENT: f64 = 1.0;

/// Largest case file read (bytes): the presets' files are ~3 kB.
const CASE_FILE_MAX: u64 = 16 << 20;

fn load(c: &CaseArgs) -> Result<(String, SceneSpec), Fail> {
    let bad = |m: String| Fail(2, m);
    // an optional quantity option: parsed in its unit, the error naming the option
    let num = |v: &Option<String>, unit, name: &str| {
        v.as_deref()
            .map(|v| parse(v, unit))
            .transpose()
            .map_err(|e| bad(format!("--{name} {e}")))
    };
    let velocity = num(&c.velocity, Unit::Velocity, "velocity")?;
    let spacing = num(&c.spacing, Unit::Length, "spacing")?;
    let end = num(&c.end, Unit::Time, "end")?;
    let height = num(&c.height, Unit::Length, "height")?;
    if let Some(h) = height {
        if !(60e-3..=1.0).contains(&h) {
            return Err(bad(format!(
                "--height {}: allowed are 60 mm to 1 m (the notch at mid-height and the 50 mm impact below it must fit)",
                c.height.as_deref().unwrap_or_default()
            )));
        }
    }
    if height.is_some() && c.case != "zrr" && c.case != "zrr-fatigue" {
        return Err(bad(format!(
            "--height is an option of the zrr and zrr-fatigue presets, not of `{}` (a case file sets size_mm, slots, boundaries and refine itself)",
            c.case
        )));
    }
    if let Some(d) = c.dim.filter(|d| *d != 2 && *d != 3) {
        return Err(bad(format!("--dim {d}: allowed values are 2 and 3")));
    }
    let (name, mut spec) = if c.case.ends_with(".toml") || std::path::Path::new(&c.case).is_file() {
        // a regular file of sane size (not a FIFO that blocks, not /dev/zero behind a link)
        let meta = std::fs::metadata(&c.case).map_err(|e| bad(format!("{}: {e}", c.case)))?;
        if !meta.is_file() {
            return Err(bad(format!(
                "{}: not a regular file (a case file is a .toml text file)",
                c.case
            )));
        }
        if meta.len() > CASE_FILE_MAX {
            return Err(bad(format!(
                "{}: {} bytes; a case file is at most {} MiB",
                c.case,
                meta.len(),
                CASE_FILE_MAX >> 20
            )));
        }
        let text = std::fs::read_to_string(&c.case).map_err(|e| bad(format!("{}: {e}", c.case)))?;
        let file = CaseFile::parse(&text).map_err(|e| bad(format!("{}: {e}", c.case)))?;
        let spec = file
            .to_spec()
            .map_err(|e| bad(format!("{}: {e}", c.case)))?;
        // the preset-building options would be silently ignored here
        if c.dim.is_some_and(|d| d != spec.dim) || c.refine.is_some() || c.layers.is_some() {
            return Err(bad(format!(
                "{}: --dim, --refine and --layers are options of the presets; a case file sets dim, refine and layers itself (this one has dim = {})",
                c.case, spec.dim
            )));
        }
        let stem = std::path::Path::new(&c.case)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        (stem, spec)
    } else {
        let spec = presets::preset(
            &c.case,
            PresetOptions {
                velocity,
                spacing,
                dim: c.dim.unwrap_or(2),
                end_time: end,
                refine: c.refine,
                layers: c.layers,
                height,
            },
        )
        .ok_or_else(|| {
            bad(format!(
                "unknown case `{}`: not a file, and the presets are {}",
                c.case,
                presets::NAMES.join(", ")
            ))
        })?;
        (c.case.clone(), spec)
    };
    // options override case-file values too
    if let Some(v) = velocity {
        for b in spec.boundaries.iter_mut().filter(|b| b.amplitude != 0.0) {
            b.amplitude = v;
        }
    }
    if let Some(s) = spacing {
        spec.spacing = s;
    }
    for b in spec.boundaries.iter_mut().filter(|b| b.amplitude != 0.0) {
        if c.half_velocity {
            b.amplitude *= 0.5;
        }
        if c.clamp {
            b.after = shearband_core::After::Clamp;
        }
        if c.release {
            b.after = shearband_core::After::Release;
        }
    }
    if let Some(e) = end {
        spec.end_time = e;
    }
    shearband_host::bench::SolverOverrides {
        bulk_viscosity: c.bulk_viscosity,
        dilation: c.dilation,
        dt_safety: c.dt_safety,
    }
    .apply(&mut spec);
    match c.enforcement.as_deref() {
        Some("boundary-rows") => {
            spec.kernel.enforcement = shearband_core::Enforcement::BoundaryRows
        }
        Some(_) => spec.kernel.enforcement = shearband_core::Enforcement::Projection,
        None => {}
    }
    shearband_core::Scene::new_checked(spec.clone())
        .map_err(|e| bad(format!("{}: {e}", c.case)))?;
    Ok((name, spec))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => ExitCode::from(code),
        Err(Fail(code, msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(code)
        }
    }
}

fn real_main(cli: Cli) -> Result<u8, Fail> {
    match cli.cmd {
        Cmd::Preset { case } => {
            if !presets::NAMES.contains(&case.case.as_str()) {
                return Err(Fail(
                    2,
                    format!(
                        "unknown preset `{}`: the presets are {}",
                        case.case,
                        presets::NAMES.join(", ")
                    ),
                ));
            }
            let (name, spec) = load(&case)?;
            say_raw!("# shearband case file: preset `{name}`\n# lengths in mm, times in us, velocities in m/s, material in SI\n{}", CaseFile::from(&spec).to_toml());
            Ok(0)
        }
        Cmd::Bench {
            threads,
            quick,
            repeat,
            svg_dir,
            peer_case,
            bulk_viscosity,
            dilation,
            dt_safety,
        } => {
            use shearband_host::bench::SolverOverrides;
            if repeat == 0 {
                return Err(Fail(2, "--repeat: must be at least 1".into()));
            }
            let given = SolverOverrides {
                bulk_viscosity,
                dilation,
                dt_safety,
            };
            given.check().map_err(|e| Fail(2, e))?;
            if let Some(dx) = peer_case {
                let dx =
                    parse(&dx, Unit::Length).map_err(|e| Fail(2, format!("--peer-case {e}")))?;
                let rows = shearband_host::bench::plane_wave(&[(2, dx)], &[1], repeat, given)
                    .map_err(|e| Fail(3, e))?;
                let r = &rows[0];
                say!(
                    "{} {} {} {} {} {} {}",
                    r.particles,
                    r.steps,
                    r.wall,
                    100.0 * r.plateau_lin_err,
                    r.front_err * 1e3,
                    100.0 * r.profile_l1_lin,
                    100.0 * r.plateau_err
                );
                return Ok(0);
            }
            let ts: Vec<usize> = threads
                .split(',')
                .map(|t| {
                    t.trim().parse().map_err(|_| {
                        Fail(
                            2,
                            format!("--threads {threads}: a comma-separated list of counts"),
                        )
                    })
                })
                .collect::<Result<_, _>>()?;
            bench_main(
                &ts,
                quick,
                repeat,
                svg_dir.as_deref(),
                SolverOverrides {
                    bulk_viscosity: Some(bulk_viscosity.unwrap_or(0.12)),
                    dilation: Some(dilation.unwrap_or(0.9)),
                    dt_safety: Some(dt_safety.unwrap_or(0.8)),
                },
            )
            .map_err(|e| Fail(3, e))?;
            Ok(0)
        }
        Cmd::Point {
            path,
            rate,
            until,
            dt,
            csv,
            no_failure,
        } => {
            use shearband_core::point::{drive, PathKind};
            let kind = match path.as_str() {
                "uniaxial-strain" => PathKind::UniaxialStrain,
                "simple-shear" => PathKind::SimpleShear,
                "pure-shear" => PathKind::PureShear,
                other => return Err(Fail(2, format!("--path {other}: allowed values are uniaxial-strain, simple-shear, pure-shear"))),
            };
            let r = parse(&rate, Unit::Rate).map_err(|e| Fail(2, format!("--rate {e}")))?;
            let h = parse(&dt, Unit::Time).map_err(|e| Fail(2, format!("--dt {e}")))?;
            if !(r > 0.0 && h > 0.0 && until > 0.0 && until.is_finite()) {
                return Err(Fail(2, "--rate, --dt and --until must be positive".into()));
            }
            // (the history is kept in memory, and one explicit step must stay a small strain)
            let inc = r * h;
            if inc > POINT_MAX_INCREMENT {
                return Err(Fail(2, format!("--rate × --dt = {inc:.3e} strain a step: allowed is at most {POINT_MAX_INCREMENT} (use a smaller --dt)")));
            }
            if until / inc > POINT_MAX_STEPS {
                return Err(Fail(2, format!("--until / (--rate × --dt) = {:.3e} steps: allowed are at most {POINT_MAX_STEPS:.0e} (use a larger --dt or a smaller --until)", until / inc)));
            }
            let mut m = shearband_core::Material::c300();
            if no_failure {
                m.band_damage = false;
                m.sigma_cr = f64::INFINITY;
            }
            let mut rows = Vec::new();
            drive(&m, kind, r, h, until, 2, |s| rows.push(*s));
            if let Some(s) = rows
                .iter()
                .find(|s| !(s.tau.iter().all(|v| v.is_finite()) && s.temp.is_finite()))
            {
                return Err(Fail(1, format!("non-finite stress or temperature at t = {:.3e} s (strain {:.3e}): the update failed; use a smaller --dt", s.time, s.strain)));
            }
            let header = "time_s,strain,tau_xx_Pa,tau_yy_Pa,tau_zz_Pa,tau_xy_Pa,sbar_Pa,ebar,ebar_rate_per_s,temperature_K,state";
            let line = |s: &shearband_core::point::Sample| {
                format!(
                    "{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.3},{}",
                    s.time,
                    s.strain,
                    s.tau[0],
                    s.tau[1],
                    s.tau[2],
                    s.tau[3],
                    s.sbar,
                    s.ebar,
                    s.rate,
                    s.temp,
                    s.phase as u32
                )
            };
            match csv {
                Some(p) => {
                    let mut text = String::from(header);
                    text.push('\n');
                    for s in &rows {
                        text.push_str(&line(s));
                        text.push('\n');
                    }
                    std::fs::write(&p, text)
                        .map_err(|e| Fail(3, format!("{}: {e}", p.display())))?;
                    say!("{} rows written to {}", rows.len(), p.display());
                }
                None => {
                    say!("{header}");
                    let every = (rows.len() / 40).max(1);
                    for (i, s) in rows.iter().enumerate() {
                        if i % every == 0 || i + 1 == rows.len() {
                            say!("{}", line(s));
                        }
                    }
                }
            }
            Ok(0)
        }
        Cmd::Sweep {
            case,
            velocities,
            jobs,
            find_transition,
            out_dir,
        } => {
            use shearband_host::sweep;
            let (name, spec) = load(&case)?;
            let vs = sweep::parse_velocities(&velocities).map_err(|e| Fail(2, e))?;
            let jobs = if jobs == 0 {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
            } else {
                jobs
            };
            let dir = out_dir.unwrap_or_else(|| PathBuf::from(format!("runs/sweep-{name}")));
            on_interrupt();
            eprintln!("sweep {name}: {} velocities, {jobs} at a time", vs.len());
            let mut rows = sweep::sweep(&name, &spec, &vs, jobs, &dir).map_err(|e| Fail(3, e))?;
            let mut transition = None;
            if let Some(n) = find_transition {
                let (t, extra) =
                    sweep::find_transition(&name, &spec, &rows, n, &dir).map_err(|e| Fail(3, e))?;
                transition = t;
                rows.extend(extra);
            }
            rows.sort_by(|a, b| a.velocity.total_cmp(&b.velocity));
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
                None if find_transition.is_some() => say!("no mode-switch/penetrates bracket in this sweep: no transition estimate"),
                None => {}
            }
            let files =
                sweep::write(&dir, &rows, transition).map_err(|e| Fail(3, e.to_string()))?;
            for f in files {
                say!("  {}", f.display());
            }
            Ok(0)
        }
        Cmd::Classify {
            dir,
            grow,
            near,
            arrest_speed,
        } => {
            let mut p = shearband_core::TrackParams::default();
            let len = |name: &str, v: &str| match parse(v, Unit::Length) {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
                Ok(_) => Err(Fail(
                    2,
                    format!("--{name} {v}: must be a length of 0 or more"),
                )),
                Err(e) => Err(Fail(2, format!("--{name} {e}"))),
            };
            if let Some(g) = &grow {
                p.grow = len("grow", g)?;
            }
            if let Some(n) = &near {
                p.near = len("near", n)?;
                if p.near == 0.0 {
                    return Err(Fail(2, "--near must be positive".into()));
                }
            }
            if let Some(a) = arrest_speed {
                if !(a.is_finite() && a > 0.0) {
                    return Err(Fail(
                        2,
                        format!("--arrest-speed {a}: must be a positive speed in m/s"),
                    ));
                }
                p.arrest_speed = a;
            }
            let r = shearband_host::classify::replay(&dir, p).map_err(|e| Fail(2, e))?;
            say!(
                "replayed    {} output steps to {:.1} us, {} cleavage events (grow {:.1} mm, near {:.1} mm, arrest below {:.0} m/s)",
                r.rows,
                r.end * 1e6,
                r.cleavages,
                p.grow * 1e3,
                p.near * 1e3,
                p.arrest_speed
            );
            print_band(&r.band);
            Ok(0)
        }
        Cmd::Profile {
            dir,
            times,
            half_width,
            window,
            bin,
        } => {
            let len = |name: &str, v: &str| {
                parse(v, Unit::Length).map_err(|e| Fail(2, format!("--{name} {e}")))
            };
            let (hw, win, b) = (
                len("half-width", &half_width)?,
                len("window", &window)?,
                len("bin", &bin)?,
            );
            if !(hw > 0.0 && win > 0.0 && b > 0.0 && b < win) {
                return Err(Fail(
                    2,
                    "--half-width, --window and --bin must be positive, with bin < window".into(),
                ));
            }
            let ts: Vec<f64> = match &times {
                Some(t) => t
                    .split(',')
                    .map(|v| parse(v.trim(), Unit::Time))
                    .collect::<Result<_, _>>()
                    .map_err(|e| Fail(2, format!("--times {e}")))?,
                None => Vec::new(),
            };
            let p = shearband_host::profile::profiles(&dir, &ts, hw, win, b)
                .map_err(|e| Fail(2, format!("{}: {e}", dir.display())))?;
            let title = format!(
                "strain rate ahead of the band tip: {}",
                shearband_host::plot::run_title(&dir)
            );
            let write = |n: &str, text: String| {
                std::fs::write(dir.join(n), text)
                    .map_err(|e| Fail(3, format!("{}: {e}", dir.join(n).display())))
            };
            write("profile.csv", shearband_host::profile::csv(&p))?;
            write("profile.svg", shearband_host::profile::svg(&p, &title))?;
            for q in &p.profiles {
                let peak = q.rate.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
                say!(
                    "t = {:6.1} us  tip ({:.2}, {:.2}) mm  {:5.0} m/s  peak rate {:.3e} /s",
                    q.time * 1e6,
                    q.tip[0] * 1e3,
                    q.tip[1] * 1e3,
                    q.speed,
                    peak
                );
            }
            say!(
                "collapse spread S = {:.3} over the window, {:.3} ahead of the tip",
                p.spread,
                p.spread_ahead
            );
            say!(
                "wrote {} and {}",
                dir.join("profile.csv").display(),
                dir.join("profile.svg").display()
            );
            Ok(0)
        }
        Cmd::Compare {
            a,
            b,
            time,
            field,
            window,
            mid_plane,
            tol,
        } => {
            use shearband_host::profile::{compare_fields, read_pvd, read_vtu};
            let t = parse(&time, Unit::Time).map_err(|e| Fail(2, format!("--time {e}")))?;
            let zb =
                parse(&mid_plane, Unit::Length).map_err(|e| Fail(2, format!("--mid-plane {e}")))?;
            let win = match &window {
                Some(w) => {
                    let v: Vec<f64> = w
                        .split(',')
                        .map(|x| x.trim().parse::<f64>().map(|x| x * 1e-3))
                        .collect::<Result<_, _>>()
                        .map_err(|e| Fail(2, format!("--window {w}: {e}")))?;
                    if v.len() != 4 {
                        return Err(Fail(
                            2,
                            format!("--window {w}: four numbers x0,y0,x1,y1 (mm)"),
                        ));
                    }
                    ([v[0], v[1]], [v[2], v[3]])
                }
                None => ([f64::MIN, f64::MIN], [f64::MAX, f64::MAX]),
            };
            let load = |d: &PathBuf| -> Result<(f64, Vec<f64>, Vec<f64>, f64), Fail> {
                let rd = |n: &str| {
                    std::fs::read_to_string(d.join(n))
                        .map_err(|e| Fail(2, format!("{}: {e}", d.join(n).display())))
                };
                let snaps = read_pvd(&rd("snapshots.pvd")?);
                let (ts, file) = snaps
                    .iter()
                    .min_by(|x, y| (x.0 - t).abs().total_cmp(&(y.0 - t).abs()))
                    .cloned()
                    .ok_or_else(|| Fail(2, format!("{}: no snapshots", d.display())))?;
                let (p, v) = read_vtu(&rd(&file)?, &field)
                    .map_err(|e| Fail(2, format!("{}/{file}: {e}", d.display())))?;
                // the mid-plane: halfway between the outermost particle layers
                let zmax = (0..v.len()).map(|i| p[3 * i + 2]).fold(f64::MIN, f64::max);
                let zmin = (0..v.len()).map(|i| p[3 * i + 2]).fold(f64::MAX, f64::min);
                Ok((ts, p, v, 0.5 * (zmin + zmax)))
            };
            let (ta, pa, va, za) = load(&a)?;
            let (tb, pb, vb, _) = load(&b)?;
            let tol = parse(&tol, Unit::Length).map_err(|e| Fail(2, format!("--tol {e}")))?;
            if tol.is_nan() || tol <= 0.0 {
                return Err(Fail(2, "--tol must be positive".into()));
            }
            let zmid = (zb > 0.0 && za > 0.0).then_some((za, zb));
            let (n, rms, dmax, bmax) = compare_fields((&pa, &va), (&pb, &vb), zmid, win, tol);
            if n == 0 {
                return Err(Fail(
                    2,
                    format!(
                        "no particle of {} pairs with one of {} (within --tol {} mm in x-y{}{}): widen --tol{}",
                        b.display(),
                        a.display(),
                        tol * 1e3,
                        if zmid.is_some() { ", on the mid-plane within --mid-plane" } else { "" },
                        if win.0[0] > f64::MIN { ", inside --window" } else { "" },
                        if zmid.is_some() { " or --mid-plane (e.g. one layer spacing)" } else { "" }
                    ),
                ));
            }
            say!(
                "{field}: {} at {:.1} us vs {} at {:.1} us: {n} points, RMS difference {rms:.4e} ({:.2} % of the largest |value| {bmax:.4e}), largest difference {dmax:.4e}",
                a.display(),
                ta * 1e6,
                b.display(),
                tb * 1e6,
                100.0 * rms / bmax
            );
            Ok(0)
        }
        Cmd::Layers { dir } => {
            let p = dir.join("layers.csv");
            let text = std::fs::read_to_string(&p)
                .map_err(|e| Fail(2, format!("{}: {e} (a 3D run writes it)", p.display())))?;
            let (mut mid, mut sur) = (Vec::new(), Vec::new());
            for (i, l) in text.lines().enumerate().skip(1) {
                let f: Vec<f64> = l
                    .split(',')
                    .map(|v| v.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| Fail(2, format!("{}:{}: {e}", p.display(), i + 1)))?;
                if f.len() != 7 {
                    return Err(Fail(
                        2,
                        format!("{}:{}: 7 columns expected", p.display(), i + 1),
                    ));
                }
                mid.push([f[0] * 1e-6, f[1] * 1e-3, f[5], 0.0]);
                sur.push([f[0] * 1e-6, f[2] * 1e-3, f[6], 0.0]);
            }
            let out = dir.join("layers.svg");
            let title = shearband_host::plot::run_title(&dir);
            std::fs::write(&out, shearband_host::plot::layers_svg(&title, mid, sur))
                .map_err(|e| Fail(3, format!("{}: {e}", out.display())))?;
            say!("wrote {}", out.display());
            Ok(0)
        }
        Cmd::Info { file } => {
            let text = shearband_host::mcaplog::info(&file)
                .map_err(|e| Fail(2, format!("{}: {e}", file.display())))?;
            say_raw!("{text}");
            Ok(0)
        }
        Cmd::Check { case } => {
            let (name, spec) = load(&case)?;
            let scene =
                shearband_core::Scene::new_checked(spec).map_err(|e| Fail(2, e.to_string()))?;
            // A case too big for this machine is still checked (it may be meant for a bigger
            // one): a huge one by the lattice estimate only, as counting its exact plan would
            // take long; otherwise counted, with a note when `run` would refuse it here.
            let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
            let avail = shearband_host::run::available_memory();
            let estimate = shearband_host::run::storage_estimate(&scene);
            if let Some(a) = avail.filter(|a| estimate > a.saturating_mul(16)) {
                say!(
                    "{name}: valid. About {:.0} GiB of storage by the lattice estimate ({} sites; the exact plan not counted), against {:.1} GiB available here: run it on a machine with more memory, or coarsen it",
                    gib(estimate),
                    scene.sites(),
                    gib(a)
                );
                return Ok(0);
            }
            let plan = shearband_core::Plan::new(&scene);
            if let Some(a) = avail.filter(|a| plan.bytes() as u64 > a / 10 * 9) {
                say!(
                    "note: {:.2} GiB of storage is more than the {:.2} GiB available here; `run` refuses it on this machine",
                    gib(plan.bytes() as u64),
                    gib(a)
                );
            }
            say!(
                "{name}: valid. {} particles, {} Gauss points, neighbour width {}, dt = {:.3e} s, {} steps, storage {:.1} MiB",
                plan.particles,
                plan.qpoints,
                plan.width,
                scene.dt(),
                (scene.spec().end_time / scene.dt()).ceil(),
                plan.bytes() as f64 / (1024.0 * 1024.0)
            );
            Ok(0)
        }
        Cmd::Run {
            case,
            out_dir,
            out,
            threads,
            summary_json,
            vtu_every,
            no_mcap,
            no_csv,
            no_plots,
            stop_when_decided,
            quiet,
            ranks,
        } => {
            let (name, spec) = load(&case)?;
            let v = shearband_host::run::impact_velocity(&spec);
            let dir = out_dir.unwrap_or_else(|| {
                PathBuf::from(format!(
                    "runs/{name}-{v}ms{}",
                    if spec.dim == 3 { "-3d" } else { "" }
                ))
            });
            let cores = std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1);
            // (0: every core, but one per rank under mpirun, whose ranks fill the cores)
            let threads = match threads {
                0 if under_mpirun() => 1,
                0 => cores,
                t => t,
            };
            if threads > cores && ranks <= 1 && !quiet {
                eprintln!(
                    "note: --threads {threads} on {cores} cores: the step's threads spin between stages, so more threads than cores run slower, not faster (the results are the same bits)"
                );
            }
            let opts = RunOptions {
                threads,
                progress: !quiet,
                stop_when_decided,
                ..Default::default()
            };
            let vtu =
                parse(&vtu_every, Unit::Time).map_err(|e| Fail(2, format!("--vtu-every {e}")))?;
            if vtu < 0.0 {
                return Err(Fail(
                    2,
                    format!(
                        "--vtu-every {vtu_every}: must be 0 (no snapshots) or a positive interval"
                    ),
                ));
            }
            if ranks == 0 {
                return Err(Fail(
                    2,
                    "--ranks 0: allowed is 1 (one process part) or more".into(),
                ));
            }
            // --out and --summary-json must not overwrite the run's own files (or each other)
            let own = |p: &std::path::Path, allowed: &str| {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default();
                let in_dir = lexical(p).parent() == Some(lexical(&dir).as_path());
                in_dir
                    && name != allowed
                    && (OWN_OUTPUTS.contains(&name.as_str())
                        || (name.starts_with("snap_")
                            && (name.ends_with(".vtu") || name.ends_with(".pvtu"))))
            };
            for (flag, p, allowed) in [
                ("--out", out.as_deref(), "run.mcap"),
                ("--summary-json", summary_json.as_deref(), "summary.json"),
            ] {
                if let Some(p) = p.filter(|p| own(p, allowed)) {
                    return Err(Fail(2, format!("{flag} {}: that is one of the run's own output files; choose another name", p.display())));
                }
            }
            if out.is_some() && out.as_deref().map(lexical) == summary_json.as_deref().map(lexical)
            {
                return Err(Fail(
                    2,
                    "--out and --summary-json name the same file".into(),
                ));
            }
            if out.is_some() && (ranks > 1 || under_mpirun()) {
                return Err(Fail(
                    2,
                    "--out: a split run writes no MCAP log yet (see --ranks)".into(),
                ));
            }
            let vtu_opt = if vtu > 0.0 { Some(vtu) } else { None };
            if let Some(code) = split_run(
                &name,
                &spec,
                &opts,
                ranks,
                &dir,
                summary_json.as_deref(),
                vtu_opt,
            )? {
                return Ok(code);
            }
            let ospec = OutputSpec {
                mcap: if no_mcap {
                    None
                } else {
                    Some(out.unwrap_or_else(|| dir.join("run.mcap")))
                },
                dir,
                csv: !no_csv,
                vtu_every: if vtu > 0.0 { Some(vtu) } else { None },
                plots: !no_plots,
                summary_json,
                case_toml: CaseFile::from(&spec).to_toml(),
                dim3: spec.dim == 3,
            };
            let mut outputs = Outputs::new(ospec).map_err(|e| Fail(3, e.to_string()))?;
            on_interrupt();
            let s = run(&name, spec, &opts, &mut outputs)
                .map_err(|e| Fail(if e.starts_with("invalid case") { 2 } else { 3 }, e))?;
            print_summary(&s);
            say!("files:");
            for f in outputs.files() {
                say!("  {}", f.display());
            }
            Ok(match s.stop {
                Stop::Finished | Stop::Decided => 0,
                Stop::Interrupted => {
                    eprintln!(
                        "interrupted: outputs are complete up to t = {:.2} us",
                        s.time * 1e6
                    );
                    130
                }
                Stop::Failed(e) => {
                    eprintln!("error: {e}\n(outputs are complete up to the last output step)");
                    1
                }
                Stop::DiskFull => {
                    eprintln!(
                        "error: the disk is full: the run stopped at t = {:.2} us; the MCAP log, histories and summary are closed and valid up to that output step (snapshots and plots that did not fit were dropped)",
                        s.time * 1e6
                    );
                    3
                }
            })
        }
    }
}

fn bench_main(
    threads: &[usize],
    quick: bool,
    repeat: usize,
    svg_dir: Option<&std::path::Path>,
    variant: shearband_host::bench::SolverOverrides,
) -> Result<(), String> {
    use shearband_host::bench;
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    say!(
        "machine: {cpu}, {} logical cores",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    if repeat > 1 {
        say!("throughput wall times: the shortest of {repeat} runs of each case");
    }
    say!("\nplane wave (elastic), t = 12 us: plateau error against the exact finite-strain tau_xx (-rho c_d V (1 - V/4c_d)), front error against c_d t, ringing = std of the y-averaged tau_xx along X over 10-50 mm / its mean, profile L1 = mean |tau_xx - exact| over 0-100 mm / plateau (exact: the ramped wave)");
    say!("| dim | spacing mm | particles | steps | threads | wall s | M particle-steps/s | per core | bytes/particle | gathered % | plateau err % | ringing % | front err mm | profile L1 % |");
    say!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut dxs = vec![(2u8, 2e-3), (2, 1e-3), (2, 0.5e-3)];
    if !quick {
        dxs.push((2, 0.25e-3));
        dxs.push((3, 1e-3));
    }
    let rows = bench::plane_wave(&dxs, threads, repeat, bench::SolverOverrides::default())?;
    for r in &rows {
        let ps = r.particles as f64 * r.steps as f64 / r.wall / 1e6;
        say!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.0} | {:.1} | {:+.3} | {:.2} | {:+.3} | {:.2} |",
            r.dim,
            r.dx * 1e3,
            r.particles,
            r.steps,
            r.threads,
            r.wall,
            ps,
            ps / r.threads as f64,
            r.bytes_per_particle,
            100.0 * r.gathered,
            100.0 * r.plateau_err,
            100.0 * r.ringing,
            r.front_err * 1e3,
            100.0 * r.profile_l1
        );
    }
    // the same strip with other solver settings (the bulk viscosity is not the paper's model)
    let label = variant.label();
    say!("\nplane wave, {label} (--bulk-viscosity, --dilation, --dt-safety; one thread, 2D)");
    say!("| spacing mm | particles | steps | wall s | plateau err % | ringing % | front err mm | profile L1 % |");
    say!("|---|---|---|---|---|---|---|---|");
    let damped: Vec<(u8, f64)> = dxs.iter().copied().filter(|d| d.0 == 2).collect();
    let damped = bench::plane_wave(&damped, &[1], repeat, variant)?;
    for r in &damped {
        say!(
            "| {} | {} | {} | {:.3} | {:+.3} | {:.2} | {:+.3} | {:.2} |",
            r.dx * 1e3,
            r.particles,
            r.steps,
            r.wall,
            100.0 * r.plateau_err,
            100.0 * r.ringing,
            r.front_err * 1e3,
            100.0 * r.profile_l1
        );
    }
    if let Some(dir) = svg_dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut keys: Vec<(u8, usize)> = rows.iter().map(|r| (r.dim, r.threads)).collect();
        keys.dedup();
        let series = |f: &dyn Fn(&bench::WaveRow) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
            let mut s: Vec<(String, Vec<(f64, f64)>)> = keys
                .iter()
                .map(|&(d, t)| {
                    (
                        format!("{d}D, {t} thread(s)"),
                        rows.iter()
                            .filter(|r| r.dim == d && r.threads == t)
                            .map(|r| (r.wall, f(r)))
                            .collect(),
                    )
                })
                .collect();
            s.push((
                format!("2D, 1 thread, {label}"),
                damped.iter().map(|r| (r.wall, f(r))).collect(),
            ));
            s
        };
        for (name, title, ylabel, s) in [
            (
                "work-precision-plateau.svg",
                "plane wave: plateau stress error vs run time (2, 1, 0.5, 0.25 mm)",
                "|plateau σ_xx error| (relative)",
                series(&|r| r.plateau_err.abs()),
            ),
            (
                "work-precision-front.svg",
                "plane wave: front position error vs run time",
                "|front position error| (m)",
                series(&|r| r.front_err.abs()),
            ),
            (
                "work-precision-profile.svg",
                "plane wave: L1 error of the whole profile vs run time",
                "L1 profile error (relative to the plateau)",
                series(&|r| r.profile_l1),
            ),
        ] {
            let p = dir.join(name);
            std::fs::write(
                &p,
                shearband_host::plot::work_precision_svg(title, ylabel, &s),
            )
            .map_err(|e| format!("{}: {e}", p.display()))?;
            say!("wrote {}", p.display());
        }
    }
    say!("\nroofline (one thread): measured ceilings and the step's counted flops and bytes");
    let (bw, fl) = bench::machine_ceilings();
    say!(
        "triad bandwidth {:.2} GB/s, multiply-add rate {:.2} Gflop/s (8 independent chains, scalar code)",
        bw / 1e9,
        fl / 1e9
    );
    say!("| case | neighbours/point | flops/particle-step | bytes/particle-step | flop/byte | memory-bound M/s | compute-bound M/s | measured M/s | of the roofline % | bound |");
    say!("|---|---|---|---|---|---|---|---|---|---|");
    for r in rows.iter().filter(|r| r.threads == 1) {
        let nbar = bench::mean_neighbours("plane-wave", r.dim, r.dx);
        let (f, b) = bench::step_cost(r.dim as usize, nbar);
        let (mem, cpu) = (bw / b / 1e6, fl / f / 1e6);
        let meas = r.particles as f64 * r.steps as f64 / r.wall / 1e6;
        say!(
            "| plane wave {}D {} mm | {nbar:.1} | {f:.0} | {b:.0} | {:.2} | {mem:.2} | {cpu:.2} | {meas:.2} | {:.0} | {} |",
            r.dim,
            r.dx * 1e3,
            f / b,
            100.0 * meas / mem.min(cpu),
            if mem < cpu { "memory" } else { "arithmetic" }
        );
    }
    say!("\nquiescent-point skip (one thread): same bits, less work early in a run");
    say!("| case | spacing mm | to us | skipped updates % | wall skip on s | wall skip off s | saving % |");
    say!("|---|---|---|---|---|---|---|");
    for (name, dx, end) in [("plane-wave", 0.5e-3, 12e-6), ("zrr", 0.5e-3, 12e-6)] {
        let (on, off, frac) = bench::skip_saving(name, dx, end, repeat)?;
        say!(
            "| {name} | {} | {:.0} | {:.1} | {on:.2} | {off:.2} | {:.1} |",
            dx * 1e3,
            end * 1e6,
            100.0 * frac,
            100.0 * (1.0 - on / off)
        );
    }
    say!("\nmaterial update, ns per Gauss-point update (one thread)");
    say!("| path | ns |");
    say!("|---|---|");
    for (name, ns) in bench::material_paths() {
        say!("| {name} | {ns:.1} |");
    }
    say!("\nzrr plate, full material, 0.5 mm, first 600 steps (25.6 us) at 33 m/s");
    say!("| threads | particles | steps | wall s | M particle-steps/s | per core | gathered % |");
    say!("|---|---|---|---|---|---|---|");
    // `repeat` rounds, each running every thread count once back to back: the table takes
    // each count's shortest wall, and the speed-ups are also given per round, whose runs
    // are minutes apart at most (this VM's speed drifts by ±15-25 % over an hour)
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); threads.len()];
    let mut info = vec![(0usize, 0u64, 0.0f64); threads.len()];
    for _ in 0..repeat {
        for (k, &t) in threads.iter().enumerate() {
            let (p, n, w, gathered) = bench::zrr_throughput(0.5e-3, 600, t)?;
            walls[k].push(w);
            info[k] = (p, n, gathered);
        }
    }
    for (k, &t) in threads.iter().enumerate() {
        let (p, n, gathered) = info[k];
        let w = walls[k].iter().copied().fold(f64::INFINITY, f64::min);
        let ps = p as f64 * n as f64 / w / 1e6;
        say!(
            "| {t} | {p} | {n} | {w:.2} | {ps:.2} | {:.2} | {:.1} |",
            ps / t as f64,
            100.0 * gathered
        );
    }
    if let Some(one) = threads.iter().position(|&t| t == 1) {
        for (k, &t) in threads.iter().enumerate().filter(|&(_, &t)| t > 1) {
            let mut r: Vec<f64> = walls[one]
                .iter()
                .zip(&walls[k])
                .map(|(a, b)| a / b)
                .collect();
            r.sort_by(f64::total_cmp);
            let list: Vec<String> = r.iter().map(|x| format!("{x:.2}")).collect();
            say!(
                "{t} threads against 1, per round ({} rounds, sorted): {}; median {:.2}",
                r.len(),
                list.join(", "),
                r[r.len() / 2]
            );
        }
    }
    Ok(())
}

/// Whether this process was started by an MPI launcher (Open MPI, MPICH/Hydra, PMIx).
fn under_mpirun() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// A split run (`--ranks N > 1`, or any run under `mpirun`): `Some(exit code)` when it ran.
fn split_run(
    name: &str,
    spec: &SceneSpec,
    opts: &RunOptions,
    ranks: usize,
    dir: &std::path::Path,
    summary_json: Option<&std::path::Path>,
    vtu_every: Option<f64>,
) -> Result<Option<u8>, Fail> {
    let fail = |e: String| Fail(if e.starts_with("invalid case") { 2 } else { 3 }, e);
    if under_mpirun() || ranks > 1 {
        on_interrupt();
    }
    let s = if under_mpirun() {
        #[cfg(feature = "mpi")]
        {
            let comm = shearband_host::dist::mpi_comm::MpiComm::init()
                .ok_or_else(|| Fail(3, "MPI could not be initialised".into()))?;
            let mut o = opts.clone();
            o.progress &= shearband_host::dist::Comm::rank(&comm) == 0;
            let s = shearband_host::dist::run(name, spec.clone(), &o, &comm, Some(dir), vtu_every)
                .map_err(fail)?;
            if shearband_host::dist::Comm::rank(&comm) != 0 {
                // rank 0 reports; the others only exit with the same code
                return Ok(Some(exit_code(&s.stop, false)));
            }
            s
        }
        #[cfg(not(feature = "mpi"))]
        {
            return Err(Fail(
                2,
                "started by mpirun, but this shearband was built without MPI: rebuild with `cargo build --release --features mpi` (or run without mpirun; `--ranks N` splits the run in one process)".into(),
            ));
        }
    } else if ranks > 1 {
        shearband_host::dist::run_local(name, spec.clone(), opts, ranks, Some(dir), vtu_every)
            .map_err(fail)?
    } else {
        return Ok(None);
    };
    if let Some(p) = summary_json {
        std::fs::write(p, shearband_host::output::summary_json(&s))
            .map_err(|e| Fail(3, format!("{}: {e}", p.display())))?;
    }
    print_summary(&s);
    say!("files:");
    for f in ["summary.json", "history.csv", "events.csv"] {
        say!("  {}", dir.join(f).display());
    }
    if vtu_every.is_some() {
        say!(
            "  {} (per-rank snap_*_r*.vtu pieces, snap_*.pvtu indices)",
            dir.join("snapshots.pvd").display()
        );
    }
    Ok(Some(exit_code(&s.stop, true)))
}

/// The exit code of a run that ended with `stop`.
fn exit_code(stop: &Stop, report: bool) -> u8 {
    match stop {
        Stop::Finished | Stop::Decided => 0,
        Stop::Interrupted => 130,
        Stop::Failed(e) => {
            if report {
                eprintln!("error: {e}\n(outputs are complete up to the last output step)");
            }
            1
        }
        Stop::DiskFull => 3,
    }
}

/// The end-of-run report on stdout (shared by single-process and distributed runs).
fn print_summary(s: &Summary) {
    let e = &s.energy;
    say!(
        "case        {} ({}D), V = {} m/s",
        s.case,
        s.dim,
        s.velocity
    );
    print_band(&s.band);
    say!(
        "energy      external {:.3e} J = kinetic {:.3e} + internal {:.3e} (dissipated {:.3e}, eroded {:.3e}); balance {:.2e} (worst {:.2e})",
        e.external,
        e.kinetic,
        e.internal,
        e.dissipated,
        e.eroded,
        if e.external != 0.0 { e.balance() / e.external } else { 0.0 },
        s.worst_balance
    );
    say!(
        "run         {} particles, {} Gauss points, {} steps of {:.3e} s, wall {:.1} s (set-up {:.1} s), {:.2} M particle-steps/s",
        s.particles,
        s.qpoints,
        s.steps,
        s.dt,
        s.wall,
        s.setup_wall,
        s.particles as f64 * s.steps as f64 / s.wall.max(1e-9) / 1e6
    );
    if let Some((n, d)) = s.digest {
        say!("digest      {n}:{d:016x} (state bits at the end; the same for any thread or rank count)");
    }
    if let Some(di) = &s.dist {
        let halo: u64 = di.per_rank.iter().map(|r| r[4]).sum();
        say!(
            "ranks       {} parts; halo {:.1} kB sent per step in all; per rank: {}",
            di.ranks,
            halo as f64 / 1e3,
            di.per_rank
                .iter()
                .map(|r| format!(
                    "{} own / {} kept particles, {:.1} MiB",
                    r[1],
                    r[0],
                    r[3] as f64 / 1048576.0
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
}

/// The classification lines of a report (a run's end or `shearband classify`).
fn print_band(b: &shearband_core::BandTracker) {
    say!(
        "outcome     {}{}",
        b.outcome.name(),
        b.decided_at
            .map(|t| format!(" (decided at {:.1} us)", t * 1e6))
            .unwrap_or_default()
    );
    say!(
        "band        initiation {}, length {:.1} mm, tip ({:.1}, {:.1}) mm, peak speed {:.0} m/s",
        b.initiation
            .map(|t| format!("{:.1} us", t * 1e6))
            .unwrap_or("none".into()),
        b.length * 1e3,
        b.tip[0] * 1e3,
        b.tip[1] * 1e3,
        b.peak_speed
    );
    if let Some((t, at)) = b.first_cleavage {
        say!(
            "cleavage    first at {:.1} us, ({:.1}, {:.1}) mm{}",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3,
            b.cleavage_angle
                .map(|a| format!(", angle {a:.0} deg"))
                .unwrap_or_default()
        );
    }
    if let Some((t, at)) = b.deciding_crack {
        say!(
            "            deciding crack at {:.1} us, ({:.1}, {:.1}) mm{}",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3,
            match (b.crack_far, b.crack_angle()) {
                (Some((d, _)), Some(a)) => format!(
                    "; the crack reaches {:.1} mm from the band tip, at {a:.0} deg",
                    d * 1e3
                ),
                _ => String::new(),
            }
        );
    }
    if let Some((t, at)) = b.running_tip_cleavage {
        say!(
            "            at the tip of the running band from {:.1} us, ({:.1}, {:.1}) mm (the band went on)",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3
        );
    }
    if let Some(k) = b.pending_crack() {
        say!(
            "            pending: a crack at the arrested tip from {:.1} us, ({:.1}, {:.1}) mm, grown {:.2} mm of the {:.1} mm a mode switch needs",
            k.start.0 * 1e6,
            k.start.1[0] * 1e3,
            k.start.1[1] * 1e3,
            k.growth * 1e3,
            b.params.grow * 1e3
        );
    }
    if let Some(k) = b.passed_crack {
        say!(
            "            the band ran past {} crack{} at its arrested tip (the last from {:.1} us, ({:.1}, {:.1}) mm, grown {:.2} mm)",
            b.passed_cracks,
            if b.passed_cracks == 1 { "" } else { "s" },
            k.start.0 * 1e6,
            k.start.1[0] * 1e3,
            k.start.1[1] * 1e3,
            k.growth * 1e3
        );
    }
    if b.evicted_cracks > 0 && b.outcome == shearband_core::Outcome::Undecided {
        say!(
            "            {} crack{} at the arrested tip dropped for room (the one grown least)",
            b.evicted_cracks,
            if b.evicted_cracks == 1 { "" } else { "s" }
        );
    }
    say!(
        "temperature peak {:.0} K (rise {:.0} K)",
        b.peak_temperature,
        b.peak_temperature - 293.0
    );
}
