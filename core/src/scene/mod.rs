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
//!
//! The spec types are in `spec.rs`, the lattice queries in `lattice.rs` and the slot
//! geometry in `slots.rs`; this file holds the validation and the lattice's blocks.

mod lattice;
mod slots;
mod spec;

use crate::projectile::Rod;
pub use lattice::hash_unit;
pub use spec::{
    After, Boundary, Collocation, Disc, Enforcement, Face, KernelParams, Refine, SceneSpec, Shape,
    Slot, SpecError, TimeStepping, MAX_BOUNDARIES, MAX_LEVELS, MAX_SLOTS,
};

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
    /// A disc level's disc: only the cells whose parent cell's centre lies within it exist.
    pub disc: Option<Disc>,
    /// In-plane refinement factor over the previous block (1 for the coarse block).
    pub factor: u32,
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
        let (blocks, holes) = levels(&spec, dim, cells, h)?;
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
        scene.check_projectile()?;
        scene.check_band_cell()?;
        Ok(scene)
    }

    /// The validated spec.
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// The projectile's fields, its one contact face, and the rod's length against the step.
    fn check_projectile(&self) -> Result<(), SpecError> {
        let contacts = self
            .spec
            .boundaries
            .iter()
            .filter(|b| b.shape == Shape::Contact)
            .count();
        let Some(p) = self.spec.projectile else {
            return if contacts == 0 {
                Ok(())
            } else {
                Err(SpecError::Contact(contacts))
            };
        };
        let g = self.contact_group().ok_or(SpecError::Contact(contacts))?;
        let b = self.spec.boundaries[g];
        if contacts != 1 || b.component as usize != b.face.normal_axis() {
            return Err(SpecError::Contact(contacts));
        }
        if self.spec.kernel.enforcement != Enforcement::Projection {
            return Err(SpecError::ContactEnforcement);
        }
        for (name, v) in [
            ("projectile.length", p.length),
            ("projectile.diameter", p.diameter),
            ("projectile.density", p.density),
            ("projectile.young", p.young),
            (
                "size[2] (the plate thickness, for the contact area)",
                self.spec.size[2],
            ),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SpecError::NotPositive(name, v));
            }
        }
        if !p.velocity.is_finite() {
            return Err(SpecError::NotFinite("projectile.velocity"));
        }
        if p.elements(self.dt()).is_none() {
            let min = crate::projectile::MIN_ELEMENTS as f64 * p.bar_speed() * self.dt();
            return Err(SpecError::ProjectileShort(p.length, min));
        }
        Ok(())
    }

    /// Index of the boundary group of shape [`Shape::Contact`] (the first), if any.
    pub fn contact_group(&self) -> Option<usize> {
        self.spec
            .boundaries
            .iter()
            .position(|b| b.shape == Shape::Contact)
    }

    /// The projectile's rod for this scene's step, with its modelled area: the rod's cross
    /// section in 3D, that per unit of the plate's thickness `size[2]` in 2D (the 2D plate
    /// is a slice of unit thickness of a plate `size[2]` thick). `None` without a projectile.
    pub fn rod(&self) -> Option<Rod> {
        let p = self.spec.projectile?;
        let b = self.spec.boundaries[self.contact_group()?];
        let area = if self.dim() == 3 {
            p.area()
        } else {
            p.area() / self.spec.size[2]
        };
        let sign = if b.face.is_max() { -1.0 } else { 1.0 };
        Rod::new(&p, self.dt(), area, sign)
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

    /// Step ratio of the particles of block `b` under [`TimeStepping::Multi`]: the largest
    /// power of two at most `h_b / h_min`, with `h_b` the block's smallest cell size over the
    /// axes [`Scene::h_min`] takes (so `r Δt` is the single-rate step of a plate of the block's
    /// spacing); 1 for every block under [`TimeStepping::Single`].
    pub fn step_ratio(&self, b: usize) -> u32 {
        if self.spec.time_stepping == TimeStepping::Single {
            return 1;
        }
        let dim = self.dim();
        let blk = &self.blocks[b];
        let hb = (0..dim).map(|d| blk.h[d]).fold(f64::INFINITY, f64::min);
        // (the ratios of nested levels are products of integer factors: the margin keeps an
        // exact 4 from rounding to 3.999…)
        let ratio = hb / self.h_min() * (1.0 + 1e-9);
        let mut r = 1u32;
        while r < (1 << 20) && (2 * r) as f64 <= ratio {
            r *= 2;
        }
        r
    }

    /// The largest [`Scene::step_ratio`] of the blocks (1 under single-rate stepping).
    pub fn max_step_ratio(&self) -> u32 {
        (0..self.blocks.len())
            .map(|b| self.step_ratio(b))
            .max()
            .unwrap_or(1)
    }

    /// The time step: `dt_safety · h_min / c_d` (docs/model.md#time-integration), times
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

/// The lattice blocks of `spec` (the coarse plate of `cells` cells of size `h`, then each
/// `[[refine]]` level nested in the one before) and, per block but the last, the cell range
/// the next one replaces: the refinement levels checked (factors, bounds, disc radii, sizes).
type Levels = (
    heapless::Vec<Block, { MAX_LEVELS + 1 }>,
    [[u32; 6]; MAX_LEVELS],
);

fn levels(spec: &SceneSpec, dim: usize, cells: [u32; 3], h: [f64; 3]) -> Result<Levels, SpecError> {
    let mut blocks = heapless::Vec::new();
    let _ = blocks.push(Block {
        origin: spec.origin,
        cells,
        h,
        first: 0,
        disc: None,
        factor: 1,
    });
    let mut holes = [[0u32; 6]; MAX_LEVELS];
    for (li, r) in spec.refine.iter().enumerate() {
        let bad = SpecError::Refine(li);
        let fz = if dim == 3 { r.factor_z } else { 1 };
        if !(2..=8).contains(&r.factor) || !(1..=8).contains(&fz) {
            return Err(bad);
        }
        let prev = blocks[li];
        // a disc's rectangle is its bounding square
        let (lo, hi) = match r.disc {
            Some(dc) => {
                let finite = dc.centre[0].is_finite() && dc.centre[1].is_finite();
                if !(dc.radius > 0.0 && dc.radius.is_finite() && finite) {
                    return Err(bad);
                }
                (
                    [dc.centre[0] - dc.radius, dc.centre[1] - dc.radius],
                    [dc.centre[0] + dc.radius, dc.centre[1] + dc.radius],
                )
            }
            None => (r.lo, r.hi),
        };
        let mut idx = [0u32; 6];
        for d in 0..2 {
            if !(lo[d].is_finite() && hi[d].is_finite() && lo[d] < hi[d]) {
                return Err(bad);
            }
            let a = libm::floor((lo[d] - prev.origin[d]) / prev.h[d] + 1e-9);
            let b = libm::ceil((hi[d] - prev.origin[d]) / prev.h[d] - 1e-9);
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
            disc: r.disc,
            factor: f,
        };
        if too_many(fine.first as u64 + fine.sites64()) {
            return Err(SpecError::TooMany);
        }
        let _ = blocks.push(fine);
        holes[li] = idx;
    }
    Ok((blocks, holes))
}
