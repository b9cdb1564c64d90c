//! Splitting a scene between processes (distributed runs): which particles and Gauss points
//! a part owns, and which others it keeps as a halo.
//!
//! Ownership is in whole **blocks** of [`BLOCK`] consecutive particles (in site order), fixed
//! by the scene alone: rank `r` of `R` owns blocks `⌊r B/R⌋ .. ⌊(r+1) B/R⌋`, and the Gauss
//! points of the cells whose site lies in its particles' site range (whole cells). The energy
//! is summed per block ([`crate::Sim::energy_parts`]: the block's particles, and the points of
//! the cells in its site range) and the blocks' sums are added in block order, so a split
//! run's energy has the single-process bits for any number of parts, up to one part per block.
//!
//! A part computes, besides its own points, the whole cells of every Gauss point in the
//! support of an owned particle (the **halo points**, updated redundantly from the same
//! inputs, hence with the same bits as on their owner), and keeps as **ghosts** every other
//! particle those points see plus every particle of the boundary groups and their
//! collocation neighbours (the velocity constraints are solved identically by every part).
//! Each step, the owners send their ghosts' accelerations; each part then kicks and drifts
//! its ghosts itself, with the same arithmetic as the owner.

use crate::error::BuildError;

use crate::scene::Scene;

/// Rank `rank` of `ranks` parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    /// This part, `0..ranks`.
    pub rank: u32,
    /// Number of parts (≥ 1).
    pub ranks: u32,
}

impl Part {
    /// The whole scene in one process.
    pub const WHOLE: Part = Part { rank: 0, ranks: 1 };
}

/// What one part owns, in global indices (half-open ranges).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Share {
    /// The part.
    pub part: Part,
    /// Particles of the whole scene.
    pub global_particles: u32,
    /// Gauss points of the whole scene.
    pub global_qpoints: u32,
    /// Owned particles.
    pub particles: (u32, u32),
    /// Owned Gauss points (whole cells).
    pub qpoints: (u32, u32),
    /// Owned blocks of [`BLOCK`] particles (block indices).
    pub blocks: (u32, u32),
    /// Lattice sites of the owned particles and points, `[lo, hi)`.
    pub sites: (u32, u32),
}

/// Chunk ends over `n` items: `per = max(target, ⌈n / max_chunks⌉)` items each, every end
/// moved up to the next admissible index by `align` (how [`crate::Sim`] splits its stages into
/// executor chunks); `f(end)` for each end after the first `0`.
pub(crate) fn chunk_ends(
    n: usize,
    target: usize,
    max_chunks: usize,
    align: impl Fn(usize) -> usize,
    mut f: impl FnMut(usize),
) {
    let per = target.max(n.div_ceil(max_chunks)).max(1);
    let mut s = 0usize;
    while s < n {
        let e = align((s + per).min(n));
        let e = e.max(s + 1).min(n);
        f(e);
        s = e;
    }
}

/// Particles per ownership block: the granularity of a split and of the energy sums.
pub const BLOCK: u32 = crate::exec::PARTICLE_CHUNK as u32;

/// Blocks of a scene with `n` particles.
pub fn blocks(n: u32) -> u32 {
    n.div_ceil(BLOCK)
}

/// Compute what `part` owns of `scene` (streams over the lattice; no storage): an error if
/// the rank is out of range or the scene has fewer particle chunks than parts.
pub fn share(scene: &Scene, part: Part) -> Result<Share, BuildError> {
    let mut n = 0u32;
    for s in 0..scene.sites() {
        if scene.particle_at(s).is_some() {
            n += 1;
        }
    }
    let chunks = blocks(n);
    if part.ranks == 0 || part.rank >= part.ranks || (part.ranks > 1 && part.ranks > chunks) {
        return Err(BuildError::Partition {
            ranks: part.ranks,
            chunks,
        });
    }
    Ok(share_unchecked(scene, part))
}

/// [`share`] for a part known to be valid (`Part::WHOLE` always is).
pub(crate) fn share_unchecked(scene: &Scene, part: Part) -> Share {
    let part = if part.ranks == 0 || part.rank >= part.ranks {
        Part::WHOLE
    } else {
        part
    };
    let sites = scene.sites();
    let mut n = 0u32;
    for s in 0..sites {
        if scene.particle_at(s).is_some() {
            n += 1;
        }
    }
    let nb = blocks(n);
    let split = |r: u32| (r as u64 * nb as u64 / part.ranks as u64) as u32;
    let (b0, b1) = (split(part.rank), split(part.rank + 1));
    let (p0, p1) = ((b0 * BLOCK).min(n), (b1 * BLOCK).min(n));
    // Sites of the first owned particle and of the next part's first particle.
    let (mut s_lo, mut s_hi) = (0u32, sites);
    let mut k = 0u32;
    for s in 0..sites {
        if scene.particle_at(s).is_some() {
            if k == p0 && part.rank > 0 {
                s_lo = s;
            }
            if k == p1 && part.rank + 1 < part.ranks {
                s_hi = s;
            }
            k += 1;
        }
    }
    // Gauss points of the cells in [s_lo, s_hi)
    let (mut qn, mut q_lo, mut q_hi) = (0u32, 0u32, 0u32);
    for s in 0..sites {
        if s == s_lo {
            q_lo = qn;
        }
        if s == s_hi {
            q_hi = qn;
        }
        scene.for_cell_gauss(s, |_, _| qn += 1);
    }
    if s_hi == sites {
        q_hi = qn;
    }
    Share {
        part,
        global_particles: n,
        global_qpoints: qn,
        particles: (p0, p1),
        qpoints: (q_lo, q_hi),
        blocks: (b0, b1),
        sites: (s_lo, s_hi),
    }
}

/// Flag bit: the site's particle is kept by the part (owned or ghost).
pub(crate) const LOCAL: u32 = 1;
/// Flag bit: the site's cell is computed by the part (owned or halo points).
pub(crate) const CELL: u32 = 2;
/// Flag bit (regularised band): the site's cell lies within `ℓ` of a [`CELL`] cell.
pub(crate) const NL_NEAR: u32 = 4;
/// Flag bit (regularised band): the site's cell lies within `ℓ` of a [`NL_NEAR`] cell.
pub(crate) const NL_FAR: u32 = 8;
/// The flag bits of a cell the part's averages hold (computed, or summed by its owner).
pub(crate) const NL_KEPT: u32 = CELL | NL_NEAR | NL_FAR;

/// Local sizes of a part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LocalCounts {
    pub particles: u32,
    pub qpoints: u32,
    pub cells: u32,
    pub width: u32,
    pub pairs: u64,
}

/// Mark what `share`'s part keeps: `gid[s]` is the global particle index of site `s`
/// (`u32::MAX` for none), `flags[s]` has [`LOCAL`] and [`CELL`] bits. Both slices are
/// `scene.sites()` long.
pub(crate) fn mark(scene: &Scene, sh: &Share, gid: &mut [u32], flags: &mut [u32]) -> LocalCounts {
    let sites = scene.sites();
    let mut k = 0u32;
    for s in 0..sites {
        gid[s as usize] = if scene.particle_at(s).is_some() {
            k += 1;
            k - 1
        } else {
            u32::MAX
        };
    }
    flags.fill(0);
    let owned = |g: u32| g >= sh.particles.0 && g < sh.particles.1;
    // cells: owned, an owned particle's own cell, or seen by an owned particle
    let mut q = 0u32;
    for s in 0..sites {
        let q_start = q;
        let mut need = owned(gid[s as usize]);
        scene.for_cell_gauss(s, |x, _| {
            q += 1;
            if !need {
                scene.for_neighbours(&x, |site, _| need |= owned(gid[site as usize]));
            }
        });
        if q > q_start && (need || (q_start >= sh.qpoints.0 && q_start < sh.qpoints.1)) {
            flags[s as usize] |= CELL;
        }
    }
    // particles: owned, seen by a kept point, or on a boundary row
    let mut c = LocalCounts::default();
    for s in 0..sites {
        if owned(gid[s as usize]) {
            flags[s as usize] |= LOCAL;
        }
        if flags[s as usize] & CELL == 0 {
            continue;
        }
        c.cells += 1;
        scene.for_cell_gauss(s, |x, _| {
            c.qpoints += 1;
            let mut m = 0u32;
            scene.for_neighbours(&x, |site, _| {
                flags[site as usize] |= LOCAL;
                m += 1;
            });
            c.width = c.width.max(m);
            c.pairs += m as u64;
        });
    }
    for b in scene.spec().boundaries.iter() {
        scene.for_boundary_sites(b, |s| {
            flags[s as usize] |= LOCAL;
            let x = scene.collocation_point(b, s);
            scene.for_neighbours(&x, |site, _| flags[site as usize] |= LOCAL);
        });
    }
    for s in 0..sites as usize {
        if flags[s] & LOCAL != 0 && gid[s] != u32::MAX {
            c.particles += 1;
        }
    }
    c.width = c.width.max(1);
    c
}

/// Mark the cells a part's regularised band keeps besides its computed ones ([`CELL`], marked
/// by [`mark`]), with Gauss points: the [`NL_NEAR`] cells within `ell` of a computed cell
/// and the [`NL_FAR`] cells within `ell` of those. A computed point reads its cell's averages
/// (over the cells within `ℓ`) and, with cleavage with a length, whether a cell of that list
/// passes (its averages: `ℓ` further), so the part needs the sums of every cell two lists
/// away; those it does not compute, their owners send it each step (the host's cell halo).
/// The lists are within distance `ell` of the cells' averaging centres (their centres
/// without an averaging cell, [`Scene::averaging_centre`]), a superset of the visible ones.
pub(crate) fn mark_nonlocal(scene: &Scene, flags: &mut [u32], ell: f64) {
    for pass in [CELL, NL_NEAR] {
        let bit = if pass == CELL { NL_NEAR } else { NL_FAR };
        // (near cells are never computed ones: the second pass grows from them alone, since
        // the cells within `ell` of a computed cell are already kept)
        for s in 0..scene.sites() {
            if flags[s as usize] & pass == 0 {
                continue;
            }
            scene.for_averaging_within_of(&scene.averaging_centre(s), ell, |bi, t, ct, _| {
                if flags[t as usize] & NL_KEPT == 0 && scene.has_gauss_at(bi, &ct) {
                    flags[t as usize] |= bit;
                }
            });
        }
    }
}
