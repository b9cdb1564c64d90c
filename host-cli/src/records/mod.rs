//! The plain records a run hands its outputs: one output step ([`Record`]), how the run
//! ended ([`Stop`]) and what it produced ([`Summary`]).
//!
//! The step loops (`run`, `dist`) fill these in; the outputs (`outputs`, `outputs::log`, `plot`)
//! only read them, so the outputs never depend on the step loops.

pub mod fields;

use crate::records::fields::ParticleFields;
use shearband_core::{BandTracker, Energy, Event, PathCounts, Sim, StepError};

/// One output step. Everything in it is the whole run's: a split run reduces its parts'
/// figures and gathers their fields on rank 0 first.
pub struct Record<'r, 's> {
    /// The solver: read for the scene, the time, the time step and the projectile, which
    /// every part of a split run holds whole (its particles are not read: `fields` are).
    pub sim: &'r Sim<'s>,
    /// Band state.
    pub band: &'r BandTracker,
    /// Events since the last record.
    pub events: &'r [Event],
    /// Energies.
    pub energy: Energy,
    /// The Gauss points' update paths in the last step.
    pub counts: PathCounts,
    /// The last step's largest band-fluid step ratio.
    pub fluid_ratio: f64,
    /// The particle fields (`None`: computed from `sim` when an output needs them).
    pub fields: Option<&'r ParticleFields>,
}

impl<'r, 's> Record<'r, 's> {
    /// The record of a single-process run's output step.
    pub fn of(
        sim: &'r Sim<'s>,
        band: &'r BandTracker,
        events: &'r [Event],
        energy: Energy,
    ) -> Self {
        Self {
            sim,
            band,
            events,
            energy,
            counts: sim.path_counts(),
            fluid_ratio: sim.fluid_ratio(),
            fields: None,
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// Reached the end time.
    Finished,
    /// Stopped early because the outcome was decided (`--stop-when-decided`).
    Decided,
    /// Interrupted (Ctrl-C).
    Interrupted,
    /// The step failed (instability or a non-finite value).
    Failed(StepError),
    /// An output found the disk full: the run stopped at the output step that tripped it
    /// and closed its log and histories in the reserved space.
    DiskFull,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct Summary {
    /// Case name.
    pub case: String,
    /// 2 or 3.
    pub dim: usize,
    /// Impact velocity (m/s) of the first loaded boundary, if any.
    pub velocity: f64,
    /// How it ended.
    pub stop: Stop,
    /// Final tracker state (outcome, band data).
    pub band: BandTracker,
    /// Particles, Gauss points.
    pub particles: usize,
    /// Gauss points.
    pub qpoints: usize,
    /// Steps taken.
    pub steps: u64,
    /// Steps taken before this process started stepping (a resumed run's checkpoint step;
    /// 0 otherwise): the rate counts only this process's steps. Not in summary.json (a
    /// resumed run's summary is the uninterrupted run's).
    pub steps_before: u64,
    /// Time step (s).
    pub dt: f64,
    /// Simulated time reached (s).
    pub time: f64,
    /// Wall time of the step loop (s).
    pub wall: f64,
    /// Wall time of the set-up (s).
    pub setup_wall: f64,
    /// Final energies.
    pub energy: Energy,
    /// Largest |balance| / external work over the output steps.
    pub worst_balance: f64,
    /// Storage bytes.
    pub bytes: usize,
    /// Events dropped by a full log.
    pub events_dropped: u64,
    /// The state digest at the end ([`Sim::digest`]; a distributed run's equals the
    /// single-process one), on rank 0.
    pub digest: Option<(u64, u64)>,
    /// Ranks, per-rank sizes and halo traffic of a distributed run.
    pub dist: Option<DistInfo>,
    /// The band fluid's viscous step ratio over the run.
    pub fluid: FluidStats,
    /// The projectile's contact, for a run loaded by one.
    pub contact: Option<ContactSummary>,
    /// The material's band width `w_b` (m; 0: the paper's local band criterion).
    pub band_width: f64,
    /// The regularised band's length `ℓ` (m; 0: the paper's local model).
    pub band_length: f64,
    /// `ℓ / h` with `h` the finest in-plane cell size (the band path's); 0 without `ℓ`.
    pub band_length_over_h: f64,
    /// The over-nonlocal factor `m` (1: the plain average).
    pub nonlocal_m: f64,
    /// The strength of cleavage with a length `σ_c` (Pa; 0: the paper's local test).
    pub sigma_cr_nl: f64,
    /// The largest step ratio of multi-rate stepping (1: single-rate,
    /// [`Sim::sync_steps`]).
    pub step_ratio: u64,
    /// Whether the scene asked for multi-rate stepping (`TimeStepping::Multi`).
    pub multi_rate: bool,
}

/// What a run loaded by a projectile adds to the summary.
#[derive(Clone, Debug, Default)]
pub struct ContactSummary {
    /// The projectile (length, diameter, velocity, material).
    pub projectile: Option<shearband_core::Projectile>,
    /// Rod elements.
    pub elements: u32,
    /// Times (s) of the contact's changes, with the state it changed to (`true`: touching).
    pub changes: Vec<(f64, bool)>,
    /// Changes the core's log could not keep.
    pub dropped: u32,
    /// The rod's energy at the start and at the end, and the work the contact did on the
    /// plate (J; per unit thickness in 2D).
    pub energy0: f64,
    /// See `energy0`.
    pub energy_end: f64,
    /// See `energy0`.
    pub work: f64,
}

impl ContactSummary {
    /// The contact of `sim`, `None` without a projectile.
    pub fn of(sim: &Sim<'_>) -> Option<ContactSummary> {
        let c = sim.projectile_state()?;
        let (changes, dropped) = sim.contact_changes();
        Some(ContactSummary {
            projectile: sim.scene().spec().projectile,
            elements: c.elements,
            changes: changes.to_vec(),
            dropped,
            energy0: c.energy0,
            energy_end: c.energy,
            work: c.work,
        })
    }
}

/// The band fluid's viscous step ratio over a run ([`Sim::fluid_ratio`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FluidStats {
    /// Largest ratio of any step (before the cap).
    pub peak_ratio: f64,
    /// Point updates whose viscosity was capped, summed over the steps.
    pub capped_updates: u64,
}

impl FluidStats {
    /// Add the last step of `sim`.
    pub fn add(&mut self, sim: &Sim<'_>) {
        self.peak_ratio = self.peak_ratio.max(sim.fluid_ratio());
        self.capped_updates += sim.path_counts().fluid_capped;
    }
}

/// What a distributed run adds to the summary.
#[derive(Clone, Debug, Default)]
pub struct DistInfo {
    /// Ranks.
    pub ranks: usize,
    /// Per rank: particles kept (own + ghost), own particles, points kept, storage bytes,
    /// halo bytes sent per step.
    pub per_rank: Vec<[u64; 5]>,
}

/// `ℓ / h` of the scene's regularised band: its length over the finest in-plane cell size
/// (the band path's), or over the averaging cell where that is coarser (the size the averages
/// are resolved at, `Material::band_cell`); 0 without the regularised band.
pub fn length_over_h(scene: &shearband_core::Scene) -> f64 {
    let l = scene.spec().material.band_length;
    if l > 0.0 {
        l / averaging_size(scene)
    } else {
        0.0
    }
}

/// The cell size the regularised band's averages are resolved at on the band path: the
/// finest in-plane cell size, or the averaging cell if that is coarser.
fn averaging_size(scene: &shearband_core::Scene) -> f64 {
    scene.h_min_plane().max(scene.spec().material.band_cell)
}

/// The warning a run with the regularised band under-resolved on its band path prints
/// (`ℓ < 4 h`), if any.
pub fn length_warning(scene: &shearband_core::Scene) -> Option<String> {
    let r = length_over_h(scene);
    (r > 0.0 && r < 4.0).then(|| {
        format!(
            "the band length {} mm is {:.2} cells of {} mm on the band path, under the 4 it needs: the band's width is then still the grid's (refine, or lengthen it)",
            scene.spec().material.band_length * 1e3,
            r,
            averaging_size(scene) * 1e3
        )
    })
}
