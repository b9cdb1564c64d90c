//! How the work is cut: the executor chunks of Gauss points and particles (fixed by the
//! scene, never by the thread count), and the fusion groups of consecutive point chunks whose
//! particles get their forces summed as the points finish (see [`crate::load_balance`] for where
//! the group borders go).

use super::qp::{QpChunk, QpCtx, Scatter, GATHERED, HALO_CHUNKS, QP_CHUNKS};
use super::Sim;
use crate::exec::{Executor, GROUPS_PER_WORKER, MAX_CHUNKS, MAX_GROUPS, PARTICLE_CHUNK, QP_CHUNK};
use crate::load_balance::{cost_borders, largest_share, REBALANCE_EVERY};
use crate::part;

/// A fusion group: consecutive point chunks, run in order, and where they add forces.
struct FuseGroup<'c, 's> {
    chunks: &'c mut [QpChunk<'s>],
    to: Scatter<'c>,
}

impl Sim<'_> {
    /// Executor chunks of the `qi` points and of the particles, fixed by the scene.
    pub(super) fn set_chunks(&mut self, qi: usize) {
        // Executor chunks: Gauss-point chunks end on a cell boundary (cell erosion stays in a
        // chunk). The own points and particles get up to MAX_CHUNKS chunks each (all of them
        // in a single-process run), a part's halo points before and after its own ones up to
        // HALO_CHUNKS each. (Results do not depend on the chunking: sums over chunks are per
        // ownership block, see `energy_parts`.)
        let qc = &self.qp_cell;
        let cell_start = |mut e: usize| {
            while e < qi && e > 0 && qc[e] == qc[e - 1] {
                e += 1;
            }
            e
        };
        let (lq0, lq1) = (self.own_q.0 as usize, self.own_q.1 as usize);
        let mut qv: heapless::Vec<u32, { QP_CHUNKS + 1 }> = heapless::Vec::new();
        let _ = qv.push(0);
        // halo before, own, halo after; `ends[k]` is the chunk count after run k
        let mut ends = [0u32; 3];
        let runs = [
            (0, lq0, HALO_CHUNKS),
            (lq0, lq1, MAX_CHUNKS),
            (lq1, qi, HALO_CHUNKS),
        ];
        for (k, (a, b, most)) in runs.into_iter().enumerate() {
            part::chunk_ends(
                b - a,
                QP_CHUNK,
                most,
                |e| cell_start(e + a) - a,
                |e| {
                    let _ = qv.push((e + a) as u32);
                },
            );
            ends[k] = qv.len() as u32 - 1;
        }
        self.qp_chunks = qv;
        self.qp_own_chunks = (ends[0], ends[1]);
        let mut pv: heapless::Vec<u32, { MAX_CHUNKS + 1 }> = heapless::Vec::new();
        let lp0 = self.own_p.0;
        let _ = pv.push(lp0);
        part::chunk_ends(
            (self.own_p.1 - lp0) as usize,
            PARTICLE_CHUNK,
            MAX_CHUNKS,
            |e| e,
            |e| {
                let _ = pv.push(lp0 + e as u32);
            },
        );
        self.p_chunks = pv;
    }

    /// Group the point chunks for `workers` workers (one group for one worker, else
    /// [`GROUPS_PER_WORKER`] per worker, at most [`MAX_GROUPS`] and one per chunk) and give
    /// every particle whose points all lie in one group a slot of that group's sums
    /// (`f_slot`). The borders start at equal chunk counts; every [`REBALANCE_EVERY`] steps
    /// they move to equal shares of the last step's [`PathCounts::cost`] (see
    /// [`crate::load_balance`]), when that cuts the largest share by more than 1 %. The results do
    /// not depend on the grouping, only the work does: a particle gets the same sum, in the
    /// same order, from its group as from the gather.
    ///
    /// [`PathCounts::cost`]: super::PathCounts::cost
    pub(super) fn fuse_for(&mut self, workers: usize) {
        if self.f_slot.is_empty() {
            return;
        }
        let nc = self.qp_chunks.len() - 1;
        let want = if workers <= 1 {
            1
        } else {
            workers.saturating_mul(GROUPS_PER_WORKER)
        };
        let g = want.min(MAX_GROUPS).min(nc).max(1);
        let mut borders: heapless::Vec<u32, { MAX_GROUPS + 1 }> = heapless::Vec::new();
        if self.fuse_chunk.len() != g + 1 {
            // at equal point-chunk counts
            for k in 0..=g {
                let _ = borders.push((k * nc / g) as u32);
            }
        } else if g > 1 && self.step.is_multiple_of(REBALANCE_EVERY) && self.chunk_cost.len() == nc
        {
            borders = cost_borders(&self.chunk_cost, g);
            let now = largest_share(&self.chunk_cost, &self.fuse_chunk);
            let then = largest_share(&self.chunk_cost, &borders);
            if borders == self.fuse_chunk || then as f64 >= 0.99 * now as f64 {
                return;
            }
        } else {
            return;
        }
        self.set_fusion(&borders);
    }

    /// Build `f_slot` for the fusion groups of chunk `borders` (see [`Sim::fuse_for`]).
    fn set_fusion(&mut self, borders: &[u32]) {
        let g = borders.len() - 1;
        self.fuse_chunk.clear();
        let _ = self.fuse_chunk.extend_from_slice(borders);
        self.fuse_base.clear();
        if g == 1 {
            // every particle in its own index (one with no points keeps a zero sum, which is
            // what the gather gives it)
            for (p, s) in self.f_slot.iter_mut().enumerate() {
                *s = p as u32;
            }
            let _ = self.fuse_base.push(0);
            let _ = self.fuse_base.push(self.f_slot.len() as u32);
            return;
        }
        // the group of point q: the last group whose first point is at or below q
        let first: heapless::Vec<u32, { MAX_GROUPS + 1 }> = self
            .fuse_chunk
            .iter()
            .map(|&c| self.qp_chunks[c as usize])
            .collect();
        let group_of = |q: u32| first[1..g].partition_point(|&f| f <= q);
        // pass 1: each particle's group (or GATHERED), counted per group
        let mut count = [0u32; MAX_GROUPS];
        for p in 0..self.f_slot.len() {
            let (a, b) = (self.p2q_off[p] as usize, self.p2q_off[p + 1] as usize);
            self.f_slot[p] = if a == b {
                GATHERED
            } else {
                let k = group_of(self.pair_q[a]);
                if group_of(self.pair_q[b - 1]) == k {
                    count[k] += 1;
                    k as u32
                } else {
                    GATHERED
                }
            };
        }
        // pass 2: slots, group by group, in particle order within a group
        let mut next = [0u32; MAX_GROUPS];
        let mut total = 0u32;
        for k in 0..g {
            let _ = self.fuse_base.push(total);
            next[k] = total;
            total += count[k];
        }
        let _ = self.fuse_base.push(total);
        for s in self.f_slot.iter_mut() {
            if *s != GATHERED {
                let k = *s as usize;
                *s = next[k];
                next[k] += 1;
            }
        }
    }

    /// The point-chunk borders of the fusion groups of the last step (group `k` runs the
    /// chunks `[b[k], b[k + 1])`; empty before the first step and in a part of a split run).
    pub fn fusion_borders(&self) -> &[u32] {
        &self.fuse_chunk
    }

    /// The number of fusion groups of the last step and how many particles their borders
    /// leave to the gather (see `Sim::fuse_for`).
    pub fn fusion(&self) -> (usize, usize) {
        let g = self.fuse_chunk.len().saturating_sub(1);
        let gathered = self.f_slot.iter().filter(|&&s| s == GATHERED).count();
        (g, gathered)
    }
}

/// Run the point chunks in the fusion groups `fuse_chunk` on `exec`, each group's chunks in
/// point order (each chunk by `stage`, the point stage), each group adding the forces of the particles it owns to its slots
/// (`fuse_base`) of `fsum`.
///
/// A single-process step adds each point's forces to its particles right after the point's
/// cell is done, while its gradients are still in cache. A group adds only to the
/// particles whose points are all its own: each of those then gets its terms in the order
/// the gather would (see `scatter_point`), and no two groups write the same slot. The other
/// particles, and every particle of a part, are gathered.
#[allow(clippy::too_many_arguments)] // (the stage, its context and the fusion layout, all borrowed separately)
pub(super) fn run_fused<E: Executor, S>(
    exec: &E,
    stage: S,
    ctx: &QpCtx<'_>,
    chunks: &mut [QpChunk<'_>],
    fsum: &mut [f64],
    slot: &[u32],
    fuse_chunk: &[u32],
    fuse_base: &[u32],
) where
    S: Fn(&QpCtx<'_>, &mut QpChunk<'_>, Option<&mut Scatter<'_>>) + Sync,
{
    let dim = ctx.dim;
    let mut groups: heapless::Vec<FuseGroup<'_, '_>, MAX_GROUPS> = heapless::Vec::new();
    let mut rest = chunks;
    let mut fs = fsum;
    for k in 0..fuse_chunk.len() - 1 {
        let nc = (fuse_chunk[k + 1] - fuse_chunk[k]) as usize;
        let base = fuse_base[k];
        let ns = (fuse_base[k + 1] - base) as usize;
        let (c, cr) = core::mem::take(&mut rest).split_at_mut(nc);
        rest = cr;
        let (f, fr) = core::mem::take(&mut fs).split_at_mut(dim * ns);
        fs = fr;
        let _ = groups.push(FuseGroup {
            chunks: c,
            to: Scatter { slot, base, fs: f },
        });
    }
    let f: &(dyn Fn(&mut FuseGroup<'_, '_>) + Sync) = &|g| {
        g.to.fs.fill(0.0);
        for c in g.chunks.iter_mut() {
            stage(ctx, c, Some(&mut g.to));
        }
    };
    exec.for_each(&mut groups, f);
}
