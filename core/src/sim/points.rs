//! The point stage: every Gauss point's kinematics and material update, chunk by chunk, with
//! the paper's cell erosion (a cleaved point erodes its whole background cell), and what the
//! chunks report (material paths, events, the first error).

use super::chunks::run_fused;
use super::forces::scatter_point;
use super::qp::{PathCounts, QpChunk, QpCtx, Scatter, QP_CHUNKS};
use super::update::{load, log_event, qp_update, store};
use super::Sim;
use crate::error::{Quantity, StepError};
use crate::event::{Event, CHUNK_EVENTS};
use crate::exec::Executor;
use crate::material::{self, Phase, Transition};

pub(super) fn qp_stage(ctx: &QpCtx<'_>, c: &mut QpChunk<'_>) {
    qp_stage_with(ctx, c, None)
}

/// The Gauss-point stage of one chunk; with `to`, each finished cell's points also add
/// their internal forces to the particles it holds ([`scatter_point`]).
pub(super) fn qp_stage_with(
    ctx: &QpCtx<'_>,
    c: &mut QpChunk<'_>,
    mut to: Option<&mut Scatter<'_>>,
) {
    let m = c.ebar.len();
    let mut i = 0usize;
    while i < m {
        // one background cell: [i, e)
        let cell = ctx.qp_cell[c.start + i];
        let mut e = i + 1;
        while e < m && ctx.qp_cell[c.start + e] == cell {
            e += 1;
        }
        // (cleavage with a length: the cell was chosen at the start of the step; its event is
        // at its most stressed point then, and it erodes after its update, as with the
        // paper's test)
        let chosen = ctx.nl.as_ref().is_some_and(|nl| nl.cleaves(c.start + i));
        if chosen {
            log_chosen(ctx, c, i, e);
        }
        let mut cleaved = chosen;
        for l in i..e {
            if let Some(t) = qp_update(ctx, c, l) {
                if t == Transition::Cleavage {
                    cleaved = true;
                }
            }
            if c.error.is_some() {
                return;
            }
        }
        if cleaved {
            // The paper's cell rule: every point of the cell is eroded with it.
            for l in i..e {
                if c.phase[l] != Phase::Cleaved as u32 {
                    let mut s = load(c, l);
                    material::erode(ctx.mat, &mut s);
                    store(c, l, &s);
                }
                for v in c.pw[l * ctx.dim * ctx.dim..(l + 1) * ctx.dim * ctx.dim].iter_mut() {
                    *v = 0.0;
                }
            }
        }
        if let Some(a) = to.as_deref_mut() {
            for l in i..e {
                match (ctx.dim, a.fs.len() == a.slot.len() * ctx.dim) {
                    (2, true) => scatter_point::<2, true>(ctx, c, l, a),
                    (2, false) => scatter_point::<2, false>(ctx, c, l, a),
                    (_, true) => scatter_point::<3, true>(ctx, c, l, a),
                    (_, false) => scatter_point::<3, false>(ctx, c, l, a),
                }
            }
        }
        i = e;
    }
}

/// Log the cleavage event of the cell `[i, e)` that cleavage with a length chose at the start
/// of the step ([`crate::Material::sigma_cr_nl`]): at its most stressed intact point then
/// (the lowest on a tie). The point stage then updates the cell and erodes it whole, the
/// paper's cell rule.
fn log_chosen(ctx: &QpCtx<'_>, c: &mut QpChunk<'_>, i: usize, e: usize) {
    let mut at = None;
    let mut top = f64::NEG_INFINITY;
    for l in i..e {
        if c.phase[l] == Phase::Intact as u32 {
            let s = load(c, l);
            let s1 = material::max_principal(&s.tau, ctx.dim);
            if s1 > top {
                (top, at) = (s1, Some(l));
            }
        }
    }
    if let Some(l) = at {
        let _ = log_event(ctx, c, c.start + l, Transition::Cleavage);
    }
}

/// The point arrays not yet handed to a chunk (see [`PointArrays::take`]).
struct PointArrays<'s> {
    tau: &'s mut [f64],
    alpha: &'s mut [f64],
    ebar: &'s mut [f64],
    temp: &'s mut [f64],
    rate: &'s mut [f64],
    work: &'s mut [f64],
    dissip: &'s mut [f64],
    pw: &'s mut [f64],
    phase: &'s mut [u32],
    gflow: &'s mut [f64],
    h_last: &'s mut [f64],
    ratio: &'s mut [u32],
    /// Whether the points have back stresses (`alpha` is empty without).
    has_alpha: bool,
    dim: usize,
}

impl<'s> PointArrays<'s> {
    /// The chunk of the next `m` points, the first of them point `start`.
    fn take(&mut self, start: usize, m: usize) -> QpChunk<'s> {
        let dim = self.dim;
        let (a, b) = core::mem::take(&mut self.tau).split_at_mut(6 * m);
        self.tau = b;
        let (al, alr) =
            core::mem::take(&mut self.alpha).split_at_mut(if self.has_alpha { 6 * m } else { 0 });
        self.alpha = alr;
        let (eb, ebr) = core::mem::take(&mut self.ebar).split_at_mut(m);
        self.ebar = ebr;
        let (tp, tpr) = core::mem::take(&mut self.temp).split_at_mut(m);
        self.temp = tpr;
        let (rt, rtr) = core::mem::take(&mut self.rate).split_at_mut(m);
        self.rate = rtr;
        let (wk, wkr) = core::mem::take(&mut self.work).split_at_mut(m);
        self.work = wkr;
        let (ds, dsr) = core::mem::take(&mut self.dissip).split_at_mut(m);
        self.dissip = dsr;
        let (p, pr) = core::mem::take(&mut self.pw).split_at_mut(dim * dim * m);
        self.pw = pr;
        let (ph, phr) = core::mem::take(&mut self.phase).split_at_mut(m);
        self.phase = phr;
        let (gf, gfr) = core::mem::take(&mut self.gflow).split_at_mut(m);
        self.gflow = gfr;
        let hm = if self.h_last.is_empty() {
            0
        } else {
            dim * dim * m
        };
        let (hl, hlr) = core::mem::take(&mut self.h_last).split_at_mut(hm);
        self.h_last = hlr;
        let rm = if self.ratio.is_empty() { 0 } else { m };
        let (ra, rar) = core::mem::take(&mut self.ratio).split_at_mut(rm);
        self.ratio = rar;
        QpChunk {
            start,
            tau: a,
            alpha: al,
            ebar: eb,
            temp: tp,
            rate: rt,
            work: wk,
            dissip: ds,
            pw: p,
            phase: ph,
            gflow: gf,
            h_last: hl,
            ratio: ra,
            events: heapless::Vec::new(),
            dropped: 0,
            error: None,
            paths: PathCounts::default(),
            fluid_ratio: 0.0,
        }
    }
}

/// What the point chunks reported ([`reduce`]).
struct PointReport {
    /// Summed over the own chunks.
    paths: PathCounts,
    /// The largest of the own chunks'.
    fluid_ratio: f64,
    /// The error at the lowest point: `(quantity, local point, value)`.
    first_err: Option<(Quantity, u32, f64)>,
    /// The own chunks' events in chunk order, with global point indices.
    events: heapless::Vec<Event, { CHUNK_EVENTS * 4 }>,
    dropped: u64,
}

/// Sum up the chunks' reports, the own chunks `own` (`[first, end)`) only but for the error,
/// and put each chunk's [`PathCounts::cost`] into `cost`.
fn reduce(
    chunks: &[QpChunk<'_>],
    own: (u32, u32),
    q_global: &[u32],
    cost: &mut heapless::Vec<u32, QP_CHUNKS>,
) -> PointReport {
    let mut r = PointReport {
        paths: PathCounts::default(),
        fluid_ratio: 0.0f64,
        first_err: None,
        events: heapless::Vec::new(),
        dropped: 0u64,
    };
    let (own0, own1) = (own.0 as usize, own.1 as usize);
    cost.clear();
    for (k, c) in chunks.iter().enumerate() {
        let _ = cost.push(u32::try_from(c.paths.cost()).unwrap_or(u32::MAX));
        // the error at the lowest point (the first in chunk order; halo chunks too, whose
        // errors their owners see as well)
        if let Some(e) = c.error {
            if r.first_err.is_none_or(|f| e.1 < f.1) {
                r.first_err = Some(e);
            }
        }
        if k < own0 || k >= own1 {
            continue;
        }
        r.paths.elastic += c.paths.elastic;
        r.paths.viscoplastic += c.paths.viscoplastic;
        r.paths.fluid += c.paths.fluid;
        r.paths.eroded += c.paths.eroded;
        r.paths.quiescent += c.paths.quiescent;
        r.paths.waiting += c.paths.waiting;
        r.paths.fluid_capped += c.paths.fluid_capped;
        r.paths.substeps += c.paths.substeps;
        r.paths.flows += c.paths.flows;
        if c.fluid_ratio > r.fluid_ratio {
            r.fluid_ratio = c.fluid_ratio;
        }
        r.dropped += c.dropped as u64;
        for e in c.events.iter() {
            let mut e = *e;
            if !q_global.is_empty() {
                e.point = q_global[e.point as usize];
            }
            if r.events.push(e).is_err() {
                r.dropped += 1;
            }
        }
    }
    r
}

impl Sim<'_> {
    /// The point stage of the step to `t_new` on `exec`: the chunks run in the fusion groups
    /// ([`Sim::fuse_for`]) when the solver sums forces as the points finish, else alone (a
    /// part of a split run). Returns the error at the lowest point, if any.
    pub(super) fn point_stage<E: Executor>(&mut self, exec: &E, t_new: f64) -> Option<StepError> {
        self.fuse_for(exec.workers());
        let dim = self.dim;
        let dt = self.dt;
        let ctx = QpCtx {
            dim,
            dt,
            t_limit: self.t_limit,
            skip: self.skip_quiescent,
            time: t_new,
            mat: &self.mat,
            grad: self.grad,
            nbr: self.nbr,
            qoff: self.qoff,
            wq: self.wq,
            xq: self.xq,
            qp_cell: self.qp_cell,
            scene: &self.scene,
            disp: self.disp,
            vel: self.vel,
            still: self.still,
            bulk: self.mat.density
                * self.scene.spec().bulk_viscosity
                * self.mat.dilatational_speed(),
            step: self.step + 1,
            nl: super::nonlocal::NlView::of(self.q_ncell, self.nl_avg, self.nl_cleave),
        };
        let has_alpha = !self.alpha.is_empty();
        let mut rest = PointArrays {
            tau: &mut *self.tau,
            alpha: &mut *self.alpha,
            ebar: &mut *self.ebar,
            temp: &mut *self.temp,
            rate: &mut *self.rate,
            work: &mut *self.work,
            dissip: &mut *self.dissip,
            pw: &mut *self.pw,
            phase: &mut *self.phase,
            gflow: &mut *self.gflow,
            h_last: &mut *self.h_last,
            ratio: &mut *self.q_ratio,
            has_alpha,
            dim,
        };
        let mut chunks: heapless::Vec<QpChunk<'_>, QP_CHUNKS> = heapless::Vec::new();
        for w in self.qp_chunks.windows(2) {
            let (s, e) = (w[0] as usize, w[1] as usize);
            let _ = chunks.push(rest.take(s, e - s));
        }
        let fused = !self.f_slot.is_empty();
        if fused {
            run_fused(
                exec,
                qp_stage_with,
                &ctx,
                &mut chunks,
                &mut *self.fsum,
                &*self.f_slot,
                &self.fuse_chunk,
                &self.fuse_base,
            );
        } else {
            let f: &(dyn Fn(&mut QpChunk<'_>) + Sync) = &|c| qp_stage(&ctx, c);
            exec.for_each(&mut chunks, f);
        }
        let report = reduce(
            &chunks,
            self.qp_own_chunks,
            self.q_global,
            &mut self.chunk_cost,
        );
        drop(chunks);
        self.record(report)
    }

    /// Keep what the point chunks reported and turn their error into the step's.
    fn record(&mut self, r: PointReport) -> Option<StepError> {
        self.paths = r.paths;
        self.fluid_ratio = r.fluid_ratio;
        let mut dropped = r.dropped;
        for e in r.events {
            if self.events.push_back(e).is_err() {
                dropped += 1;
            }
        }
        self.events_dropped += dropped;
        r.first_err.map(|(qty, q, v)| {
            let at = [
                self.xq[3 * q as usize],
                self.xq[3 * q as usize + 1],
                self.xq[3 * q as usize + 2],
            ];
            self.fail(qty, self.global_qpoint(q as usize), at, v)
        })
    }

    /// Switch the quiescent-point skip (on by default; the results are the same bits either
    /// way, only the work differs — for benchmarks and the determinism test).
    pub fn set_quiescent_skip(&mut self, on: bool) {
        self.skip_quiescent = on;
    }
}
