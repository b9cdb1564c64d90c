//! `shearband layers`: redraw a 3D run's layers.svg from its layers.csv.

use crate::exit::{Exit, Fail};
use std::path::PathBuf;

/// The arguments of `layers`.
#[derive(clap::Args)]
pub struct Args {
    /// The run directory.
    dir: PathBuf,
}

/// Read layers.csv, write layers.svg.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let dir = args.dir;
    let p = dir.join("layers.csv");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| Fail::input(format!("{}: {e} (a 3D run writes it)", p.display())))?;
    let (mut mid, mut sur) = (Vec::new(), Vec::new());
    for (i, l) in text.lines().enumerate().skip(1) {
        let f: Vec<f64> = l
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| Fail::input(format!("{}:{}: {e}", p.display(), i + 1)))?;
        if f.len() != 7 {
            return Err(Fail::input(format!(
                "{}:{}: 7 columns expected",
                p.display(),
                i + 1
            )));
        }
        mid.push([f[0] * 1e-6, f[1] * 1e-3, f[5], 0.0]);
        sur.push([f[0] * 1e-6, f[2] * 1e-3, f[6], 0.0]);
    }
    let out = dir.join("layers.svg");
    let title = shearband_cli::plot::run_title(&dir);
    std::fs::write(&out, shearband_cli::plot::layers_svg(&title, mid, sur))
        .map_err(|e| Fail::output(format!("{}: {e}", out.display())))?;
    say!("wrote {}", out.display());
    Ok(Exit::Done)
}
