//! Plate cases as data: [`SceneSpec`] (plain, `Copy`, what a case file holds) and
//! [`Scene`] (validated once by [`Scene::new_checked`], after which nothing downstream can
//! fail on the geometry).
//!
//! Units are SI throughout (m, s, kg, Pa, K).
//!
//! Layout: particles sit at the centres of a regular lattice of cells that tiles the plate
//! (`n_d = round(L_d / spacing)` cells per axis, so the cells tile the plate exactly). Each
//! lattice cell is also a background quadrature cell with 2×2 (2×2×2) Gauss points. Slots
//! (notches) remove the particles and Gauss points that fall inside them and add a
//! visibility cut along their centre line; zero-width slots are pre-cracks (cut only).
//! Cuts are through the thickness: in 3D a slot is the vertical extrusion of its 2D segment.

use crate::material::Material;
use crate::rk::Basis;

/// Maximum number of slots (notches and pre-cracks) in a scene.
pub const MAX_SLOTS: usize = 4;
/// Maximum number of boundary-condition groups in a scene.
pub const MAX_BOUNDARIES: usize = 8;
/// Maximum number of nested refinement levels beyond the coarse plate.
pub const MAX_LEVELS: usize = 3;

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
    /// physics.md §3: 0.5 µs ramp).
    RampHold {
        /// Rise time (s); 0 for a step.
        ramp: f64,
    },
    /// `sin²(π t / duration)` for `t < duration`, then 0: a smooth pulse for convergence tests.
    SinSquared {
        /// Pulse length (s).
        duration: f64,
    },
}

/// What a boundary group does after its hold time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum After {
    /// The constraint is removed: the face becomes traction-free (projectile separation).
    Release,
    /// The face is held at zero velocity (Li's code as written, physics.md §3).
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
    /// The prescribed velocity at time `t`, or `None` when the constraint is released.
    pub fn velocity(&self, t: f64) -> Option<f64> {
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

/// Discretisation parameters of the reproducing kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelParams {
    /// Dilation `a / spacing`; the support radius is `2a`. Default 1.1 (support 2.2 × spacing;
    /// Li's inputs used 1.0-1.12, physics.md §4).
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
/// a graded layout is several levels of factor 2 (physics.md §8.3: "refined along the band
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
}

impl Refine {
    /// A level refined by `factor` on every axis.
    pub const fn new(lo: [f64; 2], hi: [f64; 2], factor: u32) -> Self {
        Self {
            lo,
            hi,
            factor,
            factor_z: factor,
        }
    }
}

/// A plate case, as a case file states it. Validate with [`Scene::new_checked`].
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
    /// Time step as a fraction of `spacing / c_d` (physics.md §10 default 0.5).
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
        }
    }
}

impl core::error::Error for SpecError {}

/// A validated scene: the spec plus the derived lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    spec: SceneSpec,
    /// Coarse cells per axis (1 in z for 2D).
    pub cells: [u32; 3],
    /// Coarse cell size per axis (m).
    pub h: [f64; 3],
    blocks: heapless::Vec<Block, { MAX_LEVELS + 1 }>,
    /// Cell index ranges `[i0, i1) × [j0, j1) × [k0, k1)` of block `b` replaced by block
    /// `b + 1` (for `b + 1 < blocks.len()`).
    holes: [[u32; 6]; MAX_LEVELS],
}

/// One regular lattice of cells (the coarse plate, or the refined rectangle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// Lower corner of the block's first cell (m).
    pub origin: [f64; 3],
    /// Cells per axis.
    pub cells: [u32; 3],
    /// Cell size per axis (m).
    pub h: [f64; 3],
    /// Index of the block's first site.
    pub first: u32,
}

/// Columns per side of a tile of the site order (see [`Block::offset`]).
pub const TILE: u32 = 32;

impl Block {
    /// Position of cell `(i, j, k)` in the block's site order: the columns (cells stacked
    /// along z) are numbered in tiles of `TILE × TILE` columns, tiles along x within a tile
    /// row, tile rows along y, and each column's cells are consecutive. So any contiguous
    /// range of sites is a compact patch of columns through the whole thickness: a
    /// distributed run's parts ([`crate::part`]) are boxes, not thin slabs, and the
    /// neighbours of a point lie close together in memory.
    #[inline]
    pub fn offset(&self, i: u32, j: u32, k: u32) -> u32 {
        let [nx, ny, nz] = self.cells;
        let (tj, jj) = (j / TILE, j % TILE);
        let (ti, ii) = (i / TILE, i % TILE);
        let hj = TILE.min(ny - tj * TILE);
        let wi = TILE.min(nx - ti * TILE);
        (tj * TILE * nx + ti * TILE * hj + jj * wi + ii) * nz + k
    }

    /// Cell coordinates of position `l` in the block's site order (inverse of
    /// [`Block::offset`]).
    #[inline]
    pub fn coords(&self, l: u32) -> [u32; 3] {
        let [nx, ny, nz] = self.cells;
        let (c, k) = (l / nz, l % nz);
        let row = TILE * nx;
        let tj = c / row;
        let r = c - tj * row;
        let hj = TILE.min(ny - tj * TILE);
        let ti = r / (TILE * hj);
        let r = r - ti * TILE * hj;
        let wi = TILE.min(nx - ti * TILE);
        [ti * TILE + r % wi, tj * TILE + r / wi, k]
    }

    /// The row-major index of cell `(i, j, k)` (x fastest): the key of the jitter hash, so
    /// jittered layouts do not depend on the site order.
    #[inline]
    fn row_major(&self, ijk: [u32; 3]) -> u32 {
        self.first + (ijk[2] * self.cells[1] + ijk[1]) * self.cells[0] + ijk[0]
    }

    fn sites(&self) -> u32 {
        self.cells[0] * self.cells[1] * self.cells[2]
    }

    fn sites64(&self) -> u64 {
        self.cells[0] as u64 * self.cells[1] as u64 * self.cells[2] as u64
    }
}

fn pos_finite(name: &'static str, v: f64) -> Result<(), SpecError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SpecError::NotPositive(name, v))
    }
}

impl Scene {
    /// Validate a spec; every failure names the field.
    pub fn new_checked(spec: SceneSpec) -> Result<Scene, SpecError> {
        let dim = spec.dim as usize;
        if spec.dim != 2 && spec.dim != 3 {
            return Err(SpecError::Dim(spec.dim));
        }
        for (i, o) in spec.origin.iter().enumerate() {
            if !o.is_finite() {
                return Err(SpecError::NotFinite(
                    ["origin[0]", "origin[1]", "origin[2]"][i],
                ));
            }
        }
        pos_finite("size[0]", spec.size[0])?;
        pos_finite("size[1]", spec.size[1])?;
        if dim == 3 {
            pos_finite("size[2] (thickness)", spec.size[2])?;
        }
        pos_finite("spacing", spec.spacing)?;
        pos_finite("end_time", spec.end_time)?;
        pos_finite("output_interval", spec.output_interval)?;
        if !(spec.dt_safety.is_finite() && spec.dt_safety > 0.0 && spec.dt_safety <= 2.0) {
            return Err(SpecError::OutOfRange("dt_safety", spec.dt_safety, 0.0, 2.0));
        }
        if !(spec.bulk_viscosity >= 0.0 && spec.bulk_viscosity <= 1.0) {
            return Err(SpecError::OutOfRange(
                "bulk_viscosity",
                spec.bulk_viscosity,
                0.0,
                1.0,
            ));
        }
        if !(spec.jitter.is_finite() && (0.0..=0.45).contains(&spec.jitter)) {
            return Err(SpecError::OutOfRange("jitter", spec.jitter, 0.0, 0.45));
        }
        if !(spec.kernel.dilation.is_finite()
            && spec.kernel.dilation >= 0.8
            && spec.kernel.dilation <= 2.0)
        {
            return Err(SpecError::OutOfRange(
                "kernel.dilation",
                spec.kernel.dilation,
                0.8,
                2.0,
            ));
        }
        spec.material.validate().map_err(SpecError::Material)?;
        let mut cells = [1u32; 3];
        let mut h = [spec.spacing; 3];
        let mut sites: u64 = 1;
        if dim == 3 && spec.layers > 100_000 {
            return Err(SpecError::OutOfRange(
                "layers",
                spec.layers as f64,
                0.0,
                1e5,
            ));
        }
        for d in 0..dim {
            let n = if d == 2 && spec.layers > 0 {
                spec.layers as f64
            } else {
                libm::round(spec.size[d] / spec.spacing)
            };
            if d < 2 && n < 4.0 {
                // (also a plate smaller than one cell, or a spacing of 1e300)
                return Err(SpecError::TooCoarse(usize::MAX));
            }
            if d == 2 && n < 1.0 {
                return Err(SpecError::NotPositive(
                    "layers (the thickness / spacing rounds to 0: coarser than the plate is thick)",
                    n,
                ));
            }
            if !(1.0..=4.0e9).contains(&n) {
                return Err(SpecError::TooMany);
            }
            cells[d] = n as u32;
            h[d] = spec.size[d] / n;
            sites = sites.saturating_mul(n as u64);
        }
        if sites > u32::MAX as u64 / 8 {
            return Err(SpecError::TooMany);
        }
        if dim == 2 {
            h[2] = 1.0; // unit thickness in plane strain
        }
        let lo = spec.origin;
        let hi = [lo[0] + spec.size[0], lo[1] + spec.size[1]];
        for (i, s) in spec.slots.iter().enumerate() {
            for p in [s.a, s.b] {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(SpecError::NotFinite("slots[].a/b"));
                }
                // The mouth may sit on the edge; allow a tolerance of one spacing outside.
                let tol = spec.spacing;
                if p[0] < lo[0] - tol
                    || p[0] > hi[0] + tol
                    || p[1] < lo[1] - tol
                    || p[1] > hi[1] + tol
                {
                    return Err(SpecError::SlotOutside(i));
                }
            }
            if !(s.width.is_finite() && s.width >= 0.0) {
                return Err(SpecError::OutOfRange(
                    "slots[].width",
                    s.width,
                    0.0,
                    f64::INFINITY,
                ));
            }
            let len = libm::hypot(s.b[0] - s.a[0], s.b[1] - s.a[1]);
            if !(len > 0.0) {
                return Err(SpecError::NotPositive("slots[] length", len));
            }
            if len < 2.0 * spec.spacing {
                return Err(SpecError::TooCoarse(i));
            }
        }
        let mut blocks = heapless::Vec::new();
        let _ = blocks.push(Block {
            origin: spec.origin,
            cells,
            h,
            first: 0,
        });
        let mut holes = [[0u32; 6]; MAX_LEVELS];
        for (li, r) in spec.refine.iter().enumerate() {
            let bad = SpecError::Refine(li);
            let fz = if dim == 3 { r.factor_z } else { 1 };
            if !(2..=8).contains(&r.factor) || !(1..=8).contains(&fz) {
                return Err(bad);
            }
            let prev = blocks[li];
            let mut idx = [0u32; 6];
            for d in 0..2 {
                if !(r.lo[d].is_finite() && r.hi[d].is_finite() && r.lo[d] < r.hi[d]) {
                    return Err(bad);
                }
                let a = libm::floor((r.lo[d] - prev.origin[d]) / prev.h[d] + 1e-9);
                let b = libm::ceil((r.hi[d] - prev.origin[d]) / prev.h[d] - 1e-9);
                if a < 0.0 || b > prev.cells[d] as f64 || b <= a {
                    return Err(bad);
                }
                idx[2 * d] = a as u32;
                idx[2 * d + 1] = b as u32;
            }
            idx[4] = 0;
            idx[5] = prev.cells[2];
            let f = r.factor;
            let too_many = |v: u64| v > u32::MAX as u64 / 8;
            let fc = [
                (idx[1] - idx[0]) as u64 * f as u64,
                (idx[3] - idx[2]) as u64 * f as u64,
                prev.cells[2] as u64 * fz as u64,
            ];
            if fc.iter().any(|&c| too_many(c)) || too_many(fc[0] * fc[1] * fc[2]) {
                return Err(SpecError::TooMany);
            }
            let fine = Block {
                origin: [
                    prev.origin[0] + idx[0] as f64 * prev.h[0],
                    prev.origin[1] + idx[2] as f64 * prev.h[1],
                    prev.origin[2],
                ],
                cells: [fc[0] as u32, fc[1] as u32, fc[2] as u32],
                h: [
                    prev.h[0] / f as f64,
                    prev.h[1] / f as f64,
                    prev.h[2] / fz as f64,
                ],
                first: prev.first + prev.sites(),
            };
            if too_many(fine.first as u64 + fine.sites64()) {
                return Err(SpecError::TooMany);
            }
            let _ = blocks.push(fine);
            holes[li] = idx;
        }
        let scene = Scene {
            spec,
            cells,
            h,
            blocks,
            holes,
        };
        for (i, b) in scene.spec.boundaries.iter().enumerate() {
            if scene.blocks.len() > 1 {
                let hl = scene.holes[0];
                let n = b.face.normal_axis();
                // every face, z faces too: a 3D level spans the whole thickness
                if n < scene.dim() {
                    let layer = if b.face.is_max() {
                        scene.cells[n] - 1
                    } else {
                        0
                    };
                    let t = b.face.tangent_axis();
                    let on_layer = hl[2 * n] <= layer && layer < hl[2 * n + 1];
                    let (lo_t, hi_t) = (
                        scene.spec.origin[t] + hl[2 * t] as f64 * scene.h[t],
                        scene.spec.origin[t] + hl[2 * t + 1] as f64 * scene.h[t],
                    );
                    if on_layer
                        && lo_t < b.range[0].max(b.range[1])
                        && b.range[0].min(b.range[1]) < hi_t
                    {
                        return Err(SpecError::RefineBoundary(i));
                    }
                }
            }
        }
        for (i, b) in scene.spec.boundaries.iter().enumerate() {
            if b.component as usize >= dim {
                return Err(SpecError::BoundaryComponent(i, b.component));
            }
            if !(b.range[0].is_finite() && b.range[1].is_finite() && b.amplitude.is_finite()) {
                return Err(SpecError::NotFinite("boundaries[].range/amplitude"));
            }
            match b.shape {
                Shape::RampHold { ramp } if !(ramp.is_finite() && ramp >= 0.0) => {
                    return Err(SpecError::OutOfRange(
                        "boundaries[].ramp",
                        ramp,
                        0.0,
                        f64::INFINITY,
                    ))
                }
                Shape::SinSquared { duration } if !(duration.is_finite() && duration > 0.0) => {
                    return Err(SpecError::NotPositive("boundaries[].duration", duration))
                }
                _ => {}
            }
            if b.hold_until.is_nan() || b.hold_until <= 0.0 {
                return Err(SpecError::NotPositive(
                    "boundaries[].hold_until",
                    b.hold_until,
                ));
            }
            let mut any = false;
            scene.for_boundary_sites(b, |_| any = true);
            if !any {
                return Err(SpecError::BoundaryEmpty(i));
            }
            for (j, c) in scene.spec.boundaries.iter().enumerate().take(i) {
                // (ranges in either order and ends included, as `for_boundary_sites` reads
                // them; the sites decide)
                let (c0, c1) = (c.range[0].min(c.range[1]), c.range[0].max(c.range[1]));
                let (b0, b1) = (b.range[0].min(b.range[1]), b.range[0].max(b.range[1]));
                if c.component == b.component && c.face == b.face && c0 <= b1 && b0 <= c1 {
                    let mut clash = false;
                    scene.for_boundary_sites(b, |s| {
                        scene.for_boundary_sites(c, |t| clash |= s == t);
                    });
                    if clash {
                        return Err(SpecError::BoundaryOverlap(j, i));
                    }
                }
            }
        }
        let dt = scene.dt();
        let steps = scene.spec.end_time / dt;
        if !(dt > 0.0 && dt.is_finite() && steps <= MAX_STEPS) {
            return Err(SpecError::Steps(steps, dt));
        }
        Ok(scene)
    }

    /// The validated spec.
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// Spatial dimension (2 or 3).
    pub fn dim(&self) -> usize {
        self.spec.dim as usize
    }

    /// Number of lattice sites (cells) over all blocks.
    pub fn sites(&self) -> u32 {
        self.blocks.iter().map(|b| b.sites()).sum()
    }

    /// The lattice blocks (the coarse plate first).
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Site of coarse cell `(i, j, k)`.
    #[inline]
    pub fn site(&self, i: u32, j: u32, k: u32) -> u32 {
        self.blocks[0].first + self.blocks[0].offset(i, j, k)
    }

    /// Block index and cell coordinates of a site.
    #[inline]
    pub fn locate(&self, s: u32) -> (usize, [u32; 3]) {
        let mut bi = self.blocks.len() - 1;
        while bi > 0 && s < self.blocks[bi].first {
            bi -= 1;
        }
        let b = &self.blocks[bi];
        (bi, b.coords(s - b.first))
    }

    /// Whether a site of block `bi` is replaced by the next finer block.
    #[inline]
    fn in_hole(&self, bi: usize, ijk: [u32; 3]) -> bool {
        if bi + 1 >= self.blocks.len() {
            return false;
        }
        let h = &self.holes[bi];
        (0..3).all(|d| ijk[d] >= h[2 * d] && ijk[d] < h[2 * d + 1])
    }

    /// Centre of the cell of site `s`.
    #[inline]
    pub fn cell_centre(&self, s: u32) -> [f64; 3] {
        let (bi, ijk) = self.locate(s);
        self.centre_at(bi, ijk)
    }

    /// Centre of cell `ijk` of block `bi`.
    #[inline]
    fn centre_at(&self, bi: usize, ijk: [u32; 3]) -> [f64; 3] {
        let b = &self.blocks[bi];
        let mut x = [0.0; 3];
        for d in 0..3 {
            x[d] = b.origin[d] + (ijk[d] as f64 + 0.5) * b.h[d];
        }
        if self.dim() == 2 {
            x[2] = 0.0;
        }
        x
    }

    /// Cell size of site `s`.
    #[inline]
    pub fn cell_size(&self, s: u32) -> [f64; 3] {
        self.blocks[self.locate(s).0].h
    }

    /// Whether the cell of block `bi` with (un-jittered) centre `c` touches the plate's outer
    /// boundary.
    fn on_outer_layer(&self, bi: usize, c: &[f64; 3]) -> bool {
        let h = self.blocks[bi].h;
        (0..self.dim()).any(|d| {
            let lo = self.spec.origin[d];
            let hi = lo + self.spec.size[d];
            c[d] - 0.5 * h[d] <= lo + 1e-9 * h[d] || c[d] + 0.5 * h[d] >= hi - 1e-9 * h[d]
        })
    }

    /// Particle position of site `s`, or `None` when a slot or the refined block removes it.
    /// Interior particles are displaced by the deterministic jitter.
    pub fn particle_at(&self, s: u32) -> Option<[f64; 3]> {
        let (bi, ijk) = self.locate(s);
        self.lattice_point(bi, ijk).filter(|x| !self.in_slot(x))
    }

    /// Jittered position of the particle of cell `ijk` of block `bi` before the slots are
    /// cut out ([`Scene::particle_at`] is this and `!in_slot`), or `None` in a block's hole.
    #[inline]
    fn lattice_point(&self, bi: usize, ijk: [u32; 3]) -> Option<[f64; 3]> {
        if self.in_hole(bi, ijk) {
            return None;
        }
        let mut x = self.centre_at(bi, ijk);
        if self.spec.jitter > 0.0 && !self.on_outer_layer(bi, &x) {
            let h = self.blocks[bi].h;
            for d in 0..self.dim() {
                let r = hash_unit(self.spec.seed, self.blocks[bi].row_major(ijk), d as u32);
                x[d] += (2.0 * r - 1.0) * self.spec.jitter * h[d];
            }
        }
        Some(x)
    }

    /// Whether a point is inside the removed material of a slot.
    pub fn in_slot(&self, x: &[f64; 3]) -> bool {
        self.spec
            .slots
            .iter()
            .any(|s| s.width > 0.0 && near_box(x, s) && dist_to_segment(x, s) < 0.5 * s.width)
    }

    /// Whether the segment from `x` to `y` crosses a cut (visibility criterion).
    #[inline]
    pub fn blocked(&self, x: &[f64; 3], y: &[f64; 3]) -> bool {
        self.spec.slots.iter().any(|s| segments_cross(x, y, s))
    }

    /// Gauss points of the cell of site `s` that lie in material: calls `f(position, weight)`
    /// in a fixed order. Weights are the 2-point Gauss weights times the cell size
    /// (unit thickness in 2D).
    pub fn for_cell_gauss(&self, s: u32, mut f: impl FnMut([f64; 3], f64)) {
        let (bi, ijk) = self.locate(s);
        if self.in_hole(bi, ijk) {
            return;
        }
        let c = self.cell_centre(s);
        let h = self.blocks[bi].h;
        let g = 0.5 / libm::sqrt(3.0);
        let dim = self.dim();
        let n = 1u32 << dim;
        let mut w = 1.0;
        for d in 0..dim {
            w *= 0.5 * h[d];
        }
        for q in 0..n {
            let mut x = c;
            for d in 0..dim {
                let sg = if (q >> d) & 1 == 0 { -1.0 } else { 1.0 };
                x[d] += sg * g * h[d];
            }
            if !self.in_slot(&x) {
                f(x, w);
            }
        }
    }

    /// Calls `f(site)` for every coarse site in the first layer of `b`'s face within its
    /// range, tangent-major, skipping sites removed by slots.
    pub fn for_boundary_sites(&self, b: &Boundary, mut f: impl FnMut(u32)) {
        let n_ax = b.face.normal_axis();
        let t_ax = b.face.tangent_axis();
        let o_ax = b.face.other_axis();
        if n_ax >= self.dim() {
            return;
        }
        let layer = if b.face.is_max() {
            self.cells[n_ax] - 1
        } else {
            0
        };
        let (lo, hi) = (b.range[0].min(b.range[1]), b.range[0].max(b.range[1]));
        // Tangent axis outer, the through axis inner: consecutive rows are neighbours along
        // the shorter axis, which keeps the boundary block's band narrow.
        for t in 0..self.cells[t_ax] {
            for k in 0..self.cells[o_ax] {
                let mut ijk = [0u32, 0, 0];
                ijk[n_ax] = layer;
                ijk[t_ax] = t;
                ijk[o_ax] = k;
                let s = self.site(ijk[0], ijk[1], ijk[2]);
                let c = self.cell_centre(s);
                if c[t_ax] >= lo && c[t_ax] <= hi && self.particle_at(s).is_some() {
                    f(s);
                }
            }
        }
    }

    /// The collocation point of the constraint of `b` at site `s` (see [`Collocation`]).
    pub fn collocation_point(&self, b: &Boundary, s: u32) -> [f64; 3] {
        let mut x = self.particle_at(s).unwrap_or([0.0; 3]);
        if self.spec.kernel.collocation == Collocation::Face {
            let n = b.face.normal_axis();
            x[n] = self.spec.origin[n]
                + if b.face.is_max() {
                    self.spec.size[n]
                } else {
                    0.0
                };
        }
        x
    }

    /// Upper bound on the half-bandwidth of boundary group `b`'s block in its row order:
    /// rows `r` and `c` can only couple when their sites are within twice the kernel reach
    /// (the projection's `C M⁻¹ Cᵀ` couples two collocation points that share a particle).
    pub fn boundary_band(&self, b: &Boundary) -> u32 {
        let o_ax = b.face.other_axis();
        let n_in = self.cells[o_ax];
        let reach = libm::ceil(4.0 * self.spec.kernel.dilation + 4.0 * self.spec.jitter) as u32 + 1;
        (reach + 1) * n_in + reach
    }

    /// Per-axis dilation of block `bi`: `dilation × max(h_x, h_y)` in-plane (an isotropic
    /// in-plane kernel) and `dilation × h_z` through the thickness.
    fn block_dilation(&self, bi: usize) -> [f64; 3] {
        let h = self.blocks[bi].h;
        let a = self.spec.kernel.dilation * h[0].max(h[1]);
        let az = if self.dim() == 3 {
            self.spec.kernel.dilation * h[2]
        } else {
            a
        };
        [a, a, az]
    }

    /// In-plane kernel dilation `a` (support radius `2a`) of the coarse particles (the largest).
    pub fn dilation(&self) -> f64 {
        self.block_dilation(0)[0]
    }

    /// Per-axis kernel dilation of the particle at site `s` (`dilation ×` its cell size).
    pub fn dilation_of(&self, s: u32) -> [f64; 3] {
        self.block_dilation(self.locate(s).0)
    }

    /// The in-plane cell size at a point (that of the finest block containing it): the length
    /// that scales the reproducing basis there.
    pub fn h_at(&self, x: &[f64; 3]) -> f64 {
        for b in self.blocks.iter().skip(1).rev() {
            let inside = (0..2)
                .all(|d| x[d] >= b.origin[d] && x[d] <= b.origin[d] + b.cells[d] as f64 * b.h[d]);
            if inside {
                return b.h[0].min(b.h[1]);
            }
        }
        self.h[0].min(self.h[1])
    }

    /// Cell index ranges of block `b` whose centres lie within `reach[d]` of `x` (per axis),
    /// or `None` when the box misses the block.
    fn cell_range(
        &self,
        b: &Block,
        x: &[f64; 3],
        reach: impl Fn(usize) -> f64,
    ) -> Option<([u32; 3], [u32; 3])> {
        let mut lo = [0u32; 3];
        let mut hi = [0u32; 3];
        for d in 0..self.dim() {
            let i0 = libm::ceil((x[d] - reach(d) - b.origin[d]) / b.h[d] - 0.5).max(0.0);
            let i1 = libm::floor((x[d] + reach(d) - b.origin[d]) / b.h[d] - 0.5)
                .min(b.cells[d] as f64 - 1.0);
            if i1 < i0 {
                return None;
            }
            lo[d] = i0 as u32;
            hi[d] = i1 as u32;
        }
        Some((lo, hi))
    }

    /// Calls `f(site, position)` for every particle whose support contains `x` and that is
    /// visible from `x`, block by block and within a block in (k, j, i) order (a fixed order,
    /// independent of the site numbering). Each block's lattice is the search grid:
    /// only the cells within that block's support radius (plus the jitter bound) are visited.
    pub fn for_neighbours(&self, x: &[f64; 3], mut f: impl FnMut(u32, [f64; 3])) {
        let dim = self.dim();
        for (bi, b) in self.blocks.iter().enumerate() {
            let a = self.block_dilation(bi);
            let r = [2.0 * a[0], 2.0 * a[1], 2.0 * a[2]];
            let Some((lo, hi)) = self.cell_range(b, x, |d| r[d] + self.spec.jitter * b.h[d]) else {
                continue;
            };
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    for i in lo[0]..=hi[0] {
                        // `particle_at`, with the support test before the slot test
                        // (the same predicates, cheapest first)
                        let Some(p) = self.lattice_point(bi, [i, j, k]) else {
                            continue;
                        };
                        let inside = (0..dim).all(|d| libm::fabs(x[d] - p[d]) < r[d]);
                        if inside && !self.in_slot(&p) && !self.blocked(x, &p) {
                            f(b.first + b.offset(i, j, k), p);
                        }
                    }
                }
            }
        }
    }

    /// Calls `f(site)` for the cells adjacent to the cell of site `s` (sharing a face, edge or
    /// corner, across blocks too), excluding `s` and cells replaced by the refined block.
    pub fn for_adjacent(&self, s: u32, mut f: impl FnMut(u32)) {
        let c = self.cell_centre(s);
        let hs = self.cell_size(s);
        for (bi, b) in self.blocks.iter().enumerate() {
            let Some((lo, hi)) = self.cell_range(b, &c, |d| 0.5 * (hs[d] + b.h[d]) * (1.0 + 1e-9))
            else {
                continue;
            };
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    for i in lo[0]..=hi[0] {
                        if self.in_hole(bi, [i, j, k]) {
                            continue;
                        }
                        let t = b.first + b.offset(i, j, k);
                        if t != s {
                            f(t);
                        }
                    }
                }
            }
        }
    }

    /// Smallest cell size in the plate (the length scale of the stable time step).
    pub fn h_min(&self) -> f64 {
        let dim = self.dim();
        self.blocks
            .iter()
            .map(|b| (0..dim).map(|d| b.h[d]).fold(f64::INFINITY, f64::min))
            .fold(f64::INFINITY, f64::min)
    }

    /// Smallest in-plane cell size (the length scale of band tracking: a 3D plate with fine
    /// through-thickness layers has no finer in-plane lattice).
    pub fn h_min_plane(&self) -> f64 {
        self.blocks
            .iter()
            .map(|b| b.h[0].min(b.h[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The time step: `dt_safety · h_min / c_d` (physics.md §8.4, §10), times
    /// `√(1 + b₁²) − b₁` with a bulk viscosity (the stable step of a damped oscillator).
    pub fn dt(&self) -> f64 {
        let dt = self.spec.dt_safety * self.h_min() / self.spec.material.dilatational_speed();
        let b = self.spec.bulk_viscosity;
        if b > 0.0 {
            dt * (libm::sqrt(1.0 + b * b) - b)
        } else {
            dt
        }
    }
}

/// Most time steps a scene may need to reach its end time (`end_time / dt`): far beyond any
/// run of this solver (the longest validation runs take ~4·10⁴ steps), so only a mistyped end
/// time, step or material (a density of 1e-300 gives `dt = 0`) meets it, and gets an error
/// instead of a run that never ends.
pub const MAX_STEPS: f64 = 1e8;

/// Deterministic hash of `(seed, site, axis)` to a number in `[0, 1)`.
pub fn hash_unit(seed: u32, s: u32, d: u32) -> f64 {
    let mut h: u64 =
        0x9E37_79B9_7F4A_7C15 ^ ((seed as u64) << 32) ^ (s as u64) ^ ((d as u64) << 56);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Whether `x` lies within the slot's width (plus a rounding slack) of the box around its
/// centre line: a cheap test that is false only where `dist_to_segment(x, s) < width / 2`
/// cannot hold. The exact distance to a segment is at least the distance to its bounding
/// box. The computed one measures from a computed closest point `a + t (b − a)`, with `t`
/// clamped to [0, 1], which can lie a few ulps *of the coordinates* outside that box (for a
/// very thin slot the computed distance can then be 0 where the exact one exceeds `width/2`).
/// The slack, `1e-9` of the coordinates' magnitudes, covers those ulps by far, so
/// [`Scene::in_slot`] keeps every bit of its answer (NaN coordinates give `false`, as the
/// distance test does; an infinite one gives an infinite slack and the distance test).
#[inline]
fn near_box(x: &[f64; 3], s: &Slot) -> bool {
    let scale = libm::fabs(x[0])
        + libm::fabs(x[1])
        + libm::fabs(s.a[0])
        + libm::fabs(s.a[1])
        + libm::fabs(s.b[0])
        + libm::fabs(s.b[1]);
    let slack = s.width + 1e-9 * scale;
    (0..2).all(|d| x[d] >= s.a[d].min(s.b[d]) - slack && x[d] <= s.a[d].max(s.b[d]) + slack)
}

fn dist_to_segment(x: &[f64; 3], s: &Slot) -> f64 {
    let (dx, dy) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
    let l2 = dx * dx + dy * dy;
    let mut t = ((x[0] - s.a[0]) * dx + (x[1] - s.a[1]) * dy) / l2;
    t = t.clamp(0.0, 1.0);
    libm::hypot(x[0] - (s.a[0] + t * dx), x[1] - (s.a[1] + t * dy))
}

/// Whether segment `p`-`q` (x-y projection) properly crosses the slot's centre line.
#[inline]
fn segments_cross(p: &[f64; 3], q: &[f64; 3], s: &Slot) -> bool {
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let (p2, q2) = ([p[0], p[1]], [q[0], q[1]]);
    let d1 = orient(s.a, s.b, p2);
    let d2 = orient(s.a, s.b, q2);
    let d3 = orient(p2, q2, s.a);
    let d4 = orient(p2, q2, s.b);
    // Strict on the cut line (points never lie on it: particles and Gauss points are
    // removed within the slot, and a zero-width crack is placed off the lattice lines);
    // inclusive at the cut ends so a point exactly level with the tip is blocked.
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 >= 0.0 && d4 <= 0.0) || (d3 <= 0.0 && d4 >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bare test of `in_slot`, without the box prefilter.
    fn bare(x: &[f64; 3], s: &Slot) -> bool {
        s.width > 0.0 && dist_to_segment(x, s) < 0.5 * s.width
    }

    fn filtered(x: &[f64; 3], s: &Slot) -> bool {
        s.width > 0.0 && near_box(x, s) && dist_to_segment(x, s) < 0.5 * s.width
    }

    /// The box prefilter of `in_slot` never changes its answer: over slots of several widths
    /// and tilts, and points scattered near and far (a quarter of them on the capsule's side
    /// edge), the filtered test equals the bare distance test.
    #[test]
    fn slot_box_prefilter_keeps_every_answer() {
        let slots = [
            Slot {
                a: [0.0, 0.05],
                b: [0.05, 0.05],
                width: 3e-4,
            },
            Slot {
                a: [0.01, -0.02],
                b: [0.03, 0.04],
                width: 1e-3,
            },
            Slot {
                a: [-0.1, 0.3],
                b: [0.2, -0.1],
                width: 1e-15,
            },
        ];
        let (mut checked, mut inside) = (0u32, 0u32);
        for s in &slots {
            let (dx, dy) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
            let l = libm::hypot(dx, dy);
            let (nx, ny) = (-dy / l, dx / l);
            for k in 0..20_000u32 {
                let (u, v) = (hash_unit(7, k, 0), hash_unit(7, k, 1));
                // along the slot (t outside [0, 1] past the ends), a few widths off it or
                // exactly half a width off it
                let t = 1.4 * u - 0.2;
                let off = if k % 4 == 0 {
                    0.5 * s.width
                } else {
                    (4.0 * v - 2.0) * s.width.max(1e-6)
                };
                let x = [s.a[0] + t * dx + off * nx, s.a[1] + t * dy + off * ny, 0.0];
                assert_eq!(bare(&x, s), filtered(&x, s), "slot {s:?}, point {x:?}");
                checked += 1;
                inside += bare(&x, s) as u32;
            }
        }
        // the cases are not all on one side
        assert!(
            inside > 1000 && checked - inside > 1000,
            "{inside} of {checked}"
        );
        assert!(!near_box(&[0.5, 0.5, 0.0], &slots[0]));
        assert!(!near_box(&[f64::NAN, 0.05, 0.0], &slots[0]));
    }

    /// At a thin slot's end cap the computed closest point `a + 1 · (b − a)` is not `b`: a
    /// point there computes distance 0 although it lies outside the capsule's exact box (the
    /// case a review found). Only the rounding slack keeps it in the slot, as the bare test
    /// has it; the end caps are probed ulp by ulp.
    #[test]
    fn slot_box_prefilter_covers_the_end_caps_rounding() {
        let s = Slot {
            a: [0.09212216515015587, 0.09343785131134136],
            b: [0.7226371791859648, 0.7311584743906187],
            width: 4.5378437089743215e-18,
        };
        let x = [0.7226371791859647, 0.7311584743906188, 0.0];
        assert!(bare(&x, &s), "the computed distance is 0");
        assert!(
            x[1] > s.b[1] + 0.5 * s.width,
            "outside the capsule's exact box"
        );
        assert!(filtered(&x, &s));
        // end caps: the computed far end and the near end, ± a few ulps, for slots thinner
        // than an ulp of their coordinates and with ends of different magnitudes
        let ulp_step = |v: f64, k: i64| f64::from_bits((v.to_bits() as i64 + k) as u64);
        let mut hits = 0u32;
        for (i, a0) in [1e-3f64, 0.09212216515015587, 3.7, 250.0]
            .iter()
            .enumerate()
        {
            for (j, b0) in [0.7226371791859648f64, 12.5, 1e4].iter().enumerate() {
                let a = [*a0, 0.5 * a0 + 0.013 * i as f64];
                let b = [*b0, 1.01 * b0 + 0.07 * j as f64];
                for w in [1e-20, 1e-18, 1e-16] {
                    let s = Slot { a, b, width: w };
                    let far = [a[0] + (b[0] - a[0]), a[1] + (b[1] - a[1])];
                    for end in [far, b, a] {
                        for kx in -3..=3 {
                            for ky in -3..=3 {
                                let x = [ulp_step(end[0], kx), ulp_step(end[1], ky), 0.0];
                                assert_eq!(bare(&x, &s), filtered(&x, &s), "{s:?} {x:?}");
                                hits += bare(&x, &s) as u32;
                            }
                        }
                    }
                }
            }
        }
        assert!(hits > 0);
    }
}
