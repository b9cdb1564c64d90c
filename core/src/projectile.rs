//! The projectile: a 1D elastic rod whose front is in unilateral, frictionless contact with a
//! face segment of the plate (docs/model.md#loadings).
//!
//! The rod has `n` linear elements of length `Δx = L_p / n` and lumped node masses
//! `m = ρ_p A Δx` (half at the two ends), node 0 at the front. Its axial displacement `u_i`
//! is measured toward the plate. With the plate's central-difference step,
//!
//! ```text
//! ε_e = (u_e − u_{e+1}) / Δx            (element e joins nodes e and e+1; tension > 0)
//! f_e −= E A ε_e,   f_{e+1} += E A ε_e
//! v^{n+½} = v^{n−½} + Δt f(u^n) / m,   then the contact (below),   u^{n+1} = u^n + Δt v^{n+½}
//! ```
//!
//! `n` is the largest count with `c₀ Δt ≤ Δx` (`c₀ = √(E/ρ)`): at `c₀ Δt = Δx` the lumped
//! chain is exact for the 1D wave equation, so the rod's release wave returns at `2 L_p / c₀`
//! with an error of one element at most.
//!
//! **Contact.** The face is one boundary group of the plate ([`crate::Shape::Contact`]) with
//! the projection's rows `C v = w` (every collocation point of the face moves at the rod
//! front's velocity `w`: the rod's front is a rigid, flat end). With `S = C M⁻¹ Cᵀ` (factored
//! once), `a = S⁻¹ 1` and the face's effective mass `A = Σ a`, the plate's x-momentum change
//! is `P = Σ μ = w A − aᵀ C v*` (Σ_I Φ_I = 1 at the collocation points), and the rod front's is
//! `m_f (w − u_f*) = −P`. So
//!
//! ```text
//! w = (m_f u_f* + aᵀ C v*) / (m_f + A)
//! ```
//!
//! the momentum-weighted mean of the front and the face: rod plus plate momentum is conserved
//! to round-off. The contact holds while `P > 0` (the rod pushes) and the gap is closed;
//! when the plate would pull the rod (`P ≤ 0`), they separate and the face is traction-free
//! until the rod's front reaches the face again.
//!
//! **Area.** The rod's cross-section `A_rod = π D_p² / 4` is larger than the face patch
//! (segment length `ℓ` × plate thickness `t`): the rod pushes the patch with its whole
//! impedance, `Z_p = ρ_p c₀ A_rod / (ℓ t)` per unit face area. In 3D the rod's area is
//! `A_rod`; in 2D (per unit thickness) it is `A_rod / t`. A 50 mm rod on a 50 mm × 6 mm face
//! has `Z_p ≈ 6.5 ρ c₀`, and the face moves at about `0.85 V` in uniaxial strain
//! (docs/model.md#impact-estimates).

/// Fewest rod elements: a shorter rod (against the plate's time step) is rejected.
pub const MIN_ELEMENTS: u32 = 8;
/// Most rod elements (a longer rod, against the step, gets fewer, longer elements: its
/// Courant number drops below 1, still stable).
pub const MAX_ELEMENTS: u32 = 1 << 16;

/// A projectile: an elastic rod of the given size and material, moving at `velocity` toward
/// the face it hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projectile {
    /// Length `L_p` (m). Default 119 mm: an estimate (docs/model.md#scene-constants: Li's 47 µs cut-off
    /// ≈ 2 L_p / c₀ gives 115-120 mm; the specimen's projectile is not in the stored sources).
    pub length: f64,
    /// Diameter `D_p` (m). Default 50 mm: an estimate (docs/model.md#scene-constants, "≈ 50 mm").
    pub diameter: f64,
    /// Impact velocity (m/s) toward the face.
    pub velocity: f64,
    /// Density `ρ_p` (kg/m³). Default the plate's (the same steel, docs/model.md#loadings).
    pub density: f64,
    /// Young's modulus `E_p` (Pa). Default the plate's.
    pub young: f64,
}

impl Projectile {
    /// Default length (m), an estimate: see [`Projectile::length`].
    pub const DEFAULT_LENGTH: f64 = 119e-3;
    /// Default diameter (m), an estimate: see [`Projectile::diameter`].
    pub const DEFAULT_DIAMETER: f64 = 50e-3;

    /// A rod of the plate's steel (`density`, `young` from `m`) of the default size.
    pub fn of(m: &crate::Material, velocity: f64) -> Self {
        Self {
            length: Self::DEFAULT_LENGTH,
            diameter: Self::DEFAULT_DIAMETER,
            velocity,
            density: m.density,
            young: m.young,
        }
    }

    /// Bar wave speed `c₀ = √(E_p / ρ_p)` (m/s).
    pub fn bar_speed(&self) -> f64 {
        libm::sqrt(self.young / self.density)
    }

    /// Cross-section `π D_p² / 4` (m²).
    pub fn area(&self) -> f64 {
        0.25 * core::f64::consts::PI * self.diameter * self.diameter
    }

    /// Elements for the plate's step `dt`: the most with `c₀ dt ≤ Δx`, at most
    /// [`MAX_ELEMENTS`]; `None` if fewer than [`MIN_ELEMENTS`] (a rod too short for the step).
    pub fn elements(&self, dt: f64) -> Option<u32> {
        let n = libm::floor(self.length / (self.bar_speed() * dt));
        if !(n >= MIN_ELEMENTS as f64) {
            return None;
        }
        Some(if n > MAX_ELEMENTS as f64 {
            MAX_ELEMENTS
        } else {
            n as u32
        })
    }
}

/// The rod's discretisation: what the step needs besides its state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod {
    /// Elements (nodes `n + 1`).
    pub n: u32,
    /// Element length (m).
    pub dx: f64,
    /// Axial stiffness `E A` of the rod's modelled area (N, per unit thickness in 2D).
    pub ea: f64,
    /// Mass of an interior node `ρ A Δx` (kg, per unit thickness in 2D); the ends have half.
    pub m: f64,
    /// Sign of the rod's axis on the plate's axis: +1 when the rod moves toward +x (it hits a
    /// min face), −1 for a max face.
    pub sign: f64,
}

impl Rod {
    /// The rod of `p` for a plate step `dt`: `area` is the rod's modelled cross-section,
    /// [`Projectile::area`] in 3D, that over the plate thickness in 2D.
    pub fn new(p: &Projectile, dt: f64, area: f64, sign: f64) -> Option<Rod> {
        let n = p.elements(dt)?;
        let dx = p.length / n as f64;
        Some(Rod {
            n,
            dx,
            ea: p.young * area,
            m: p.density * area * dx,
            sign,
        })
    }

    /// Nodes `n + 1`.
    pub fn nodes(&self) -> usize {
        self.n as usize + 1
    }

    /// Mass of node `i`.
    #[inline]
    pub fn mass(&self, i: usize) -> f64 {
        if i == 0 || i == self.n as usize {
            0.5 * self.m
        } else {
            self.m
        }
    }

    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        self.m * self.n as f64
    }

    /// Each node's axial force at `u`, in node order: `f(i, f_i)`, from its two elements
    /// (front element first).
    #[inline]
    pub fn forces(&self, u: &[f64], mut f: impl FnMut(usize, f64)) {
        let n = self.n as usize;
        let k = self.ea / self.dx;
        let mut back = 0.0; // force on node i from element i−1
        for i in 0..=n {
            let mut fi = back;
            if i < n {
                let ne = k * (u[i] - u[i + 1]); // E A ε of element i
                fi -= ne;
                back = ne;
            }
            f(i, fi);
        }
    }

    /// Kick: `v += dt f(u) / m` from the elements' axial forces at `u`.
    pub fn kick(&self, u: &[f64], v: &mut [f64], dt: f64) {
        self.forces(u, |i, f| v[i] += dt * f / self.mass(i));
    }

    /// Drift: `u += dt v`.
    pub fn drift(u: &mut [f64], v: &[f64], dt: f64) {
        for (x, y) in u.iter_mut().zip(v) {
            *x += dt * *y;
        }
    }

    /// Kinetic energy `½ Σ m_i v_i²` of the (half-step) velocities.
    pub fn kinetic(&self, v: &[f64]) -> f64 {
        let mut e = 0.0;
        for (i, x) in v.iter().enumerate() {
            e += 0.5 * self.mass(i) * x * x;
        }
        e
    }

    /// Strain energy `Σ ½ E A ε_e² Δx`.
    pub fn strain(&self, u: &[f64]) -> f64 {
        let k = self.ea / self.dx;
        let mut e = 0.0;
        for w in u.windows(2) {
            let d = w[0] - w[1];
            e += 0.5 * k * d * d;
        }
        e
    }

    /// Momentum `Σ m_i v_i` along the rod's axis.
    pub fn momentum(&self, v: &[f64]) -> f64 {
        let mut p = 0.0;
        for (i, x) in v.iter().enumerate() {
            p += self.mass(i) * x;
        }
        p
    }

    /// Axial force in the front element, `−E A ε_0` (compression > 0; N, per unit thickness
    /// in 2D).
    pub fn front_force(&self, u: &[f64]) -> f64 {
        -self.ea / self.dx * (u[0] - u[1])
    }
}

/// The contact solve's common velocity: `w = (m_f u_f + b) / (m_f + A)` for a front of mass
/// `m_f` at velocity `u_f` (along the rod) against a face of effective mass `A = 1ᵀ S⁻¹ 1` and
/// momentum `b = 1ᵀ S⁻¹ C v` (both along the rod's axis); returns `(w, P)` with the plate's
/// momentum change `P = m_f (u_f − w)` (> 0 when the rod pushes).
#[inline]
pub fn contact_velocity(m_f: f64, u_f: f64, a: f64, b: f64) -> (f64, f64) {
    let w = (m_f * u_f + b) / (m_f + a);
    (w, m_f * (u_f - w))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel(l: f64) -> Projectile {
        Projectile {
            length: l,
            diameter: 0.05,
            velocity: 10.0,
            density: 7830.0,
            young: 200e9,
        }
    }

    /// A rod hitting a rigid wall (`A = ∞`: the front held at 0 while the wall pushes) stays
    /// in contact for `2 L / c₀` at the magic step, and leaves with its momentum reversed.
    #[test]
    fn rigid_wall_contact_lasts_two_transits() {
        let p = steel(0.1);
        let c0 = p.bar_speed();
        let n = 200u32;
        let dt = p.length / (n as f64 * c0);
        let rod = Rod::new(&p, dt, 1e-3, 1.0).unwrap();
        assert_eq!(rod.n, n);
        let mut u = [0.0f64; 201];
        let mut v = [p.velocity; 201];
        let mut t = 0.0;
        let mut end = None;
        for _ in 0..3 * n {
            rod.kick(&u, &mut v, dt);
            // wall: the front may not move toward it while it pushes
            let push = v[0] > 0.0 && u[0] >= 0.0;
            if push {
                v[0] = 0.0;
            } else if end.is_none() {
                end = Some(t);
            }
            Rod::drift(&mut u, &v, dt);
            t += dt;
        }
        let end = end.unwrap();
        let want = 2.0 * p.length / c0;
        assert!(
            (end - want).abs() <= 1.5 * dt,
            "contact ended {end} s, 2L/c0 {want} s"
        );
        // elastic: the rod leaves with its momentum reversed, to within the front node's
        // share `1/(2n)` (the wall's last impulse falls on a half step); the nodes ring in the
        // chain's highest mode (0 and −2V alternating) about that mean
        let pm = rod.momentum(&v) / rod.total_mass();
        assert!((pm + p.velocity).abs() <= p.velocity / n as f64, "{pm}");
    }

    #[test]
    fn momentum_weighted_contact_conserves_momentum() {
        let (w, pp) = contact_velocity(2.0, 10.0, 3.0, 6.0);
        assert_eq!(w, (20.0 + 6.0) / 5.0);
        // rod loses what the plate gains: m_f (u_f − w) = P, face gains P = w A − b
        assert!((pp - (w * 3.0 - 6.0)).abs() < 1e-12);
    }

    #[test]
    fn elements_follow_the_step() {
        let p = steel(0.119);
        let c0 = p.bar_speed();
        let dt = 4.26e-8;
        let n = p.elements(dt).unwrap();
        assert!(c0 * dt <= p.length / n as f64);
        assert!(c0 * dt > p.length / (n + 1) as f64);
        assert!(p.elements(p.length / c0).is_none());
    }
}
