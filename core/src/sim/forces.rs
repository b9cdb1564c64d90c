//! The force stage: each particle's internal force `f_I = Σ_q w_q ∇_X Φ_I(X_q) · P_q`, in
//! increasing point index, and its acceleration `a_I = −f_I / M_I`. The force is either added
//! up by the point stage as each cell finishes (the fused sums, [`scatter_point`]) or
//! gathered here from the particle's own (point, slot) list ([`force_particle`]); both add the
//! same terms in the same order, so they give the same bits.

use super::qp::{QpChunk, QpCtx, Scatter, GATHERED};
use super::Sim;
use crate::error::{Quantity, StepError};
use crate::exec::{Executor, MAX_CHUNKS};

/// Add point `l`'s internal forces to those of its neighbours that `to` holds:
/// `f_J,i += Σ_j ∇Φ_J(X_q)_j (w P)_q[j][i]`, the term [`force_particle`] adds for this point,
/// computed the same way. Called for the points in increasing order, it gives each particle
/// its terms in the gather's order (increasing point index), so the sums have the gather's
/// bits. `ALL`: `to` holds every particle at its own index (one group, see `Sim::fuse_for`),
/// so the slots need no lookup.
#[inline(always)]
pub(super) fn scatter_point<const D: usize, const ALL: bool>(
    ctx: &QpCtx<'_>,
    c: &QpChunk<'_>,
    l: usize,
    to: &mut Scatter<'_>,
) {
    let q = c.start + l;
    let base = ctx.qoff[q] as usize;
    let n = ctx.qoff[q + 1] as usize - base;
    let pw = &c.pw[l * D * D..(l + 1) * D * D];
    // A point with no stress (quiescent, eroded) adds `+0` to each sum: `s` below starts at
    // `+0` and adds products `g · (±0)` of finite gradients, which are `±0`, and
    // `+0 + ±0 = +0`. A sum is never `−0` (it starts at `+0`, and `x + y` is `−0` only for
    // two `−0`), so adding `+0` leaves its bits. Skipping the point saves the gradient
    // stream, which is what such a point cost.
    if pw.iter().all(|&v| v == 0.0) {
        return;
    }
    let g = &ctx.grad[base * D..(base + n) * D];
    let held = to.fs.len() / D;
    for (j, &p) in ctx.nbr[base..base + n].iter().enumerate() {
        // (a slot below `base`, and `GATHERED`, wrap to beyond `held`)
        let k = if ALL {
            p as usize
        } else {
            to.slot[p as usize].wrapping_sub(to.base) as usize
        };
        if !ALL && k >= held {
            continue;
        }
        let gj = &g[j * D..j * D + D];
        for i in 0..D {
            let mut s = 0.0;
            for m in 0..D {
                s += gj[m] * pw[m * D + i];
            }
            to.fs[k * D + i] += s;
        }
    }
}

struct ForceCtx<'s> {
    dim: usize,
    pair_q: &'s [u32],
    grad: &'s [f64],
    pw: &'s [f64],
    p2q_off: &'s [u32],
    p2q: &'s [u32],
    grad_p: &'s [f64],
    mass: &'s [f64],
    /// Each particle's slot in `fsum`, or [`GATHERED`] (empty: gather every particle).
    f_slot: &'s [u32],
    fsum: &'s [f64],
}

struct ForceChunk<'s> {
    start: usize,
    acc: &'s mut [f64],
    bad: Option<(u32, f64)>,
}

/// The internal force on particle `p`: `f_i = Σ_q ∇Φ_p(X_q)_j (w P)_q[j][i]` over the points
/// `q` in its support, in point order. The gradient comes from `grad` through its slot
/// (2D) or from the gather-ordered copy `grad_p` (3D, `COPY`); the same numbers either way.
#[inline(always)]
fn force_particle<const D: usize, const COPY: bool>(ctx: &ForceCtx<'_>, p: usize) -> [f64; D] {
    let mut f = [0.0f64; D];
    let (c0, c1) = (ctx.p2q_off[p] as usize, ctx.p2q_off[p + 1] as usize);
    for (k, &q) in ctx.pair_q[c0..c1].iter().enumerate() {
        let q = q as usize;
        let g = if COPY {
            crate::prefetch::ahead(ctx.grad_p, (c0 + k) * D);
            &ctx.grad_p[(c0 + k) * D..(c0 + k + 1) * D]
        } else {
            let slot = ctx.p2q[c0 + k] as usize;
            &ctx.grad[slot * D..slot * D + D]
        };
        let pw = &ctx.pw[q * D * D..(q + 1) * D * D];
        for i in 0..D {
            let mut s = 0.0;
            for j in 0..D {
                s += g[j] * pw[j * D + i];
            }
            f[i] += s;
        }
    }
    f
}

fn force_stage(ctx: &ForceCtx<'_>, c: &mut ForceChunk<'_>) {
    let n = c.acc.len() / ctx.dim;
    for l in 0..n {
        let p = c.start + l;
        let inv_m = 1.0 / ctx.mass[p];
        // (which table the gradients come from is the plan's choice, `Plan::gather_copy`:
        // the copy is there exactly when `p2q` is not)
        let copy = ctx.p2q.is_empty();
        let slot = ctx.f_slot.get(p).map_or(GATHERED, |&s| s) as usize;
        if ctx.dim == 2 {
            let f = if slot != GATHERED as usize {
                [ctx.fsum[2 * slot], ctx.fsum[2 * slot + 1]]
            } else if copy {
                force_particle::<2, true>(ctx, p)
            } else {
                force_particle::<2, false>(ctx, p)
            };
            c.acc[2 * l] = -f[0] * inv_m;
            c.acc[2 * l + 1] = -f[1] * inv_m;
        } else {
            let f = if slot != GATHERED as usize {
                [
                    ctx.fsum[3 * slot],
                    ctx.fsum[3 * slot + 1],
                    ctx.fsum[3 * slot + 2],
                ]
            } else if copy {
                force_particle::<3, true>(ctx, p)
            } else {
                force_particle::<3, false>(ctx, p)
            };
            c.acc[3 * l] = -f[0] * inv_m;
            c.acc[3 * l + 1] = -f[1] * inv_m;
            c.acc[3 * l + 2] = -f[2] * inv_m;
        }
        let s: f64 = c.acc[ctx.dim * l..ctx.dim * (l + 1)].iter().sum();
        if !s.is_finite() && c.bad.is_none() {
            c.bad = Some((p as u32, s));
        }
    }
}

impl Sim<'_> {
    /// The force stage and its check: the error of the first particle whose acceleration is
    /// not finite.
    pub(super) fn forces<E: Executor>(&mut self, exec: &E) -> Option<StepError> {
        let bad = self.run_forces(exec);
        bad.map(|(p, v)| {
            let at = [
                self.x0[3 * p as usize],
                self.x0[3 * p as usize + 1],
                self.x0[3 * p as usize + 2],
            ];
            self.fail(
                Quantity::Acceleration,
                self.global_particle(p as usize),
                at,
                v,
            )
        })
    }

    /// The force stage over the particle chunks on `exec`: each particle's force is read
    /// from its fused sum (`f_slot`) or gathered; returns the first particle whose
    /// acceleration is not finite.
    pub(super) fn run_forces<E: Executor>(&mut self, exec: &E) -> Option<(u32, f64)> {
        let dim = self.dim;
        let fctx = ForceCtx {
            dim,
            pair_q: self.pair_q,
            grad: self.grad,
            pw: self.pw,
            p2q_off: self.p2q_off,
            p2q: self.p2q,
            grad_p: self.grad_p,
            mass: self.mass,
            f_slot: self.f_slot,
            fsum: self.fsum,
        };
        let mut pchunks: heapless::Vec<ForceChunk<'_>, MAX_CHUNKS> = heapless::Vec::new();
        {
            // (a part's own particles start after its ghosts of lower index)
            let first = self.p_chunks.first().copied().unwrap_or(0) as usize;
            let mut acc = &mut self.acc[dim * first..];
            for w in self.p_chunks.windows(2) {
                let (s, e) = (w[0] as usize, w[1] as usize);
                let (a, b) = core::mem::take(&mut acc).split_at_mut(dim * (e - s));
                acc = b;
                let _ = pchunks.push(ForceChunk {
                    start: s,
                    acc: a,
                    bad: None,
                });
            }
        }
        let g: &(dyn Fn(&mut ForceChunk<'_>) + Sync) = &|c| force_stage(&fctx, c);
        exec.for_each(&mut pchunks, g);
        pchunks.iter().find_map(|c| c.bad)
    }
}
