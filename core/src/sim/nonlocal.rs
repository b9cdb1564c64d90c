//! The regularised band's nonlocal averages ([`Material::band_length`] `ℓ > 0`).
//!
//! The softening variables a solid point reads are averaged over the material within `ℓ`
//! (see [`material::update_nonlocal`] for how the update uses them):
//!
//! ```text
//! x̃_i = Σ_j K(r_ij) S_j / Σ_j K(r_ij) W_j,   K(r) = (1 − r²/ℓ²)²  (r < ℓ),
//! ```
//!
//! over the background cells `j` whose averaging centres lie within `ℓ` of cell `i`'s and are
//! visible from it (the segment between them crosses no cut: the notch's two faces do not
//! average across it), `i` included. A cell's averaging centre is its centre, or with an
//! averaging cell `H` ([`Material::band_cell`]) the centre of its box of side `H`
//! ([`Scene::averaging_centre`]). Every Gauss point of cell `i` reads cell `i`'s averages:
//! the averaged field is resolved at the cell size (or `H`, if coarser), which is why a run
//! needs `ℓ ≥ 4 h` on the band path. What enters:
//!
//! * the temperature over the material present (intact and band fluid; an eroded point is
//!   no material), as its rise clipped at full softening,
//!   `S_j = Σ_{q ∈ j} w_q min(T_q − T₀, ΔT_sat)`, `W_j = Σ_{q ∈ j} w_q`
//!   ([`Material::softening_limit`], 405 K): the heat of a band's fluid core softens the solid
//!   beside it, as conduction would, but a core hotter than full softening softens it no
//!   more (the core heats without bound, and would otherwise melt its neighbours one `ℓ` at a
//!   time);
//! * `ε̄` and `ε̄̇` over the intact points only: the fluid's strain and rate grow without bound
//!   once it is fluid, and would turn every solid point within `ℓ` of a core fluid by
//!   themselves, stressed or not;
//! * with cleavage with a length ([`Material::sigma_cr_nl`]), the largest principal stress
//!   `σ₁` over the intact points, for the cells whose own largest point stress reaches
//!   `σ_cr` (the only ones that can cleave). A last pass chooses, among the cells that pass
//!   both tests, the most stressed of each neighbourhood ([`Sim::cleave_stage`]); the point
//!   stage erodes them.
//!
//! The averages are taken from the state at the start of the step (the end of the last), so
//! they are derived each step from the checkpointed point state and need no checkpoint of
//! their own, and they do not depend on the order the points of a step are updated in. The
//! temperature is averaged as its rise `T − T₀`: a neighbourhood that never heated gives
//! `T̃ = T₀` exactly. Each sum runs over a cell's points, then over its list, in increasing
//! index order, cell chunks of a size fixed by the scene: the same bits for any executor,
//! thread count or target.
//!
//! A limitation: a cell is the unit of the averages, so a cut through a cell's interior
//! narrower than its Gauss points' spacing would pool the points on its two sides (the
//! presets' notches lie on cell boundaries).
//!
//! [`Material::band_length`]: crate::Material::band_length
//! [`Material::sigma_cr_nl`]: crate::Material::sigma_cr_nl
//! [`Material::softening_limit`]: crate::Material::softening_limit
//! [`Material::band_cell`]: crate::Material::band_cell
//! [`Scene::averaging_centre`]: crate::Scene::averaging_centre
//! [`material::update_nonlocal`]: crate::material::update_nonlocal

use super::Sim;
use crate::error::{BuildError, Storage};
use crate::exec::{Executor, MAX_CHUNKS};
use crate::linalg::Sym;
use crate::material::{max_principal, principal_below, Nonlocal, Phase};

/// The Kirchhoff stress of point `q`.
#[inline(always)]
fn stress_at(tau: &[f64], q: usize) -> Sym {
    let mut t = [0.0; 6];
    t.copy_from_slice(&tau[6 * q..6 * q + 6]);
    t
}

/// Sums per cell: the material volume `Σ w` and `Σ w min(T − T₀, ΔT_sat)` over the points
/// not eroded; the solid volume `Σ w`, `Σ w ε̄` and `Σ w ε̄̇` over the intact points; with
/// cleavage with a length, `max σ₁` over the intact points where it reaches `σ_cr` (else 0)
/// and `Σ w σ₁` over them (only for the cells in the list of a cell whose `max σ₁` reaches
/// `σ_cr`, the only sums read; else 0); the largest step ratio of its points (1 at a single
/// rate). A split run's parts exchange them (the words of a cell a part keeps but does not
/// compute come from its owner), so they hold all a cell's list needs to know of it.
pub const NL_SUMS: usize = 8;

/// Where [`NL_SUMS`] holds a cell's `max σ₁`, its `Σ w σ₁` and its step ratio.
const S_MAX: usize = 5;
const S_STRESS: usize = 6;
const S_RATIO: usize = 7;

/// Averages per cell: `T̃, ε̃, ε̃̇, σ̃₁`.
pub(crate) const NL_AVG: usize = 4;

// (the plan sizes the arrays from its own count of the words a cell holds)
const _: () = assert!(crate::plan::NL_CELL_F64 == 3 + NL_SUMS + NL_AVG);

/// Cells per chunk of the two averaging passes (grown for scenes of more than
/// `MAX_CHUNKS` chunks).
const NL_CHUNK: usize = 1024;

/// The averages of one point's cell, `None` without the regularised band.
#[derive(Clone, Copy)]
pub(super) struct NlView<'s> {
    /// Each point's cell.
    pub(super) q_ncell: &'s [u32],
    /// `T̃, ε̃, ε̃̇, σ̃₁` of each cell.
    pub(super) avg: &'s [f64],
    /// Whether each cell cleaves this step (cleavage with a length).
    pub(super) cleave: &'s [u32],
}

impl<'s> NlView<'s> {
    /// The view over a solver's arrays, `None` when they are empty (no regularised band).
    pub(super) fn of(q_ncell: &'s [u32], avg: &'s [f64], cleave: &'s [u32]) -> Option<Self> {
        (!q_ncell.is_empty()).then_some(NlView {
            q_ncell,
            avg,
            cleave,
        })
    }

    /// Whether the cell of point `q` cleaves this step ([`Material::sigma_cr_nl`]).
    ///
    /// [`Material::sigma_cr_nl`]: crate::Material::sigma_cr_nl
    #[inline(always)]
    pub(super) fn cleaves(&self, q: usize) -> bool {
        self.cleave[self.q_ncell[q] as usize] != 0
    }

    /// The averages point `q` reads.
    #[inline(always)]
    pub(super) fn at(&self, q: usize) -> Nonlocal {
        let c = self.q_ncell[q] as usize;
        Nonlocal {
            temp: self.avg[NL_AVG * c],
            ebar: self.avg[NL_AVG * c + 1],
            rate: self.avg[NL_AVG * c + 2],
        }
    }
}

struct Chunk<'s, T = f64> {
    /// First cell.
    first: usize,
    /// This chunk's slice of the output ([`NL_SUMS`], [`NL_AVG`] or 1 word a cell).
    out: &'s mut [T],
}

/// Split `out` (`per` words a cell, `cells` cells) into chunks of `size` cells.
fn chunks<'s, T>(
    mut out: &'s mut [T],
    per: usize,
    cells: usize,
    size: usize,
) -> heapless::Vec<Chunk<'s, T>, MAX_CHUNKS> {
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

/// How [`Sim::set_need_marking`] finds the cells whose averages need computing (those with a
/// cell of nonzero sums in their list). Each gives the same cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NeedMarking {
    /// The lists of the cells with nonzero sums marked, serially, where fewer than half the
    /// cells have nonzero sums; each cell's own list searched, in parallel, elsewhere.
    Auto,
    /// Always the marking of the lists.
    Lists,
    /// Always the search of each cell's list.
    Search,
}

/// Cells whose lists [`Lists::sums_lanes`] sums side by side. Each cell's sums keep their own
/// order (its list's, one term after another), so the lanes change how many independent
/// additions are in flight, not a bit of any sum. Two measured 6-9 % faster than one on
/// the 0.0625 mm plate (`examples/nonlocal_bench`); four slower (their 24 sums do not stay
/// in registers).
const LANES: usize = 2;

/// What the averaging pass reads: the cells' sums and centres, their lists, and `1/ℓ²`.
struct Lists<'s> {
    sum: &'s [[f64; NL_SUMS]],
    centre: &'s [[f64; 3]],
    off: &'s [u32],
    idx: &'s [u32],
    inv_l2: f64,
}

impl Lists<'_> {
    /// The kernel-weighted sums `Σ_j K(r_ij) (Σw, ΣwΔT, Σw_s, Σw_s ε̄, Σw_s ε̄̇, Σw_s σ₁)` of
    /// cell `i` over its list from entry `from` on, added to `acc` in list order.
    #[inline(always)]
    fn sums_from<const D3: bool>(&self, i: usize, from: usize, acc: &mut [f64; 6]) {
        let list = &self.idx[self.off[i] as usize..self.off[i + 1] as usize];
        let c = self.centre[i];
        let mut v = *acc;
        for &j in &list[from.min(list.len())..] {
            self.add_pair::<D3>(&c, j as usize, &mut v);
        }
        *acc = v;
    }

    /// One term of the sums: `K = (1 − r²/ℓ²)²` of the centres' distance times cell `j`'s
    /// sums. In 2D (`D3` false) every centre has `z = 0`, so the `dz²` term the 3D form adds
    /// is `+0` and leaving it out changes no bit.
    #[inline(always)]
    fn add_pair<const D3: bool>(&self, c: &[f64; 3], j: usize, acc: &mut [f64; 6]) {
        let cj = &self.centre[j];
        let (dx, dy) = (cj[0] - c[0], cj[1] - c[1]);
        let r2 = if D3 {
            let dz = cj[2] - c[2];
            dx * dx + dy * dy + dz * dz
        } else {
            dx * dx + dy * dy
        };
        let u = 1.0 - r2 * self.inv_l2;
        let kk = u * u;
        let s = &self.sum[j];
        acc[0] += kk * s[0];
        acc[1] += kk * s[1];
        acc[2] += kk * s[2];
        acc[3] += kk * s[3];
        acc[4] += kk * s[4];
        acc[5] += kk * s[S_STRESS];
    }

    /// The sums of the first `n` of `cells` (`LANES` of them side by side, fewer one by one),
    /// in 2D or 3D.
    #[inline(always)]
    fn sums(&self, cells: &[usize; LANES], n: usize, d3: bool) -> [[f64; 6]; LANES] {
        let mut acc = [[0.0; 6]; LANES];
        match (n == LANES, d3) {
            (true, false) => self.sums_lanes::<false>(cells, &mut acc),
            (true, true) => self.sums_lanes::<true>(cells, &mut acc),
            (false, false) => {
                (0..n).for_each(|l| self.sums_from::<false>(cells[l], 0, &mut acc[l]))
            }
            (false, true) => (0..n).for_each(|l| self.sums_from::<true>(cells[l], 0, &mut acc[l])),
        }
        acc
    }

    /// [`Lists::sums_from`] of `LANES` cells at once: their lists side by side up to the
    /// shortest, then each one's rest.
    #[inline(always)]
    fn sums_lanes<const D3: bool>(&self, cells: &[usize; LANES], acc: &mut [[f64; 6]; LANES]) {
        let mut c = [[0.0; 3]; LANES];
        let mut lists: [&[u32]; LANES] = [&[]; LANES];
        let mut len = usize::MAX;
        for l in 0..LANES {
            let i = cells[l];
            c[l] = self.centre[i];
            lists[l] = &self.idx[self.off[i] as usize..self.off[i + 1] as usize];
            len = len.min(lists[l].len());
        }
        let mut v = *acc;
        for p in 0..len {
            for l in 0..LANES {
                self.add_pair::<D3>(&c[l], lists[l][p] as usize, &mut v[l]);
            }
        }
        for l in 0..LANES {
            self.sums_from::<D3>(cells[l], len, &mut v[l]);
        }
        *acc = v;
    }
}

impl Sim<'_> {
    /// The regularised band's averages `T̃, ε̃, ε̃̇` that Gauss point `q` read in the last step
    /// (from the state at its start), or after [`Sim::refresh_nonlocal`] of the current
    /// state; `None` without the regularised band.
    pub fn nonlocal_average(&self, q: usize) -> Option<Nonlocal> {
        NlView::of(self.q_ncell, self.nl_avg, self.nl_cleave).map(|v| v.at(q))
    }

    /// The averages of the current state (what the next step will read): for inspection;
    /// the step computes them itself. In one process only: a split run's part would average
    /// zero sums for the cells it keeps but does not compute (the step receives their owners').
    pub fn refresh_nonlocal(&mut self) {
        self.refresh_nonlocal_on(&crate::exec::Serial);
    }

    /// [`Sim::refresh_nonlocal`] on `exec` (the same bits on any executor): for timing.
    pub fn refresh_nonlocal_on<E: Executor>(&mut self, exec: &E) {
        self.nonlocal_stage(exec, &mut |_, _| {});
    }

    /// The cells the averages of Gauss point `q`'s cell run over, as the first Gauss point of
    /// each (empty without the regularised band).
    pub fn nonlocal_cells(&self, q: usize) -> impl Iterator<Item = u32> + '_ {
        let (a, b) = if self.nonlocal_on() {
            let c = self.q_ncell[q] as usize;
            (self.nl_off[c] as usize, self.nl_off[c + 1] as usize)
        } else {
            (0, 0)
        };
        self.nl_idx[a..b].iter().map(|&j| self.nl_q0[j as usize])
    }

    /// The averaging cells, in their order: each one's lattice site and whether this solver
    /// computes its points (in one process, every cell; a split run's part also keeps the
    /// cells within two lists of its own, whose sums their owners send it: the host's cell
    /// halo is built from this). Empty without the regularised band.
    pub fn nonlocal_sites(&self) -> impl Iterator<Item = (u32, bool)> + '_ {
        let n = if self.nonlocal_on() {
            self.nl_q0.len() - 1
        } else {
            0
        };
        (0..n).map(move |i| {
            let (a, b) = (self.nl_q0[i] as usize, self.nl_q0[i + 1] as usize);
            let site = if self.nl_site.is_empty() {
                self.qp_cell[a]
            } else {
                self.nl_site[i]
            };
            (site, b > a)
        })
    }

    /// Switch the skip of the averages of cells whose neighbourhood has zero sums (on by
    /// default; the same bits either way, only the work differs: for the determinism test).
    pub fn set_nonlocal_skip(&mut self, on: bool) {
        self.nl_skip = on;
    }

    /// Choose how the cells that need their averages are found (automatic by default; the
    /// same bits whichever is taken, only the work differs: for the test that says so).
    pub fn set_need_marking(&mut self, how: NeedMarking) {
        self.nl_marking = how;
    }

    /// Whether the regularised band is on (its lists are built).
    pub(crate) fn nonlocal_on(&self) -> bool {
        !self.nl_q0.is_empty()
    }

    /// Build the averaging cells and their lists (after the Gauss points: `qi` of them). The
    /// same cells and pairs as [`crate::plan::nonlocal_counts`], which sized the arrays; a
    /// plan that does not match is refused ([`BuildError::Capacity`]) rather than building
    /// truncated lists. Uses `scratch` as the site-to-cell map (free during set-up). The
    /// averages start as those of material at rest, `(T₀, 0, 0)`.
    pub(super) fn set_nonlocal(&mut self, qi: usize) -> Result<(), BuildError> {
        if self.plan.nl_cells == 0 {
            return Ok(());
        }
        let cap = self.nl_q0.len() - 1;
        let mismatch = |needed: usize, available: usize| BuildError::Capacity {
            what: Storage::U32Words,
            needed: needed as u64,
            available: available as u64,
        };
        let sites = self.scene.sites() as usize;
        let whole = !self.plan.has_maps();
        if !whole {
            // a part: the cells it computes, then those it keeps for its lists (as its plan)
            let (gid, flags) = self.scratch.split_at_mut(sites);
            crate::part::mark(&self.scene, &self.plan.share, gid, flags);
            crate::part::mark_nonlocal(&self.scene, flags, self.mat.band_length);
        }
        let (map, flags) = self.scratch.split_at_mut(sites);
        map.fill(u32::MAX);
        // the cells in site order (a part's points are too), each with its points, if any
        let mut nc = 0usize;
        let mut q = 0usize;
        for s in 0..sites as u32 {
            let kept = if whole {
                q < qi && self.qp_cell[q] == s
            } else {
                flags[s as usize] & crate::part::NL_KEPT != 0 && self.scene.has_gauss(s)
            };
            if !kept {
                continue;
            }
            if nc == cap {
                return Err(mismatch(nc + 1, cap));
            }
            map[s as usize] = nc as u32;
            self.nl_q0[nc] = q as u32;
            let c = self.scene.averaging_centre(s);
            self.nl_centre[3 * nc..3 * nc + 3].copy_from_slice(&c);
            if !whole {
                self.nl_site[nc] = s;
            }
            while q < qi && self.qp_cell[q] == s {
                self.q_ncell[q] = nc as u32;
                q += 1;
            }
            nc += 1;
        }
        if nc != cap || q != qi {
            return Err(mismatch(nc, cap));
        }
        self.nl_q0[nc] = qi as u32;
        let ell = self.mat.band_length;
        let scene = &self.scene;
        let mut off = 0usize;
        let mut over = 0usize;
        self.nl_off[0] = 0;
        for i in 0..nc {
            let c = [
                self.nl_centre[3 * i],
                self.nl_centre[3 * i + 1],
                self.nl_centre[3 * i + 2],
            ];
            let start = off;
            let idx = &mut *self.nl_idx;
            let si = if whole {
                self.qp_cell[self.nl_q0[i] as usize]
            } else {
                self.nl_site[i]
            };
            scene.for_averaging_within_of(&c, ell, |_, t, _, at| {
                let j = map[t as usize];
                if j != u32::MAX && !crate::plan::nonlocal_blocked(scene, si, &c, t, &at) {
                    if off < idx.len() {
                        idx[off] = j;
                        off += 1;
                    } else {
                        over += 1;
                    }
                }
            });
            // increasing cell order: the block-by-block search is not (a finer block's
            // cells come later in site order but may lie anywhere)
            idx[start..off].sort_unstable();
            self.nl_off[i + 1] = off as u32;
        }
        if over > 0 || off != self.nl_idx.len() {
            return Err(mismatch(off + over, self.nl_idx.len()));
        }
        // (the scratch is the band tracker's from here on)
        let used = if whole { sites } else { 2 * sites };
        self.scratch[..used].fill(0);
        let t0 = self.mat.t0;
        for a in self.nl_avg.chunks_exact_mut(NL_AVG) {
            a.copy_from_slice(&[t0, 0.0, 0.0, 0.0]);
        }
        self.nl_cleave.fill(0);
        Ok(())
    }

    /// The averages of every cell from the current point state (the start of the step), and
    /// with cleavage with a length, which cells cleave in this step. `share(sums, NL_SUMS)`
    /// gives a split run's part the sums of the cells it keeps but does not compute, from
    /// their owners: called after the sums and, with cleavage with a length, after the
    /// stress sums ([`Sim::step_split`]).
    pub(super) fn nonlocal_stage<E: Executor>(
        &mut self,
        exec: &E,
        share: &mut dyn FnMut(&mut [f64], usize),
    ) {
        if !self.nonlocal_on() {
            return;
        }
        let nc = self.nl_q0.len() - 1;
        let size = NL_CHUNK.max(nc.div_ceil(MAX_CHUNKS));
        let t0 = self.mat.t0;
        let dim = self.dim;
        // cleavage with a length: the point test's `σ_cr` and the averaged test's `σ_nl`
        let (sc, sp) = (self.mat.sigma_cr_nl, self.mat.sigma_cr);
        {
            let (q0, temp, ebar, rate, phase, wq, tau, q_ratio) = (
                &*self.nl_q0,
                &*self.temp,
                &*self.ebar,
                &*self.rate,
                &*self.phase,
                &*self.wq,
                &*self.tau,
                &*self.q_ratio,
            );
            let sat = self.mat.softening_limit();
            let mut cs = chunks(&mut *self.nl_sum, NL_SUMS, nc, size);
            let f: &(dyn Fn(&mut Chunk<'_>) + Sync) = &|ch| {
                for (k, out) in ch.out.chunks_exact_mut(NL_SUMS).enumerate() {
                    let i = ch.first + k;
                    let (mut wm, mut st, mut w, mut se, mut sr) = (0.0, 0.0, 0.0, 0.0, 0.0);
                    let mut smax = 0.0f64;
                    // (the step ratios are powers of two, so every point is due exactly at
                    // the steps the largest is: a cell of ratio `r` is due when `r` divides
                    // the step)
                    let mut ratio = 1u32;
                    for q in q0[i] as usize..q0[i + 1] as usize {
                        if !q_ratio.is_empty() {
                            ratio = ratio.max(q_ratio[q]);
                        }
                        let p = phase[q];
                        if p == Phase::Cleaved as u32 {
                            continue;
                        }
                        let wv = wq[q];
                        wm += wv;
                        st += wv * (temp[q] - t0).min(sat);
                        if p != Phase::Intact as u32 {
                            continue;
                        }
                        w += wv;
                        se += wv * ebar[q];
                        sr += wv * rate[q];
                        // (a point certainly below `σ_cr` cannot make the cell pass: the
                        // bound skips the exact value, so `smax` is exact where it passes)
                        if sc > 0.0 {
                            let t = stress_at(tau, q);
                            if !principal_below(&t, dim, sp) {
                                smax = smax.max(max_principal(&t, dim));
                            }
                        }
                    }
                    out.copy_from_slice(&[wm, st, w, se, sr, smax, 0.0, ratio as f64]);
                }
            };
            exec.for_each(&mut cs, f);
        }
        share(self.nl_sum, NL_SUMS);
        // Which cells need their averages computed (with cleavage with a length, also those
        // whose own largest stress reaches `σ_cr`: only they read `σ̃₁`); every other cell's
        // averages are `(T₀, 0, 0)` to the bit (zero sums over a positive volume), and are
        // written so.
        self.need_stage(exec, size);
        if sc > 0.0 {
            self.stress_sums(exec, size);
            share(self.nl_sum, NL_SUMS);
        }
        {
            let a = Lists {
                sum: self.nl_sum.as_chunks::<NL_SUMS>().0,
                centre: self.nl_centre.as_chunks::<3>().0,
                off: &*self.nl_off,
                idx: &*self.nl_idx,
                inv_l2: 1.0 / (self.mat.band_length * self.mat.band_length),
            };
            let need = &*self.nl_need;
            let mut cs = chunks(&mut *self.nl_avg, NL_AVG, nc, size);
            let f: &(dyn Fn(&mut Chunk<'_>) + Sync) = &|ch| {
                // the cells that need their lists summed, `LANES` at a time
                let flush = |out: &mut [f64], lanes: &[usize; LANES], n: usize| {
                    let acc = a.sums(lanes, n, dim == 3);
                    for l in 0..n {
                        let i = lanes[l];
                        let [wm, st, w, se, sr, ss] = acc[l];
                        // (`σ̃₁` is read only where the cell's own stress reaches `σ_cr`:
                        // computed there alone, 0 elsewhere, whether or not the skip is on;
                        // `w ≥` this cell's own intact volume `> 0`, and `wm ≥ w`)
                        let stress = sc > 0.0 && a.sum[i][S_MAX] >= sp;
                        let s1 = if stress { ss / w } else { 0.0 };
                        let k = i - ch.first;
                        out[NL_AVG * k..NL_AVG * (k + 1)].copy_from_slice(&[
                            t0 + st / wm,
                            se / w,
                            sr / w,
                            s1,
                        ]);
                    }
                };
                let mut lanes = [0usize; LANES];
                let mut n = 0;
                for k in 0..ch.out.len() / NL_AVG {
                    let i = ch.first + k;
                    // (a cell without intact points reads nothing, and one whose neighbourhood
                    // has zero sums reads exactly the values of material at rest)
                    if a.sum[i][2] == 0.0 || need[i] == 0 {
                        ch.out[NL_AVG * k..NL_AVG * (k + 1)].copy_from_slice(&[t0, 0.0, 0.0, 0.0]);
                        continue;
                    }
                    lanes[n] = i;
                    n += 1;
                    if n == LANES {
                        flush(ch.out, &lanes, n);
                        n = 0;
                    }
                }
                flush(ch.out, &lanes, n);
            };
            exec.for_each(&mut cs, f);
        }
        if sc > 0.0 {
            self.cleave_stage(exec, size);
        }
    }

    /// Which cells need their averages computed (`nl_need`): with the skip on, those with a
    /// cell of nonzero sums (`ΣwΔT`, `Σw ε̄`, `Σw ε̄̇`) in their list and, with cleavage with a
    /// length, those whose own largest stress reaches `σ_cr`; without it, all.
    ///
    /// The cells' nonzero flags come first (a gather into `nl_cleave`, free until
    /// [`Sim::stress_sums`] or [`Sim::cleave_stage`] writes it, and zeroed again for a
    /// material without cleavage with a length, whose point stage reads it). The lists are
    /// symmetric (`plan::nonlocal_blocked`), so marking the lists of the flagged cells and
    /// asking of each cell whether its list holds a flagged one mark the same cells. The
    /// first costs a store a pair of the flagged cells and runs serially (the lists overlap);
    /// the second a load a pair of the others (up to the first flagged one) and runs in
    /// parallel, each cell writing only its own flag. So [`NeedMarking::Auto`] takes the
    /// second where at least half the cells are flagged (a grown plastic zone), the first
    /// otherwise: the same flags either way.
    fn need_stage<E: Executor>(&mut self, exec: &E, size: usize) {
        let nc = self.nl_q0.len() - 1;
        if !self.nl_skip {
            self.nl_need.fill(1);
            return;
        }
        let (sc, sp) = (self.mat.sigma_cr_nl, self.mat.sigma_cr);
        {
            let sum = self.nl_sum.as_chunks::<NL_SUMS>().0;
            let mut cs = chunks(&mut *self.nl_cleave, 1, nc, size);
            let f: &(dyn Fn(&mut Chunk<'_, u32>) + Sync) = &|ch| {
                for (k, out) in ch.out.iter_mut().enumerate() {
                    let s = &sum[ch.first + k];
                    *out = u32::from(s[1] != 0.0 || s[3] != 0.0 || s[4] != 0.0);
                }
            };
            exec.for_each(&mut cs, f);
        }
        let lists = match self.nl_marking {
            NeedMarking::Auto => 2 * self.nl_cleave.iter().filter(|&&f| f != 0).count() < nc,
            NeedMarking::Lists => true,
            NeedMarking::Search => false,
        };
        if lists {
            self.nl_need.fill(0);
            for j in 0..nc {
                if sc > 0.0 && self.nl_sum[NL_SUMS * j + S_MAX] >= sp {
                    self.nl_need[j] = 1;
                }
                if self.nl_cleave[j] != 0 {
                    for &i in &self.nl_idx[self.nl_off[j] as usize..self.nl_off[j + 1] as usize] {
                        self.nl_need[i as usize] = 1;
                    }
                }
            }
        } else {
            let (sum, off, idx, nz) = (
                self.nl_sum.as_chunks::<NL_SUMS>().0,
                &*self.nl_off,
                &*self.nl_idx,
                &*self.nl_cleave,
            );
            let mut cs = chunks(&mut *self.nl_need, 1, nc, size);
            let f: &(dyn Fn(&mut Chunk<'_, u32>) + Sync) = &|ch| {
                for (k, out) in ch.out.iter_mut().enumerate() {
                    let i = ch.first + k;
                    let list = &idx[off[i] as usize..off[i + 1] as usize];
                    let stressed = sc > 0.0 && sum[i][S_MAX] >= sp;
                    *out = u32::from(
                        stressed || nz[i] != 0 || list.iter().any(|&j| nz[j as usize] != 0),
                    );
                }
            };
            exec.for_each(&mut cs, f);
        }
        if sc <= 0.0 {
            self.nl_cleave.fill(0);
        }
    }

    /// `Σ w σ₁` over the intact points of every cell in the list of a cell whose own
    /// `max σ₁` reaches `σ_cr` (the sums `σ̃₁` reads), into its sums' [`S_STRESS`] word: marked
    /// serially in `nl_cleave` (free until [`Sim::cleave_stage`] writes it), summed in
    /// parallel, each cell's points in order.
    fn stress_sums<E: Executor>(&mut self, exec: &E, size: usize) {
        let nc = self.nl_q0.len() - 1;
        let sp = self.mat.sigma_cr;
        self.nl_cleave.fill(0);
        for i in 0..nc {
            if self.nl_sum[NL_SUMS * i + S_MAX] >= sp {
                for &j in &self.nl_idx[self.nl_off[i] as usize..self.nl_off[i + 1] as usize] {
                    self.nl_cleave[j as usize] = 1;
                }
            }
        }
        let dim = self.dim;
        let (q0, phase, wq, tau, mark) = (
            &*self.nl_q0,
            &*self.phase,
            &*self.wq,
            &*self.tau,
            &*self.nl_cleave,
        );
        let mut cs = chunks(&mut *self.nl_sum, NL_SUMS, nc, size);
        let f: &(dyn Fn(&mut Chunk<'_>) + Sync) = &|ch| {
            for (k, out) in ch.out.chunks_exact_mut(NL_SUMS).enumerate() {
                let j = ch.first + k;
                if mark[j] == 0 {
                    continue;
                }
                let mut ss = 0.0;
                for q in q0[j] as usize..q0[j + 1] as usize {
                    if phase[q] == Phase::Intact as u32 {
                        ss += wq[q] * max_principal(&stress_at(tau, q), dim);
                    }
                }
                out[S_STRESS] = ss;
            }
        };
        exec.for_each(&mut cs, f);
    }

    /// Which cells cleave in this step ([`Material::sigma_cr_nl`]): a cell passes where its
    /// largest point stress `max σ₁` reaches `σ_cr`, its average `σ̃₁` reaches `σ_nl` and its
    /// points are due; it cleaves if no passing cell in its list has a larger `max σ₁` (equal:
    /// the lower cell). A gather over the lists, each cell deciding only its own flag: the
    /// same bits for any executor.
    ///
    /// [`Material::sigma_cr_nl`]: crate::Material::sigma_cr_nl
    fn cleave_stage<E: Executor>(&mut self, exec: &E, size: usize) {
        let nc = self.nl_q0.len() - 1;
        let (sc, sp) = (self.mat.sigma_cr_nl, self.mat.sigma_cr);
        let (sum, avg, off, idx) = (&*self.nl_sum, &*self.nl_avg, &*self.nl_off, &*self.nl_idx);
        // (multi-rate: a cell cleaves at a step where all its points are updated, as the
        // paper's test does, after their update; a cell not due neither cleaves nor holds a
        // neighbour back)
        let next = self.step + 1;
        let due = |i: usize| {
            let r = sum[NL_SUMS * i + S_RATIO] as u64;
            r <= 1 || next.is_multiple_of(r)
        };
        let passes =
            |i: usize| sum[NL_SUMS * i + S_MAX] >= sp && avg[NL_AVG * i + 3] >= sc && due(i);
        let mut cs = chunks(&mut *self.nl_cleave, 1, nc, size);
        let f: &(dyn Fn(&mut Chunk<'_, u32>) + Sync) = &|ch| {
            for (k, out) in ch.out.iter_mut().enumerate() {
                let i = ch.first + k;
                *out = 0;
                if !passes(i) {
                    continue;
                }
                let si = sum[NL_SUMS * i + S_MAX];
                let beaten = idx[off[i] as usize..off[i + 1] as usize].iter().any(|&j| {
                    let j = j as usize;
                    let sj = sum[NL_SUMS * j + S_MAX];
                    j != i && passes(j) && (sj > si || (sj == si && j < i))
                });
                *out = u32::from(!beaten);
            }
        };
        exec.for_each(&mut cs, f);
    }
}
