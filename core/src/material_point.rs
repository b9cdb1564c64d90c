//! Material-point driver: one point under a homogeneous deformation path, with exactly the
//! solver's update ([`crate::material::update`]). For calibration and the constitutive tests.
//! A point has no cell, so band fluid here keeps the full viscosity (the solver caps it by
//! the step ratio of [`crate::material::fluid_step_ratio`], which needs the cell size).
//!
//! Paths at a constant rate `r` (velocity gradient `L`, held constant):
//! * uniaxial strain: `L = r e₁⊗e₁` (the plane-wave state);
//! * simple shear: `L = r e₁⊗e₂` (`D₁₂ = W₁₂ = r/2`, engineering shear rate `r`);
//! * pure shear: `L = r (e₁⊗e₁ − e₂⊗e₂)`;
//! * spin: `L = r (e₁⊗e₂ − e₂⊗e₁)`: a rigid rotation at angular rate `r`.
//!
//! `F(t) = exp(L t)` is known in closed form for each, so `J` is exact.

use crate::linalg::{von_mises, Sym, M3};
use crate::material::{update, Material, Phase, PointState, Transition};

/// A homogeneous deformation path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// `L = r e₁⊗e₁`.
    UniaxialStrain,
    /// `L = r e₁⊗e₂`.
    SimpleShear,
    /// `L = r (e₁⊗e₁ − e₂⊗e₂)`.
    PureShear,
    /// `L = r (e₁⊗e₂ − e₂⊗e₁)`.
    Spin,
}

impl PathKind {
    /// Velocity gradient for rate `r`.
    pub fn velocity_gradient(self, r: f64) -> M3 {
        let mut l = [[0.0; 3]; 3];
        match self {
            PathKind::UniaxialStrain => l[0][0] = r,
            PathKind::SimpleShear => l[0][1] = r,
            PathKind::PureShear => {
                l[0][0] = r;
                l[1][1] = -r;
            }
            PathKind::Spin => {
                l[0][1] = r;
                l[1][0] = -r;
            }
        }
        l
    }

    /// `J = det F` at time `t` (only uniaxial strain changes volume: `J = e^{r t}`).
    pub fn jacobian(self, r: f64, t: f64) -> f64 {
        match self {
            PathKind::UniaxialStrain => libm::exp(r * t),
            _ => 1.0,
        }
    }
}

/// One recorded state of the driven point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Nominal strain `r t` (engineering shear strain for simple shear).
    pub strain: f64,
    /// Kirchhoff stress (Pa).
    pub tau: Sym,
    /// Von Mises equivalent of `τ − α` (Pa).
    pub sbar: f64,
    /// Effective plastic strain.
    pub ebar: f64,
    /// Its rate over the last step (1/s).
    pub rate: f64,
    /// Temperature (K).
    pub temp: f64,
    /// Phase.
    pub phase: Phase,
}

/// Drive one point from rest along `path` at rate `r` with steps of `dt` until the nominal
/// strain reaches `until`, calling `f` after every step (and once at the start). `dim` picks
/// the cleavage measure. Returns the number of steps taken.
pub fn drive(
    m: &Material,
    path: PathKind,
    r: f64,
    dt: f64,
    until: f64,
    dim: usize,
    mut f: impl FnMut(&Sample),
) -> u64 {
    let l = path.velocity_gradient(r);
    let (mut d, w) = crate::linalg::split_velocity_gradient(&l);
    let mut s = PointState::initial(m);
    let mut t = 0.0;
    let sample = |t: f64, s: &PointState| Sample {
        time: t,
        strain: r * t,
        tau: s.tau,
        sbar: {
            let mut x = s.tau;
            for c in 0..6 {
                x[c] -= s.alpha[c];
            }
            von_mises(&x)
        },
        ebar: s.ebar,
        rate: s.rate,
        temp: s.temp,
        phase: s.phase,
    };
    f(&sample(t, &s));
    let mut n = 0u64;
    let steps = libm::ceil(until / (libm::fabs(r) * dt)).max(1.0) as u64;
    while n < steps {
        let jac = path.jacobian(r, t + dt);
        let (_, tr) = update(m, &mut s, &d, &w, jac, dt, dim);
        if tr == Transition::Cleavage {
            d = [0.0; 6]; // eroded: nothing more happens
        }
        t += dt;
        n += 1;
        f(&sample(t, &s));
    }
    n
}
