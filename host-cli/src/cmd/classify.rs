//! `shearband classify`: classify a finished run again from its histories.

use crate::cmd::summary::print_band;
use crate::exit::{Exit, Fail};
use shearband_host::units::{parse, Unit};
use std::path::PathBuf;

/// The arguments of `classify`.
#[derive(clap::Args)]
pub struct Args {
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
}

/// Replay the tracker over the run's histories and print the classification.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let p = track_params(&args)?;
    let r = shearband_host::classify::replay(&args.dir, p).map_err(Fail::input)?;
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
    Ok(Exit::Done)
}

/// The tracker's settings: the defaults with the options given.
fn track_params(args: &Args) -> Result<shearband_core::TrackParams, Fail> {
    let mut p = shearband_core::TrackParams::default();
    let len = |name: &str, v: &str| match parse(v, Unit::Length) {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(_) => Err(Fail::input(format!(
            "--{name} {v}: must be a length of 0 or more"
        ))),
        Err(e) => Err(Fail::input(format!("--{name} {e}"))),
    };
    if let Some(g) = &args.grow {
        p.grow = len("grow", g)?;
    }
    if let Some(n) = &args.near {
        p.near = len("near", n)?;
        if p.near == 0.0 {
            return Err(Fail::input("--near must be positive"));
        }
    }
    if let Some(s) = args.arrest_speed {
        if !(s.is_finite() && s > 0.0) {
            return Err(Fail::input(format!(
                "--arrest-speed {s}: must be a positive speed in m/s"
            )));
        }
        p.arrest_speed = s;
    }
    Ok(p)
}
