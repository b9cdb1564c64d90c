//! The point stage's data, shared by the stages that run it: the read-only context
//! ([`QpCtx`]), one chunk's slices and report ([`QpChunk`], [`PathCounts`]), where a fusion
//! group adds its forces ([`Scatter`]), and the chunk list's capacity. The stages (`points`,
//! `update`, `forces`, `chunks`) depend on this room and not on each other's data.

use crate::error::Quantity;
use crate::event::{Event, CHUNK_EVENTS};
use crate::exec::MAX_CHUNKS;
use crate::load_balance::{COST_FLOW, COST_POINT, COST_QUIESCENT, COST_SUBSTEP, COST_UPDATE};
use crate::material::Material;
use crate::scene::Scene;

/// Most chunks the halo points before (and after) a part's own points are split into.
pub(super) const HALO_CHUNKS: usize = 8;
/// Capacity of the Gauss-point chunk list: the global chunks plus the two halo runs.
pub(super) const QP_CHUNKS: usize = MAX_CHUNKS + 2 * HALO_CHUNKS;
/// `f_slot` of a particle whose force is gathered: its points lie in more than one fusion
/// group (or it has none, when there are several groups).
pub(super) const GATHERED: u32 = u32::MAX;

/// Counts of the material paths taken in the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathCounts {
    /// Elastic path (viscoplastic rate skipped).
    pub elastic: u64,
    /// Full rate-tangent update.
    pub viscoplastic: u64,
    /// Band fluid.
    pub fluid: u64,
    /// Eroded (skipped).
    pub eroded: u64,
    /// Quiescent (skipped): unstressed at rest, with every neighbour at rest, so the update
    /// would return the same bits.
    pub quiescent: u64,
    /// Of the band-fluid points, those whose viscosity was capped at the stable step ratio
    /// (`Material::fluid_ratio_cap`).
    pub fluid_capped: u64,
    /// Waiting (skipped): under multi-rate stepping, not due this step (its ratio does not
    /// divide the step number).
    pub waiting: u64,
    /// Rate-tangent sub-steps of the viscoplastic updates (at least `viscoplastic`).
    pub substeps: u64,
    /// Flow-stress evaluations (a `pow` and an `exp` each) of the solid updates.
    pub flows: u64,
}

impl PathCounts {
    /// The work these updates took, in units of about a nanosecond of one core of the CI
    /// machine (the material bench's per-path costs, docs/benchmarks.md, and the 125 ns of
    /// a fresh elastic point in the zrr step): [`COST_POINT`] for every point,
    /// [`COST_QUIESCENT`] more for a quiescent one, [`COST_UPDATE`] more for every one
    /// updated (its gather, kinematics, a fresh elastic update and its force scatter),
    /// [`COST_SUBSTEP`] per viscoplastic sub-step, [`COST_FLOW`] per flow stress (the
    /// constants are in [`crate::load_balance`]). Deterministic: [`Sim`](super::Sim) places its fusion
    /// borders by it.
    pub fn cost(&self) -> u64 {
        let points = self.elastic
            + self.viscoplastic
            + self.fluid
            + self.eroded
            + self.quiescent
            + self.waiting;
        let updated = self.elastic + self.viscoplastic + self.fluid;
        COST_POINT * points
            + COST_QUIESCENT * self.quiescent
            + COST_UPDATE * updated
            + COST_SUBSTEP * self.substeps
            + COST_FLOW * self.flows
    }
}

/// Shared, read-only inputs of the Gauss-point stage.
pub(super) struct QpCtx<'s> {
    pub(super) dim: usize,
    pub(super) dt: f64,
    /// Temperature above which the state is reported as non-physical (see
    /// [`T_LIMIT`](super::T_LIMIT)).
    pub(super) t_limit: f64,
    /// Skip quiescent points (see `update::quiescent`).
    pub(super) skip: bool,
    pub(super) time: f64,
    pub(super) mat: &'s Material,
    pub(super) grad: &'s [f64],
    pub(super) nbr: &'s [u32],
    pub(super) qoff: &'s [u32],
    pub(super) wq: &'s [f64],
    pub(super) xq: &'s [f64],
    pub(super) qp_cell: &'s [u32],
    /// The scene (cell sizes of band-fluid points).
    pub(super) scene: &'s Scene,
    pub(super) disp: &'s [f64],
    pub(super) vel: &'s [f64],
    /// Particles at rest (see `Sim::still`).
    pub(super) still: &'s [u32],
    /// `ρ₀ b₁ c_d` of the bulk viscosity (0: off; see [`crate::SceneSpec::bulk_viscosity`]).
    pub(super) bulk: f64,
    /// The number of the step being taken (1 for the first): a point of ratio `r` is due
    /// when `r` divides it.
    pub(super) step: u64,
    /// The regularised band's averages (`None`: the paper's local model).
    pub(super) nl: Option<super::nonlocal::NlView<'s>>,
}

/// One chunk of Gauss points: the slices it owns and what it reports.
pub(super) struct QpChunk<'s> {
    pub(super) start: usize,
    pub(super) tau: &'s mut [f64],
    pub(super) alpha: &'s mut [f64],
    pub(super) ebar: &'s mut [f64],
    pub(super) temp: &'s mut [f64],
    pub(super) rate: &'s mut [f64],
    pub(super) work: &'s mut [f64],
    pub(super) dissip: &'s mut [f64],
    pub(super) pw: &'s mut [f64],
    pub(super) phase: &'s mut [u32],
    /// The points' flow-stress caches (see `Sim::gflow`).
    pub(super) gflow: &'s mut [f64],
    /// The points' last displacement gradients (multi-rate; see `Sim::h_last`).
    pub(super) h_last: &'s mut [f64],
    /// The points' step ratios (multi-rate; empty under single-rate stepping).
    pub(super) ratio: &'s mut [u32],
    pub(super) events: heapless::Vec<Event, CHUNK_EVENTS>,
    pub(super) dropped: u32,
    pub(super) error: Option<(Quantity, u32, f64)>,
    pub(super) paths: PathCounts,
    /// Largest band-fluid step ratio of the chunk's points this step (before any cap).
    pub(super) fluid_ratio: f64,
}

/// Where a fusion group adds its forces: particle `p` has slot `slot[p]`, and the group
/// holds the sums of the slots `[base, base + fs.len() / dim)`.
pub(super) struct Scatter<'c> {
    pub(super) slot: &'c [u32],
    pub(super) base: u32,
    pub(super) fs: &'c mut [f64],
}
