//! `shearband point`: drive one material point along a homogeneous path.

use crate::exit::{Exit, Fail};
use shearband_cli::case::units::{parse, Unit};
use shearband_core::material_point::{drive, PathKind, Sample};
use std::path::PathBuf;

/// The arguments of `point`.
#[derive(clap::Args)]
pub struct Args {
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
}

/// Most steps of the `point` driver (its history is kept in memory; the default is ~1200).
const POINT_MAX_STEPS: f64 = 1e6;
/// Largest strain increment of one `point` step (the default is 4.3e-4; inside a band the
/// solver's own steps reach ~0.4, which the update sub-steps).
const POINT_MAX_INCREMENT: f64 = 1.0;

/// The history's CSV header.
const HEADER: &str = "time_s,strain,tau_xx_Pa,tau_yy_Pa,tau_zz_Pa,tau_xy_Pa,sbar_Pa,ebar,ebar_rate_per_s,temperature_K,state";

/// Drive the point and write or print its history.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let kind = match args.path.as_str() {
        "uniaxial-strain" => PathKind::UniaxialStrain,
        "simple-shear" => PathKind::SimpleShear,
        "pure-shear" => PathKind::PureShear,
        other => {
            return Err(Fail::input(format!(
                "--path {other}: allowed values are uniaxial-strain, simple-shear, pure-shear"
            )))
        }
    };
    let r = parse(&args.rate, Unit::Rate).map_err(|e| Fail::input(format!("--rate {e}")))?;
    let h = parse(&args.dt, Unit::Time).map_err(|e| Fail::input(format!("--dt {e}")))?;
    let until = args.until;
    if !(r > 0.0 && h > 0.0 && until > 0.0 && until.is_finite()) {
        return Err(Fail::input("--rate, --dt and --until must be positive"));
    }
    // (the history is kept in memory, and one explicit step must stay a small strain)
    let inc = r * h;
    if inc > POINT_MAX_INCREMENT {
        return Err(Fail::input(format!("--rate × --dt = {inc:.3e} strain a step: allowed is at most {POINT_MAX_INCREMENT} (use a smaller --dt)")));
    }
    if until / inc > POINT_MAX_STEPS {
        return Err(Fail::input(format!("--until / (--rate × --dt) = {:.3e} steps: allowed are at most {POINT_MAX_STEPS:.0e} (use a larger --dt or a smaller --until)", until / inc)));
    }
    let mut m = shearband_core::Material::c300();
    if args.no_failure {
        m.band_damage = false;
        m.sigma_cr = f64::INFINITY;
    }
    let mut rows = Vec::new();
    drive(&m, kind, r, h, until, 2, |s| rows.push(*s));
    if let Some(s) = rows
        .iter()
        .find(|s| !(s.tau.iter().all(|v| v.is_finite()) && s.temp.is_finite()))
    {
        return Err(Fail::numerical(format!("non-finite stress or temperature at t = {:.3e} s (strain {:.3e}): the update failed; use a smaller --dt", s.time, s.strain)));
    }
    match args.csv {
        Some(p) => {
            let mut text = String::from(HEADER);
            text.push('\n');
            for s in &rows {
                text.push_str(&line(s));
                text.push('\n');
            }
            std::fs::write(&p, text).map_err(|e| Fail::output(format!("{}: {e}", p.display())))?;
            say!("{} rows written to {}", rows.len(), p.display());
        }
        None => {
            say!("{HEADER}");
            let every = (rows.len() / 40).max(1);
            for (i, s) in rows.iter().enumerate() {
                if i % every == 0 || i + 1 == rows.len() {
                    say!("{}", line(s));
                }
            }
        }
    }
    Ok(Exit::Done)
}

/// One row of the history.
fn line(s: &Sample) -> String {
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
}
