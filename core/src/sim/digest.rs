//! The state digest: FNV-1a 64 over the bits of every state value, the determinism tests'
//! fingerprint (see `docs/determinism.md`).

use super::Sim;

impl Sim<'_> {
    /// FNV-1a digest over the bits of every state value and the event log.
    pub fn digest(&self) -> (u64, u64) {
        let mut h = crate::digest::Fnv::new();
        h.u64(self.step);
        h.f64(self.time);
        h.f64(self.w_ext);
        self.digest_rod(&mut h);
        let phase = self.digest_slices(|v| h.f64s(v));
        h.u32s(phase);
        for e in self.events.iter() {
            h.f64(e.time);
            h.u32(e.point);
            h.u32(e.kind as u32);
        }
        (h.count(), h.finish())
    }

    /// The projectile's state (nothing without one): hashed after the external work, once
    /// (every part of a split run holds the same rod; its host hashes rank 0's).
    pub fn digest_rod(&self, h: &mut crate::digest::Fnv) {
        if self.rod.is_none() {
            return;
        }
        h.f64s(self.rod_u);
        h.f64s(self.rod_v);
        h.u32(self.contact.on as u32);
        h.f64(self.contact.impulse);
        h.f64(self.contact.work);
    }

    /// The own state arrays in the order [`Sim::digest`] hashes them: `f64s` gets ten
    /// slices, the phases are returned. A distributed host hashes every part's slices in rank
    /// order after the step, time and external work, then the merged event log.
    pub fn digest_slices(&self, mut f64s: impl FnMut(&[f64])) -> &[u32] {
        let (p0, p1) = (
            self.own_p.0 as usize * self.dim,
            self.own_p.1 as usize * self.dim,
        );
        let (q0, q1) = (self.own_q.0 as usize, self.own_q.1 as usize);
        f64s(&self.disp[p0..p1]);
        f64s(&self.vel[p0..p1]);
        f64s(&self.acc[p0..p1]);
        f64s(&self.tau[6 * q0..6 * q1]);
        f64s(if self.alpha.is_empty() {
            &[]
        } else {
            &self.alpha[6 * q0..6 * q1]
        });
        for a in [
            &*self.ebar,
            &*self.temp,
            &*self.rate,
            &*self.work,
            &*self.dissip,
        ] {
            f64s(&a[q0..q1]);
        }
        &self.phase[q0..q1]
    }
}
