//! The projectile's contact stage: the rod's own kick and drift, and the unilateral contact of
//! its front with the face group of shape [`Shape::Contact`], solved inside the projection
//! (the equations are in `crate::projectile`).
//!
//! [`Shape::Contact`]: crate::scene::Shape::Contact

use super::Sim;
use crate::linalg::band_solve;
use crate::projectile::{contact_velocity, Rod};

/// Most contact changes (touch or separation) kept with their times.
pub const CONTACT_LOG: usize = 32;

/// The contact's state between steps (all of it hashed by the digest, but the log, which
/// follows from the flags).
#[derive(Clone, Debug, Default)]
pub(crate) struct Contact {
    /// Whether the rod pushed the face in the last step.
    pub(crate) on: bool,
    /// The face's effective mass `A = 1ᵀ S⁻¹ 1` (along the rod; per unit thickness in 2D).
    pub(crate) mass: f64,
    /// The plate's momentum change `P` of the last step (along the rod).
    pub(crate) impulse: f64,
    /// Work the contact did on the plate (part of the external work).
    pub(crate) work: f64,
    /// The rod's energy before the first step (kinetic).
    pub(crate) energy0: f64,
    /// Times of the contact's changes, with the state it changed to (`true`: touching).
    pub(crate) log: heapless::Vec<(f64, bool), CONTACT_LOG>,
    /// Changes that did not fit in the log.
    pub(crate) log_dropped: u32,
}

/// What the projectile is doing, for outputs (along the plate's axis: +x for a rod that hits
/// the x-min face; forces and energies per unit thickness in 2D unless stated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactState {
    /// Whether the rod pushed the face in the last step.
    pub in_contact: bool,
    /// Contact force of the last step (N; in 2D the rod's whole force, the per-unit-thickness
    /// force times the plate thickness).
    pub force: f64,
    /// Velocity of the face (its collocation points' mean, weighted by `S⁻¹ 1`; m/s).
    pub face_velocity: f64,
    /// Velocity of the rod's front node (m/s).
    pub front_velocity: f64,
    /// The rod's momentum along the plate's axis (kg m/s; per unit thickness in 2D).
    pub momentum: f64,
    /// Kinetic plus strain energy of the rod (J; per unit thickness in 2D).
    pub energy: f64,
    /// The rod's energy before the first step.
    pub energy0: f64,
    /// Work the contact did on the plate (included in [`crate::Energy::external`]).
    pub work: f64,
    /// Rod elements.
    pub elements: u32,
}

impl Sim<'_> {
    /// The rod at rest in its own frame, moving at the projectile's velocity toward the face.
    pub(super) fn init_rod(&mut self) {
        let (Some(rod), Some(p)) = (self.rod, self.scene.spec().projectile) else {
            return;
        };
        self.rod_u.fill(0.0);
        self.rod_v.fill(p.velocity);
        self.contact = Contact::default();
        self.contact.energy0 = rod.kinetic(self.rod_v);
    }

    /// After the projection systems are factored: `a = S⁻¹ 1` over the contact face's rows
    /// and the face's effective mass `A = Σ a`.
    pub(super) fn factor_contact(&mut self) {
        let Some(g) = self.contact_g() else { return };
        let (r0, r1) = (
            self.bc_group_row[g] as usize,
            self.bc_group_row[g + 1] as usize,
        );
        let nb = r1 - r0;
        let bw = self.plan.bc_band[g] as usize;
        let lu = &self.bc_lu[self.bc_group_lu[g]..self.bc_group_lu[g] + nb * (2 * bw + 1)];
        self.contact_a[..nb].fill(1.0);
        band_solve(lu, nb, bw, &mut self.contact_a[..nb]);
        let mut a = 0.0;
        for x in self.contact_a[..nb].iter() {
            a += *x;
        }
        self.contact.mass = a;
    }

    /// The contact group, when the scene has a projectile.
    #[inline]
    pub(super) fn contact_g(&self) -> Option<usize> {
        self.rod?;
        self.scene.contact_group()
    }

    /// `aᵀ C y` over the contact face's rows for the plate array `y` (velocities or
    /// displacements), along the plate's axis.
    fn face_sum(&self, g: usize, y: &[f64]) -> f64 {
        let c = self.scene.spec().boundaries[g].component as usize;
        let r0 = self.bc_group_row[g] as usize;
        let nb = self.bc_group_row[g + 1] as usize - r0;
        let mut s = 0.0;
        for r in 0..nb {
            let mut cy = 0.0;
            for e in self.bc_row_off[r0 + r] as usize..self.bc_row_off[r0 + r + 1] as usize {
                let p = self.bc_particle(r0, e);
                cy += self.bc_phi[e] * y[p * self.dim + c];
            }
            s += self.contact_a[r] * cy;
        }
        s
    }

    /// The rod's kick from its elements' forces at `u^n` (before the contact).
    pub(super) fn rod_kick(&mut self) {
        if let Some(rod) = self.rod {
            rod.kick(self.rod_u, self.rod_v, self.dt);
        }
    }

    /// The rod's drift `u += Δt v`.
    pub(super) fn rod_drift(&mut self) {
        if self.rod.is_some() {
            Rod::drift(self.rod_u, self.rod_v, self.dt);
        }
    }

    /// The contact face's velocity for this step (along the plate's axis), or `None` when the
    /// rod does not push it: the gap is open (the front behind the face) or the common
    /// velocity would pull (`P ≤ 0`). Sets the front's velocity and the impulse, and logs a
    /// change at `t`.
    pub(super) fn contact_velocity(&mut self, g: usize, t: f64) -> Option<f64> {
        let rod = self.rod?;
        let a = self.contact.mass;
        let b = rod.sign * self.face_sum(g, self.vel);
        let face_d = rod.sign * self.face_sum(g, self.disp) / a;
        // touching: in contact the step before (front and face then drift together, so
        // comparing their positions would only compare round-off), or the front at or past
        // the face (a gap closes within a step: checked at the start of the step)
        let closed = self.contact.on || self.rod_u[0] >= face_d;
        let (w, p) = contact_velocity(0.5 * rod.m, self.rod_v[0], a, b);
        let on = closed && p > 0.0;
        if on != self.contact.on && self.contact.log.push((t, on)).is_err() {
            self.contact.log_dropped += 1;
        }
        self.contact.on = on;
        if !on {
            self.contact.impulse = 0.0;
            return None;
        }
        self.rod_v[0] = w;
        self.contact.impulse = p;
        Some(rod.sign * w)
    }

    /// The projectile's state, `None` without one.
    pub fn projectile_state(&self) -> Option<ContactState> {
        let rod = self.rod?;
        let g = self.scene.contact_group()?;
        let a = self.contact.mass;
        let face_velocity = if a > 0.0 {
            self.face_sum(g, self.vel) / a
        } else {
            0.0
        };
        let thick = if self.dim == 2 {
            self.scene.spec().size[2]
        } else {
            1.0
        };
        Some(ContactState {
            in_contact: self.contact.on,
            force: self.contact.impulse / self.dt * thick,
            face_velocity,
            front_velocity: rod.sign * self.rod_v[0],
            momentum: rod.sign * rod.momentum(self.rod_v),
            energy: self.rod_energy(),
            energy0: self.contact.energy0,
            work: self.contact.work,
            elements: rod.n,
        })
    }

    /// The rod's kinetic energy (of the velocities synchronised to the step, as the plate's)
    /// plus its strain energy.
    pub(super) fn rod_energy(&self) -> f64 {
        let Some(rod) = self.rod else { return 0.0 };
        let mut e = rod.strain(self.rod_u);
        rod.forces(self.rod_u, |i, f| {
            let v = self.rod_v[i] + 0.5 * self.dt * f / rod.mass(i);
            e += 0.5 * rod.mass(i) * v * v;
        });
        e
    }

    /// The rod's energy now and before the first step, and the work the contact did on the
    /// plate (J; per unit thickness in 2D): the projectile's terms of [`crate::Energy`]
    /// (zeros without a projectile).
    pub fn projectile_energies(&self) -> (f64, f64, f64) {
        (self.rod_energy(), self.contact.energy0, self.contact.work)
    }

    /// The times the contact changed (`true`: touching from then on), and how many changes
    /// did not fit in the log.
    pub fn contact_changes(&self) -> (&[(f64, bool)], u32) {
        (&self.contact.log, self.contact.log_dropped)
    }
}
