//! `shearband bench`: benchmark tables (plane wave at three spacings, material paths, zrr
//! throughput); the measurements themselves are in [`shearband_cli::studies::bench`].

use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
use shearband_cli::studies::bench::{self, SolverOverrides, WaveRow};
use std::path::{Path, PathBuf};

/// The arguments of `bench`.
#[derive(clap::Args)]
pub struct Args {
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
    /// Only the multi-rate table: the graded zrr layouts (`--refine 4`, `--refine 8`,
    /// `--refine 4 --refine-tip 4`) at 37 m/s to `--multi-end`, single-rate then multi-rate
    /// on each thread count.
    #[arg(long)]
    multi_rate: bool,
    /// Only the material update's table: nanoseconds per Gauss-point update on each path
    /// (elastic, one rate-tangent step, sub-stepped and implicit at 1e5 and 1e6 /s, band
    /// fluid, eroded), one thread.
    #[arg(long, conflicts_with = "multi_rate")]
    material: bool,
    /// End time of the multi-rate table's runs, e.g. 20us.
    #[arg(long, default_value = "20us")]
    multi_end: String,
    /// Layouts of the multi-rate table, comma-separated among `r4`, `r8`, `r4t4` (default
    /// all three).
    #[arg(long, default_value = "r4,r8,r4t4")]
    multi_cases: String,
}

/// Check the options, then print the one `--peer-case` line or every table.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    if args.repeat == 0 {
        return Err(Fail::input("--repeat: must be at least 1"));
    }
    let given = SolverOverrides {
        bulk_viscosity: args.bulk_viscosity,
        dilation: args.dilation,
        dt_safety: args.dt_safety,
    };
    given.check().map_err(Fail::input)?;
    if let Some(dx) = args.peer_case {
        let dx = parse(&dx, Unit::Length).map_err(|e| Fail::input(format!("--peer-case {e}")))?;
        let rows = bench::plane_wave(&[(2, dx)], &[1], args.repeat, given).map_err(Fail::output)?;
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
        return Ok(Exit::Done);
    }
    let ts: Vec<usize> = args
        .threads
        .split(',')
        .map(|t| {
            t.trim().parse().map_err(|_| {
                Fail::input(format!(
                    "--threads {}: a comma-separated list of counts",
                    args.threads
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    if args.material {
        material_table();
        return Ok(Exit::Done);
    }
    if args.multi_rate {
        let end = parse(&args.multi_end, Unit::Time)
            .map_err(|e| Fail::input(format!("--multi-end {e}")))?;
        let mut cases = Vec::new();
        for c in args.multi_cases.split(',').map(str::trim) {
            cases.push(match c {
                "r4" => (c, 4, None),
                "r8" => (c, 8, None),
                "r4t4" => (c, 4, Some(4)),
                _ => {
                    return Err(Fail::input(format!(
                        "--multi-cases {c}: allowed are r4, r8 and r4t4"
                    )))
                }
            });
        }
        multi_rate_table(&ts, end, &cases).map_err(Fail::output)?;
        return Ok(Exit::Done);
    }
    tables(
        &ts,
        args.quick,
        args.repeat,
        args.svg_dir.as_deref(),
        SolverOverrides {
            bulk_viscosity: Some(args.bulk_viscosity.unwrap_or(0.12)),
            dilation: Some(args.dilation.unwrap_or(0.9)),
            dt_safety: Some(args.dt_safety.unwrap_or(0.8)),
        },
    )
    .map_err(Fail::output)?;
    Ok(Exit::Done)
}

/// Every table, in order, and the work-precision charts when `svg_dir` is given.
fn tables(
    threads: &[usize],
    quick: bool,
    repeat: usize,
    svg_dir: Option<&Path>,
    variant: SolverOverrides,
) -> Result<(), String> {
    machine(repeat);
    let mut dxs = vec![(2u8, 2e-3), (2, 1e-3), (2, 0.5e-3)];
    if !quick {
        dxs.push((2, 0.25e-3));
        dxs.push((3, 1e-3));
    }
    let rows = plane_wave_table(&dxs, threads, repeat)?;
    // the same strip with other solver settings (the bulk viscosity is not the paper's model)
    let label = variant.label();
    let damped = variant_table(&dxs, repeat, variant, &label)?;
    if let Some(dir) = svg_dir {
        work_precision_svgs(dir, &rows, &damped, &label)?;
    }
    skip_table(repeat)?;
    material_table();
    zrr_table(threads, repeat)?;
    roofline_table(&rows, repeat)
}

/// The machine line (CPU model and logical cores).
fn machine(repeat: usize) {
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
}

/// The plane wave at the spacings `dxs` for every thread count: its rows.
fn plane_wave_table(
    dxs: &[(u8, f64)],
    threads: &[usize],
    repeat: usize,
) -> Result<Vec<WaveRow>, String> {
    say!("\nplane wave (elastic), t = 12 us: plateau error against the exact finite-strain tau_xx (-rho c_d V (1 - V/4c_d)), front error against c_d t, ringing = std of the y-averaged tau_xx along X over 10-50 mm / its mean, profile L1 = mean |tau_xx - exact| over 0-100 mm / plateau (exact: the ramped wave)");
    say!("| dim | spacing mm | particles | steps | threads | wall s | M particle-steps/s | per core | bytes/particle | gathered % | plateau err % | ringing % | front err mm | profile L1 % |");
    say!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let rows = bench::plane_wave(dxs, threads, repeat, SolverOverrides::default())?;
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
    Ok(rows)
}

/// The 2D plane wave with the `variant` solver settings, one thread: its rows.
fn variant_table(
    dxs: &[(u8, f64)],
    repeat: usize,
    variant: SolverOverrides,
    label: &str,
) -> Result<Vec<WaveRow>, String> {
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
    Ok(damped)
}

/// The work-precision charts (error against wall time) of the plane-wave rows.
fn work_precision_svgs(
    dir: &Path,
    rows: &[WaveRow],
    damped: &[WaveRow],
    label: &str,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut keys: Vec<(u8, usize)> = rows.iter().map(|r| (r.dim, r.threads)).collect();
    keys.dedup();
    let series = |f: &dyn Fn(&WaveRow) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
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
            shearband_cli::plot::work_precision_svg(title, ylabel, &s),
        )
        .map_err(|e| format!("{}: {e}", p.display()))?;
        say!("wrote {}", p.display());
    }
    Ok(())
}

/// The roofline of the one-thread plane-wave rows and of the zrr plate at 0.5 mm: measured
/// ceilings (the scalar and the vector arithmetic rate) against counted flops and bytes.
fn roofline_table(rows: &[WaveRow], repeat: usize) -> Result<(), String> {
    say!("\nroofline (one thread): measured ceilings and the step's counted flops and bytes");
    let c = bench::machine_ceilings();
    say!(
        "triad bandwidth {:.2} GB/s; multiply-add rate {:.2} Gflop/s scalar (8 independent chains, as this code is compiled), {:.2} Gflop/s in {}-lane vectors",
        c.bandwidth / 1e9,
        c.scalar / 1e9,
        c.vector / 1e9,
        c.lanes
    );
    say!("| case | neighbours/point | flops/particle-step | bytes/particle-step | flop/byte | memory-bound M/s | compute-bound M/s scalar / vector | measured M/s | of the scalar roofline % | bound (scalar / vector) |");
    say!("|---|---|---|---|---|---|---|---|---|---|");
    let row = |label: String, nbar: f64, dim: usize, meas: f64| {
        let (f, b) = bench::step_cost(dim, nbar);
        let mem = c.bandwidth / b / 1e6;
        let (cpu, vec) = (c.scalar / f / 1e6, c.vector / f / 1e6);
        let bound = |x: f64| if mem < x { "memory" } else { "arithmetic" };
        say!(
            "| {label} | {nbar:.1} | {f:.0} | {b:.0} | {:.2} | {mem:.2} | {cpu:.2} / {vec:.2} | {meas:.2} | {:.0} | {} / {} |",
            f / b,
            100.0 * meas / mem.min(cpu),
            bound(cpu),
            bound(vec)
        );
    };
    for r in rows.iter().filter(|r| r.threads == 1) {
        let nbar = bench::mean_neighbours("plane-wave", r.dim, r.dx);
        let meas = r.particles as f64 * r.steps as f64 / r.wall / 1e6;
        row(
            format!("plane wave {}D {} mm", r.dim, r.dx * 1e3),
            nbar,
            r.dim as usize,
            meas,
        );
    }
    // (every point updated every step: the skip off; its points counted as elastic ones,
    // so where the plastic zone has grown the arithmetic ceiling is lower than the row says)
    let (p, n, w) = bench::zrr_full_work(0.5e-3, 600, repeat)?;
    row(
        "zrr 2D 0.5 mm, 600 steps, skip off".into(),
        bench::mean_neighbours("zrr", 2, 0.5e-3),
        2,
        p as f64 * n as f64 / w / 1e6,
    );
    Ok(())
}

/// What skipping quiescent points saves early in a run.
fn skip_table(repeat: usize) -> Result<(), String> {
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
    Ok(())
}

/// The material update's cost per path.
fn material_table() {
    say!("\nmaterial update, ns per Gauss-point update (one thread)");
    say!("| path | ns |");
    say!("|---|---|");
    for (name, ns) in bench::material_paths() {
        say!("| {name} | {ns:.1} |");
    }
}

/// The zrr plate's throughput for every thread count, and the speed-ups per round.
fn zrr_table(threads: &[usize], repeat: usize) -> Result<(), String> {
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

/// Single- against multi-rate stepping on the graded zrr layouts `cases` (name, strip
/// factor, tip-disc factor) at 37 m/s to `end`, each on every thread count.
fn multi_rate_table(
    threads: &[usize],
    end: f64,
    cases: &[(&str, u32, Option<u32>)],
) -> Result<(), String> {
    use shearband_core::presets::{preset, PresetOptions};
    say!(
        "\nmulti-rate stepping: zrr at 37 m/s to {:.1} us, single-rate then multi-rate (the same case); updates = Gauss-point updates done",
        end * 1e6
    );
    say!("| layout | threads | particles | steps | single wall s | multi wall s | speed-up | single M updates/s | multi M updates/s | fewer updates | balance single / multi | band cells single / multi |");
    say!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for &(name, refine, tip) in cases {
        let spec = preset(
            "zrr",
            PresetOptions {
                velocity: Some(37.0),
                refine: Some(refine),
                refine_tip: tip,
                end_time: Some(end),
                ..Default::default()
            },
        )
        .ok_or("zrr preset")?;
        let label = match tip {
            Some(t) => format!("--refine {refine} --refine-tip {t}"),
            None => format!("--refine {refine}"),
        };
        let _ = name;
        for &t in threads {
            let (parts, [s, m]) = bench::stepping_pair(&spec, t)?;
            say!(
                "| `{label}` | {t} | {parts} | {} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1e} / {:.1e} | {} / {} |",
                s.steps,
                s.wall,
                m.wall,
                s.wall / m.wall,
                s.updates as f64 / s.wall / 1e6,
                m.updates as f64 / m.wall / 1e6,
                s.updates as f64 / m.updates as f64,
                s.balance,
                m.balance,
                s.band_cells,
                m.band_cells
            );
        }
    }
    Ok(())
}
