//! Where the fusion groups' borders go: equal shares of a deterministic work estimate.
//!
//! A point next to a shear band costs many times a fresh elastic point: its rate-tangent
//! update is sub-stepped (14 sub-steps took 2157 ns in the material bench, against 48 ns
//! for a fresh elastic update and about 77 ns of gather and scatter around either), and
//! every point that has yielded evaluates its flow stress (a `pow`, an `exp`). So two
//! groups of equal point counts carry unequal work once a plate yields near its notch: on
//! the zrr plate at 33 m/s the helper thread waited 12 % of its time before this.
//! [`crate::PathCounts::cost`] prices each point chunk's last step with the weights below,
//! and [`cost_borders`] splits the chunks into consecutive groups of about equal cost. The
//! borders change only the work, never a bit (see `Sim::fuse_for`).

use crate::exec::MAX_GROUPS;

/// [`crate::PathCounts::cost`] of any point: the loop and the phase test (an eroded point
/// costs this: 11.6 ns in the material bench; its force scatter adds nothing and is
/// skipped).
pub const COST_POINT: u64 = 12;
/// [`crate::PathCounts::cost`] of the quiescent test of a skipped point beyond
/// [`COST_POINT`]: its state, and one word a neighbour (`Sim::still`). Calibrated by timing
/// the two fusion groups one after the other on one core (zrr 0.5 mm, the first 12.8 µs,
/// the wave's front between them): with a quiescent point priced at 25 in all the group
/// times were in the ratio 0.96, at 55 (this plus [`COST_POINT`]) 1.00
/// (docs/benchmarks.md).
pub const COST_QUIESCENT: u64 = 43;
/// [`crate::PathCounts::cost`] of an update beyond [`COST_POINT`]: the gather of `F` and
/// `Ḟ`, the inverses, a fresh elastic material update (48 ns measured), the nominal stress
/// and the force scatter; about 125 ns in all for a fresh elastic point on the zrr plate.
pub const COST_UPDATE: u64 = 113;
/// [`crate::PathCounts::cost`] of a viscoplastic sub-step beyond an elastic one (130-154 ns
/// each measured, one to [`crate::material::MAX_SUBSTEPS`] of them).
pub const COST_SUBSTEP: u64 = 100;
/// [`crate::PathCounts::cost`] of a flow-stress evaluation (a `pow`, an `exp`).
pub const COST_FLOW: u64 = 50;
/// Steps between two placements of the fusion borders by the measured
/// [`crate::PathCounts::cost`].
pub const REBALANCE_EVERY: u64 = 32;

/// Chunk borders `0 = b_0 < b_1 < … < b_g = n` of `g` groups of consecutive chunks with
/// about equal shares of `cost` (`n = cost.len()`): `b_k` is the last chunk border whose
/// prefix sum is below `k/g` of the total, or the next one if that is strictly closer, kept
/// at least one chunk from its neighbours (equal chunk counts if the total is 0). `g` is
/// taken as at least 1 and at most `n` and [`MAX_GROUPS`]; no chunks give `[0, 0]`.
pub fn cost_borders(cost: &[u32], g: usize) -> heapless::Vec<u32, { MAX_GROUPS + 1 }> {
    let n = cost.len();
    let g = g.min(n).clamp(1, MAX_GROUPS);
    let total: u64 = cost.iter().map(|&c| c as u64).sum();
    let mut b: heapless::Vec<u32, { MAX_GROUPS + 1 }> = heapless::Vec::new();
    if total == 0 {
        // (no work measured: equal chunk counts)
        for k in 0..=g {
            let _ = b.push((k * n / g) as u32);
        }
        return b;
    }
    let _ = b.push(0);
    let mut prefix = 0u64; // sum of cost[..i]
    let mut i = 0usize;
    for k in 1..g {
        // (k/g of the total, in integers: prefix·g against k·total)
        let goal = k as u64 * total;
        while i < n && (prefix + cost[i] as u64) * (g as u64) < goal {
            prefix += cost[i] as u64;
            i += 1;
        }
        // border i (prefix below the goal) or i + 1 (at or above it): the closer
        let mut at = i;
        if i < n {
            let below = goal - prefix * g as u64;
            let above = (prefix + cost[i] as u64) * g as u64 - goal;
            if above < below {
                at = i + 1;
            }
        }
        let lo = b[k - 1] as usize + 1;
        let hi = n - (g - k);
        let _ = b.push(at.clamp(lo, hi) as u32);
    }
    let _ = b.push(n as u32);
    b
}

/// The largest group's share of `cost` for chunk `borders`.
pub fn largest_share(cost: &[u32], borders: &[u32]) -> u64 {
    borders
        .windows(2)
        .map(|w| {
            cost[w[0] as usize..w[1] as usize]
                .iter()
                .map(|&c| c as u64)
                .sum::<u64>()
        })
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_cost_splits_evenly() {
        let c = [10u32; 8];
        assert_eq!(cost_borders(&c, 2).as_slice(), &[0, 4, 8]);
        assert_eq!(cost_borders(&c, 4).as_slice(), &[0, 2, 4, 6, 8]);
        assert_eq!(cost_borders(&c, 1).as_slice(), &[0, 8]);
    }

    #[test]
    fn a_heavy_chunk_gets_a_group_of_its_own_share() {
        // the heavy chunk is half the total: one group holds it alone or with the least
        let c = [1u32, 30, 1, 1, 1, 1, 1, 1];
        let b = cost_borders(&c, 2);
        assert_eq!(b.as_slice(), &[0, 2, 8]);
        assert_eq!(largest_share(&c, &b), 31);
        assert!(largest_share(&c, &b) < largest_share(&c, &[0, 4, 8]));
    }

    #[test]
    fn borders_stay_ordered_and_within_one_chunk_of_the_goal() {
        // a deterministic pseudo-random cost
        let mut x = 12345u32;
        for n in [2usize, 3, 7, 40, 78] {
            let mut c = [0u32; 78];
            for v in c[..n].iter_mut() {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                *v = 1 + (x >> 20) % 1000;
            }
            let c = &c[..n];
            for g in 1..=n.min(8) {
                let b = cost_borders(c, g);
                assert_eq!(b.len(), g + 1);
                assert_eq!((b[0], b[g]), (0, n as u32));
                assert!(b.windows(2).all(|w| w[0] < w[1]), "n {n} g {g}: {b:?}");
                // no group exceeds its share by more than its largest chunk
                let total: u64 = c.iter().map(|&v| v as u64).sum();
                let big = *c.iter().max().unwrap() as u64;
                assert!(
                    largest_share(c, &b) <= total / g as u64 + big,
                    "n {n} g {g}: {b:?}"
                );
            }
        }
    }

    #[test]
    fn out_of_range_group_counts_are_clamped() {
        assert_eq!(cost_borders(&[], 2).as_slice(), &[0, 0]);
        assert_eq!(cost_borders(&[5, 5, 5], 0).as_slice(), &[0, 3]);
        assert_eq!(cost_borders(&[5, 5, 5], 7).as_slice(), &[0, 1, 2, 3]);
        let c = [1u32; 70];
        let b = cost_borders(&c, 66);
        assert_eq!((b.len(), b[MAX_GROUPS]), (MAX_GROUPS + 1, 70));
        // a tie keeps the lower border
        assert_eq!(cost_borders(&[1, 2, 1], 2).as_slice(), &[0, 1, 3]);
    }

    #[test]
    fn zero_or_huge_costs_do_not_break_the_split() {
        assert_eq!(cost_borders(&[0u32; 6], 3).as_slice(), &[0, 2, 4, 6]);
        let c = [u32::MAX; 64];
        let b = cost_borders(&c, 64);
        assert!(b.windows(2).all(|w| w[1] == w[0] + 1));
        assert_eq!(cost_borders(&[u32::MAX, 0, 0, 0], 2).as_slice(), &[0, 1, 4]);
    }
}
