//! `shearband profile`: strain-rate profiles ahead of the band tip from a run's snapshots.

use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
use std::path::PathBuf;

/// The arguments of `profile`.
#[derive(clap::Args)]
pub struct Args {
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
}

/// Write profile.csv and profile.svg into the run directory and print each profile's peak.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let dir = args.dir;
    let len = |name: &str, v: &str| {
        parse(v, Unit::Length).map_err(|e| Fail::input(format!("--{name} {e}")))
    };
    let (hw, win, b) = (
        len("half-width", &args.half_width)?,
        len("window", &args.window)?,
        len("bin", &args.bin)?,
    );
    if !(hw > 0.0 && win > 0.0 && b > 0.0 && b < win) {
        return Err(Fail::input(
            "--half-width, --window and --bin must be positive, with bin < window",
        ));
    }
    let ts: Vec<f64> = match &args.times {
        Some(t) => t
            .split(',')
            .map(|v| parse(v.trim(), Unit::Time))
            .collect::<Result<_, _>>()
            .map_err(|e| Fail::input(format!("--times {e}")))?,
        None => Vec::new(),
    };
    let p = shearband_cli::studies::profile::profiles(&dir, &ts, hw, win, b)
        .map_err(|e| Fail::input(format!("{}: {e}", dir.display())))?;
    let title = format!(
        "strain rate ahead of the band tip: {}",
        shearband_cli::plot::run_title(&dir)
    );
    let write = |n: &str, text: String| {
        std::fs::write(dir.join(n), text)
            .map_err(|e| Fail::output(format!("{}: {e}", dir.join(n).display())))
    };
    write("profile.csv", shearband_cli::studies::profile::csv(&p))?;
    write(
        "profile.svg",
        shearband_cli::studies::profile::svg(&p, &title),
    )?;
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
    Ok(Exit::Done)
}
