//! `shearband bands`: the band length and tip speed histories of several runs on one figure
//! (from their history.csv), to set loadings, plates or resolutions side by side.

use crate::exit::{Exit, Fail};
use std::path::PathBuf;

/// The arguments of `bands`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directories (each with its history.csv; single-process runs).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Legend labels, one per run, comma-separated (default: the directories' names).
    #[arg(long)]
    labels: Option<String>,
    /// The figure's title.
    #[arg(long, default_value = "band length and tip speed")]
    title: String,
    /// Where to write the figure (SVG).
    #[arg(long, default_value = "bands.svg")]
    out: PathBuf,
}

/// Read every run's band history and draw them.
pub fn exec(a: Args) -> Result<Exit, Fail> {
    let labels: Vec<String> = match &a.labels {
        Some(l) => l.split(',').map(|s| s.trim().to_string()).collect(),
        None => a
            .dirs
            .iter()
            .map(|d| {
                d.file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_else(|| d.display().to_string())
            })
            .collect(),
    };
    if labels.len() != a.dirs.len() {
        return Err(Fail::input(format!(
            "--labels: {} labels for {} runs",
            labels.len(),
            a.dirs.len()
        )));
    }
    let mut runs = Vec::new();
    for (d, label) in a.dirs.iter().zip(labels) {
        let p = d.join("history.csv");
        let text = std::fs::read_to_string(&p)
            .map_err(|e| Fail::input(format!("{}: {e}", p.display())))?;
        let file = p.display().to_string();
        let want = [
            "time_us",
            "band_length_mm",
            "tip_speed_m_s",
            "peak_temperature_K",
        ];
        let rows = shearband_cli::studies::table::columns(&file, &text, &want).map_err(|e| {
            Fail::input(format!(
                "{e} (a single-process run's history; a split run's has other columns)"
            ))
        })?;
        let mut series = Vec::with_capacity(rows.len());
        for (line, f) in rows {
            let n = |k: usize| shearband_cli::studies::table::number(&file, line, f[k]);
            series.push([
                n(0).map_err(Fail::input)? * 1e-6,
                n(1).map_err(Fail::input)? * 1e-3,
                n(2).map_err(Fail::input)?,
                n(3).map_err(Fail::input)?,
            ]);
        }
        runs.push((label, series));
    }
    let svg = shearband_cli::plot::band_svg(&a.title, &runs, None);
    std::fs::write(&a.out, svg).map_err(|e| Fail::output(format!("{}: {e}", a.out.display())))?;
    say!("wrote {}", a.out.display());
    Ok(Exit::Done)
}
