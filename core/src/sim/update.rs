//! One Gauss point's update: `F` and `Ḟ` gathered from the neighbours, the mid-step velocity
//! gradient, the material update (solid or band fluid), its work and heat, and the weighted
//! nominal stress the force stage reads. Also the quiescent skip, which leaves a point at
//! rest with every neighbour at rest untouched (the same bits either way).

use super::qp::{QpChunk, QpCtx};
use super::Sim;
use crate::error::Quantity;
use crate::event::{Event, EventKind};
use crate::linalg::{inverse, sym_dot, Sym, M3};
use crate::material::{self, Path, Phase, PointState, Transition};

/// A Gauss point hotter than this (K) stops the step with [`Quantity::Temperature`]: the
/// model has no melting or vaporisation (iron melts at 1811 K and boils at 3134 K), so such a
/// state is outside its physics, and in practice it is a local runaway that the global energy
/// balance does not see (at 0.0625 mm along the zrr band path the band fluid at the notch tip
/// heated to 26 000 K by 30 µs while the balance stayed at 3e-4; docs/validation.md).
pub const T_LIMIT: f64 = 5000.0;

/// `F` and `Ḟ` at point `q` by gathering over its neighbours (`D` = 2 or 3 in-plane axes).
/// `RATE = false` gathers `F` alone and leaves `Ḟ` zero: multi-rate stepping takes `Ḟ` from
/// the displacement gradients instead (`kinematics`), so the velocities are not read.
#[inline(always)]
fn gather_f<const D: usize, const RATE: bool>(ctx: &QpCtx<'_>, q: usize) -> (M3, M3) {
    let mut f = [[0.0f64; D]; D];
    let mut fd = [[0.0f64; D]; D];
    let base = ctx.qoff[q] as usize;
    let n = ctx.qoff[q + 1] as usize - base;
    let g = &ctx.grad[base * D..(base + n) * D];
    let ids = &ctx.nbr[base..base + n];
    for (j, &p) in ids.iter().enumerate() {
        crate::prefetch::ahead(g, j * D);
        let p = p as usize;
        let gj = &g[j * D..j * D + D];
        let dj = &ctx.disp[p * D..p * D + D];
        if RATE {
            let vj = &ctx.vel[p * D..p * D + D];
            for a in 0..D {
                for b in 0..D {
                    f[a][b] += dj[a] * gj[b];
                    fd[a][b] += vj[a] * gj[b];
                }
            }
        } else {
            for a in 0..D {
                for b in 0..D {
                    f[a][b] += dj[a] * gj[b];
                }
            }
        }
    }
    let mut ff = crate::linalg::I3;
    let mut ffd = [[0.0; 3]; 3];
    for a in 0..D {
        for b in 0..D {
            ff[a][b] += f[a][b];
            ffd[a][b] = fd[a][b];
        }
    }
    (ff, ffd)
}

#[inline(always)]
pub(super) fn load(c: &QpChunk<'_>, l: usize) -> PointState {
    let mut tau = [0.0; 6];
    tau.copy_from_slice(&c.tau[6 * l..6 * l + 6]);
    let mut alpha = [0.0; 6];
    if !c.alpha.is_empty() {
        alpha.copy_from_slice(&c.alpha[6 * l..6 * l + 6]);
    }
    PointState {
        tau,
        alpha,
        ebar: c.ebar[l],
        temp: c.temp[l],
        rate: c.rate[l],
        phase: Phase::from_u32(c.phase[l]),
    }
}

#[inline(always)]
pub(super) fn store(c: &mut QpChunk<'_>, l: usize, s: &PointState) {
    c.tau[6 * l..6 * l + 6].copy_from_slice(&s.tau);
    if !c.alpha.is_empty() {
        c.alpha[6 * l..6 * l + 6].copy_from_slice(&s.alpha);
    }
    c.ebar[l] = s.ebar;
    c.temp[l] = s.temp;
    c.rate[l] = s.rate;
    c.phase[l] = s.phase as u32;
}

/// Whether point `l` is untouched (stress exactly +0, ε̄ = 0, T = T₀, no rate) and every
/// neighbour is at rest. Then F = 1 and Ḟ = 0 exactly, the update maps +0 to +0 and adds no
/// work, so skipping it leaves the same bits (the pinned digests check this).
#[inline]
fn quiescent(ctx: &QpCtx<'_>, c: &QpChunk<'_>, l: usize) -> bool {
    if c.ebar[l] != 0.0
        || c.rate[l] != 0.0
        || c.temp[l] != ctx.mat.t0
        || c.tau[6 * l..6 * l + 6].iter().any(|t| t.to_bits() != 0)
    {
        return false;
    }
    if !c.alpha.is_empty() && c.alpha[6 * l..6 * l + 6].iter().any(|t| t.to_bits() != 0) {
        return false;
    }
    let dd = ctx.dim * ctx.dim;
    if !c.h_last.is_empty()
        && c.h_last[l * dd..(l + 1) * dd]
            .iter()
            .any(|t| t.to_bits() != 0)
    {
        return false;
    }
    let q = c.start + l;
    // (the regularised band: a neighbourhood that has heated or strained could turn the
    // point fluid through its averages, so such a point is updated)
    if let Some(nl) = &ctx.nl {
        let a = nl.at(q);
        if a.temp != ctx.mat.t0 || a.ebar != 0.0 || a.rate != 0.0 {
            return false;
        }
    }
    // (one word a neighbour: reading their displacements and velocities cost about as much
    // as the update the test saves)
    ctx.nbr[ctx.qoff[q] as usize..ctx.qoff[q + 1] as usize]
        .iter()
        .all(|&p| ctx.still[p as usize] != 0)
}

/// `F⁻¹` and `J = det F` at the end of the step, and the rate of deformation `D` and spin
/// `W` of the mid-step velocity gradient `L = Ḟ (F^{n+½})⁻¹` (eqs. 41-43).
struct Kinematics {
    finv: M3,
    jac: f64,
    d: Sym,
    w: M3,
}

/// Update one Gauss point (local index `l` in the chunk).
#[inline]
pub(super) fn qp_update(ctx: &QpCtx<'_>, c: &mut QpChunk<'_>, l: usize) -> Option<Transition> {
    let q = c.start + l;
    if c.phase[l] == Phase::Cleaved as u32 {
        c.paths.eroded += 1;
        return None;
    }
    // (multi-rate: a point not due adds no force this step; a due one steps over its own
    // interval `r Δt`)
    let r = c.ratio.get(l).copied().unwrap_or(1);
    if r > 1 && !ctx.step.is_multiple_of(r as u64) {
        let dd = ctx.dim * ctx.dim;
        c.pw[l * dd..(l + 1) * dd].fill(0.0);
        c.paths.waiting += 1;
        return None;
    }
    if ctx.skip && quiescent(ctx, c, l) {
        c.paths.quiescent += 1;
        return None;
    }
    let dt = if r > 1 { ctx.dt * r as f64 } else { ctx.dt };
    let k = kinematics(ctx, c, l, dt)?;
    let d = k.d;
    let mut s = load(c, l);
    let tau_old = s.tau;
    let t_old = s.temp;
    let tr = material_update(ctx, c, l, &k, &mut s, dt);
    let wq = ctx.wq[q];
    let mut tmid = [0.0; 6];
    for i in 0..6 {
        tmid[i] = 0.5 * (tau_old[i] + s.tau[i]);
    }
    c.work[l] += wq * dt * sym_dot(&tmid, &d);
    if ctx.mat.taylor_quinney > 0.0 && s.temp != t_old && s.phase != Phase::Cleaved {
        c.dissip[l] += wq * (s.temp - t_old) * ctx.mat.density * ctx.mat.specific_heat
            / ctx.mat.taylor_quinney;
    }
    let tsum = s.tau[0] + s.tau[1] + s.tau[2] + s.tau[3] + s.tau[4] + s.tau[5] + s.temp + s.ebar;
    if !tsum.is_finite() {
        c.error = Some((Quantity::Stress, q as u32, tsum));
        return None;
    }
    if !(s.temp <= ctx.t_limit) {
        c.error = Some((Quantity::Temperature, q as u32, s.temp));
        return None;
    }
    store(c, l, &s);
    nominal_stress(ctx, c, l, wq, &s, &k, dt);
    if r > 1 {
        // A point of the band fluid steps at the finest rate from now on: its viscous
        // stable step is the fluid's own (`material::fluid_step_ratio`), and its fine
        // neighbours' band runs through it. The impulse covers the interval to the point's
        // next update, as the asynchronous variational integrator's does (`r` is a power of
        // two: exact).
        let next = if s.phase == Phase::Band { 1 } else { r };
        c.ratio[l] = next;
        if next > 1 {
            let dd = ctx.dim * ctx.dim;
            for v in c.pw[l * dd..(l + 1) * dd].iter_mut() {
                *v *= next as f64;
            }
        }
    }
    log_event(ctx, c, q, tr)
}

/// The kinematics of point `l` over the step `dt` from the current displacements and
/// velocities: `None`, with the chunk's error set, if `F` or `F^{n+½}` is singular. Under
/// multi-rate stepping `Ḟ = (H − H_last) / dt` from the displacement gradient the point last
/// saw (its interval spans several particle steps, so the current velocities are not its
/// mean rate), and `H` is kept for its next update.
#[inline(always)]
fn kinematics(ctx: &QpCtx<'_>, c: &mut QpChunk<'_>, l: usize, dt: f64) -> Option<Kinematics> {
    let q = c.start + l;
    let (f, mut fd) = match (ctx.dim == 2, c.h_last.is_empty()) {
        (true, true) => gather_f::<2, true>(ctx, q),
        (true, false) => gather_f::<2, false>(ctx, q),
        (false, true) => gather_f::<3, true>(ctx, q),
        (false, false) => gather_f::<3, false>(ctx, q),
    };
    if !c.h_last.is_empty() {
        let dim = ctx.dim;
        let hl = &mut c.h_last[l * dim * dim..(l + 1) * dim * dim];
        for a in 0..dim {
            for b in 0..dim {
                let h = f[a][b] - if a == b { 1.0 } else { 0.0 };
                fd[a][b] = (h - hl[a * dim + b]) / dt;
                hl[a * dim + b] = h;
            }
        }
    }
    let mut fmid = f;
    for a in 0..3 {
        for b in 0..3 {
            fmid[a][b] -= 0.5 * dt * fd[a][b];
        }
    }
    let Some((fmid_inv, _)) = inverse(&fmid) else {
        c.error = Some((Quantity::Jacobian, q as u32, crate::linalg::det(&fmid)));
        return None;
    };
    let Some((finv, jac)) = inverse(&f) else {
        c.error = Some((Quantity::Jacobian, q as u32, crate::linalg::det(&f)));
        return None;
    };
    let l_ = crate::linalg::mul(&fd, &fmid_inv);
    let (d, w) = crate::linalg::split_velocity_gradient(&l_);
    Some(Kinematics { finv, jac, d, w })
}

/// The material update of point `l` into `s`: the band fluid's viscous update (its viscosity
/// capped at the stable step ratio) or the solid's rate-tangent update, counted by path.
#[inline(always)]
fn material_update(
    ctx: &QpCtx<'_>,
    c: &mut QpChunk<'_>,
    l: usize,
    k: &Kinematics,
    s: &mut PointState,
    dt: f64,
) -> Transition {
    let q = c.start + l;
    let dim = ctx.dim;
    let (finv, jac, d, w) = (&k.finv, k.jac, &k.d, &k.w);
    // the cell sizes of the point's block: read by the band fluid's step ratio and by the
    // band width (nothing else needs them)
    let fluid = s.phase == Phase::Band;
    let h = if fluid || ctx.mat.band_width > 0.0 {
        ctx.scene.blocks()[ctx.scene.locate(ctx.qp_cell[q]).0].h
    } else {
        [0.0; 3]
    };
    // (the band width's scaled constants where the cell, its smallest in-plane extent, is
    // wider than the band)
    let scaled = if ctx.mat.band_width > 0.0 {
        ctx.mat.band_scaled(h[0].min(h[1]))
    } else {
        None
    };
    let mat = scaled.as_ref().unwrap_or(ctx.mat);
    let (path, tr) = if fluid {
        // F⁻¹ at the end of the step: the one the nominal stress below uses
        let r = material::fluid_step_ratio(mat, finv, &h, dt, dim);
        if r > c.fluid_ratio {
            c.fluid_ratio = r;
        }
        let (mu, capped) = material::fluid_viscosity(mat, r);
        if capped {
            c.paths.fluid_capped += 1;
        }
        material::update_fluid(mat, mu, s, d, jac, dt);
        (Path::Fluid, Transition::None)
    } else {
        let g = &mut c.gflow[l];
        let (p, t, effort) = match &ctx.nl {
            Some(nl) => material::update_nonlocal(mat, s, d, w, jac, dt, dim, g, &nl.at(q)),
            None => material::update_cached(mat, s, d, w, jac, dt, dim, g),
        };
        c.paths.substeps += effort.substeps as u64;
        c.paths.flows += effort.flows as u64;
        (p, t)
    };
    match path {
        Path::Elastic => c.paths.elastic += 1,
        Path::Viscoplastic => c.paths.viscoplastic += 1,
        Path::Fluid => c.paths.fluid += 1,
        Path::Eroded => c.paths.eroded += 1,
    }
    tr
}

/// Nominal stress times weight `wq` of point `l`: `Pw[j][i] = w Σ_k F⁻¹[j][k] τ[k][i]`, τ with
/// the bulk viscosity's `τ_q = ρ₀ b₁ ℓ c_d (tr D) 1` under compression (not stored; its work
/// is internal work, all of it dissipated).
#[inline(always)]
fn nominal_stress(
    ctx: &QpCtx<'_>,
    c: &mut QpChunk<'_>,
    l: usize,
    wq: f64,
    s: &PointState,
    k: &Kinematics,
    dt: f64,
) {
    let q = c.start + l;
    let dim = ctx.dim;
    let (finv, d) = (&k.finv, &k.d);
    let mut tm = crate::linalg::sym_to_m3(&s.tau);
    if ctx.bulk > 0.0 {
        let trd = d[0] + d[1] + d[2];
        if trd < 0.0 {
            // the smallest cell size of the point's block, the length the step reduction of
            // `Scene::dt` assumes
            let h = ctx.scene.blocks()[ctx.scene.locate(ctx.qp_cell[q]).0].h;
            let mut ell = h[0];
            for &hd in &h[1..dim] {
                ell = ell.min(hd);
            }
            let tq = ctx.bulk * ell * trd;
            for a in 0..3 {
                tm[a][a] += tq;
            }
            c.work[l] += wq * dt * tq * trd;
            c.dissip[l] += wq * dt * tq * trd;
        }
    }
    let pw = &mut c.pw[l * dim * dim..(l + 1) * dim * dim];
    for j in 0..dim {
        for i in 0..dim {
            let mut acc = 0.0;
            for kk in 0..dim {
                acc += finv[j][kk] * tm[kk][i];
            }
            pw[j * dim + i] = wq * acc;
        }
    }
}

/// Log the event of point `q`'s transition `tr`, if any.
#[inline(always)]
pub(super) fn log_event(
    ctx: &QpCtx<'_>,
    c: &mut QpChunk<'_>,
    q: usize,
    tr: Transition,
) -> Option<Transition> {
    let kind = match tr {
        Transition::None => return Some(tr),
        Transition::BandOnset => EventKind::BandOnset,
        Transition::Softened => EventKind::Softened,
        Transition::Cleavage => EventKind::Cleavage,
    };
    let ev = Event {
        time: ctx.time,
        point: q as u32,
        kind,
        at: [ctx.xq[3 * q], ctx.xq[3 * q + 1], ctx.xq[3 * q + 2]],
    };
    if c.events.push(ev).is_err() {
        c.dropped += 1;
    }
    Some(tr)
}

impl Sim<'_> {
    /// Set the temperature limit (default [`T_LIMIT`]; `f64::INFINITY` disables the check).
    pub fn set_temperature_limit(&mut self, t: f64) {
        self.t_limit = t;
    }
}
