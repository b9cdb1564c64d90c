//! The solver: state in caller-owned arenas, set-up in the reference configuration, and the
//! explicit step.
//!
//! Time integration is central difference (leapfrog; the paper's θ = 1/2 predictor, eq. 39):
//!
//! ```text
//! v^{n+½} = v^{n−½} + Δt a^n            (then the velocity constraints at t^{n+½})
//! d^{n+1} = d^n + Δt v^{n+½}
//! F^{n+1} = 1 + Σ_I d_I ⊗ ∇_X Φ_I,   Ḟ = Σ_I v_I^{n+½} ⊗ ∇_X Φ_I
//! L = Ḟ (F^{n+½})⁻¹,  F^{n+½} = F^{n+1} − ½Δt Ḟ,  D = sym L,  W = skew L     (eqs. 41-43)
//! τ^{n+1} from the material update;  P = (F^{n+1})⁻¹ τ^{n+1}  (nominal stress)
//! f_I = Σ_q w_q ∇_X Φ_I(X_q) · P_q,  a_I^{n+1} = −f_I / M_I                    (eq. 13)
//! ```
//!
//! with the row-sum lumped mass `M_I = Σ_q ρ₀ w_q Φ_I(X_q)` (eq. 11).
//!
//! # Set-up
//!
//! [`Sim::new`] builds, once, in the reference configuration:
//!
//! 1. the arrays, carved out of the caller's two arenas after the capacity checks
//!    (`build.rs`);
//! 2. the particles in site order, the Gauss points with their neighbour tables and
//!    shape-function gradients, the lumped masses with their floor ([`MASS_FLOOR`]), the force
//!    gather's (point, slot) lists and the initial state (`setup.rs`);
//! 3. the boundary groups' collocation rows `Φ_J(X_I)` and their banded factors
//!    (`constraints.rs`, `projection.rs`);
//! 4. the executor chunks of points and particles (`chunks.rs`).
//!
//! # One step
//!
//! [`Sim::step_agreed`] (`step.rs`) runs, in this order:
//!
//! 1. the kick `v += Δt a`, the velocity constraints at `t^{n+½}` (`constraints.rs`, or the
//!    projection in `projection.rs`) and the velocity check (`integrate.rs`);
//! 2. the drift `d += Δt v`, marking the particles at rest (`integrate.rs`);
//! 3. the point stage (`points.rs`; one point in `update.rs`; the data they share in `qp.rs`):
//!    kinematics, the material update or a skip (eroded, quiescent), the erosion of a
//!    cleaved point's cell, the nominal stress, the events. Its chunks run in fusion groups (`chunks.rs`), each adding the
//!    forces of the particles whose points are all its own as each cell finishes;
//! 4. the force stage (`forces.rs`): the other particles' forces gathered, `a = −f / M`;
//! 5. the time advanced and, when due, the energy balance checked (`energy.rs`).
//!
//! Stages 1, 3 and 4 can fail; the parts of a split run agree on the error after each. Each
//! particle's internal force sums its points' terms in increasing point index, whether the
//! point stage adds them or the force stage gathers them, so both give the same bits.
//!
//! The state is read through `access.rs`; `digest.rs` hashes it for the determinism tests.

use crate::event::{Event, EVENT_LOG};
use crate::exec::{MAX_CHUNKS, MAX_GROUPS};
use crate::material::Material;
use crate::plan::Plan;
use crate::projectile::Rod;
use crate::scene::{Scene, MAX_BOUNDARIES};

mod access;
mod build;
mod chunks;
mod constraints;
mod contact;
mod digest;
mod energy;
mod forces;
mod integrate;
mod nonlocal;
mod points;
mod projection;
mod qp;
mod setup;
mod state;
mod step;
mod update;

/// Words of each averaging cell's sums a split run's parts exchange ([`Sim::step_split`]).
pub use nonlocal::NeedMarking;
pub use nonlocal::NL_SUMS as NONLOCAL_SUMS;

use qp::QP_CHUNKS;

pub use contact::{ContactState, CONTACT_LOG};
pub use energy::{Energy, ENERGY_EVERY, ENERGY_GRACE, ENERGY_TOL};
pub use projection::MAX_PROJECTION_SWEEPS;
pub use qp::PathCounts;
pub use update::T_LIMIT;

/// Widest neighbour table the set-up supports (the per-point scratch is on the stack).
pub const MAX_WIDTH: usize = 512;
/// Row-sum masses below this fraction of the particle's own cell mass are replaced by it.
pub const MASS_FLOOR: f64 = 0.25;

/// The solver over caller-owned storage.
pub struct Sim<'a> {
    pub(crate) scene: Scene,
    pub(crate) plan: Plan,
    pub(crate) mat: Material,
    pub(crate) dim: usize,
    pub(crate) dt: f64,
    pub(crate) time: f64,
    pub(crate) step: u64,
    pub(crate) w_ext: f64,
    // particles
    pub(crate) x0: &'a mut [f64],
    pub(crate) mass: &'a mut [f64],
    pub(crate) disp: &'a mut [f64],
    pub(crate) vel: &'a mut [f64],
    pub(crate) acc: &'a mut [f64],
    /// Velocity corrections of the boundary projection (NaN between uses).
    pub(crate) dv: &'a mut [f64],
    /// Internal forces summed by the fused point stage before they become `acc` (so a step
    /// that fails in the point stage leaves `acc` as it was, as the gather does), at the
    /// particles' slots `f_slot`.
    pub(crate) fsum: &'a mut [f64],
    // Gauss points
    pub(crate) xq: &'a mut [f64],
    pub(crate) wq: &'a mut [f64],
    pub(crate) grad: &'a mut [f64],
    /// In 3D ([`Plan::gather_copy`]), the same gradients again in the force gather's order
    /// (the order of `pair_q`), so the gather streams them; empty in 2D.
    pub(crate) grad_p: &'a mut [f64],
    pub(crate) tau: &'a mut [f64],
    pub(crate) alpha: &'a mut [f64],
    pub(crate) ebar: &'a mut [f64],
    pub(crate) temp: &'a mut [f64],
    pub(crate) rate: &'a mut [f64],
    pub(crate) work: &'a mut [f64],
    pub(crate) dissip: &'a mut [f64],
    pub(crate) pw: &'a mut [f64],
    /// Each point's flow stress `g(ε̄, T)` at its current state, or NaN when not known
    /// (`material::update_cached`): derived, not state, so the digest leaves it out.
    pub(crate) gflow: &'a mut [f64],
    // boundary blocks
    pub(crate) bc_phi: &'a mut [f64],
    pub(crate) bc_lu: &'a mut [f64],
    pub(crate) bc_rhs: &'a mut [f64],
    // indices
    pub(crate) site_particle: &'a mut [u32],
    pub(crate) particle_site: &'a mut [u32],
    /// Neighbour particles of every Gauss point, point-major (CSR, offsets in `qoff`).
    pub(crate) nbr: &'a mut [u32],
    /// Start of point `q`'s entries in `nbr` and `grad` (`Q + 1` offsets).
    pub(crate) qoff: &'a mut [u32],
    /// The Gauss point of each entry of the force gather (particle-major, in point order
    /// within a particle; offsets in `p2q_off`), stored in the gather's order.
    pub(crate) pair_q: &'a mut [u32],
    pub(crate) qp_cell: &'a mut [u32],
    pub(crate) phase: &'a mut [u32],
    pub(crate) scratch: &'a mut [u32],
    pub(crate) p2q_off: &'a mut [u32],
    /// In 2D, the slot in `grad` of each entry of the force gather; empty in 3D, which reads
    /// `grad_p` instead.
    pub(crate) p2q: &'a mut [u32],
    /// The slot in `fsum` of each particle whose points all lie in one fusion group (see
    /// [`Sim::fuse_for`]), or [`GATHERED`](qp::GATHERED); empty in a part of a split run,
    /// which gathers.
    pub(crate) f_slot: &'a mut [u32],
    /// The fusion groups `f_slot` is built for: group `k` runs the point chunks
    /// `[fuse_chunk[k], fuse_chunk[k + 1])` and owns the slots `[fuse_base[k], fuse_base[k + 1])`.
    pub(crate) fuse_chunk: heapless::Vec<u32, { MAX_GROUPS + 1 }>,
    pub(crate) fuse_base: heapless::Vec<u32, { MAX_GROUPS + 1 }>,
    /// [`PathCounts::cost`] of each point chunk in the last step (empty before the first).
    pub(crate) chunk_cost: heapless::Vec<u32, QP_CHUNKS>,
    /// 1 for a particle at rest after this step's drift (every displacement and velocity
    /// component `±0`), else 0: what the quiescent test reads (see `integrate::advance`).
    /// Derived each step, not state.
    pub(crate) still: &'a mut [u32],
    pub(crate) bc_list: &'a mut [u32],
    pub(crate) bc_nbr: &'a mut [u32],
    pub(crate) bc_row_off: &'a mut [u32],
    pub(crate) bc_group_row: [u32; MAX_BOUNDARIES + 1],
    pub(crate) bc_group_lu: [usize; MAX_BOUNDARIES + 1],
    pub(crate) bc_shared: bool,
    /// Whether the projection systems `C M⁻¹ Cᵀ` of the boundary groups are factored with the
    /// final masses ([`Enforcement::Projection`]; a split run's ghosts get theirs after set-up).
    ///
    /// [`Enforcement::Projection`]: crate::scene::Enforcement::Projection
    bc_factored: bool,
    pub(crate) qp_chunks: heapless::Vec<u32, { QP_CHUNKS + 1 }>,
    /// The chunks of `qp_chunks` with the part's own points, `[first, end)` (all of them in
    /// a single-process run); the others are halo points.
    pub(crate) qp_own_chunks: (u32, u32),
    pub(crate) p_chunks: heapless::Vec<u32, { MAX_CHUNKS + 1 }>,
    /// Global index of each local particle and Gauss point (empty in a single-process run,
    /// where they are the identity).
    pub(crate) p_global: &'a mut [u32],
    pub(crate) q_global: &'a mut [u32],
    /// Local ranges of the own particles and points.
    pub(crate) own_p: (u32, u32),
    pub(crate) own_q: (u32, u32),
    pub(crate) events: heapless::Deque<Event, EVENT_LOG>,
    pub(crate) events_dropped: u64,
    pub(crate) paths: PathCounts,
    /// Largest band-fluid step ratio of the last step's own points (before any cap).
    pub(crate) fluid_ratio: f64,
    pub(crate) v_limit: f64,
    /// Energy-balance check: stop when `|K + W_int − W_ext| > energy_tol · max W_ext`
    /// (0 disables). See [`Sim::set_energy_check`].
    energy_tol: f64,
    /// Largest `|W_ext|` seen by the check.
    ext_peak: f64,
    /// Balance and total energy `K + |W_int|` before the first step (nonzero when the caller
    /// set initial velocities or displacements): the check measures the change from it.
    bal0: f64,
    scale0: f64,
    /// Skip Gauss points that are exactly at rest (bit-identical either way).
    skip_quiescent: bool,
    /// See [`T_LIMIT`].
    t_limit: f64,
    pub(crate) mass_fallbacks: u32,
    // the projectile (the slices empty without one)
    /// The rod of the scene's projectile.
    pub(crate) rod: Option<Rod>,
    /// Rod node displacements and (half-step) velocities along the rod, front first.
    pub(crate) rod_u: &'a mut [f64],
    pub(crate) rod_v: &'a mut [f64],
    /// `S⁻¹ 1` over the contact face's rows (see `crate::projectile`).
    pub(crate) contact_a: &'a mut [f64],
    pub(crate) contact: contact::Contact,
    // multi-rate stepping (both empty under single-rate stepping)
    /// Each Gauss point's in-plane displacement gradient `H = F − 1` (`dim × dim`, row-major)
    /// at its last update: its `Ḟ = (H − H_last) / (r Δt)` over its own interval.
    pub(crate) h_last: &'a mut [f64],
    /// Each Gauss point's step ratio `r` (a power of two; see
    /// [`TimeStepping::Multi`](crate::scene::TimeStepping::Multi)): set from the geometry,
    /// then 1 for a point once it is band fluid (state: checkpointed).
    pub(crate) q_ratio: &'a mut [u32],
    // the regularised band's averages (all empty when the material's `band_length` is 0;
    // see `nonlocal.rs`)
    /// Each averaging cell's centre (3 each).
    pub(crate) nl_centre: &'a mut [f64],
    /// Each cell's sums from the start of the step (`nonlocal::NL_SUMS` each: the volume and
    /// clipped temperature rise of its points not eroded, the volume, `ε̄` and `ε̄̇` of its
    /// intact ones, and with cleavage with a length their `max σ₁` and `Σ w σ₁`, and the
    /// largest step ratio of its points). Derived each step, not state.
    pub(crate) nl_sum: &'a mut [f64],
    /// Each cell's averages `T̃`, `ε̃`, `ε̃̇`, `σ̃₁` (`nonlocal::NL_AVG` each). Derived each
    /// step, not state.
    pub(crate) nl_avg: &'a mut [f64],
    /// Each Gauss point's averaging cell.
    pub(crate) q_ncell: &'a mut [u32],
    /// The first Gauss point of each averaging cell (`cells + 1` offsets).
    pub(crate) nl_q0: &'a mut [u32],
    /// Start of each cell's entries in `nl_idx` (`cells + 1` offsets).
    pub(crate) nl_off: &'a mut [u32],
    /// The cells each cell averages over, in increasing cell order (CSR).
    pub(crate) nl_idx: &'a mut [u32],
    /// 1 for a cell whose averages this step are computed (a cell of nonzero sums is in its
    /// list), else 0. Derived each step.
    pub(crate) nl_need: &'a mut [u32],
    /// 1 for a cell that cleaves in this step (cleavage with a length,
    /// [`Material::sigma_cr_nl`](crate::Material::sigma_cr_nl)), else 0. Derived each step.
    pub(crate) nl_cleave: &'a mut [u32],
    /// A part's cells' sites (its cell halo's addresses; empty in one process).
    pub(crate) nl_site: &'a mut [u32],
    /// Skip the averages of cells whose neighbourhood has zero sums (see
    /// [`Sim::set_nonlocal_skip`]).
    pub(crate) nl_skip: bool,
    /// How the cells that need their averages are found ([`Sim::set_need_marking`]).
    pub(crate) nl_marking: NeedMarking,
}
