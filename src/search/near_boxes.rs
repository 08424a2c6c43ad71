//! Each point against the boxes of its leaf's neighbours before their points. Where leaves are
//! several cutoffs wide (the octree's merged leaves in a sparse gas), the sphere of cutoff
//! around a point meets one or two of the 13 neighbour leaves' boxes, not all of them: on the
//! 10,000 gas, 709,334 tests of every neighbour's points become about 110,000.
//!
//! The test only filters: the pairs are decided by the pair test alone, so the list is the one
//! every other way of testing gives, bit for bit. A box is the smallest one around its
//! points, moved by the shift vector once per leaf (lo + v), and the limit carries the
//! points' slack and that of the shift (as the leaf boxes' test, `cull_neighbors`): rounding
//! cannot put a pair within the cutoff outside its box's reach.

use crate::cells::sorted_points::SortedPoints;
use crate::geometry::simulation_box::Basis;
use crate::search::lanes::Simd;
use std::ops::Range;

/// Most neighbours a leaf can have for the test: the 13 of a one-leaf stencil, in lanes.
pub(crate) const MAX_BOXES: usize = 16;

/// The neighbour leaves of one leaf: their boxes (SoA, one lane each), the shift vectors they
/// are seen through, and their runs of sorted points. Unshifted neighbours come first (as the
/// leaf sets give them), as in the gathered candidates, so the pairs come in the same order.
#[derive(Debug, Clone)]
pub(crate) struct NeighborBoxes {
    len: usize,
    /// The neighbours seen through no shift (bit k for the k-th): the first ones.
    pub unshifted: u32,
    /// The squared distance a box must lie within: the cutoff and the slack.
    limit: f64,
    /// The boxes, moved by their shift vectors.
    lo: [[f64; MAX_BOXES]; 3],
    hi: [[f64; MAX_BOXES]; 3],
    /// The shift vectors.
    v: [[f64; MAX_BOXES]; 3],
    /// Each neighbour's sorted slots: its first point, the end of its owned points, its end.
    runs: [[u32; 3]; MAX_BOXES],
    shift: [[i32; 3]; MAX_BOXES],
}

impl Default for NeighborBoxes {
    fn default() -> Self {
        NeighborBoxes {
            len: 0,
            unshifted: 0,
            limit: 0.0,
            lo: [[f64::INFINITY; MAX_BOXES]; 3],
            hi: [[f64::INFINITY; MAX_BOXES]; 3],
            v: [[0.0; MAX_BOXES]; 3],
            runs: [[0; 3]; MAX_BOXES],
            shift: [[0; 3]; MAX_BOXES],
        }
    }
}

impl NeighborBoxes {
    /// Takes `neighbors` (leaf, leaf-level shift; the unshifted ones first), at most `MAX_BOXES`
    /// of them, with their boxes from `sorted.bounds`, for points within `cutoff`; `owned_end`
    /// gives the end of a leaf's owned points.
    #[inline(always)]
    pub fn fill(
        &mut self,
        sorted: &SortedPoints,
        basis: &Basis,
        neighbors: &[(u32, [i32; 3])],
        cutoff: f64,
        owned_end: &impl Fn(Range<usize>) -> usize,
    ) {
        debug_assert!(neighbors.len() <= MAX_BOXES);
        let previous = self.len;
        self.len = 0;
        self.unshifted = 0;
        let mut largest_shift = 0.0f64;
        // The leaf sets list the neighbours inside the leaves first, those through periodic
        // faces after (`StencilFaces::entries`).
        debug_assert!(neighbors.is_sorted_by_key(|(_, s)| *s != [0; 3]), "unshifted neighbours first");
        for &(b, shift) in neighbors {
            let k = self.len;
            let bounds = &sorted.bounds[b as usize];
            let v = if shift == [0; 3] { [0.0; 3] } else { basis.shift_vector(shift) };
            for a in 0..3 {
                (self.lo[a][k], self.hi[a][k], self.v[a][k]) = (bounds.lo[a] + v[a], bounds.hi[a] + v[a], v[a]);
                largest_shift = largest_shift.max(v[a].abs());
            }
            let run = sorted.range(b as usize);
            self.runs[k] = [run.start as u32, owned_end(run.clone()) as u32, run.end as u32];
            self.shift[k] = shift;
            self.unshifted |= ((shift == [0; 3]) as u32) << k;
            self.len += 1;
        }
        // The lanes past the neighbours: boxes at infinity, never near.
        for k in self.len..previous {
            for a in 0..3 {
                (self.lo[a][k], self.hi[a][k], self.v[a][k]) = (f64::INFINITY, f64::INFINITY, 0.0);
            }
        }
        let within = cutoff + sorted.slack + 1e-9 * largest_shift;
        self.limit = within * within;
    }

    /// The neighbours (bit k for the k-th) whose box lies within the limit of `xi`, on path
    /// `simd`: every register of lanes that holds a neighbour tested, then one mask (a branch
    /// per box mispredicted). Every path gives the same mask.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn near(&self, simd: Simd, xi: [f64; 3]) -> u32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `detect` returned this path only where the CPU has its features; the
            // columns hold `MAX_BOXES` entries, a whole number of registers.
            match simd {
                Simd::Avx512 => return unsafe { x86::near_avx512(self, xi) },
                Simd::Avx2 => return unsafe { x86::near_avx2(self, xi) },
                Simd::Portable => {}
            }
        }
        let _ = simd;
        let mut mask = 0u32;
        for k in 0..MAX_BOXES {
            let gap = |a: usize| {
                let (low, high) = (self.lo[a][k] - xi[a], xi[a] - self.hi[a][k]);
                let g = if low > high { low } else { high };
                if g > 0.0 {
                    g
                } else {
                    0.0
                }
            };
            let (gx, gy, gz) = (gap(0), gap(1), gap(2));
            mask |= ((((gx * gx) + (gy * gy)) + (gz * gz) <= self.limit) as u32) << k;
        }
        mask
    }

    /// Neighbour k's run: its sorted slots, owned (`owned`) or ghosts, its leaf-level shift and
    /// its shift vector.
    #[inline(always)]
    pub fn run(&self, k: usize, owned: bool) -> (Range<usize>, [i32; 3], [f64; 3]) {
        let [start, owned_end, end] = self.runs[k].map(|s| s as usize);
        let slots = if owned { start..owned_end } else { owned_end..end };
        (slots, self.shift[k], [self.v[0][k], self.v[1][k], self.v[2][k]])
    }
}

/// `NeighborBoxes::near` in registers: the portable loop's operations, lane by lane.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use super::NeighborBoxes;
    use std::arch::x86_64::*;

    /// Only where the CPU has AVX-512F; inlined into the leaf loop compiled for it.
    #[inline(always)]
    pub unsafe fn near_avx512(b: &NeighborBoxes, xi: [f64; 3]) -> u32 {
        let limit = _mm512_set1_pd(b.limit);
        let zero = _mm512_setzero_pd();
        let mut mask = 0u32;
        for at in (0..b.len).step_by(8) {
            let mut d2 = zero;
            for a in 0..3 {
                // SAFETY: each column holds MAX_BOXES entries, a multiple of 8, and at <= len.
                unsafe {
                    let x = _mm512_set1_pd(xi[a]);
                    let low = _mm512_sub_pd(_mm512_loadu_pd(b.lo[a].as_ptr().add(at)), x);
                    let high = _mm512_sub_pd(x, _mm512_loadu_pd(b.hi[a].as_ptr().add(at)));
                    let g = _mm512_max_pd(_mm512_max_pd(low, high), zero);
                    let g2 = _mm512_mul_pd(g, g);
                    d2 = if a == 0 { g2 } else { _mm512_add_pd(d2, g2) };
                }
            }
            mask |= (_mm512_cmp_pd_mask::<_CMP_LE_OQ>(d2, limit) as u32) << at;
        }
        mask
    }

    /// Only where the CPU has AVX2; inlined into the leaf loop compiled for it.
    #[inline(always)]
    pub unsafe fn near_avx2(b: &NeighborBoxes, xi: [f64; 3]) -> u32 {
        let limit = _mm256_set1_pd(b.limit);
        let zero = _mm256_setzero_pd();
        let mut mask = 0u32;
        for at in (0..b.len).step_by(4) {
            let mut d2 = zero;
            for a in 0..3 {
                // SAFETY: each column holds MAX_BOXES entries, a multiple of 4, and at <= len.
                unsafe {
                    let x = _mm256_set1_pd(xi[a]);
                    let low = _mm256_sub_pd(_mm256_loadu_pd(b.lo[a].as_ptr().add(at)), x);
                    let high = _mm256_sub_pd(x, _mm256_loadu_pd(b.hi[a].as_ptr().add(at)));
                    let g = _mm256_max_pd(_mm256_max_pd(low, high), zero);
                    let g2 = _mm256_mul_pd(g, g);
                    d2 = if a == 0 { g2 } else { _mm256_add_pd(d2, g2) };
                }
            }
            mask |= (_mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(d2, limit)) as u32) << at;
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::sorted_points::Bounds;
    use crate::search::norm2;
    use crate::SimulationBox;

    /// Random points against the boxes of random neighbour leaves, seen through the shifts of
    /// a tilted box or not, with points on the boxes' faces and pairs at the limit: every pair
    /// within the cutoff has its box near, many boxes are not, and every path the CPU has
    /// gives the portable mask.
    #[test]
    fn a_pair_within_the_cutoff_has_its_box_near() {
        let mut random = crate::test_random::unit_random(7);
        let simbox = SimulationBox::new([[40.0, 0.0, 0.0], [7.0, 40.0, 0.0], [-3.0, 5.0, 40.0]], [true; 3]);
        let basis = Basis::new(&simbox).unwrap();
        let mut boxes = NeighborBoxes::default();
        let (mut near_pairs, mut culled) = (0, 0);
        for round in 0..20000 {
            let len = 1 + round % MAX_BOXES;
            let xi = [random() * 40.0, random() * 40.0, random() * 40.0];
            let mut sorted = SortedPoints::default();
            let (mut neighbors, mut points) = (Vec::new(), Vec::new());
            sorted.start.push(0);
            for k in 0..len {
                let shift = if k % 3 == 0 { [0; 3] } else { [(k % 3) as i32 - 1, 1, -1] };
                let v = if shift == [0; 3] { [0.0; 3] } else { basis.shift_vector(shift) };
                // Boxes of a few points, about 3 wide, within 8 of the point on each axis.
                let centre = [0, 1, 2].map(|a| xi[a] - v[a] + (random() - 0.5) * 16.0);
                let mut b = Bounds { lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3] };
                for _ in 0..3 {
                    let p = [0, 1, 2].map(|a| centre[a] + (random() - 0.5) * 3.0);
                    for a in 0..3 {
                        (b.lo[a], b.hi[a]) = (b.lo[a].min(p[a]), b.hi[a].max(p[a]));
                    }
                    points.push((k, p, v));
                }
                sorted.bounds.push(b);
                sorted.start.push(3 * (k as u32 + 1));
                neighbors.push((k as u32, shift));
            }
            sorted.slack = 1e-9 * 60.0;
            // Unshifted neighbours first, as the leaf sets give them.
            neighbors.sort_by_key(|&(_, s)| s != [0; 3]);
            // The cutoff at one pair's distance (the inclusive edge) or 2.
            let (_, p, v) = points[round % points.len()];
            let limit = if round % 2 == 0 { norm2([0, 1, 2].map(|a| (p[a] - xi[a]) + v[a])) } else { 4.0 };
            boxes.fill(&sorted, &basis, &neighbors, limit.sqrt(), &|r| r.end);
            let mask = boxes.near(Simd::Portable, xi);
            for simd in [Simd::Avx2, Simd::Avx512].into_iter().filter(|&s| s <= Simd::detect()) {
                assert_eq!(boxes.near(simd, xi), mask, "{simd:?}, round {round}");
            }
            assert_eq!(mask >> len, 0, "no lane past the neighbours is near");
            culled += len - mask.count_ones() as usize;
            // Lane k holds the k-th neighbour after the sort.
            let lane = |leaf: usize| neighbors.iter().position(|&(b, _)| b as usize == leaf).unwrap();
            for (k, p, v) in points {
                let d2 = norm2([0, 1, 2].map(|a| (p[a] - xi[a]) + v[a]));
                if d2 <= limit {
                    near_pairs += 1;
                    assert_ne!(mask & 1 << lane(k), 0, "round {round}: a pair within the cutoff, its box not near");
                }
            }
        }
        assert!(near_pairs > 20000, "pairs within the cutoff: {near_pairs}");
        assert!(culled > 20000, "boxes not near: {culled}");
    }
}
