//! Slot geometry: whether a point lies in a slot's removed material and whether a segment
//! crosses a cut (the kernel visibility criterion).

use super::{Scene, Slot};

impl Scene {
    /// Whether a point is inside the removed material of a slot.
    pub fn in_slot(&self, x: &[f64; 3]) -> bool {
        self.spec
            .slots
            .iter()
            .any(|s| s.width > 0.0 && near_box(x, s) && dist_to_segment(x, s) < 0.5 * s.width)
    }

    /// Whether the segment from `x` to `y` crosses a cut (visibility criterion).
    #[inline]
    pub fn blocked(&self, x: &[f64; 3], y: &[f64; 3]) -> bool {
        self.spec.slots.iter().any(|s| segments_cross(x, y, s))
    }
}

/// Whether `x` lies within the slot's width (plus a rounding slack) of the box around its
/// centre line: a cheap test that is false only where `dist_to_segment(x, s) < width / 2`
/// cannot hold. The exact distance to a segment is at least the distance to its bounding
/// box. The computed one measures from a computed closest point `a + t (b − a)`, with `t`
/// clamped to [0, 1], which can lie a few ulps *of the coordinates* outside that box (for a
/// very thin slot the computed distance can then be 0 where the exact one exceeds `width/2`).
/// The slack, `1e-9` of the coordinates' magnitudes, covers those ulps by far, so
/// [`Scene::in_slot`] keeps every bit of its answer (NaN coordinates give `false`, as the
/// distance test does; an infinite one gives an infinite slack and the distance test).
#[inline]
fn near_box(x: &[f64; 3], s: &Slot) -> bool {
    let scale = libm::fabs(x[0])
        + libm::fabs(x[1])
        + libm::fabs(s.a[0])
        + libm::fabs(s.a[1])
        + libm::fabs(s.b[0])
        + libm::fabs(s.b[1]);
    let slack = s.width + 1e-9 * scale;
    (0..2).all(|d| x[d] >= s.a[d].min(s.b[d]) - slack && x[d] <= s.a[d].max(s.b[d]) + slack)
}

fn dist_to_segment(x: &[f64; 3], s: &Slot) -> f64 {
    let (dx, dy) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
    let l2 = dx * dx + dy * dy;
    let mut t = ((x[0] - s.a[0]) * dx + (x[1] - s.a[1]) * dy) / l2;
    t = t.clamp(0.0, 1.0);
    libm::hypot(x[0] - (s.a[0] + t * dx), x[1] - (s.a[1] + t * dy))
}

/// Whether segment `p`-`q` (x-y projection) properly crosses the slot's centre line.
#[inline]
fn segments_cross(p: &[f64; 3], q: &[f64; 3], s: &Slot) -> bool {
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let (p2, q2) = ([p[0], p[1]], [q[0], q[1]]);
    let d1 = orient(s.a, s.b, p2);
    let d2 = orient(s.a, s.b, q2);
    let d3 = orient(p2, q2, s.a);
    let d4 = orient(p2, q2, s.b);
    // Strict on the cut line (points never lie on it: particles and Gauss points are
    // removed within the slot, and a zero-width crack is placed off the lattice lines);
    // inclusive at the cut ends so a point exactly level with the tip is blocked.
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 >= 0.0 && d4 <= 0.0) || (d3 <= 0.0 && d4 >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::hash_unit;

    /// The bare test of `in_slot`, without the box prefilter.
    fn bare(x: &[f64; 3], s: &Slot) -> bool {
        s.width > 0.0 && dist_to_segment(x, s) < 0.5 * s.width
    }

    fn filtered(x: &[f64; 3], s: &Slot) -> bool {
        s.width > 0.0 && near_box(x, s) && dist_to_segment(x, s) < 0.5 * s.width
    }

    /// The box prefilter of `in_slot` never changes its answer: over slots of several widths
    /// and tilts, and points scattered near and far (a quarter of them on the capsule's side
    /// edge), the filtered test equals the bare distance test.
    #[test]
    fn slot_box_prefilter_keeps_every_answer() {
        let slots = [
            Slot {
                a: [0.0, 0.05],
                b: [0.05, 0.05],
                width: 3e-4,
            },
            Slot {
                a: [0.01, -0.02],
                b: [0.03, 0.04],
                width: 1e-3,
            },
            Slot {
                a: [-0.1, 0.3],
                b: [0.2, -0.1],
                width: 1e-15,
            },
        ];
        let (mut checked, mut inside) = (0u32, 0u32);
        for s in &slots {
            let (dx, dy) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
            let l = libm::hypot(dx, dy);
            let (nx, ny) = (-dy / l, dx / l);
            for k in 0..20_000u32 {
                let (u, v) = (hash_unit(7, k, 0), hash_unit(7, k, 1));
                // along the slot (t outside [0, 1] past the ends), a few widths off it or
                // exactly half a width off it
                let t = 1.4 * u - 0.2;
                let off = if k % 4 == 0 {
                    0.5 * s.width
                } else {
                    (4.0 * v - 2.0) * s.width.max(1e-6)
                };
                let x = [s.a[0] + t * dx + off * nx, s.a[1] + t * dy + off * ny, 0.0];
                assert_eq!(bare(&x, s), filtered(&x, s), "slot {s:?}, point {x:?}");
                checked += 1;
                inside += bare(&x, s) as u32;
            }
        }
        // the cases are not all on one side
        assert!(
            inside > 1000 && checked - inside > 1000,
            "{inside} of {checked}"
        );
        assert!(!near_box(&[0.5, 0.5, 0.0], &slots[0]));
        assert!(!near_box(&[f64::NAN, 0.05, 0.0], &slots[0]));
    }

    /// At a thin slot's end cap the computed closest point `a + 1 · (b − a)` is not `b`: a
    /// point there computes distance 0 although it lies outside the capsule's exact box (the
    /// case a review found). Only the rounding slack keeps it in the slot, as the bare test
    /// has it; the end caps are probed ulp by ulp.
    #[test]
    fn slot_box_prefilter_covers_the_end_caps_rounding() {
        let s = Slot {
            a: [0.09212216515015587, 0.09343785131134136],
            b: [0.7226371791859648, 0.7311584743906187],
            width: 4.5378437089743215e-18,
        };
        let x = [0.7226371791859647, 0.7311584743906188, 0.0];
        assert!(bare(&x, &s), "the computed distance is 0");
        assert!(
            x[1] > s.b[1] + 0.5 * s.width,
            "outside the capsule's exact box"
        );
        assert!(filtered(&x, &s));
        // end caps: the computed far end and the near end, ± a few ulps, for slots thinner
        // than an ulp of their coordinates and with ends of different magnitudes
        let ulp_step = |v: f64, k: i64| f64::from_bits((v.to_bits() as i64 + k) as u64);
        let mut hits = 0u32;
        for (i, a0) in [1e-3f64, 0.09212216515015587, 3.7, 250.0]
            .iter()
            .enumerate()
        {
            for (j, b0) in [0.7226371791859648f64, 12.5, 1e4].iter().enumerate() {
                let a = [*a0, 0.5 * a0 + 0.013 * i as f64];
                let b = [*b0, 1.01 * b0 + 0.07 * j as f64];
                for w in [1e-20, 1e-18, 1e-16] {
                    let s = Slot { a, b, width: w };
                    let far = [a[0] + (b[0] - a[0]), a[1] + (b[1] - a[1])];
                    for end in [far, b, a] {
                        for kx in -3..=3 {
                            for ky in -3..=3 {
                                let x = [ulp_step(end[0], kx), ulp_step(end[1], ky), 0.0];
                                assert_eq!(bare(&x, &s), filtered(&x, &s), "{s:?} {x:?}");
                                hits += bare(&x, &s) as u32;
                            }
                        }
                    }
                }
            }
        }
        assert!(hits > 0);
    }
}
