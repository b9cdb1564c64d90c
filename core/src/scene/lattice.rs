//! Queries on the validated lattice: where a site's cell and particle are, its Gauss points,
//! the boundary groups' sites and collocation points, the kernel dilation and the cell size
//! at a point, and the neighbour and adjacency searches.

use super::{Block, Boundary, Collocation, Scene};

impl Scene {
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

    /// Whether a site of block `bi` holds no cell: it is replaced by the next finer block, or
    /// (a disc level) its parent cell lies outside the disc. Both tests read the same parent
    /// cell centre ([`Scene::centre_at`] of the coarser block), so a parent cell is either
    /// refined or kept, never both nor neither.
    #[inline]
    fn in_hole(&self, bi: usize, ijk: [u32; 3]) -> bool {
        if let Some(dc) = self.blocks[bi].disc {
            if !dc.contains(&self.parent_centre(bi, ijk)) {
                return true;
            }
        }
        if bi + 1 >= self.blocks.len() {
            return false;
        }
        let h = &self.holes[bi];
        (0..3).all(|d| ijk[d] >= h[2 * d] && ijk[d] < h[2 * d + 1])
            && self.blocks[bi + 1]
                .disc
                .is_none_or(|dc| dc.contains(&self.centre_at(bi, ijk)))
    }

    /// Centre of the cell of block `bi - 1` that cell `ijk` of block `bi` refines.
    #[inline]
    fn parent_centre(&self, bi: usize, ijk: [u32; 3]) -> [f64; 3] {
        let f = self.blocks[bi].factor;
        let h = &self.holes[bi - 1];
        self.centre_at(bi - 1, [h[0] + ijk[0] / f, h[2] + ijk[1] / f, 0])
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

    /// Where the cell of site `s` sits in the regularised band's averages: its centre, or
    /// with an averaging cell `H` ([`Material::band_cell`]) the centre of its box of side `H`
    /// on each in-plane axis along which the cell is smaller than `H`, from its block's corner.
    ///
    /// [`Material::band_cell`]: crate::Material::band_cell
    #[inline]
    pub fn averaging_centre(&self, s: u32) -> [f64; 3] {
        let (bi, ijk) = self.locate(s);
        self.averaging_centre_at(bi, &self.centre_at(bi, ijk))
    }

    /// [`Scene::averaging_centre`] of the cell of block `bi` with centre `c`: along an axis
    /// where the block's cells are smaller than `H`, `o + (⌊(c − o)/H⌋ + ½) H` from the block's
    /// corner `o`. `c − o = (k + ½) h` with `H/h` a whole number `f` (the scene checks it), so
    /// the quotient lies at least `1/(2f)` from a whole number and the floor is exact. With
    /// `H = 0` (or a cell at least `H` wide) it is `c`, to the bit.
    #[inline]
    pub(crate) fn averaging_centre_at(&self, bi: usize, c: &[f64; 3]) -> [f64; 3] {
        let hb = self.spec.material.band_cell;
        let mut a = *c;
        if hb > 0.0 {
            let b = &self.blocks[bi];
            for d in 0..self.dim().min(2) {
                if boxed(b.h[d], hb) {
                    let k = libm::floor((c[d] - b.origin[d]) / hb);
                    a[d] = b.origin[d] + (k + 0.5) * hb;
                }
            }
        }
        a
    }

    /// Calls `f(block, site, centre, averaging centre)` for every cell whose averaging centre
    /// ([`Scene::averaging_centre`]) lies strictly within `r` of `a`, in the order of
    /// [`Scene::for_cells_within_of`]. Without an averaging cell it is that search (the
    /// averaging centre is the centre); with one, that search over `r + 2H` (a centre lies
    /// within `H/√2` of its averaging centre), kept to the averaging distance.
    pub(crate) fn for_averaging_within_of(
        &self,
        a: &[f64; 3],
        r: f64,
        mut f: impl FnMut(usize, u32, [f64; 3], [f64; 3]),
    ) {
        let hb = self.spec.material.band_cell;
        if hb == 0.0 {
            return self.for_cells_within_of(a, r, |bi, t, ct| f(bi, t, ct, ct));
        }
        let dim = self.dim();
        self.for_cells_within_of(a, r + 2.0 * hb, |bi, t, ct| {
            let at = self.averaging_centre_at(bi, &ct);
            let mut r2 = 0.0;
            for d in 0..dim {
                r2 += (at[d] - a[d]) * (at[d] - a[d]);
            }
            if r2 < r * r {
                f(bi, t, ct, at);
            }
        });
    }

    /// With an averaging cell `H` ([`Material::band_cell`]): every block whose cells are
    /// smaller than `H` along an in-plane axis has `H` a whole multiple (at least 2) of its
    /// cell size there, so a box of side `H` holds whole cells. The boxes are each block's
    /// own, from its corner: where a block's extent is not a multiple of `H` its last boxes
    /// are partial, and the boxes of two blocks need not line up (they do when `H` is the
    /// parent level's cell size, whose lattice a level's corner lies on).
    ///
    /// [`Material::band_cell`]: crate::Material::band_cell
    pub(super) fn check_band_cell(&self) -> Result<(), super::SpecError> {
        let hb = self.spec.material.band_cell;
        if hb == 0.0 {
            return Ok(());
        }
        for b in self.blocks.iter() {
            for d in 0..self.dim().min(2) {
                // (one narrower than H must fit whole at least twice)
                if boxed(b.h[d], hb) {
                    let f = hb / b.h[d];
                    if libm::round(f) < 2.0 || libm::fabs(f - libm::round(f)) > 1e-6 * f {
                        return Err(super::SpecError::Material("band_cell"));
                    }
                }
            }
        }
        Ok(())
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

    /// Gauss points of the cell of site `s` that lie in material: calls `f(position, weight)`
    /// in a fixed order. Weights are the 2-point Gauss weights times the cell size
    /// (unit thickness in 2D).
    pub fn for_cell_gauss(&self, s: u32, f: impl FnMut([f64; 3], f64)) {
        let (bi, ijk) = self.locate(s);
        if self.in_hole(bi, ijk) {
            return;
        }
        self.for_gauss_at(bi, &self.centre_at(bi, ijk), f);
    }

    /// [`Scene::for_cell_gauss`] of the cell of block `bi` with centre `c` (not in its
    /// block's hole).
    #[inline]
    fn for_gauss_at(&self, bi: usize, c: &[f64; 3], mut f: impl FnMut([f64; 3], f64)) {
        let c = *c;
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
        for (bi, b) in self.blocks.iter().enumerate().skip(1).rev() {
            let inside = (0..2)
                .all(|d| x[d] >= b.origin[d] && x[d] <= b.origin[d] + b.cells[d] as f64 * b.h[d]);
            // a disc level: the parent cell of x must be one it refines
            let in_disc = || {
                let Some(dc) = b.disc else { return true };
                let p = &self.blocks[bi - 1];
                let mut ij = [0u32; 3];
                for d in 0..2 {
                    let i = libm::floor((x[d] - p.origin[d]) / p.h[d]).max(0.0);
                    ij[d] = (i as u32).min(p.cells[d] - 1);
                }
                dc.contains(&self.centre_at(bi - 1, ij))
            };
            if inside && in_disc() {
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

    /// Whether the cell of site `s` holds a Gauss point ([`Scene::for_cell_gauss`] calls its
    /// `f` at least once): it is not in a block's hole and not wholly inside a slot.
    pub fn has_gauss(&self, s: u32) -> bool {
        let mut any = false;
        self.for_cell_gauss(s, |_, _| any = true);
        any
    }

    /// Calls `f(site, centre)` for every cell (of any block, not replaced by a finer block)
    /// whose centre lies strictly within distance `r` of `x`, block by block and within a
    /// block in (k, j, i) order. It does not test for Gauss points or visibility (the
    /// averages' search, `Scene::for_averaging_within_of`, is built on it).
    pub fn for_cells_within(&self, x: &[f64; 3], r: f64, mut f: impl FnMut(u32, [f64; 3])) {
        self.for_cells_within_of(x, r, |_, t, c| f(t, c));
    }

    /// [`Scene::has_gauss`] of the cell of block `bi` with centre `c` (a cell
    /// [`Scene::for_cells_within_of`] gives), without locating its site again.
    #[inline]
    pub(crate) fn has_gauss_at(&self, bi: usize, c: &[f64; 3]) -> bool {
        let mut any = false;
        self.for_gauss_at(bi, c, |_, _| any = true);
        any
    }

    /// [`Scene::for_cells_within`] with each cell's block index: `f(block, site, centre)`.
    pub(crate) fn for_cells_within_of(
        &self,
        x: &[f64; 3],
        r: f64,
        mut f: impl FnMut(usize, u32, [f64; 3]),
    ) {
        let dim = self.dim();
        // (the box a rounding wider, so that the distance test alone decides: a cell at
        // `r` on the lattice's own spacing is in or out by its computed distance)
        self.for_cells_in_boxes(
            x,
            |_, _| r * (1.0 + 1e-9),
            |bi, t, c| {
                let mut r2 = 0.0;
                for d in 0..dim {
                    r2 += (c[d] - x[d]) * (c[d] - x[d]);
                }
                if r2 < r * r {
                    f(bi, t, c);
                }
            },
        );
    }

    /// Calls `f(site)` for the cells adjacent to the cell of site `s` (sharing a face, edge or
    /// corner, across blocks too), excluding `s` and cells replaced by the refined block.
    pub fn for_adjacent(&self, s: u32, mut f: impl FnMut(u32)) {
        let c = self.cell_centre(s);
        let hs = self.cell_size(s);
        self.for_cells_in_boxes(
            &c,
            |b, d| 0.5 * (hs[d] + b.h[d]) * (1.0 + 1e-9),
            |_, t, _| {
                if t != s {
                    f(t);
                }
            },
        );
    }

    /// Calls `f(block, site, centre)` for every cell of every block (not in its hole) in the
    /// box about `x` of half-width `half(block, axis)` (`cell_range`), block by block and
    /// within a block in (k, j, i) order.
    fn for_cells_in_boxes(
        &self,
        x: &[f64; 3],
        half: impl Fn(&Block, usize) -> f64,
        mut f: impl FnMut(usize, u32, [f64; 3]),
    ) {
        for (bi, b) in self.blocks.iter().enumerate() {
            let Some((lo, hi)) = self.cell_range(b, x, |d| half(b, d)) else {
                continue;
            };
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    for i in lo[0]..=hi[0] {
                        if !self.in_hole(bi, [i, j, k]) {
                            f(
                                bi,
                                b.first + b.offset(i, j, k),
                                self.centre_at(bi, [i, j, k]),
                            );
                        }
                    }
                }
            }
        }
    }
}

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

/// Whether a cell of size `h` lies in boxes of the averaging cell `hb` > 0 along an axis (it
/// is narrower than `hb`; one within 1e-9 of `hb` is `hb` wide and averages at its centre): the
/// one test [`Scene::averaging_centre_at`] and the scene's check of `hb` share.
#[inline]
fn boxed(h: f64, hb: f64) -> bool {
    h < hb * (1.0 - 1e-9)
}
