//! The regularised band's nonlocal averages ([`Material::band_length`] `ℓ > 0`).
//!
//! The softening variables a solid point reads are averaged over the intact material within
//! `ℓ` (see [`material::update_nonlocal`] for how the update uses them):
//!
//! ```text
//! x̃_i = Σ_j K(r_ij) S_j / Σ_j K(r_ij) W_j,   K(r) = (1 − r²/ℓ²)²  (r < ℓ),
//! W_j = Σ_{q ∈ j, intact} w_q,   S_j = Σ_{q ∈ j, intact} w_q x_q,
//! ```
//!
//! over the background cells `j` whose centres lie within `ℓ` of cell `i`'s and are visible
//! from it (the segment between the centres crosses no cut: the notch's two faces do not
//! average across it), `i` included. Every Gauss point of cell `i` reads cell `i`'s
//! averages: the averaged field is resolved at the cell size, which is why a run needs
//! `ℓ ≥ 4 h` on the band path. Only intact points enter: a cleaved (eroded) point is no
//! material, and a band-fluid point carries no solid softening (its temperature and strain
//! grow without bound once fluid, and would otherwise turn its neighbours fluid one `ℓ` at a
//! time); so `W_j` is the intact volume and the weights are normalised over it.
//!
//! The averages are taken from the state at the start of the step (the end of the last), so
//! they are derived each step from the checkpointed point state and need no checkpoint of
//! their own, and they do not depend on the order the points of a step are updated in. The
//! temperature is averaged as its rise `T − T₀`: a neighbourhood that never heated gives
//! `T̃ = T₀` exactly. Each sum runs over a cell's points, then over its list, in increasing
//! index order, cell chunks of a size fixed by the scene: the same bits for any executor,
//! thread count or target.
//!
//! [`Material::band_length`]: crate::Material::band_length
//! [`material::update_nonlocal`]: crate::material::update_nonlocal

use super::Sim;
use crate::exec::{Executor, MAX_CHUNKS};
use crate::material::{Nonlocal, Phase};

/// Cells per chunk of the two averaging passes (grown for scenes of more than
/// `MAX_CHUNKS` chunks).
const NL_CHUNK: usize = 1024;

/// The averages of one point's cell, `None` without the regularised band.
#[derive(Clone, Copy)]
pub(super) struct NlView<'s> {
    /// Each point's cell.
    pub(super) q_ncell: &'s [u32],
    /// `T̃, ε̃, ε̃̇` of each cell.
    pub(super) avg: &'s [f64],
}

impl NlView<'_> {
    /// The averages point `q` reads.
    #[inline(always)]
    pub(super) fn at(&self, q: usize) -> Nonlocal {
        let c = self.q_ncell[q] as usize;
        Nonlocal {
            temp: self.avg[3 * c],
            ebar: self.avg[3 * c + 1],
            rate: self.avg[3 * c + 2],
        }
    }
}

struct Chunk<'s> {
    /// First cell.
    first: usize,
    /// This chunk's slice of the output (`4` or `3` words a cell).
    out: &'s mut [f64],
}

/// Split `out` (`per` words a cell, `cells` cells) into chunks of `size` cells.
fn chunks<'s>(
    mut out: &'s mut [f64],
    per: usize,
    cells: usize,
    size: usize,
) -> heapless::Vec<Chunk<'s>, MAX_CHUNKS> {
    let mut v = heapless::Vec::new();
    let mut first = 0;
    while first < cells {
        let n = size.min(cells - first);
        let (a, b) = core::mem::take(&mut out).split_at_mut(per * n);
        out = b;
        let _ = v.push(Chunk { first, out: a });
        first += n;
    }
    v
}

impl Sim<'_> {
    /// Whether the regularised band is on (its lists are built).
    pub(crate) fn nonlocal_on(&self) -> bool {
        !self.nl_q0.is_empty()
    }

    /// Build the averaging cells and their lists (after the Gauss points: `qi` of them). The
    /// same cells and pairs as [`crate::plan::nonlocal_counts`], which sized the arrays.
    /// Uses `scratch` as the site-to-cell map (free during set-up).
    pub(super) fn set_nonlocal(&mut self, qi: usize) {
        if self.plan.nl_cells == 0 {
            return;
        }
        let sites = self.scene.sites() as usize;
        let map = &mut self.scratch[..sites];
        map.fill(u32::MAX);
        let mut nc = 0usize;
        let mut last = u32::MAX;
        for q in 0..qi {
            let s = self.qp_cell[q];
            if s != last {
                map[s as usize] = nc as u32;
                self.nl_q0[nc] = q as u32;
                let c = self.scene.cell_centre(s);
                self.nl_centre[3 * nc..3 * nc + 3].copy_from_slice(&c);
                nc += 1;
                last = s;
            }
            self.q_ncell[q] = (nc - 1) as u32;
        }
        self.nl_q0[nc] = qi as u32;
        let ell = self.mat.band_length;
        let scene = &self.scene;
        let mut off = 0usize;
        self.nl_off[0] = 0;
        for i in 0..nc {
            let c = [
                self.nl_centre[3 * i],
                self.nl_centre[3 * i + 1],
                self.nl_centre[3 * i + 2],
            ];
            let start = off;
            let idx = &mut *self.nl_idx;
            scene.for_cells_within(&c, ell, |t, ct| {
                let j = map[t as usize];
                if j != u32::MAX && !scene.blocked(&c, &ct) && off < idx.len() {
                    idx[off] = j;
                    off += 1;
                }
            });
            // increasing cell order: the block-by-block search is not (a finer block's
            // cells come later in site order but may lie anywhere)
            idx[start..off].sort_unstable();
            self.nl_off[i + 1] = off as u32;
        }
        // (the scratch is the band tracker's from here on)
        map.fill(0);
    }

    /// The averages of every cell from the current point state (the start of the step).
    pub(super) fn nonlocal_stage<E: Executor>(&mut self, exec: &E) {
        if !self.nonlocal_on() {
            return;
        }
        let nc = self.nl_q0.len() - 1;
        let size = NL_CHUNK.max(nc.div_ceil(MAX_CHUNKS));
        let t0 = self.mat.t0;
        {
            let (q0, temp, ebar, rate, phase, wq) = (
                &*self.nl_q0,
                &*self.temp,
                &*self.ebar,
                &*self.rate,
                &*self.phase,
                &*self.wq,
            );
            let mut cs = chunks(&mut *self.nl_sum, 4, nc, size);
            let f: &(dyn Fn(&mut Chunk<'_>) + Sync) = &|ch| {
                for (k, out) in ch.out.chunks_exact_mut(4).enumerate() {
                    let i = ch.first + k;
                    let (mut w, mut st, mut se, mut sr) = (0.0, 0.0, 0.0, 0.0);
                    for q in q0[i] as usize..q0[i + 1] as usize {
                        if phase[q] != Phase::Intact as u32 {
                            continue;
                        }
                        let wv = wq[q];
                        w += wv;
                        st += wv * (temp[q] - t0);
                        se += wv * ebar[q];
                        sr += wv * rate[q];
                    }
                    out.copy_from_slice(&[w, st, se, sr]);
                }
            };
            exec.for_each(&mut cs, f);
        }
        let inv_l2 = 1.0 / (self.mat.band_length * self.mat.band_length);
        let (sum, centre, off, idx) = (
            &*self.nl_sum,
            &*self.nl_centre,
            &*self.nl_off,
            &*self.nl_idx,
        );
        let mut cs = chunks(&mut *self.nl_avg, 3, nc, size);
        let f: &(dyn Fn(&mut Chunk<'_>) + Sync) = &|ch| {
            for (k, out) in ch.out.chunks_exact_mut(3).enumerate() {
                let i = ch.first + k;
                // (a cell without intact points reads nothing: the values of material at rest)
                if sum[4 * i] == 0.0 {
                    out.copy_from_slice(&[t0, 0.0, 0.0]);
                    continue;
                }
                let (x, y, z) = (centre[3 * i], centre[3 * i + 1], centre[3 * i + 2]);
                let (mut w, mut st, mut se, mut sr) = (0.0, 0.0, 0.0, 0.0);
                for &j in &idx[off[i] as usize..off[i + 1] as usize] {
                    let j = j as usize;
                    let (dx, dy, dz) = (
                        centre[3 * j] - x,
                        centre[3 * j + 1] - y,
                        centre[3 * j + 2] - z,
                    );
                    let u = 1.0 - (dx * dx + dy * dy + dz * dz) * inv_l2;
                    let kk = u * u;
                    let s = &sum[4 * j..4 * j + 4];
                    w += kk * s[0];
                    st += kk * s[1];
                    se += kk * s[2];
                    sr += kk * s[3];
                }
                out.copy_from_slice(&[t0 + st / w, se / w, sr / w]);
            }
        };
        exec.for_each(&mut cs, f);
    }
}
