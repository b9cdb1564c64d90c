//! A read hint for the streams the step walks in order: the shape-function gradients.
//!
//! The point stage reads each point's gradients in order while it reads its neighbours'
//! displacements and velocities by index. On the benchmark machine (a KVM guest) the hardware
//! prefetcher did not keep ahead of that gradient stream: a software prefetch about 1.5 KiB
//! ahead made the 3D step 1.45× faster (docs/benchmarks.md, "Prefetching the gradient
//! stream"). A hint changes no value, so every target gives the same bits; off x86-64 it
//! compiles to nothing.

/// How far ahead of the current read the stream is prefetched, in `f64` words (1.5 KiB: about
/// one 3D point's gradients, four 2D points'). Measured on the 3D plane wave, one run each:
/// 256 B, 512 B, 768 B, 1.3 KiB and 2 KiB ahead gave 0.23, 0.25, 0.25-0.26, 0.29 and 0.28 M
/// particle-steps/s; this distance 0.23-0.27 in an A/B (the VM varies by ±15 %). The hint is
/// issued once per neighbour, 3-4 times per cache line (a repeat to a line already requested
/// costs an instruction); issuing it once per line was not tried.
pub const AHEAD: usize = 192;

/// Hint that `s[i + AHEAD]` will be read soon. Never faults, whatever the index.
#[inline(always)]
pub fn ahead(s: &[f64], i: usize) {
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    // SAFETY: `_mm_prefetch` only hints the cache and never faults (an address past the
    // slice, or unmapped, is ignored); `wrapping_add` makes no claim on the allocation.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
            s.as_ptr().wrapping_add(i + AHEAD) as *const i8,
        );
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, i);
}
