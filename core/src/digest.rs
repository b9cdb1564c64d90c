//! FNV-1a 64 digests over the bits of state values, for the determinism contract.

/// FNV-1a 64 hasher.
#[derive(Clone, Copy, Debug)]
pub struct Fnv {
    h: u64,
    count: u64,
}

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv {
    /// Start a digest.
    pub const fn new() -> Self {
        Self {
            h: 0xcbf2_9ce4_8422_2325,
            count: 0,
        }
    }
    /// The running state `(hash, values absorbed)`, to continue the digest elsewhere (a split
    /// run passes it from rank to rank).
    pub const fn state(&self) -> (u64, u64) {
        (self.h, self.count)
    }
    /// Continue from a [`Fnv::state`].
    pub const fn from_state(h: u64, count: u64) -> Self {
        Self { h, count }
    }
    /// Absorb bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        for x in b {
            self.h ^= *x as u64;
            self.h = self.h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Absorb one `u64`.
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
        self.count += 1;
    }
    /// Absorb one `u32`.
    pub fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
        self.count += 1;
    }
    /// Absorb one `f64` by its bits; every NaN maps to one canonical pattern (NaN payloads
    /// differ between targets).
    pub fn f64(&mut self, v: f64) {
        let bits = if v.is_nan() {
            0x7ff8_0000_0000_0000
        } else {
            v.to_bits()
        };
        self.u64(bits);
    }
    /// Absorb a slice of `f64`.
    pub fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
    /// Absorb a slice of `u32`.
    pub fn u32s(&mut self, v: &[u32]) {
        for x in v {
            self.u32(*x);
        }
    }
    /// The digest.
    pub fn finish(&self) -> u64 {
        self.h
    }
    /// Values absorbed.
    pub fn count(&self) -> u64 {
        self.count
    }
}

/// Version of what [`crate::Sim::digest`] hashes and how (docs/determinism.md): a checkpoint
/// records it, so a digest saved with one scheme is never compared with another's.
pub const SCHEME: u32 = 1;
