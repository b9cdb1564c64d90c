//! What the examples that work on a run's checkpoint share.

use shearband_cli::case::CaseFile;
use shearband_cli::run::checkpoint;
use shearband_cli::Buffers;
use shearband_core::band::{BandTracker, TrackParams};
use shearband_core::{Scene, Sim};

/// Build the solver of the run in `dir` (its `case.toml`), restore the run's checkpoint into
/// it and hand it to `f`.
pub fn with_restored<R>(
    dir: &std::path::Path,
    f: impl FnOnce(&mut Sim<'_>) -> Result<R, String>,
) -> Result<R, String> {
    let text = std::fs::read_to_string(dir.join("case.toml")).map_err(|e| e.to_string())?;
    let spec = CaseFile::parse(&text)?.to_spec()?;
    let scene = Scene::new_checked(spec).map_err(|e| e.to_string())?;
    let ck = checkpoint::read(&dir.join(checkpoint::FILE))?;
    let mut buf = Buffers::for_plan(shearband_cli::run::plan_within_memory(&scene)?);
    let mut sim =
        Sim::with_plan(scene, buf.plan, &mut buf.f64s, &mut buf.u32s).map_err(|e| e.to_string())?;
    let mut tracker = BandTracker::new(&sim, TrackParams::default());
    ck.restore(&mut sim, &mut tracker)?;
    f(&mut sim)
}
