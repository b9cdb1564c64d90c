//! The point stage: every Gauss point's kinematics and material update, chunk by chunk, with
//! the paper's cell erosion (a cleaved point erodes its whole background cell), and what the
//! chunks report (material paths, events, the first error).

use super::update::{load, qp_update, store};
use super::{scatter_point, Scatter, Sim};
use crate::balance::{COST_FLOW, COST_POINT, COST_QUIESCENT, COST_SUBSTEP, COST_UPDATE};
use crate::error::Quantity;
use crate::event::{Event, CHUNK_EVENTS};
use crate::material::{self, Material, Phase, Transition};
use crate::scene::Scene;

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
    /// constants are in [`crate::balance`]). Deterministic: [`Sim`] places its fusion
    /// borders by it.
    pub fn cost(&self) -> u64 {
        let points = self.elastic + self.viscoplastic + self.fluid + self.eroded + self.quiescent;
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
    /// Temperature above which the state is reported as non-physical (see [`T_LIMIT`](super::T_LIMIT)).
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
    pub(super) events: heapless::Vec<Event, CHUNK_EVENTS>,
    pub(super) dropped: u32,
    pub(super) error: Option<(Quantity, u32, f64)>,
    pub(super) paths: PathCounts,
    /// Largest band-fluid step ratio of the chunk's points this step (before any cap).
    pub(super) fluid_ratio: f64,
}

pub(super) fn qp_stage(ctx: &QpCtx<'_>, c: &mut QpChunk<'_>) {
    qp_stage_with(ctx, c, None)
}

/// The Gauss-point stage of one chunk; with `to`, each finished cell's points also add
/// their internal forces to the particles it holds ([`scatter_point`]).
pub(super) fn qp_stage_with(
    ctx: &QpCtx<'_>,
    c: &mut QpChunk<'_>,
    mut to: Option<&mut Scatter<'_>>,
) {
    let m = c.ebar.len();
    let mut i = 0usize;
    while i < m {
        // one background cell: [i, e)
        let cell = ctx.qp_cell[c.start + i];
        let mut e = i + 1;
        while e < m && ctx.qp_cell[c.start + e] == cell {
            e += 1;
        }
        let mut cleaved = false;
        for l in i..e {
            if let Some(t) = qp_update(ctx, c, l) {
                if t == Transition::Cleavage {
                    cleaved = true;
                }
            }
            if c.error.is_some() {
                return;
            }
        }
        if cleaved {
            // The paper's cell rule: every point of the cell is eroded with it.
            for l in i..e {
                if c.phase[l] != Phase::Cleaved as u32 {
                    let mut s = load(c, l);
                    material::erode(ctx.mat, &mut s);
                    store(c, l, &s);
                }
                for v in c.pw[l * ctx.dim * ctx.dim..(l + 1) * ctx.dim * ctx.dim].iter_mut() {
                    *v = 0.0;
                }
            }
        }
        if let Some(a) = to.as_deref_mut() {
            for l in i..e {
                match (ctx.dim, a.fs.len() == a.slot.len() * ctx.dim) {
                    (2, true) => scatter_point::<2, true>(ctx, c, l, a),
                    (2, false) => scatter_point::<2, false>(ctx, c, l, a),
                    (_, true) => scatter_point::<3, true>(ctx, c, l, a),
                    (_, false) => scatter_point::<3, false>(ctx, c, l, a),
                }
            }
        }
        i = e;
    }
}

impl Sim<'_> {
    /// Switch the quiescent-point skip (on by default; the results are the same bits either
    /// way, only the work differs — for benchmarks and the determinism test).
    pub fn set_quiescent_skip(&mut self, on: bool) {
        self.skip_quiescent = on;
    }
}
