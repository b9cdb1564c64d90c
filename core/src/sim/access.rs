//! Read access to the solver's state and set-up, and the few setters a host needs (initial
//! conditions, a distributed run's ghost values, the time step).

use super::{PathCounts, Sim};
use crate::event::Event;
use crate::linalg::{von_mises, Sym, M3};
use crate::material::{self, Material};
use crate::part::Share;
use crate::plan::Plan;
use crate::scene::Scene;

impl Sim<'_> {
    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The storage plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// Material constants in use.
    pub fn material(&self) -> &Material {
        &self.mat
    }
    /// Spatial dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Steps between the states where every Gauss point has just been updated: 1 under
    /// single-rate stepping, the largest step ratio of the scene under multi-rate
    /// ([`Scene::max_step_ratio`](crate::Scene::max_step_ratio)). Every part of a split run
    /// has the same. Hosts take their output steps (and the energy check its checks) at
    /// multiples of it, where the internal work and the stresses of every point are up to
    /// the current time.
    pub fn sync_steps(&self) -> u64 {
        self.scene.max_step_ratio() as u64
    }
    /// Whether this step number is one of [`Sim::sync_steps`]'s.
    pub fn synced(&self) -> bool {
        self.step.is_multiple_of(self.sync_steps())
    }
    /// The end rule every loop uses: the time has reached `t` to within half a step,
    /// `time ≥ t − Δt/2`, so the step that would pass it is not taken (a time reached by
    /// summing steps is off by rounding, never by half a step).
    pub fn reached(&self, t: f64) -> bool {
        self.time >= t - 0.5 * self.dt
    }
    /// Whether something scheduled at `t` (an output, a checkpoint, a stop) is due:
    /// `time + Δt/2 ≥ t`, the same half-step margin as [`Sim::reached`].
    pub fn due(&self, t: f64) -> bool {
        self.time + 0.5 * self.dt >= t
    }
    /// The run's end: the scene's end time [`Sim::reached`] at a [`Sim::synced`] step
    /// (multi-rate: where every point is up to date; every step under single-rate stepping).
    pub fn at_end(&self) -> bool {
        self.synced() && self.reached(self.scene.spec().end_time)
    }
    /// Override the time step (s); for stability studies. Must be positive and finite, and
    /// with a projectile at most the rod's stable step `Δx / c₀` (else refused).
    pub fn set_dt(&mut self, dt: f64) -> bool {
        let rod_ok = match (self.rod, self.scene.spec().projectile) {
            (Some(r), Some(p)) => dt * p.bar_speed() <= r.dx,
            _ => true,
        };
        if dt.is_finite() && dt > 0.0 && rod_ok {
            self.dt = dt;
            true
        } else {
            false
        }
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// What this solver owns of the scene ([`crate::Part::WHOLE`] in a single-process run).
    pub fn share(&self) -> &Share {
        &self.plan.share
    }

    /// Local indices of the own particles (all of them in a single-process run).
    pub fn owned_particles(&self) -> core::ops::Range<usize> {
        self.own_p.0 as usize..self.own_p.1 as usize
    }

    /// Local indices of the own Gauss points.
    pub fn owned_qpoints(&self) -> core::ops::Range<usize> {
        self.own_q.0 as usize..self.own_q.1 as usize
    }

    /// Global index of local particle `i`.
    pub fn global_particle(&self, i: usize) -> u32 {
        if self.p_global.is_empty() {
            i as u32
        } else {
            self.p_global[i]
        }
    }

    /// Global index of local Gauss point `q`.
    pub fn global_qpoint(&self, q: usize) -> u32 {
        if self.q_global.is_empty() {
            q as u32
        } else {
            self.q_global[q]
        }
    }

    /// Accelerations `a^n` (`dim` per particle).
    pub fn accelerations(&self) -> &[f64] {
        self.acc
    }

    /// Mutable accelerations: a distributed host writes its ghosts' from their owners.
    pub fn accelerations_mut(&mut self) -> &mut [f64] {
        self.acc
    }

    /// Mutable lumped masses: a distributed host writes its ghosts' from their owners once
    /// after set-up (their local sums miss the points only the owner has). This drops the
    /// factored projection systems; the next step factors them again, and fails with
    /// [`Quantity::Boundary`] if they are not positive definite with the new masses.
    ///
    /// [`Quantity::Boundary`]: crate::error::Quantity::Boundary
    pub fn masses_mut(&mut self) -> &mut [f64] {
        self.bc_factored = false;
        self.mass
    }

    /// Work done by the prescribed velocities so far.
    pub fn external_work(&self) -> f64 {
        self.w_ext
    }

    /// Particles stored (a part: own and ghost).
    pub fn particles(&self) -> usize {
        self.mass.len()
    }
    /// Number of Gauss points.
    pub fn qpoints(&self) -> usize {
        self.wq.len()
    }
    /// Reference positions, 3 per particle.
    pub fn reference_positions(&self) -> &[f64] {
        self.x0
    }
    /// Generalised displacements `d_I`, `dim` per particle.
    pub fn displacements(&self) -> &[f64] {
        self.disp
    }
    /// Generalised velocities `v_I` at the last half step, `dim` per particle.
    pub fn velocities(&self) -> &[f64] {
        self.vel
    }
    /// Mutable velocities, to set initial conditions before the first step.
    pub fn velocities_mut(&mut self) -> &mut [f64] {
        self.vel
    }
    /// Particles whose row-sum mass fell below [`MASS_FLOOR`] of their cell mass and were
    /// given the cell mass instead.
    ///
    /// [`MASS_FLOOR`]: crate::sim::MASS_FLOOR
    pub fn mass_fallbacks(&self) -> u32 {
        self.mass_fallbacks
    }
    /// Lumped masses.
    pub fn masses(&self) -> &[f64] {
        self.mass
    }
    /// Gauss-point reference positions, 3 per point.
    pub fn qp_positions(&self) -> &[f64] {
        self.xq
    }
    /// Gauss-point weights (m³; m² per unit thickness in 2D).
    pub fn qp_weights(&self) -> &[f64] {
        self.wq
    }
    /// The lattice site of particle `i`.
    pub fn site_of_particle(&self, i: usize) -> u32 {
        self.particle_site[i]
    }
    /// The particle at lattice site `s`, if a slot did not remove it.
    pub fn particle_of_site(&self, s: u32) -> Option<u32> {
        self.site_particle
            .get(s as usize)
            .copied()
            .filter(|p| *p != u32::MAX)
    }
    /// Background cell of each Gauss point, as its lattice site index.
    pub fn qp_cells(&self) -> &[u32] {
        self.qp_cell
    }
    /// Kirchhoff stress, 6 per point `[xx, yy, zz, xy, yz, zx]` (Pa).
    pub fn stress(&self) -> &[f64] {
        self.tau
    }
    /// Effective plastic strain per point.
    pub fn eff_strain(&self) -> &[f64] {
        self.ebar
    }
    /// Temperature per point (K).
    pub fn temperature(&self) -> &[f64] {
        self.temp
    }
    /// Temperature per point (K), to set an initial field (an imperfection) before the first
    /// step. The flow-stress caches are cleared, since they hold `g` at the old temperatures.
    pub fn temperature_mut(&mut self) -> &mut [f64] {
        self.gflow.fill(f64::NAN);
        self.temp
    }
    /// Effective plastic strain rate per point (1/s).
    pub fn strain_rate(&self) -> &[f64] {
        self.rate
    }
    /// Inelastic work per point so far (J per unit thickness in 2D): the plastic work of the
    /// solid, the viscous work of the band fluid and the bulk viscosity's, as the heat they
    /// made over `χ` (the energy balance's dissipated part).
    pub fn dissipation(&self) -> &[f64] {
        self.dissip
    }
    /// Phase per point (see [`Phase`](crate::material::Phase)).
    pub fn phases(&self) -> &[u32] {
        self.phase
    }
    /// Each Gauss point's step ratio under multi-rate stepping (empty under single-rate
    /// stepping, and for a plate of one spacing).
    pub fn step_ratios(&self) -> &[u32] {
        self.q_ratio
    }
    /// Von Mises stress of point `q` (Pa).
    pub fn von_mises(&self, q: usize) -> f64 {
        let t: Sym = self.tau[6 * q..6 * q + 6].try_into().unwrap_or([0.0; 6]);
        von_mises(&t)
    }
    /// Largest principal Kirchhoff stress at point `q` (in-plane in 2D): the cleavage
    /// measure ([`material::max_principal`]).
    pub fn max_principal(&self, q: usize) -> f64 {
        let t: Sym = self.tau[6 * q..6 * q + 6].try_into().unwrap_or([0.0; 6]);
        material::max_principal(&t, self.dim)
    }
    /// Neighbour table of point `q`: particle indices.
    pub fn neighbours(&self, q: usize) -> &[u32] {
        &self.nbr[self.qoff[q] as usize..self.qoff[q + 1] as usize]
    }
    /// Shape-function gradients of point `q`, `dim` per neighbour.
    pub fn gradients(&self, q: usize) -> &[f64] {
        &self.grad[self.qoff[q] as usize * self.dim..self.qoff[q + 1] as usize * self.dim]
    }
    /// Material paths taken in the last step.
    pub fn path_counts(&self) -> PathCounts {
        self.paths
    }

    /// Largest band-fluid viscous step ratio `r` of the last step's own points, before the
    /// cap ([`material::fluid_step_ratio`]; 0 without band fluid). An uncapped explicit step
    /// runs away once it passes ~0.9-1.1 (the default cap is 0.5).
    pub fn fluid_ratio(&self) -> f64 {
        self.fluid_ratio
    }
    /// Events dropped because the log was full (drain more often).
    pub fn events_dropped(&self) -> u64 {
        self.events_dropped
    }
    /// Take the events recorded since the last drain, oldest first.
    pub fn drain_events(&mut self, mut f: impl FnMut(Event)) {
        while let Some(e) = self.events.pop_front() {
            f(e);
        }
    }

    /// Mutable generalised displacements, to set initial conditions before the first step.
    pub fn displacements_mut(&mut self) -> &mut [f64] {
        self.disp
    }

    /// Deformation gradient `F = 1 + Σ_I d_I ⊗ ∇_X Φ_I` at Gauss point `q` from the current
    /// displacements (plane strain: `F₃₃ = 1`).
    pub fn deformation_gradient(&self, q: usize) -> M3 {
        let mut f = crate::linalg::I3;
        let base = self.qoff[q] as usize;
        for j in 0..(self.qoff[q + 1] - self.qoff[q]) as usize {
            let p = self.nbr[base + j] as usize;
            for a in 0..self.dim {
                for b in 0..self.dim {
                    f[a][b] += self.disp[p * self.dim + a] * self.grad[(base + j) * self.dim + b];
                }
            }
        }
        f
    }

    /// Current positions `X_I + d_I` of particle `i`.
    pub fn position(&self, i: usize) -> [f64; 3] {
        let mut x = [self.x0[3 * i], self.x0[3 * i + 1], self.x0[3 * i + 2]];
        for d in 0..self.dim {
            x[d] += self.disp[self.dim * i + d];
        }
        x
    }
}
