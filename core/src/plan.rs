//! How much storage a scene needs, computed before anything is built.
//!
//! [`Plan::new`] streams over the lattice (no storage): it counts particles, Gauss points,
//! the exact neighbour-table width and entry counts, and the boundary-condition blocks.
//! The caller then provides two word arenas of [`Plan::f64_words`] and [`Plan::u32_words`];
//! [`crate::Sim::new`] carves them into the solver's arrays.

use crate::error::BuildError;
use crate::part::{self, Part, Share};
use crate::scene::{Scene, MAX_BOUNDARIES};

/// Sizes of everything the solver stores for one scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// 2 or 3.
    pub dim: u32,
    /// Lattice sites.
    pub sites: u32,
    /// Particles.
    pub particles: u32,
    /// Gauss (quadrature) points.
    pub qpoints: u32,
    /// Background cells holding at least one Gauss point.
    pub cells: u32,
    /// The most particles any Gauss point sees (the tables are CSR: no padding to it).
    pub width: u32,
    /// Total (Gauss point, particle) pairs: the entries of the particle-to-point gather lists.
    pub pairs: u64,
    /// Particles constrained by each boundary group.
    pub bc_rows: [u32; MAX_BOUNDARIES],
    /// Neighbour entries of all constrained particles (the rows of `Φ_J(X_I)`).
    pub bc_entries: u32,
    /// Half-bandwidth bound of each boundary block.
    pub bc_band: [u32; MAX_BOUNDARIES],
    /// Entries of the banded boundary blocks, `Σ rows · (2 band + 1)`.
    pub bc_dense: u64,
    /// Whether the backstress is stored.
    pub backstress: bool,
    /// Nodes of the projectile's rod (0 without one).
    pub rod_nodes: u32,
    /// Collocation rows of the projectile's contact face (0 without one).
    pub contact_rows: u32,
    /// Whether the points step at their own rates ([`TimeStepping::Multi`] on a plate with
    /// more than one step ratio): each stores its step ratio and the in-plane displacement
    /// gradient it last saw.
    ///
    /// [`TimeStepping::Multi`]: crate::scene::TimeStepping::Multi
    pub multi_rate: bool,
    /// Cells of the regularised band's averages (those with a Gauss point; 0 when the
    /// material's `band_length` is 0). A part keeps, besides the cells it computes, every
    /// cell within two lists of them, whose sums its owner sends each step.
    pub nl_cells: u32,
    /// (cell, cell) pairs of the averages: centres closer than `band_length`, visible.
    pub nl_pairs: u64,
    /// What this part owns ([`Part::WHOLE`] for a single-process run). `particles`,
    /// `qpoints`, `cells`, `width` and `pairs` above count the part's own and halo entries.
    pub share: Share,
}

/// `f64` words per cell of the regularised band's averages: the centre (3), the sums over
/// its points (8, see `sim/nonlocal.rs`), the averages (4: `T̃`, `ε̃`, `ε̃̇`, `σ̃₁`).
pub const NL_CELL_F64: usize = 15;

/// The cells and pairs of the regularised band's averages (`(0, 0)` when the material's
/// `band_length` is 0, or the material is elastic): every cell with a Gauss point, paired with every such cell (itself
/// included) whose averaging centre ([`Scene::averaging_centre`]: the centre without an
/// averaging cell) lies closer than `ℓ` to its own and is visible from it (the segment between
/// the averaging centres crosses no cut). The set-up (`sim/nonlocal.rs`) builds the same lists.
pub fn nonlocal_counts(scene: &Scene) -> (u32, u64) {
    nonlocal_counts_of(scene, |_| true)
}

/// The band's averages on, for this scene's material.
pub(crate) fn nonlocal_enabled(scene: &Scene) -> bool {
    let m = &scene.spec().material;
    // (an elastic material has no softening to average)
    m.band_length > 0.0 && m.model != crate::material::Model::Elastic
}

/// [`nonlocal_counts`] over the cells with Gauss points whose site `kept` holds (a part's:
/// see [`part::mark_nonlocal`]): their lists run over the kept cells only.
pub(crate) fn nonlocal_counts_of(scene: &Scene, kept: impl Fn(u32) -> bool) -> (u32, u64) {
    if !nonlocal_enabled(scene) {
        return (0, 0);
    }
    let ell = scene.spec().material.band_length;
    let (mut cells, mut pairs) = (0u32, 0u64);
    for s in 0..scene.sites() {
        if !kept(s) || !scene.has_gauss(s) {
            continue;
        }
        cells += 1;
        let c = scene.averaging_centre(s);
        // The relation is symmetric (the distance, the Gauss-point and kept tests are the
        // cells' own, `nonlocal_blocked` is taken in site order), so each pair (s, t > s)
        // counts for both lists and the other half is not tested.
        scene.for_averaging_within_of(&c, ell, |bi, t, ct, at| {
            if t >= s
                && kept(t)
                && scene.has_gauss_at(bi, &ct)
                && !nonlocal_blocked(scene, s, &c, t, &at)
            {
                pairs += if t == s { 1 } else { 2 };
            }
        });
    }
    (cells, pairs)
}

/// Whether a cut hides cell `t` (averaging centre `ct`) from cell `s` (averaging centre `c`)
/// in the averages:
/// [`Scene::blocked`] of the segment taken from the lower site to the higher, so that the
/// relation is symmetric to the bit (the lists are, which the set-up's skip relies on).
pub fn nonlocal_blocked(scene: &Scene, s: u32, c: &[f64; 3], t: u32, ct: &[f64; 3]) -> bool {
    if s <= t {
        scene.blocked(c, ct)
    } else {
        scene.blocked(ct, c)
    }
}

impl Plan {
    /// Count what `scene` needs (the whole scene in one process).
    pub fn new(scene: &Scene) -> Plan {
        let sites = scene.sites();
        let mut particles = 0u32;
        for s in 0..sites {
            if scene.particle_at(s).is_some() {
                particles += 1;
            }
        }
        let (mut qpoints, mut cells, mut width, mut pairs) = (0u32, 0u32, 0u32, 0u64);
        for s in 0..sites {
            let mut any = false;
            scene.for_cell_gauss(s, |x, _| {
                any = true;
                qpoints += 1;
                let mut n = 0u32;
                scene.for_neighbours(&x, |_, _| n += 1);
                width = width.max(n);
                pairs += n as u64;
            });
            if any {
                cells += 1;
            }
        }
        let share = part::share_unchecked(scene, Part::WHOLE);
        let mut plan = Self::with_counts(scene, share, particles, qpoints, cells, width, pairs);
        (plan.nl_cells, plan.nl_pairs) = nonlocal_counts(scene);
        plan
    }

    /// Count what part `part` of `scene` needs: its own particles and Gauss points plus its
    /// halo ([`crate::part`]). `scratch` holds at least `2 · scene.sites()` words (the host
    /// lends it for the count; it is not kept). `Part::WHOLE` gives [`Plan::new`].
    pub fn new_part(scene: &Scene, part: Part, scratch: &mut [u32]) -> Result<Plan, BuildError> {
        let sh = part::share(scene, part)?;
        if part.ranks == 1 {
            return Ok(Plan::new(scene));
        }
        let sites = scene.sites() as usize;
        if scratch.len() < 2 * sites {
            return Err(BuildError::Scratch {
                needed: 2 * sites as u64,
            });
        }
        let (gid, flags) = scratch[..2 * sites].split_at_mut(sites);
        let c = part::mark(scene, &sh, gid, flags);
        let mut plan =
            Self::with_counts(scene, sh, c.particles, c.qpoints, c.cells, c.width, c.pairs);
        if nonlocal_enabled(scene) {
            part::mark_nonlocal(scene, flags, scene.spec().material.band_length);
            let kept = |s: u32| flags[s as usize] & part::NL_KEPT != 0;
            (plan.nl_cells, plan.nl_pairs) = nonlocal_counts_of(scene, kept);
        }
        Ok(plan)
    }

    fn with_counts(
        scene: &Scene,
        share: Share,
        particles: u32,
        qpoints: u32,
        cells: u32,
        width: u32,
        pairs: u64,
    ) -> Plan {
        let dim = scene.dim();
        let sites = scene.sites();
        let mut bc_rows = [0u32; MAX_BOUNDARIES];
        let mut bc_entries = 0u32;
        let mut bc_dense = 0u64;
        let mut bc_band = [0u32; MAX_BOUNDARIES];
        for (g, b) in scene.spec().boundaries.iter().enumerate() {
            let mut rows = 0u32;
            scene.for_boundary_sites(b, |s| {
                rows += 1;
                let x = scene.collocation_point(b, s);
                scene.for_neighbours(&x, |_, _| bc_entries += 1);
            });
            bc_rows[g] = rows;
            let band = scene.boundary_band(b).min(rows.saturating_sub(1));
            bc_band[g] = band;
            bc_dense += rows as u64 * (2 * band as u64 + 1);
        }
        let width = width.max(1);
        let rod_nodes = scene.rod().map_or(0, |r| r.nodes() as u32);
        let contact_rows = scene.contact_group().map_or(0, |g| bc_rows[g]);
        Plan {
            dim: dim as u32,
            sites,
            particles,
            qpoints,
            cells,
            width,
            pairs,
            bc_rows,
            bc_entries,
            bc_band,
            bc_dense,
            backstress: scene.spec().material.backstress != 0.0,
            rod_nodes,
            contact_rows,
            // (a plate of one spacing steps every point every step either way: it keeps the
            // single-rate arrays and bits)
            multi_rate: scene.max_step_ratio() > 1,
            nl_cells: 0,
            nl_pairs: 0,
            share,
        }
    }

    /// Whether the part stores its local-to-global index maps (only split scenes do).
    pub fn has_maps(&self) -> bool {
        self.share.part.ranks > 1
    }

    /// Total constrained particles over all groups.
    pub fn bc_total(&self) -> u32 {
        self.bc_rows.iter().sum()
    }

    /// Largest boundary group.
    pub fn bc_max(&self) -> u32 {
        self.bc_rows.iter().copied().max().unwrap_or(0)
    }

    /// Whether the force gather reads its own, gather-ordered copy of the gradients (3D)
    /// rather than the point-major table through a slot index (2D). In 3D the slot reads
    /// touch one cache line per pair of a 70 MB table (45 neighbours × 8 points per particle)
    /// and were 46 % of the force gather's samples; the copy streams it instead (3D plane
    /// wave at 1 mm: 0.15 → 0.18 M particle-steps/s on one core, for 7 kB more per particle).
    /// In 2D the copy measured no faster (1.68 → 1.53 M/s at 0.25 mm, within this machine's
    /// ±10 %) for 30 % more bytes, so 2D keeps the slots (docs/benchmarks.md).
    pub fn gather_copy(&self) -> bool {
        self.dim == 3
    }

    /// `f64` words of state and tables.
    pub fn f64_words(&self) -> usize {
        let n = self.particles as usize;
        let q = self.qpoints as usize;
        let d = self.dim as usize;
        let per_particle = 3 + 2 + 4 * d; // x0, mass, constraint scratch, d, v, a, summed forces
        let per_qp = 3 + 1 + 6 + 4 + 1 + d * d + 1 + if self.backstress { 6 } else { 0 };
        n * per_particle
            + q * per_qp
            + d * self.pairs as usize // gradients
            + if self.gather_copy() { d * self.pairs as usize } else { 0 } // grad_p
            + self.bc_entries as usize
            + self.bc_dense as usize
            + self.bc_max() as usize
            + 2 * self.rod_nodes as usize // rod displacements and velocities
            + self.contact_rows as usize // the contact face's S⁻¹ 1
            + if self.multi_rate { d * d * q } else { 0 } // the last displacement gradients
            + self.nonlocal_f64_words()
    }

    /// `f64` words of the regularised band's averages: each cell's centre, sums and values.
    fn nonlocal_f64_words(&self) -> usize {
        NL_CELL_F64 * self.nl_cells as usize
    }

    /// `u32` words of the regularised band's averages: each point's cell, the cells' points
    /// and lists (offsets), the lists, each cell's two marks, and in a part each cell's site;
    /// 0 without the band.
    fn nonlocal_u32_words(&self) -> usize {
        if self.nl_cells == 0 {
            return 0;
        }
        let nc = self.nl_cells as usize;
        self.qpoints as usize
            + 2 * (nc + 1)
            + self.nl_pairs as usize
            + 2 * nc
            + self.nonlocal_site_words()
    }

    /// `u32` words of a part's cell sites (for its cell halo; 0 in one process).
    pub(crate) fn nonlocal_site_words(&self) -> usize {
        if self.has_maps() {
            self.nl_cells as usize
        } else {
            0
        }
    }

    /// Bytes of the regularised band's averages (part of [`Plan::bytes`]).
    pub fn nonlocal_bytes(&self) -> usize {
        8 * self.nonlocal_f64_words() + 4 * self.nonlocal_u32_words()
    }

    /// `u32` words of indices and flags.
    pub fn u32_words(&self) -> usize {
        let n = self.particles as usize;
        let q = self.qpoints as usize;
        let bt = self.bc_total() as usize;
        3 * self.sites as usize
            + n
            + 3 * q // qp_cell, phase, and one more for the offsets below
            + 1
            + 2 * self.pairs as usize // nbr, pair_q
            + (n + 1)
            + if self.gather_copy() { 0 } else { self.pairs as usize } // p2q
            + if self.has_maps() { 0 } else { n } // f_slot
            + bt
            + self.bc_entries as usize
            + (bt + 1)
            + if self.has_maps() { n + q } else { 0 }
            + n // still
            + if self.multi_rate { q } else { 0 } // step ratios
            + self.nonlocal_u32_words()
    }

    /// Total bytes of the two arenas.
    pub fn bytes(&self) -> usize {
        8 * self.f64_words() + 4 * self.u32_words()
    }
}
