//! The central-difference update of the particle arrays: the kick `v += Δt a` and the drift
//! `u += Δt v`, each word updated alone, in blocks run on the executor.

use super::Sim;
use crate::error::{Quantity, StepError};
use crate::exec::{Executor, MAX_CHUNKS, PARTICLE_CHUNK};

impl Sim<'_> {
    /// The kick `v^{n+½} = v^{n−½} + Δt a^n`, the velocity constraints at `t^{n+½}`, and the
    /// velocity check: the first error of the constraints or the first velocity component
    /// over the limit (half the dilatational wave speed).
    pub(super) fn kick<E: Executor>(&mut self, exec: &E) -> Option<StepError> {
        let dt = self.dt;
        let dim = self.dim;
        advance(exec, dim, self.vel, self.acc, dt, &mut []);
        self.rod_kick();
        let mut bad_v = self.apply_boundaries(self.time + 0.5 * dt, dt).err();
        for i in 0..self.vel.len() {
            if bad_v.is_some() {
                break;
            }
            let v = self.vel[i];
            if !(libm::fabs(v) <= self.v_limit) {
                let p = i / dim;
                bad_v = Some(self.fail(
                    Quantity::Velocity,
                    self.global_particle(p),
                    [self.x0[3 * p], self.x0[3 * p + 1], self.x0[3 * p + 2]],
                    v,
                ));
                break;
            }
        }
        bad_v
    }

    /// The drift `d^{n+1} = d^n + Δt v^{n+½}`, marking the particles at rest (`still`).
    pub(super) fn drift<E: Executor>(&mut self, exec: &E) {
        advance(exec, self.dim, self.disp, self.vel, self.dt, self.still);
        self.rod_drift();
    }
}

/// One block of [`advance`] (`still` empty for the kick).
struct Advance<'a> {
    y: &'a mut [f64],
    x: &'a [f64],
    still: &'a mut [u32],
}

/// `y += a · x` over the particles on `exec`: the kick (`v += Δt a`) and the drift
/// (`u += Δt v`). A non-empty `still` (the drift) is set to 1 for a particle whose every
/// component of `y` and `x` is `±0` after the update, else 0. One block on a single worker;
/// on several, blocks of whole particles, about `3 ·` [`PARTICLE_CHUNK`] words (larger
/// blocks for a scene with over [`MAX_CHUNKS`] of them), so that an executor that gives each
/// worker a contiguous run of blocks (the host's team) updates the particles its points read
/// next, in its own core's cache. Each word is updated alone: the bits do not depend on the
/// blocks.
fn advance<E: Executor>(exec: &E, dim: usize, y: &mut [f64], x: &[f64], a: f64, still: &mut [u32]) {
    let flags = !still.is_empty();
    let mut n = y.len().min(x.len()) / dim;
    if flags {
        n = n.min(still.len());
    }
    let per = if exec.workers() <= 1 {
        n.max(1)
    } else {
        (3 * PARTICLE_CHUNK / dim).max(n.div_ceil(MAX_CHUNKS))
    };
    let mut blocks: heapless::Vec<Advance<'_>, MAX_CHUNKS> = heapless::Vec::new();
    let (mut yr, mut xr) = (&mut y[..dim * n], &x[..dim * n]);
    let mut sr = if flags { &mut still[..n] } else { still };
    while !yr.is_empty() {
        let m = per.min(yr.len() / dim);
        let (yb, yrest) = core::mem::take(&mut yr).split_at_mut(dim * m);
        let (xb, xrest) = xr.split_at(dim * m);
        let (sb, srest) = core::mem::take(&mut sr).split_at_mut(if flags { m } else { 0 });
        yr = yrest;
        xr = xrest;
        sr = srest;
        let pushed = blocks.push(Advance {
            y: yb,
            x: xb,
            still: sb,
        });
        debug_assert!(
            pushed.is_ok(),
            "at most MAX_CHUNKS blocks by the choice of `per`"
        );
    }
    exec.for_each(&mut blocks, &|b: &mut Advance<'_>| {
        if b.still.is_empty() {
            for (y, x) in b.y.iter_mut().zip(b.x.iter()) {
                *y += a * *x;
            }
            return;
        }
        for (p, s) in b.still.iter_mut().enumerate() {
            let mut rest = true;
            for i in dim * p..dim * p + dim {
                b.y[i] += a * b.x[i];
                rest &= b.y[i] == 0.0 && b.x[i] == 0.0;
            }
            *s = rest as u32;
        }
    });
}
