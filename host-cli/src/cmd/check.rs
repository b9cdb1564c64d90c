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
    let (name, scene) = load(&args.case)?;
    // A case too big for this machine is still checked (it may be meant for a bigger
    // one): a huge one by the lattice estimate only, as counting its exact plan would
    // take long; otherwise counted, with a note when `run` would refuse it here.
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    let avail = shearband_cli::run::available_memory();
    let estimate = shearband_cli::run::storage_estimate(&scene);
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
    if plan.nl_cells > 0 {
        say!(
            "regularised band: length {} mm{}, {:.1} cells on the band path; {} averaging cells, {} pairs ({:.1} per cell, {:.1} MiB of the storage)",
            scene.spec().material.band_length * 1e3,
            match scene.spec().material.band_cell {
                0.0 => String::new(),
                hb => format!(" averaged on cells of {} mm", hb * 1e3),
            },
            shearband_cli::records::length_over_h(&scene),
            plan.nl_cells,
            plan.nl_pairs,
            plan.nl_pairs as f64 / plan.nl_cells as f64,
            plan.nonlocal_bytes() as f64 / (1024.0 * 1024.0)
        );
        let m = scene.spec().material;
        if m.sigma_cr_nl > 0.0 {
            say!(
                "cleavage with a length: σ₁ ≥ {:.3} GPa at a point and ≥ {:.3} GPa averaged over the band length (a crack tip's K ≥ {:.1} MPa√m)",
                m.sigma_cr * 1e-9,
                m.sigma_cr_nl * 1e-9,
                m.sigma_cr_nl / m.cleavage_strength_for(1.0) * 1e-6
            );
        }
        if let Some(w) = shearband_cli::records::length_warning(&scene) {
            say!("warning: {w}");
        }
    }
    if scene.blocks().len() > 1 {
        levels(&scene);
    }
    Ok(Exit::Done)
}

/// The refinement levels: cell size, particles and Gauss points of each, and what stepping
/// each at its own stable step saves at most (the cost model of multi-rate stepping, issue 28:
/// a step's cost is about proportional to its Gauss points; a level whose cells are `2^k`
/// times the finest steps `2^k` times less often).
fn levels(scene: &shearband_core::Scene) {
    let blocks = scene.blocks();
    let mut count = vec![(0u64, 0u64); blocks.len()];
    for s in 0..scene.sites() {
        let (bi, _) = scene.locate(s);
        if scene.particle_at(s).is_some() {
            count[bi].0 += 1;
        }
        scene.for_cell_gauss(s, |_, _| count[bi].1 += 1);
    }
    // (the ratios are the solver's own: those of the same scene under multi-rate stepping)
    let mut spec = scene.spec().clone();
    spec.time_stepping = shearband_core::TimeStepping::Multi;
    let Ok(multi_scene) = shearband_core::Scene::new_checked(spec) else {
        return;
    };
    let (mut single, mut multi) = (0.0, 0.0);
    say!("level  kind       cell mm   particles  Gauss points  step / finest step");
    for (k, (b, (np, nq))) in blocks.iter().zip(&count).enumerate() {
        let h = b.h[0].min(b.h[1]);
        // the largest power of two of finest steps that fits the level's own stable step
        let ratio = multi_scene.step_ratio(k) as f64;
        single += *nq as f64;
        multi += *nq as f64 / ratio;
        let kind = match (k, b.disc) {
            (0, _) => "plate",
            (_, Some(_)) => "disc",
            _ => "rectangle",
        };
        say!(
            "{k:>5}  {kind:<9}  {:>8.4}  {np:>10}  {nq:>12}  {ratio:>5}",
            h * 1e3
        );
    }
    say!(
        "multi-rate stepping (--time-stepping multi) does at most {:.2}x fewer Gauss-point updates than single-rate (a point that reaches a finer level's particle steps at its rate)",
        single / multi
    );
}
