//! Morton keys of leaf coordinates and a radix sort of points by them: points taken in Morton
//! order insert the octree's nodes in depth-first order (nearby leaves sit nearby in memory) and
//! meet the leaves already numbered in the order the search visits them.

use crate::cells::octree::{boxes_pay, cube_depth};
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use crate::search::leaf_pairs::BOX_WIDTHS;
use rayon::prelude::*;

/// Bits per axis a `u64` key holds.
const KEY_BITS_PER_AXIS: usize = 21;

/// The bits of `v` (21 of them) spread to every third bit.
#[inline(always)]
fn spread(v: u32) -> u64 {
    let mut x = v as u64 & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// `spread` of every value below 2^10 (4 KB): cubes of up to 2^10 leaves a side, all the
/// sorts but the largest, take their keys from it, three reads instead of 45 shifts and masks
/// (the keys were a third of the sort's time on the 10,000 gas).
const SPREAD_10: [u32; 1 << 10] = {
    let mut table = [0u32; 1 << 10];
    let mut v = 0;
    while v < 1 << 10 {
        let mut bit = 0;
        while bit < 10 {
            table[v] |= ((v as u32 >> bit) & 1) << (3 * bit);
            bit += 1;
        }
        v += 1;
    }
    table
};

/// The Morton key of leaf coordinates below 2^21 per axis: bit 3l + a is bit l of axis a, the
/// child position of the octree (bit 0 = x) at every level.
#[inline(always)]
pub(crate) fn morton_key(c: [u32; 3]) -> u64 {
    if (c[0] | c[1] | c[2]) < 1 << 10 {
        let t = |v: u32| SPREAD_10[v as usize] as u64;
        return t(c[0]) | t(c[1]) << 1 | t(c[2]) << 2;
    }
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

/// Every third bit of `x` (from bit 0) gathered into 21 bits: the inverse of `spread`.
#[inline(always)]
fn compact(x: u64) -> u32 {
    let mut x = x & 0x1249_2492_4924_9249;
    x = (x | x >> 2) & 0x10c3_0c30_c30c_30c3;
    x = (x | x >> 4) & 0x100f_00f0_0f00_f00f;
    x = (x | x >> 8) & 0x001f_0000_ff00_00ff;
    x = (x | x >> 16) & 0x001f_0000_0000_ffff;
    x = (x | x >> 32) & 0x1f_ffff;
    x as u32
}

/// The leaf coordinates of a Morton key: a leaf's coordinates from its key, which the sort
/// holds in order, rather than from its first point's, read at random.
#[inline(always)]
pub(crate) fn morton_coord(key: u64) -> [u32; 3] {
    [compact(key), compact(key >> 1), compact(key >> 2)]
}

/// Digit width of the radix sort: 2^11 counters fit in L1, and 63-bit keys take 6 passes at
/// most (a 2^7-leaf cube, 21 bits, takes 2).
const DIGIT: u32 = 11;

/// Most levels by which `sparse_levels` merges leaves (leaves of 8 cutoffs).
pub(crate) const MAX_COARSENING: usize = 3;
/// Most levels without the boxes (the dense grid's cells): leaves of 4 cutoffs. At 8 each
/// point meets its 13 neighbours' points at 8 times the volume (the 10,000 gas on the grid,
/// forced: 0.68 ms at 2 levels, 2.01 at 3; the 100,000 gas 7.59 and 9.69).
pub(crate) const MAX_COARSENING_UNBOXED: usize = 2;
/// The cost of an occupied leaf, in candidate tests: fitted to forced merges (one thread,
/// 2026-12-16) of a 10,000 gas (best at 2 levels), the open floor of scripts/benchmarks.py
/// (1 level: 0.47x the unmerged time) and dense liquids (none: 1 level costs 4x at 1,000).
pub(crate) const LEAF_COST: f64 = 800.0;
/// The cost of each point's test of its neighbours' boxes, in candidate tests, where the
/// leaves take it (`leaf_against_boxes`): fitted to forced merges (one thread, 2026-12-24) of
/// the 10,000 and 100,000 gases (best at 3 levels: 0.37 and 4.03 ms, against 0.44 and 5.15 at
/// 2) and the open floor (best at 1 level, without the boxes: 3.20 ms, 3.54 at 3). Any value
/// from 100 to 200 picks all three, and the dense liquids and the slab unmerged.
const POINT_COST: f64 = 150.0;

/// What a merge level's cost depends on beside its occupancy: the points, the width of the
/// unmerged leaves in cutoffs (each level doubles it), and whether the leaves may take boxes
/// (the octree's do, the dense grid's cells do not).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MergeShape {
    pub points: u64,
    pub width: f64,
    pub boxes: bool,
    /// Leaves per axis, unmerged: level j has at most their 2^j-th (rounded up) per axis.
    pub dims: [u32; 3],
}

impl MergeShape {
    /// The shape of `binning`'s unmerged leaves, for the octree (`boxes`) or the grid.
    pub fn of(binning: &Binning, boxes: bool) -> MergeShape {
        let (points, width, dims) = (binning.coords.len() as u64, binning.narrowest_leaf(), binning.dims);
        MergeShape { points, width, boxes, dims }
    }

    /// The estimated cost of merge level `j`, of `leaves` occupied leaves whose occupancies'
    /// squares sum to `squares`: `LEAF_COST` per leaf (its neighbour lookups) and its
    /// candidates, about (0.5 + near) m^2 for a leaf of m points, half its own and near
    /// neighbours' worth. Without the boxes the near neighbours are the 13, as full as the
    /// leaf, and the gathering of them (14 m^2 in all, the fit of `LEAF_COST`).
    /// Where the leaves keep boxes and are wide enough for the search to test each point
    /// against them (the rules of `OctreeLeaves::bound_leaves` and `leaf_against_boxes`), a
    /// point meets only the boxes within a cutoff: in a leaf w cutoffs wide of uniform points,
    /// those across the 3 faces (1/w each), the 6 edges (pi/4 / w^2) and the 4 corners
    /// (pi/6 / w^3) of the half stencil; then each point pays `POINT_COST` for the box test.
    pub fn level_cost(&self, j: usize, leaves: u64, squares: u64) -> f64 {
        let w = self.width * (1u64 << j) as f64;
        let per_leaf = self.points as f64 / leaves.max(1) as f64;
        let boxes = self.wide(w) && boxes_pay(w, per_leaf);
        self.cost_of(w, boxes, leaves, squares)
    }

    /// A floor of `level_cost(j, ..)` for at least `leaves` leaves and `squares` squares: the
    /// lower of its costs with and without the boxes (each grows with both counts).
    pub fn cost_floor(&self, j: usize, leaves: u64, squares: u64) -> f64 {
        let w = self.width * (1u64 << j) as f64;
        let without = self.cost_of(w, false, leaves, squares);
        if self.wide(w) {
            without.min(self.cost_of(w, true, leaves, squares))
        } else {
            without
        }
    }

    /// A floor of `level_cost(j, ..)` before level j is counted. Its points lie in at most L =
    /// min(its cells, the points) leaves, and L leaves of n points in all have squares summing
    /// to n^2 / L at least (Cauchy-Schwarz); each form of the cost, a L + b squares + c, is
    /// then a L + b n^2 / L + c at least, least at L = n sqrt(b / a) clamped to [1, L]. A dense
    /// box's merged levels, whose cells are few, are ruled out by it without a pass over the
    /// points.
    pub fn uncounted_floor(&self, j: usize) -> f64 {
        if self.points == 0 {
            return 0.0;
        }
        let cells = self.dims.iter().map(|&d| d.div_ceil(1 << j) as f64).product::<f64>();
        let (n, most) = (self.points as f64, cells.min(self.points as f64).max(1.0));
        let w = self.width * (1u64 << j) as f64;
        let least = |boxes: bool| {
            let (b, c) = self.coefficients(w, boxes);
            let leaves = (n * (b / LEAF_COST).sqrt()).clamp(1.0, most);
            LEAF_COST * leaves + b * n * n / leaves + c
        };
        if self.wide(w) {
            least(false).min(least(true))
        } else {
            least(false)
        }
    }

    /// Whether leaves `w` cutoffs wide may take the boxes.
    fn wide(&self, w: f64) -> bool {
        self.boxes && w >= BOX_WIDTHS
    }

    fn cost_of(&self, w: f64, boxes: bool, leaves: u64, squares: u64) -> f64 {
        let (per_square, rest) = self.coefficients(w, boxes);
        LEAF_COST * leaves as f64 + per_square * squares as f64 + rest
    }

    /// The cost's factor of the squares and its part that depends on neither count.
    fn coefficients(&self, w: f64, boxes: bool) -> (f64, f64) {
        use std::f64::consts::PI;
        let (near, per_point) = if boxes {
            (3.0 / w + 6.0 * (PI / 4.0) / (w * w) + 4.0 * (PI / 6.0) / (w * w * w), POINT_COST)
        } else {
            (13.5, 0.0)
        };
        (0.5 + near, per_point * self.points as f64)
    }
}

/// Below this many points a comparison sort beats the passes over 2^11 counters.
const SMALL: usize = 2048;
/// From this many points a sort on several threads may pay.
const PARALLEL: usize = 1 << 16;

/// The spare columns a parallel pass scatters into, shared by the threads.
struct Slots(*mut u64, *mut u32);
// SAFETY: the threads write disjoint slots (see `sort_keys_parallel`).
#[allow(unsafe_code)]
unsafe impl Sync for Slots {}

/// Moves the indices of `run` below `owned` before the others, each part in its order; `spare`
/// is scratch.
pub(crate) fn owned_first(run: &mut [u32], owned: u32, spare: &mut Vec<u32>) {
    if run.is_sorted_by_key(|&i| i >= owned) {
        return;
    }
    spare.clear();
    spare.extend(run.iter().filter(|&&i| i >= owned));
    let mut next = 0;
    for k in 0..run.len() {
        if run[k] < owned {
            run[next] = run[k];
            next += 1;
        }
    }
    run[next..].copy_from_slice(spare);
}

/// The merge level of least estimated cost ([`MergeShape::level_cost`]) for a cube of
/// `depth` levels, from each level j's occupied leaves and sum of squared occupancies,
/// `occupancy(j)`, asked for j = 0, 1, ... in turn; the lower level where two cost the same.
/// A level not counted (None) is known to cost more than another; a level whose floor before
/// counting ([`MergeShape::uncounted_floor`]) is above the cheapest so far is not asked for.
pub(crate) fn cheapest_level(
    depth: usize,
    shape: &MergeShape,
    mut occupancy: impl FnMut(usize) -> Option<(u64, u64)>,
) -> usize {
    let mut best = (f64::INFINITY, 0);
    let most = if shape.boxes { MAX_COARSENING } else { MAX_COARSENING_UNBOXED };
    for j in 0..=most.min(depth - 1) {
        // A level whose floor is above the best so far is not counted (a dense box's merged
        // levels); the margin covers the floor's rounding.
        if shape.uncounted_floor(j) * (1.0 - 1e-9) > best.0 {
            continue;
        }
        let Some((leaves, squares)) = occupancy(j) else { continue };
        let cost = shape.level_cost(j, leaves, squares);
        if cost < best.0 {
            best = (cost, j);
        }
    }
    best.1
}

/// Whether a cube of `depth` levels has the leaf keys a merge is decided on (deeper cubes do
/// not merge).
pub(crate) fn keys_hold(depth: usize) -> bool {
    depth <= KEY_BITS_PER_AXIS
}

/// Scratch of the sort, kept from call to call.
#[derive(Debug, Default)]
pub(crate) struct MortonSort {
    keys: Vec<u64>,
    spare_keys: Vec<u64>,
    spare_order: Vec<u32>,
    counts: Vec<usize>,
    /// Point indices in Morton order of their keys (stable: input order within a key).
    pub order: Vec<u32>,
    /// Levels of the octree's cube, and the levels below the keys' resolution (0 unless the
    /// cube is deeper than 21 levels: then the keys order the points by coarser cells only).
    pub depth: usize,
    shift: usize,
}

impl MortonSort {
    /// Sorts the points by the Morton keys of their leaves in the cube that covers `dims`, on
    /// rayon's threads when `parallel` and there are enough points (the order is the same).
    pub fn sort(&mut self, coords: &[[u32; 3]], dims: [u32; 3], parallel: bool) {
        self.depth = cube_depth(dims);
        self.shift = self.depth.saturating_sub(KEY_BITS_PER_AXIS);
        let bits = 3 * (self.depth - self.shift) as u32;
        if parallel && coords.len() >= PARALLEL {
            self.sort_keys_parallel(coords, self.shift as u32, bits);
        } else {
            self.sort_keys(coords, self.shift as u32, bits);
        }
    }

    /// `sort_keys` on rayon's threads: each pass counts the digits of contiguous blocks of
    /// keys in parallel, gives every (digit, block) its range of slots in that order (so the
    /// sort stays stable), and scatters the blocks in parallel.
    fn sort_keys_parallel(&mut self, coords: &[[u32; 3]], shift: u32, bits: u32) {
        let n = coords.len();
        for v in [&mut self.keys, &mut self.spare_keys] {
            resize_exact(v, n, 0);
        }
        for v in [&mut self.order, &mut self.spare_order] {
            resize_exact(v, n, 0);
        }
        let block = n.div_ceil(4 * rayon::current_num_threads()).max(1);
        let keys = self.keys.par_chunks_mut(block).zip(self.order.par_chunks_mut(block));
        keys.zip(coords.par_chunks(block)).enumerate().for_each(|(b, ((keys, order), coords))| {
            for (k, (key, c)) in keys.iter_mut().zip(coords).enumerate() {
                *key = morton_key([c[0] >> shift, c[1] >> shift, c[2] >> shift]);
                order[k] = (b * block + k) as u32;
            }
        });
        for low in (0..bits).step_by(DIGIT as usize) {
            let digit = |key: u64| (key >> low) as usize & ((1 << DIGIT) - 1);
            let mut counts: Vec<Vec<usize>> = self
                .keys
                .par_chunks(block)
                .map(|keys| {
                    let mut counts = vec![0usize; 1 << DIGIT];
                    keys.iter().for_each(|&key| counts[digit(key)] += 1);
                    counts
                })
                .collect();
            // A digit every key shares moves nothing: skip the pass.
            if (0..1 << DIGIT).any(|d| counts.iter().map(|c| c[d]).sum::<usize>() == n) {
                continue;
            }
            let mut next = 0;
            for d in 0..1 << DIGIT {
                for c in counts.iter_mut() {
                    let here = c[d];
                    c[d] = next;
                    next += here;
                }
            }
            let slots = Slots(self.spare_keys.as_mut_ptr(), self.spare_order.as_mut_ptr());
            let blocks = self.keys.par_chunks(block).zip(self.order.par_chunks(block));
            blocks.zip(counts.par_iter_mut()).for_each(|((keys, order), counts)| {
                let slots = &slots;
                for (&key, &index) in keys.iter().zip(order) {
                    let slot = &mut counts[digit(key)];
                    // SAFETY: the (digit, block) ranges of slots partition 0..n, each block
                    // writes only its own, and `slot` stays inside it.
                    #[allow(unsafe_code)]
                    unsafe {
                        slots.0.add(*slot).write(key);
                        slots.1.add(*slot).write(index);
                    }
                    *slot += 1;
                }
            });
            std::mem::swap(&mut self.keys, &mut self.spare_keys);
            std::mem::swap(&mut self.order, &mut self.spare_order);
        }
    }

    /// The sort of the same points after `Binning::coarsen(levels)` (leaf coordinates shifted
    /// right by `levels`, `dims` the new leaf counts), without sorting again: a coarse key is
    /// the fine key shifted by three bits a level, so the order stays sorted. Within each
    /// coarse leaf the points stay in the fine leaves' order, each fine leaf in input order;
    /// with ghosts (indices from `owned` up) the leaf's owned points are moved before its
    /// ghosts, each part keeping that order, as the leaf loop needs. (Putting each coarse leaf
    /// back in input order cost a tenth of a sparse gas's search: a sort of a few points
    /// mispredicts most of its branches.)
    pub fn coarsen(&mut self, levels: usize, dims: [u32; 3], owned: u32) {
        debug_assert!(self.whole_keys());
        let depth = cube_depth(dims);
        // A cube has one level at least (the levels path may merge a cube of two leaves).
        debug_assert_eq!(depth, self.depth.saturating_sub(levels).max(1));
        self.depth = depth;
        for key in &mut self.keys {
            *key >>= 3 * levels;
        }
        if owned as usize >= self.order.len() {
            return;
        }
        let mut start = 0;
        while start < self.keys.len() {
            let key = self.keys[start];
            let end = start + self.keys[start..].iter().take_while(|&&k| k == key).count();
            owned_first(&mut self.order[start..end], owned, &mut self.spare_order);
            start = end;
        }
    }

    /// The keys of the points in `order`, sorted.
    pub fn keys(&self) -> &[u64] {
        &self.keys
    }

    /// Whether equal keys mean equal leaves.
    pub fn whole_keys(&self) -> bool {
        self.shift == 0
    }

    /// Sorts the points by the Morton key of `coords[i] >> shift`, `bits` the key's width.
    fn sort_keys(&mut self, coords: &[[u32; 3]], shift: u32, bits: u32) {
        let n = coords.len();
        resize_exact(&mut self.keys, n, 0);
        resize_exact(&mut self.order, n, 0);
        for (k, (key, c)) in self.keys.iter_mut().zip(coords).enumerate() {
            *key = morton_key([c[0] >> shift, c[1] >> shift, c[2] >> shift]);
            self.order[k] = k as u32;
        }
        resize_exact(&mut self.spare_keys, n, 0);
        // The packed passes need no spare order (4 bytes a point fewer).
        let packed = n >= SMALL && bits <= u32::BITS;
        if packed {
            self.spare_order = Vec::new();
            return self.sort_packed(bits);
        }
        resize_exact(&mut self.spare_order, n, 0);
        if n < SMALL {
            let keys = &self.keys;
            self.order.sort_by_key(|&i| keys[i as usize]);
            for (sorted, &i) in self.spare_keys.iter_mut().zip(&self.order) {
                *sorted = self.keys[i as usize];
            }
            std::mem::swap(&mut self.keys, &mut self.spare_keys);
            return;
        }
        let counts = &mut self.counts;
        resize_exact(counts, 1 << DIGIT, 0);
        let mut low = 0;
        while low < bits {
            let digit = |key: u64| (key >> low) as usize & ((1 << DIGIT) - 1);
            counts.fill(0);
            for &key in &self.keys {
                counts[digit(key)] += 1;
            }
            // A digit every key shares moves nothing: skip the pass.
            if counts.contains(&n) {
                low += DIGIT;
                continue;
            }
            let mut next = 0;
            for c in counts.iter_mut() {
                let here = *c;
                *c = next;
                next += here;
            }
            for (&key, &index) in self.keys.iter().zip(&self.order) {
                let slot = &mut counts[digit(key)];
                self.spare_keys[*slot] = key;
                self.spare_order[*slot] = index;
                *slot += 1;
            }
            std::mem::swap(&mut self.keys, &mut self.spare_keys);
            std::mem::swap(&mut self.order, &mut self.spare_order);
            low += DIGIT;
        }
    }

    /// The passes of `sort_keys` for keys of at most 32 bits (a cube of up to 2^10 leaves per
    /// side): each key and its index packed in one `u64`, so that a pass scatters one column,
    /// not two, and the digits of every pass counted in one read of the keys.
    fn sort_packed(&mut self, bits: u32) {
        const BUCKETS: usize = 1 << DIGIT;
        let n = self.keys.len();
        let passes = bits.div_ceil(DIGIT) as usize;
        let (mut packed, mut spare) = (std::mem::take(&mut self.keys), std::mem::take(&mut self.spare_keys));
        for (k, p) in packed.iter_mut().enumerate() {
            *p = *p << u32::BITS | k as u64;
        }
        let counts = &mut self.counts;
        resize_exact(counts, passes * BUCKETS, 0);
        counts.fill(0);
        let digit = |p: u64, pass: usize| (p >> (u32::BITS as usize + pass * DIGIT as usize)) as usize & (BUCKETS - 1);
        for &p in &packed {
            for pass in 0..passes {
                counts[pass * BUCKETS + digit(p, pass)] += 1;
            }
        }
        for pass in 0..passes {
            let counts = &mut counts[pass * BUCKETS..(pass + 1) * BUCKETS];
            // A digit every key shares moves nothing: skip the pass.
            if counts.contains(&n) {
                continue;
            }
            let mut next = 0;
            for c in counts.iter_mut() {
                (*c, next) = (next, next + *c);
            }
            // Distinct slices: the cursor is not read again after each store, as it was when
            // the columns could alias the counts.
            let (from, to) = (&packed[..], &mut spare[..]);
            for &p in from {
                let slot = &mut counts[digit(p, pass)];
                to[*slot] = p;
                *slot += 1;
            }
            std::mem::swap(&mut packed, &mut spare);
        }
        for (p, index) in packed.iter_mut().zip(self.order.iter_mut()) {
            *index = *p as u32;
            *p >>= u32::BITS;
        }
        (self.keys, self.spare_keys) = (packed, spare);
    }

    /// With whole keys, the slot where each leaf's points begin in `order` (each run of equal
    /// keys is one leaf), and n last.
    pub fn leaf_starts(&self, start: &mut Vec<u32>) {
        debug_assert!(self.whole_keys());
        start.clear();
        let mut previous = None;
        for (slot, &key) in self.keys.iter().enumerate() {
            if previous != Some(key) {
                start.push(slot as u32);
                previous = Some(key);
            }
        }
        start.push(self.keys.len() as u32);
        start.shrink_to(2 * start.len());
    }

    /// How many levels to merge the leaves by (0 to `MAX_COARSENING`) so that sparse leaves
    /// become fuller ones: a leaf of 2^j leaves per side still meets every pair within the
    /// cutoff among its 26 neighbours, and the search visits 8^j times fewer leaves for more
    /// candidates per point. The estimated cost of level j ([`MergeShape::level_cost`]) is
    /// `LEAF_COST` per occupied leaf (its 13 neighbour lookups and the gathering of its
    /// candidates) plus one per candidate. In a dense liquid (13 points per leaf) the
    /// candidates rule and j is 0; in a gas of 0.08 points per leaf the lookups do.
    pub fn sparse_levels(&self, shape: &MergeShape) -> usize {
        if self.shift > 0 || self.keys.is_empty() {
            return 0;
        }
        cheapest_level(self.depth, shape, |j| {
            // Without a branch: where leaves hold a few points each, whether the next key
            // starts a leaf is a coin toss. A run's k-th point adds 2 k - 1 to its square.
            let (mut leaves, mut squares, mut run) = (0u64, 0u64, 0u64);
            let mut previous = u64::MAX;
            for &key in &self.keys {
                let cell = key >> (3 * j);
                let starts = (cell != previous) as u64;
                leaves += starts;
                run = (run + 1) * (1 - starts) + starts;
                squares += 2 * run - 1;
                previous = cell;
            }
            Some((leaves, squares))
        })
    }

    pub fn bytes(&self) -> usize {
        vec_bytes(&self.keys)
            + vec_bytes(&self.spare_keys)
            + vec_bytes(&self.spare_order)
            + vec_bytes(&self.order)
            + vec_bytes(&self.counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit tests' generator (`test_random`), 24 bits of each state.
    fn numbers(seed: u64) -> impl FnMut() -> u32 {
        let mut next = crate::test_random::random_states(seed);
        move || (next() >> 40) as u32
    }

    #[test]
    fn keys_interleave_the_child_positions() {
        assert_eq!(morton_key([1, 0, 0]), 1);
        assert_eq!(morton_key([0, 1, 0]), 2);
        assert_eq!(morton_key([0, 0, 1]), 4);
        assert_eq!(morton_key([2, 0, 0]), 8);
        let top = (1 << 21) - 1;
        assert_eq!(morton_key([top, top, top]), (1u64 << 63) - 1);
        // The table of small coordinates is the spread of each.
        for v in 0..1 << 10 {
            assert_eq!(SPREAD_10[v as usize] as u64, spread(v), "{v}");
            assert_eq!(morton_key([v, 1023 - v, v / 3]), spread(v) | spread(1023 - v) << 1 | spread(v / 3) << 2);
        }
        let mut random = numbers(99);
        for _ in 0..1000 {
            let c = [random() & top, random() & top, random() & top];
            assert_eq!(morton_coord(morton_key(c)), c);
        }
        // Each level's three bits are the child position of that level.
        let c = [0b101, 0b011, 0b110];
        let key = morton_key(c);
        for level in 0..3 {
            let pos = (c[0] >> level & 1) | (c[1] >> level & 1) << 1 | (c[2] >> level & 1) << 2;
            assert_eq!((key >> (3 * level)) & 7, pos as u64);
        }
    }

    #[test]
    fn the_sort_is_a_stable_sort_by_key() {
        let mut random = numbers(12345);
        for (n, range, bits) in
            [(0, 4, 6), (1, 4, 6), (1000, 8, 9), (5000, 1 << 20, 60), (3000, 2, 3), (9000, 64, 18), (70_000, 100, 21)]
        {
            let coords: Vec<[u32; 3]> =
                (0..n).map(|_| [random() % range, random() % range, random() % range]).collect();
            let mut sort = MortonSort::default();
            sort.sort_keys(&coords, 0, bits);
            let mut want: Vec<u32> = (0..n as u32).collect();
            want.sort_by_key(|&i| morton_key(coords[i as usize]));
            assert_eq!(sort.order, want, "n {n}");
            let keys: Vec<u64> = want.iter().map(|&i| morton_key(coords[i as usize])).collect();
            assert_eq!(sort.keys, keys, "n {n}: the keys in sorted order");
            let mut parallel = MortonSort::default();
            parallel.sort_keys_parallel(&coords, 0, bits);
            assert_eq!((parallel.order, parallel.keys), (want, keys), "n {n}: on threads");
        }
    }

    #[test]
    fn coarsening_a_sort_gives_the_sort_of_the_coarse_leaves() {
        let mut random = numbers(777);
        for (n, dims, levels) in
            [(1, [5, 3, 9], 1), (3000, [37, 8, 100], 2), (9000, [64, 64, 64], 1), (5000, [9, 4, 3], 3)]
        {
            let coords: Vec<[u32; 3]> = (0..n).map(|_| dims.map(|d| random() % d)).collect();
            let coarse: Vec<[u32; 3]> = coords.iter().map(|c| c.map(|v| v >> levels)).collect();
            let coarse_dims = dims.map(|d| d.div_ceil(1 << levels));
            let mut fresh = MortonSort::default();
            fresh.sort(&coarse, coarse_dims, false);
            // Without ghosts, then with the last third of the points ghosts.
            for owned in [u32::MAX, (2 * n / 3) as u32] {
                let mut sort = MortonSort::default();
                sort.sort(&coords, dims, false);
                let fine = sort.order.clone();
                sort.coarsen(levels, coarse_dims, owned);
                assert_eq!((&sort.keys, sort.depth), (&fresh.keys, fresh.depth), "n {n}");
                // Each coarse leaf: its owned points, then its ghosts, each in the fine order.
                let mut start = 0;
                while start < n {
                    let end = start + sort.keys[start..].iter().take_while(|&&k| k == sort.keys[start]).count();
                    let (mut want, ghosts): (Vec<u32>, Vec<u32>) = fine[start..end].iter().partition(|&&i| i < owned);
                    want.extend(ghosts);
                    assert_eq!(sort.order[start..end], want[..], "n {n}, owned {owned}, leaf from {start}");
                    start = end;
                }
            }
        }
    }
}
