//! Energy terms and the energy-balance check.
//!
//! The balance `K + W_int − W_ext` is zero for an exact integration; the check stops a run
//! whose balance drifts from its start by more than a fraction of the largest external work.

use super::Sim;
use crate::error::{Quantity, StepError};
use crate::material::Phase;

/// Energy terms (J; per unit thickness in 2D).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy of the half-step velocities `½ Σ M_I v_I²`.
    pub kinetic: f64,
    /// Work done on the material, `Σ_q w_q ∫ τ:D dt` (stored + dissipated).
    pub internal: f64,
    /// Of it, dissipated as heat (plastic and viscous work).
    pub dissipated: f64,
    /// Of it, held by eroded points when they were eroded (lost with them).
    pub eroded: f64,
    /// Work done by the prescribed velocities and the projectile's contact.
    pub external: f64,
    /// The projectile's kinetic plus strain energy (0 without one).
    pub projectile: f64,
    /// The projectile's energy before the first step.
    pub projectile0: f64,
    /// Of `external`, the work the projectile's contact did on the plate.
    pub contact_work: f64,
}

impl Energy {
    /// Sum per-chunk parts in order ([`Sim::energy_parts`]).
    pub fn from_parts(
        external: f64,
        kinetic: impl IntoIterator<Item = f64>,
        points: impl IntoIterator<Item = [f64; 3]>,
    ) -> Energy {
        let mut e = Energy {
            external,
            ..Energy::default()
        };
        for k in kinetic {
            e.kinetic += k;
        }
        for w in points {
            e.internal += w[0];
            e.dissipated += w[1];
            e.eroded += w[2];
        }
        e
    }

    /// `kinetic + internal − external`, which is zero for an exact integration.
    pub fn balance(&self) -> f64 {
        self.kinetic + self.internal - self.external
    }

    /// The balance of plate and projectile together, `K + W_int + E_rod − E_rod,0 −
    /// (W_ext − W_contact)`: what the contact took from the rod and did not give the plate (a
    /// discrete loss where the rod's front and the face meet at different velocities, at the
    /// first touch). Equal to [`Energy::balance`] without a projectile.
    pub fn system_balance(&self) -> f64 {
        self.kinetic + self.internal + self.projectile
            - self.projectile0
            - (self.external - self.contact_work)
    }
}

impl Sim<'_> {
    /// Energy terms at the current step. The kinetic energy uses the velocities synchronised
    /// to the step, `v^{n} = v^{n−½} + ½Δt a^{n}`, so it is second-order accurate in time.
    ///
    /// Summed per chunk, then over the chunks in order ([`Sim::energy_parts`]), so a
    /// distributed run reduces the parts' chunk sums to the same bits.
    pub fn energy(&self) -> Energy {
        // the sums of `Energy::from_parts`, in the same order, without storing the parts (a
        // scene has one per block of 1024 particles: any number)
        let mut k = 0.0;
        let mut w = [0.0f64; 3];
        self.energy_parts(
            |b| k += b,
            |p| {
                for i in 0..3 {
                    w[i] += p[i];
                }
            },
        );
        Energy {
            kinetic: k,
            internal: w[0],
            dissipated: w[1],
            eroded: w[2],
            external: self.w_ext,
            projectile: self.rod_energy(),
            projectile0: self.contact.energy0,
            contact_work: self.contact.work,
        }
    }

    /// Energy sums per ownership block ([`crate::part::BLOCK`] particles, and the points of
    /// the cells in the block's site range), of the own blocks, in block order:
    /// `kinetic(K_b)` and `points([W_int, W_dissipated, W_eroded])` once per block. Adding
    /// them in block order gives the same bits however the scene is split.
    pub fn energy_parts(&self, mut kinetic: impl FnMut(f64), mut points: impl FnMut([f64; 3])) {
        let sh = &self.plan.share;
        let (lp0, lp1) = (self.own_p.0 as usize, self.own_p.1 as usize);
        let (mut q, q1) = (self.own_q.0 as usize, self.own_q.1 as usize);
        let bl = crate::part::BLOCK as usize;
        let mut i = lp0;
        while i < lp1 || (i == lp0 && q < q1) {
            // block of global particle index g: [g0, g0 + BLOCK)
            let g = sh.particles.0 as usize + (i - lp0);
            let e = (lp0 + (g / bl + 1) * bl - sh.particles.0 as usize).min(lp1);
            let mut k = 0.0;
            for p in i..e {
                let mut v2 = 0.0;
                for d in 0..self.dim {
                    let j = self.dim * p + d;
                    let v = self.vel[j] + 0.5 * self.dt * self.acc[j];
                    v2 += v * v;
                }
                k += 0.5 * self.mass[p] * v2;
            }
            kinetic(k);
            // the block's points: cells before the next block's first site
            let site_end = if e < lp1 {
                self.particle_site[e]
            } else {
                sh.sites.1
            };
            let mut w = [0.0f64; 3];
            while q < q1 && self.qp_cell[q] < site_end {
                w[0] += self.work[q];
                w[1] += self.dissip[q];
                if self.phase[q] == Phase::Cleaved as u32 {
                    w[2] += self.work[q] - self.dissip[q];
                }
                q += 1;
            }
            points(w);
            if e == i {
                break;
            }
            i = e;
        }
    }

    /// Set the energy-balance tolerance (default [`ENERGY_TOL`]; 0 disables the check).
    pub fn set_energy_check(&mut self, tol: f64) {
        self.energy_tol = tol;
    }

    /// The energy-balance check: an unstable step grows `K + W_int` without external work
    /// (or drives the internal work negative), which the velocity bound misses when the
    /// growing points are eroded by the cleavage criterion first. Measures the change of
    /// `K + W_int − W_ext` since the first step relative to the larger of the peak external
    /// work and the initial energy (so runs started from initial velocities are checked too).
    /// Reports the particle with the largest speed (where the growth is) and the imbalance.
    pub(super) fn check_energy(&mut self) -> Result<(), StepError> {
        let e = self.energy();
        match self.check_energy_with(&e) {
            None => Ok(()),
            Some(rel) => {
                let (p, _) = self.fastest_particle();
                Err(StepError {
                    step: self.step,
                    time: self.time,
                    quantity: Quantity::Energy,
                    index: p as u32,
                    at: [self.x0[3 * p], self.x0[3 * p + 1], self.x0[3 * p + 2]],
                    value: rel,
                })
            }
        }
    }

    /// Record the balance and total energy before the first step (the energy check measures
    /// the change from them). A distributed host calls this with the reduced energy.
    pub fn start_energy_check(&mut self, e: &Energy) {
        self.bal0 = e.balance();
        self.scale0 = e.kinetic + libm::fabs(e.internal);
    }

    /// The energy-balance rule on `e` (the whole scene's energy; a distributed host reduces
    /// it from the parts): `Some(relative imbalance)` if it exceeds the tolerance.
    pub fn check_energy_with(&mut self, e: &Energy) -> Option<f64> {
        self.ext_peak = self.ext_peak.max(libm::fabs(e.external));
        let scale = self.ext_peak.max(self.scale0);
        let rel = if scale > 0.0 {
            libm::fabs(e.balance() - self.bal0) / scale
        } else {
            0.0
        };
        (!(rel <= self.energy_tol)).then_some(rel)
    }

    /// Whether the energy check is due after the current step, when enabled: every
    /// [`ENERGY_EVERY`] steps from [`ENERGY_GRACE`], and once at the end time for a run too
    /// short to reach the grace's end, if it has at least [`ENERGY_EVERY`] steps (a 2 mm plate
    /// at `dt_safety` 1.9 blows up within its 31 steps to 20 µs, the balance off by 700 %).
    pub fn energy_check_due(&self) -> bool {
        if self.energy_tol <= 0.0 {
            return false;
        }
        // (multi-rate: only where every point has just been updated, so the internal work
        // of each is up to the same time as the kinetic energy)
        let sync = self.sync_steps();
        let periodic =
            self.step >= ENERGY_GRACE && self.step.is_multiple_of(ENERGY_EVERY.max(sync));
        let last = self.reached(self.scene.spec().end_time) && self.step.is_multiple_of(sync);
        periodic || (last && (ENERGY_EVERY..ENERGY_GRACE).contains(&self.step))
    }

    /// The own particle with the largest speed: local index and `|v|²` (the first of equals).
    pub fn fastest_particle(&self) -> (usize, f64) {
        let mut best = (self.own_p.0 as usize, -1.0f64);
        for p in self.own_p.0 as usize..self.own_p.1 as usize {
            let mut v2 = 0.0;
            for d in 0..self.dim {
                let v = self.vel[self.dim * p + d];
                v2 += v * v;
            }
            if v2 > best.1 {
                best = (p, v2);
            }
        }
        best
    }
}

/// Default energy-balance tolerance: 10 % of the largest external work. Stable runs stay
/// below 2.5e-3 once loaded (the 1 ms zrr run: 4.8e-4; with erosion 2.1e-3; docs/validation.md);
/// the unstable zrr step at c = 1.5 sits at 0.18-0.37 from its first microseconds.
pub const ENERGY_TOL: f64 = 0.1;
/// The check runs every this many steps (its cost, one pass over the particles and points,
/// is then under 1 % of a step's).
pub const ENERGY_EVERY: u64 = 16;
/// ... from this step on: the first steps of a ramped load carry an O(Δt / ramp) start-up
/// error in the boundary work (34 % at step 2 for c = 1.2, 1 % by step 20).
pub const ENERGY_GRACE: u64 = 32;
