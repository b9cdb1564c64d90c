//! `shearband check`: validate a case without running it.

use crate::cmd::case::{load, CaseArgs};
use crate::exit::{Exit, Fail};

/// The arguments of `check`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
}

/// Check the case and print its size, step and storage.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let (name, spec) = load(&args.case)?;
    let scene = shearband_core::Scene::new_checked(spec).map_err(|e| Fail::input(e.to_string()))?;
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
        return Ok(Exit::Done);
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
    Ok(Exit::Done)
}
