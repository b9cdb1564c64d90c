//! `shearband compare`: compare a field of two runs' snapshots at the same time.

use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
use shearband_cli::studies::profile::{compare_fields, read_pvd, read_snapshot};
use std::path::{Path, PathBuf};

/// The arguments of `compare`.
#[derive(clap::Args)]
pub struct Args {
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
}

/// A run's snapshot nearest a time: its time, positions (3 per particle), the field's
/// values, and the z of its mid-plane.
struct Snapshot {
    time: f64,
    pos: Vec<f64>,
    values: Vec<f64>,
    mid_z: f64,
}

/// Pair the particles of the two snapshots and print the differences.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let t = parse(&args.time, Unit::Time).map_err(|e| Fail::input(format!("--time {e}")))?;
    let zb = parse(&args.mid_plane, Unit::Length)
        .map_err(|e| Fail::input(format!("--mid-plane {e}")))?;
    let win = window(args.window.as_deref())?;
    let sa = snapshot(&args.a, t, &args.field)?;
    let sb = snapshot(&args.b, t, &args.field)?;
    let tol = parse(&args.tol, Unit::Length).map_err(|e| Fail::input(format!("--tol {e}")))?;
    if tol.is_nan() || tol <= 0.0 {
        return Err(Fail::input("--tol must be positive"));
    }
    let zmid = (zb > 0.0 && sa.mid_z > 0.0).then_some((sa.mid_z, zb));
    let (n, rms, dmax, bmax) =
        compare_fields((&sa.pos, &sa.values), (&sb.pos, &sb.values), zmid, win, tol);
    if n == 0 {
        return Err(Fail::input(format!(
            "no particle of {} pairs with one of {} (within --tol {} mm in x-y{}{}): widen --tol{}",
            args.b.display(),
            args.a.display(),
            tol * 1e3,
            if zmid.is_some() {
                ", on the mid-plane within --mid-plane"
            } else {
                ""
            },
            if win.0[0] > f64::MIN {
                ", inside --window"
            } else {
                ""
            },
            if zmid.is_some() {
                " or --mid-plane (e.g. one layer spacing)"
            } else {
                ""
            }
        )));
    }
    say!(
        "{}: {} at {:.1} us vs {} at {:.1} us: {n} points, RMS difference {rms:.4e} ({:.2} % of the largest |value| {bmax:.4e}), largest difference {dmax:.4e}",
        args.field,
        args.a.display(),
        sa.time * 1e6,
        args.b.display(),
        sb.time * 1e6,
        100.0 * rms / bmax
    );
    Ok(Exit::Done)
}

/// The `--window` option (mm) in m, or the whole plane.
fn window(w: Option<&str>) -> Result<([f64; 2], [f64; 2]), Fail> {
    let Some(w) = w else {
        return Ok(([f64::MIN, f64::MIN], [f64::MAX, f64::MAX]));
    };
    let v: Vec<f64> = w
        .split(',')
        .map(|x| x.trim().parse::<f64>().map(|x| x * 1e-3))
        .collect::<Result<_, _>>()
        .map_err(|e| Fail::input(format!("--window {w}: {e}")))?;
    if v.len() != 4 {
        return Err(Fail::input(format!(
            "--window {w}: four numbers x0,y0,x1,y1 (mm)"
        )));
    }
    Ok(([v[0], v[1]], [v[2], v[3]]))
}

/// Read the snapshot of run `d` nearest time `t`, with its `field`.
fn snapshot(d: &Path, t: f64, field: &str) -> Result<Snapshot, Fail> {
    let rd = |n: &str| {
        std::fs::read_to_string(d.join(n))
            .map_err(|e| Fail::input(format!("{}: {e}", d.join(n).display())))
    };
    let snaps = read_pvd(&rd("snapshots.pvd")?);
    let (ts, file) = snaps
        .iter()
        .min_by(|x, y| (x.0 - t).abs().total_cmp(&(y.0 - t).abs()))
        .cloned()
        .ok_or_else(|| Fail::input(format!("{}: no snapshots", d.display())))?;
    let (p, v) = read_snapshot(d, &file, field).map_err(Fail::input)?;
    // the mid-plane: halfway between the outermost particle layers
    let zmax = (0..v.len()).map(|i| p[3 * i + 2]).fold(f64::MIN, f64::max);
    let zmin = (0..v.len()).map(|i| p[3 * i + 2]).fold(f64::MAX, f64::min);
    Ok(Snapshot {
        time: ts,
        pos: p,
        values: v,
        mid_z: 0.5 * (zmin + zmax),
    })
}
