//! `shearband classify`: classify a finished run again from its histories.

use crate::cmd::summary::print_band;
use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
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
    /// The band penetrates within this distance of the far edge, e.g. 1mm.
    #[arg(long)]
    edge: Option<String>,
    /// Cleavage events within this distance of a crack's belong to it, e.g. 0.5mm.
    #[arg(long)]
    link: Option<String>,
    /// The kink range of a mode-switch crack off the band's line, in degrees, e.g. 30,150
    /// (0,180 accepts any direction).
    #[arg(long)]
    kink: Option<String>,
}

/// Replay the tracker over the run's histories and print the classification.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let p = track_params(&args)?;
    let r = shearband_cli::studies::classify::replay(&args.dir, p).map_err(Fail::input)?;
    say!(
        "replayed    {} output steps to {:.1} us, {} cleavage events (grow {:.1} mm, near {:.1} mm, edge {:.1} mm, link {:.2} mm, kink {:.0}-{:.0} deg, arrest below {:.0} m/s)",
        r.rows,
        r.end * 1e6,
        r.cleavages,
        p.grow * 1e3,
        p.near * 1e3,
        p.edge * 1e3,
        p.link * 1e3,
        p.kink_min_deg,
        p.kink_max_deg,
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
    if let Some(e) = &args.edge {
        p.edge = len("edge", e)?;
    }
    if let Some(l) = &args.link {
        p.link = len("link", l)?;
    }
    if let Some(k) = &args.kink {
        let bad = || {
            Fail::input(format!(
                "--kink {k}: must be two angles in degrees, MIN,MAX with 0 <= MIN <= MAX <= 180"
            ))
        };
        let (a, b) = k.split_once(',').ok_or_else(bad)?;
        let (a, b): (f64, f64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if !(0.0..=180.0).contains(&a) || !(a..=180.0).contains(&b) {
            return Err(bad());
        }
        p.kink_min_deg = a;
        p.kink_max_deg = b;
    }
    Ok(p)
}
