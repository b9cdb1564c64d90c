//! The case as data: [`SceneSpec`] and its parts (slots, boundary groups, kernel and
//! refinement parameters), plain `Copy` values as a case file holds them, and the
//! [`SpecError`] that names the field a spec fails on.

use super::MAX_STEPS;
use crate::material::Material;
use crate::projectile::Projectile;
use crate::rk::Basis;

/// Maximum number of slots (notches and pre-cracks) in a scene.
pub const MAX_SLOTS: usize = 4;
/// Maximum number of boundary-condition groups in a scene.
pub const MAX_BOUNDARIES: usize = 8;
/// Maximum number of nested refinement levels beyond the coarse plate.
pub const MAX_LEVELS: usize = 6;

/// A notch slot or a pre-crack in the x-y plane.
///
/// Material within `width/2` of the segment `a`-`b` is removed (a capsule, so the tip is
/// rounded with radius `width/2`), and no kernel reaches across the segment (visibility).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slot {
    /// Start of the centre line (m).
    pub a: [f64; 2],
    /// End of the centre line (the tip) (m).
    pub b: [f64; 2],
    /// Width (m); 0 for a sharp pre-crack.
    pub width: f64,
}

/// A plate face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Face {
    /// x = x_min.
    XMin,
    /// x = x_max.
    XMax,
    /// y = y_min.
    YMin,
    /// y = y_max.
    YMax,
    /// z = z_min (3D only).
    ZMin,
    /// z = z_max (3D only).
    ZMax,
}

impl Face {
    /// The axis normal to the face.
    pub const fn normal_axis(self) -> usize {
        match self {
            Face::XMin | Face::XMax => 0,
            Face::YMin | Face::YMax => 1,
            Face::ZMin | Face::ZMax => 2,
        }
    }
    /// The axis along the face on which [`Boundary::range`] is measured (y for x faces,
    /// x for y and z faces). The remaining axis is taken whole.
    pub const fn tangent_axis(self) -> usize {
        match self {
            Face::XMin | Face::XMax => 1,
            _ => 0,
        }
    }
    /// The axis taken whole (z for x and y faces, y for z faces).
    pub const fn other_axis(self) -> usize {
        match self {
            Face::ZMin | Face::ZMax => 1,
            _ => 2,
        }
    }
    /// Whether the face is at the upper end of its axis.
    pub const fn is_max(self) -> bool {
        matches!(self, Face::XMax | Face::YMax | Face::ZMax)
    }
}

/// Time shape of a prescribed velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Linear ramp from 0 over `ramp` seconds, then constant (paper's "kalthoff loading",
    /// docs/model.md#loadings: 0.5 µs ramp).
    RampHold {
        /// Rise time (s); 0 for a step.
        ramp: f64,
    },
    /// `sin²(π t / duration)` for `t < duration`, then 0: a smooth pulse for convergence tests.
    SinSquared {
        /// Pulse length (s).
        duration: f64,
    },
    /// The face of the scene's [`SceneSpec::projectile`]: unconstrained until the rod's front
    /// touches it, then moving with the front while the rod pushes (the velocity comes from
    /// the contact solve, `crate::projectile`); `amplitude`, `hold_until` and `after` are not
    /// read.
    Contact,
}

/// What a boundary group does after its hold time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum After {
    /// The constraint is removed: the face becomes traction-free (projectile separation).
    Release,
    /// The face is held at zero velocity (Li's code as written, docs/model.md#loadings).
    Clamp,
}

/// A prescribed velocity component on part of a face, imposed at collocation points on the
/// face's first particle layer (see [`Enforcement`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// The face whose first particle layer carries the collocation points.
    pub face: Face,
    /// Range along the face's tangent axis (m); particles whose centre lies inside are taken.
    pub range: [f64; 2],
    /// Velocity component prescribed (0 = x, 1 = y, 2 = z).
    pub component: u8,
    /// Peak velocity (m/s); 0 for a roller or a fixed support.
    pub amplitude: f64,
    /// Time shape.
    pub shape: Shape,
    /// End of the loading (s); `f64::INFINITY` for never.
    pub hold_until: f64,
    /// What happens after `hold_until`.
    pub after: After,
}

/// Where the constraint makes the approximation equal the prescribed value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Collocation {
    /// At the constrained particles themselves (half a spacing inside the face).
    Particles,
    /// At the particles' projections onto the face: the constraint acts on the physical
    /// surface (default; removes the half-cell boundary layer a particle-row roller leaves).
    Face,
}

impl Boundary {
    /// The prescribed velocity at time `t`, or `None` when the constraint is released (and
    /// always for a [`Shape::Contact`] face, whose velocity the contact solve sets).
    pub fn velocity(&self, t: f64) -> Option<f64> {
        if self.shape == Shape::Contact {
            return None;
        }
        if t >= self.hold_until {
            return match self.after {
                After::Release => None,
                After::Clamp => Some(0.0),
            };
        }
        let s = match self.shape {
            Shape::RampHold { ramp } => {
                if ramp > 0.0 && t < ramp {
                    t / ramp
                } else {
                    1.0
                }
            }
            Shape::SinSquared { duration } => {
                if t < duration {
                    let q = libm::sin(core::f64::consts::PI * t / duration);
                    q * q
                } else {
                    0.0
                }
            }
            Shape::Contact => 0.0,
        };
        Some(self.amplitude * s)
    }
}

/// How the velocity constraints correct the velocities after the kick.
///
/// The constraints are `C v = v̄` with `C_{JI} = Φ_I(X_J)` at the collocation points `X_J`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Enforcement {
    /// The lumped-mass projection `v ← v + M⁻¹ Cᵀ μ`, `(C M⁻¹ Cᵀ) μ = v̄ − C v` (default): the
    /// smallest change in kinetic-energy norm that meets the constraints, i.e. a Lagrange
    /// multiplier whose reaction `Cᵀ μ` reaches every particle whose shape function is non-zero
    /// at a collocation point, as the traction on the face does. A roller then holds uniaxial
    /// strain to the wall (docs/validation.md, "Roller faces"). Groups of one component whose
    /// rows share particles are solved by block Gauss-Seidel to convergence.
    Projection,
    /// Only the constrained (first-layer) particles take the correction: solve
    /// `Σ_{J∈B} Φ_J(X_I) v_J = v̄ − Σ_{J∉B} Φ_J(X_I) v_J` for `v_B` (the transformation method
    /// as coded before 2026-12-16; the runs in docs/validation.md dated before then used it).
    /// The second-layer particles, whose shape functions also reach the face, get no share of
    /// the reaction, so a roller lets them move: τ_xx is 8 % low in the two cells next to the
    /// plane wave's roller faces at 1 mm.
    BoundaryRows,
}

/// How the explicit step advances the Gauss points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeStepping {
    /// Every point at the scene's step [`Scene::dt`](super::Scene::dt), set by the finest
    /// cells (default; the paper's scheme).
    #[default]
    Single,
    /// Asynchronous levels (the asynchronous variational integrator of Lew, Marsden, Ortiz and
    /// West, *Int. J. Numer. Meth. Engng* 60 (2004) 153, with power-of-two steps): a Gauss
    /// point steps at `r Δt`, `r` the largest power of two at most the ratio of the finest
    /// cell size among its neighbours' blocks to the scene's finest (so each point keeps the
    /// stable step of a single-rate run at its neighbours' spacing). The particles drift and
    /// take impulses every `Δt`: a point of ratio `r` is updated at the steps `n` with
    /// `n ≡ 0 (mod r)` over the interval `[t − rΔt, t]` (its `Ḟ` from the deformation gradient
    /// it last saw, so it needs no velocity history) and gives its neighbours the impulse of
    /// `rΔt` of its force at once; in between it adds nothing. Every impulse reaches every
    /// neighbour of the point in the same step, so the momentum balance holds as in a
    /// single-rate step. A point that turns band fluid steps at the finest rate from its
    /// next update on. On a plate of one spacing it is the single-rate step, bit for bit.
    Multi,
}

/// Discretisation parameters of the reproducing kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelParams {
    /// Dilation `a / spacing`; the support radius is `2a`. Default 1.1 (support 2.2 × spacing;
    /// Li's inputs used 1.0-1.12, docs/model.md#discretisation-constants).
    pub dilation: f64,
    /// Reproducing basis. Default linear.
    pub basis: Basis,
    /// Collocation points of the velocity constraints. Default [`Collocation::Face`].
    pub collocation: Collocation,
    /// How the constraints correct the velocities. Default [`Enforcement::Projection`].
    pub enforcement: Enforcement,
}

impl Default for KernelParams {
    fn default() -> Self {
        Self {
            dilation: 1.1,
            basis: Basis::Linear,
            collocation: Collocation::Face,
            enforcement: Enforcement::Projection,
        }
    }
}

/// One level of refinement: a rectangle (in 3D a box through the whole thickness) whose
/// cells of the previous level are replaced by cells `factor` times smaller in-plane and
/// `factor_z` times smaller through the thickness (3D). The rectangle is snapped outward to
/// the previous level's cell boundaries and must lie inside that level's block, so levels nest:
/// a graded layout is several levels of factor 2 (docs/model.md#particles-cells-and-notches: "refined along the band
/// path"; a single large jump makes a stress raiser where the interface meets the notch,
/// docs/validation.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refine {
    /// Lower corner (m).
    pub lo: [f64; 2],
    /// Upper corner (m).
    pub hi: [f64; 2],
    /// Previous spacing / this level's in-plane spacing, 2..=8.
    pub factor: u32,
    /// Previous / this level's through-thickness spacing (3D), 1..=8; ignored in 2D.
    pub factor_z: u32,
    /// A disc (a cylinder through the thickness in 3D) instead of the rectangle: the cells of
    /// the previous level whose centres lie within it are refined. `lo`/`hi` are its bounding
    /// square (set by [`Refine::disc`]).
    pub disc: Option<Disc>,
}

/// A disc of a refinement level (see [`Refine::disc`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre (m).
    pub centre: [f64; 2],
    /// Radius (m).
    pub radius: f64,
}

impl Disc {
    /// Whether `x` (in-plane) lies within the disc (its rim included).
    #[inline]
    pub fn contains(&self, x: &[f64; 3]) -> bool {
        let (dx, dy) = (x[0] - self.centre[0], x[1] - self.centre[1]);
        dx * dx + dy * dy <= self.radius * self.radius
    }
}

impl Refine {
    /// A level refined by `factor` on every axis.
    pub const fn new(lo: [f64; 2], hi: [f64; 2], factor: u32) -> Self {
        Self {
            lo,
            hi,
            factor,
            factor_z: factor,
            disc: None,
        }
    }

    /// A disc of `radius` about `centre` refined by `factor` on every axis: the previous
    /// level's cells whose centres lie within it are replaced (a staircase of whole cells, so
    /// the levels still nest cell by cell).
    pub const fn disc(centre: [f64; 2], radius: f64, factor: u32) -> Self {
        Self {
            lo: [centre[0] - radius, centre[1] - radius],
            hi: [centre[0] + radius, centre[1] + radius],
            factor,
            factor_z: factor,
            disc: Some(Disc { centre, radius }),
        }
    }
}

/// A plate case, as a case file states it. Validate with [`Scene::new_checked`].
///
/// [`Scene::new_checked`]: super::Scene::new_checked
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSpec {
    /// 2 (plane strain) or 3.
    pub dim: u8,
    /// Lower corner of the plate (m); z ignored in 2D.
    pub origin: [f64; 3],
    /// Plate size (m): length, height, thickness (thickness ignored in 2D).
    pub size: [f64; 3],
    /// Particle spacing (m).
    pub spacing: f64,
    /// Particle layers through the thickness of the coarse plate (3D); 0 means
    /// `round(thickness / spacing)`. Fewer layers than that give a coarse-through-thickness
    /// layout (the kernel support is set per axis).
    pub layers: u32,
    /// Nested refinement levels, coarse to fine (each inside the previous).
    pub refine: heapless::Vec<Refine, MAX_LEVELS>,
    /// Random displacement of interior particles, as a fraction of the spacing (0..0.45).
    pub jitter: f64,
    /// Seed of the jitter.
    pub seed: u32,
    /// Notches and pre-cracks.
    pub slots: heapless::Vec<Slot, MAX_SLOTS>,
    /// Prescribed velocities.
    pub boundaries: heapless::Vec<Boundary, MAX_BOUNDARIES>,
    /// Kernel parameters.
    pub kernel: KernelParams,
    /// Material constants.
    pub material: Material,
    /// Simulated end time (s).
    pub end_time: f64,
    /// Time step as a fraction of `spacing / c_d` (docs/model.md#time-integration default 0.5).
    pub dt_safety: f64,
    /// Linear bulk viscosity coefficient `b₁` (default 0: off, the paper's model has none).
    /// Under compression (`tr D < 0`) the forces see the extra Kirchhoff stress
    /// `τ_q = ρ₀ b₁ ℓ c_d (tr D) 1`, with `ℓ` the smallest cell size of the point's block: the
    /// linear term of the von Neumann-Richtmyer-Landshoff viscosity of explicit codes
    /// (LS-DYNA's default `b₁` is 0.06). It damps the dispersive ringing behind a step front
    /// (docs/benchmarks.md), is not part of the stored stress, and its work is internal work,
    /// all of it dissipated. The step shrinks by `√(1 + b₁²) − b₁`.
    pub bulk_viscosity: f64,
    /// Interval between output steps (s).
    pub output_interval: f64,
    /// A projectile (an elastic rod) hitting the face of the one boundary whose shape is
    /// [`Shape::Contact`]; `None` for prescribed-velocity loading only. The plate's thickness
    /// `size[2]` sets the face patch (segment × thickness) the rod's area is spread over,
    /// in 2D as in 3D.
    pub projectile: Option<Projectile>,
    /// Single-rate or multi-rate stepping (default [`TimeStepping::Single`]).
    pub time_stepping: TimeStepping,
}

impl SceneSpec {
    /// The impact velocity (m/s): the projectile's when there is one, else the amplitude of
    /// the first loaded boundary (0 if none).
    pub fn impact_velocity(&self) -> f64 {
        match self.projectile {
            Some(p) => p.velocity,
            None => self
                .boundaries
                .iter()
                .map(|b| b.amplitude)
                .find(|a| *a != 0.0)
                .unwrap_or(0.0),
        }
    }

    /// Set the impact velocity (m/s): every loaded boundary's amplitude (a nonzero one) and
    /// the projectile's velocity, so that a velocity override reaches either loading.
    pub fn set_impact_velocity(&mut self, v: f64) {
        for b in self.boundaries.iter_mut().filter(|b| b.amplitude != 0.0) {
            b.amplitude = v;
        }
        if let Some(p) = self.projectile.as_mut() {
            p.velocity = v;
        }
    }
}

/// A field of a [`SceneSpec`] that failed validation, with what is allowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecError {
    /// `dim` is not 2 or 3.
    Dim(u8),
    /// A length, time or count that must be positive and finite is not (`field`, value).
    NotPositive(&'static str, f64),
    /// A value that must be finite is not.
    NotFinite(&'static str),
    /// A value is outside its allowed range (`field`, value, lo, hi).
    OutOfRange(&'static str, f64, f64, f64),
    /// Slot `i` lies (partly) outside the plate.
    SlotOutside(usize),
    /// Boundary `i` selects no particle (range outside the face, or too narrow).
    BoundaryEmpty(usize),
    /// Boundary `i` prescribes component `c`, which does not exist in this dimension.
    BoundaryComponent(usize, u8),
    /// Boundaries `i` and `j` constrain the same component of the same particle.
    BoundaryOverlap(usize, usize),
    /// The spacing is too coarse for slot `i`: its width must be resolved by the cut, and
    /// the plate must be at least four particles across every in-plane axis.
    TooCoarse(usize),
    /// The lattice would have more sites than `u32` can index.
    TooMany,
    /// The time step is not positive and finite, or `end_time` needs more than
    /// [`MAX_STEPS`] of them (`steps` needed, `dt`).
    Steps(f64, f64),
    /// Material constant invalid (`field`).
    Material(&'static str),
    /// Refinement level `i` is invalid: outside the previous level's block, empty, or a
    /// factor outside its range.
    Refine(usize),
    /// Refinement level 0 covers particles constrained by boundary `i`.
    RefineBoundary(usize),
    /// A projectile needs exactly one boundary of shape `contact` whose component is its
    /// face's normal, and such a boundary needs a projectile (the count of contact faces).
    Contact(usize),
    /// The projectile is too short for the time step: its rod needs
    /// [`crate::projectile::MIN_ELEMENTS`] elements of at least `c₀ Δt` (`length`, the
    /// shortest allowed, m).
    ProjectileShort(f64, f64),
    /// A projectile needs the projection enforcement (`kernel.enforcement = projection`).
    ContactEnforcement,
}

impl core::fmt::Display for SpecError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            SpecError::Dim(d) => write!(f, "dim = {d}: allowed values are 2 and 3"),
            SpecError::NotPositive(n, v) => write!(f, "{n} = {v}: must be positive and finite"),
            SpecError::NotFinite(n) => write!(f, "{n}: must be a finite number"),
            SpecError::OutOfRange("dt_safety", v, _, hi) => {
                write!(f, "dt_safety = {v}: allowed is above 0 and at most {hi}")
            }
            SpecError::OutOfRange(n, v, lo, hi) => write!(f, "{n} = {v}: allowed range is {lo} .. {hi}"),
            SpecError::SlotOutside(i) => write!(f, "slots[{i}]: the slot must lie inside the plate"),
            SpecError::BoundaryEmpty(i) => {
                write!(f, "boundaries[{i}]: the range selects no particle on that face")
            }
            SpecError::BoundaryComponent(i, c) => {
                write!(f, "boundaries[{i}].component = {c}: must be below the dimension")
            }
            SpecError::BoundaryOverlap(i, j) => write!(
                f,
                "boundaries[{i}] and boundaries[{j}] prescribe the same component on the same particles"
            ),
            SpecError::TooCoarse(i) if i == usize::MAX => {
                write!(f, "spacing: the plate must be at least 4 particles across each in-plane axis")
            }
            SpecError::TooCoarse(i) => write!(
                f,
                "spacing: too coarse to resolve slots[{i}] (need spacing below the slot length / 2)"
            ),
            SpecError::TooMany => write!(
                f,
                "spacing: more than {} lattice sites (coarsen the spacing or refine only a strip)",
                u32::MAX / 8
            ),
            SpecError::Steps(n, dt) => write!(
                f,
                "end_time: {n:.3e} time steps of {dt:.3e} s; allowed are at most {MAX_STEPS:.0e} steps of a positive, finite step (check end_time, dt_safety, spacing and the material's density and moduli)"
            ),
            SpecError::Material(n) => {
                write!(f, "material.{n}: invalid value ({})", crate::material::Material::rule(n))
            }
            SpecError::Refine(0) => write!(
                f,
                "refine[0]: the rectangle must lie inside the plate with lo < hi, factor 2..=8, factor_z 1..=8"
            ),
            SpecError::Refine(i) => write!(
                f,
                "refine[{i}]: the rectangle must lie inside refine[{}] with lo < hi, factor 2..=8, factor_z 1..=8",
                i - 1
            ),
            SpecError::RefineBoundary(i) => {
                write!(f, "refine[0]: the rectangle must not cover the particles constrained by boundaries[{i}]")
            }
            SpecError::Contact(n) => write!(
                f,
                "projectile: needs exactly one boundary with shape = \"contact\" whose component is its face's normal axis (found {n}), and a contact boundary needs a [projectile]"
            ),
            SpecError::ProjectileShort(l, min) => write!(
                f,
                "projectile.length = {:.4} mm: too short for the time step; allowed is at least {:.4} mm ({} rod elements of c0 dt)",
                l * 1e3,
                min * 1e3,
                crate::projectile::MIN_ELEMENTS
            ),
            SpecError::ContactEnforcement => write!(
                f,
                "projectile: the contact needs kernel.enforcement = projection (boundary-rows cannot couple the rod)"
            ),
        }
    }
}

impl core::error::Error for SpecError {}
