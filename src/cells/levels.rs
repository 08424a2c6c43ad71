//! Leaves at several depths of one octree, for cutoffs that differ from pair to pair (the
//! paper's future work; design and figure in docs/levels.md).
//!
//! Every point has a reach radius rho_i with c_ij <= rho_i + rho_j for every pair (its radius,
//! or the radius of its type from `CutoffRule::reach_radii`). Level l has cells of side
//! s_l = s_0 2^l, and a point sits in the finest level whose cells are at least 2 rho_i wide:
//! a level-l cell is the node of the octree at depth `levels - l` from the leaves, so small
//! points sit in deep, small leaves and large points in shallow, large ones, all in one tree.
//! A pair of points of levels a <= b is then within one level-b cell of the other: rho_i +
//! rho_j <= s_a / 2 + s_b / 2 <= s_b.
//!
//! The search meets each pair once, from the leaf of its finer point:
//! - points of one level: the leaf itself and its 13 half-stencil neighbours of the same
//!   level, found by Algorithm 2 over the levels above it;
//! - a point and a coarser one: from the leaf, up to its ancestor at the coarser level (the
//!   parent links: the path's upper part), then that ancestor's 27 cells of the coarser level,
//!   again by Algorithm 2. A small point never scans a large point's leaves at the large
//!   points' cutoff: it meets only large points, in large leaves, at their mutual reach.
//!
//! On periodic axes the leaf counts are multiples of 2^(levels - 1), so that the cells of every
//! level tile the period exactly.

use crate::cells::morton::{morton_coord, owned_first, MortonSort, LEAF_COST};
use crate::cells::octree::ParentNodes;
use crate::cells::octree::{cube_depth, within_cube_step_in, LeafPath, Octree};
use crate::cells::sorted_points::{LeafSet, SortedPoints};
use crate::cells::EMPTY;
use crate::cutoffs::{CutoffRule, SortedCutoffs};
use crate::geometry::binning::{floor, Binning};
use crate::geometry::simulation_box::Basis;
use crate::memory::{resize_exact, vec_bytes};
use std::ops::ControlFlow;

/// Most levels: reach radii spanning more than 2^9 share the coarsest.
const MAX_LEVELS: usize = 10;
/// Levels pay only where the reach radii differ this much: below, one cutoff tests few more
/// candidates than the levels would, and saves their lookups.
const MIN_RATIO: f64 = 2.0;
/// Most levels by which sparse finest leaves are merged.
const MAX_MERGED: usize = 2;
/// Periodic faces must hold the coarsest cells with this margin over the leaf margins.
const FACE_MARGIN: f64 = 1.0 + 1e-6;

/// The 27 offsets of a cell and its neighbours.
const FULL_STENCIL: [[i32; 3]; 27] = {
    let mut all = [[0; 3]; 27];
    let mut k = 0;
    while k < 27 {
        all[k] = [k as i32 / 9 - 1, (k as i32 / 3) % 3 - 1, k as i32 % 3 - 1];
        k += 1;
    }
    all
};

/// The 27 cells around the last ancestor met at each coarser level, as (leaf or `EMPTY`,
/// shift): the fine leaves under one ancestor come one after another in Morton order, and
/// share these lookups.
#[derive(Debug, Default)]
pub(crate) struct CoarseCells {
    cells: Vec<Option<([u32; 3], Around)>>,
    /// The one-level octree's counterpart: the lowest inner nodes around the last parent met.
    pub parent: ParentNodes,
}

/// The 27 cells around one, each as (leaf or `EMPTY`, shift).
type Around = [(u32, [i32; 3]); 27];

impl CoarseCells {
    pub fn clear(&mut self) {
        self.cells.clear();
        self.parent = ParentNodes::default();
    }
}

/// The levels of a search: the finest cell side and the number of levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LevelPlan {
    /// s_0, the side of the finest cells (the leaves of the binning).
    pub leaf_cutoff: f64,
    pub levels: usize,
}

impl LevelPlan {
    /// The levels for points of reach radii `reach`, or None when one level serves as well
    /// (radii within `MIN_RATIO`) or the coarsest cells would not fit a periodic face.
    pub fn new(reach: &[f64], basis: &Basis) -> Option<LevelPlan> {
        let largest = reach.iter().fold(0.0f64, |m, &r| m.max(r));
        let smallest = reach.iter().filter(|&&r| r > 0.0).fold(f64::INFINITY, |m, &r| m.min(r));
        if !(largest > 0.0 && largest >= MIN_RATIO * smallest) {
            return None;
        }
        let levels = (1 + (largest / smallest).log2().ceil() as usize).clamp(2, MAX_LEVELS);
        let mut leaf_cutoff = (2.0 * smallest).max(2.0 * largest / (1u64 << (levels - 1)) as f64);
        // Rounding in the logarithm: the coarsest cells must hold the largest reach.
        while leaf_cutoff * ((1u64 << (levels - 1)) as f64) < 2.0 * largest {
            leaf_cutoff = leaf_cutoff.next_up();
        }
        let top = leaf_cutoff * (1u64 << (levels - 1)) as f64 * FACE_MARGIN;
        if (0..3).any(|k| basis.periodic[k] && basis.face_distance[k] < top) {
            return None;
        }
        Some(LevelPlan { leaf_cutoff, levels })
    }

    /// How many of the finest levels to merge (0 to `MAX_MERGED`) where leaves would hold too
    /// few points: the cost model of the one-level octree's merge (`MortonSort::sparse_levels`),
    /// `LEAF_COST` per occupied leaf and 14 per pair of points sharing one, summed over the
    /// points at their levels. `keys` are the leaf keys of the points in Morton `order`,
    /// `level` the points' levels (`levels_of`).
    pub fn sparse_levels(&self, order: &[u32], keys: &[u64], level: &[u8]) -> usize {
        const MERGES: usize = MAX_MERGED + 1;
        let merges = MERGES.min(self.levels);
        // Within one level, the points in Morton order meet each cell in one run: per level
        // and merge, the last cell met and its points so far.
        let mut previous = [[u64::MAX; MERGES]; MAX_LEVELS];
        let mut run = [[0u64; MERGES]; MAX_LEVELS];
        let (mut leaves, mut squares) = ([0u64; MERGES], [0u64; MERGES]);
        for (&i, &key) in order.iter().zip(keys) {
            let l = level[i as usize] as usize;
            for j in 0..merges {
                let cell = key >> (3 * l.max(j));
                if cell == previous[l][j] {
                    run[l][j] += 1;
                } else {
                    squares[j] += run[l][j] * run[l][j];
                    leaves[j] += 1;
                    run[l][j] = 1;
                    previous[l][j] = cell;
                }
            }
        }
        let mut best = (f64::INFINITY, 0);
        for j in 0..merges {
            squares[j] += run.iter().map(|r| r[j] * r[j]).sum::<u64>();
            let cost = LEAF_COST * leaves[j] as f64 + 14.0 * squares[j] as f64;
            if cost < best.0 {
                best = (cost, j);
            }
        }
        best.1
    }

    /// The plan with its `merged` finest levels made one: cells twice as wide per level
    /// merged. The points' `level` become theirs in the merged plan: `merged` lower, 0 at least.
    pub fn merge(self, merged: usize, level: &mut [u8]) -> LevelPlan {
        for l in level {
            *l = l.saturating_sub(merged as u8);
        }
        LevelPlan { leaf_cutoff: self.leaf_cutoff * (1u64 << merged) as f64, levels: self.levels - merged }
    }

    /// The level of each point of reach radius `reach`, into `level`: computed once, in input
    /// order, and read at random as one byte per point.
    pub fn levels_of(&self, reach: &[f64], level: &mut Vec<u8>) {
        level.clear();
        level.extend(reach.iter().map(|&r| self.level_of(r)));
    }

    /// The level of a point of reach radius `rho`: the finest whose cells are 2 rho wide.
    #[inline]
    pub fn level_of(&self, rho: f64) -> u8 {
        let mut level = 0;
        let mut side = self.leaf_cutoff;
        while side < 2.0 * rho && level + 1 < self.levels {
            side *= 2.0;
            level += 1;
        }
        level as u8
    }
}

/// The octree with leaves at several levels and the points sorted by level, then by leaf in
/// Morton order, for the leaf-pair traversal.
#[derive(Debug, Default)]
pub(crate) struct LevelLeaves {
    tree: Octree,
    /// The leaf held by each node (a cell of level >= 1), or `EMPTY`; leaves of level 0 are
    /// entries of the lowest nodes, as in the one-level octree.
    node_leaf: Vec<u32>,
    /// Leaf coordinates at the leaf's level, and the level, by leaf number.
    leaf_coord: Vec<[u32; 3]>,
    leaf_level: Vec<u8>,
    /// Cells along each axis at each level.
    dims: Vec<[u32; 3]>,
    /// The levels that hold points, finest first.
    occupied: Vec<u8>,
    /// The largest reach radius of the points of each level.
    largest: Vec<f64>,
    sorted: SortedPoints,
    /// Scratch: the Morton order regrouped by level, with its keys.
    order: Vec<u32>,
    keys: Vec<u64>,
    spare: Vec<u32>,
    /// The points' cutoff values in sorted order.
    cutoffs: SortedCutoffs,
}

impl LevelLeaves {
    /// Algorithm 1 at several depths: the points of `morton` (sorted by leaf for this binning,
    /// whole keys) regrouped by level, each level's runs of cells made leaves (their owned
    /// points first), and each leaf inserted at its depth. `reach` holds each point's reach
    /// radius and `level` its level in `plan`, and `cutoffs` gives their pair cutoffs (gathered
    /// in the sorted order, `sorted_cutoffs`); points from `owned` up are ghosts.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        binning: &Binning,
        morton: &MortonSort,
        plan: LevelPlan,
        cutoffs: &CutoffRule,
        reach: &[f64],
        level: &[u8],
        owned: u32,
        parallel: bool,
    ) {
        debug_assert!(morton.whole_keys());
        debug_assert!(level.iter().zip(reach).all(|(&l, &r)| l == plan.level_of(r)));
        let n = binning.coords.len();
        let levels = plan.levels;
        self.largest.clear();
        self.largest.resize(levels, 0.0);
        for (&l, &r) in level.iter().zip(reach) {
            self.largest[l as usize] = self.largest[l as usize].max(r);
        }
        // A counting sort of the Morton order by level: stable, so each level stays in Morton
        // order, and a level-l cell's key is the leaf key without its 3l lowest bits.
        let mut count = vec![0usize; levels + 1];
        for &l in level {
            count[l as usize + 1] += 1;
        }
        for l in 0..levels {
            count[l + 1] += count[l];
        }
        resize_exact(&mut self.order, n, 0);
        resize_exact(&mut self.keys, n, 0);
        for (&i, &key) in morton.order.iter().zip(morton.keys()) {
            let slot = &mut count[level[i as usize] as usize];
            self.order[*slot] = i;
            self.keys[*slot] = key;
            *slot += 1;
        }
        self.dims.clear();
        let periodic = binning.basis().periodic;
        for l in 0..levels {
            let d = binning.dims.map(|d| d.div_ceil(1 << l));
            debug_assert!((0..3).all(|k| !periodic[k] || binning.dims[k].is_multiple_of(1 << (levels - 1))));
            self.dims.push(d);
        }
        self.tree.reset_depth(cube_depth(binning.dims).max(levels));
        self.leaf_coord.clear();
        self.leaf_level.clear();
        self.occupied.clear();
        self.node_leaf.clear();
        let start = &mut self.sorted.start;
        start.clear();
        // Each level's points, `count[l - 1]..count[l]` after the scatter, in runs of cells.
        let mut from = 0;
        for l in 0..levels {
            let to = count[l];
            if to > from {
                self.occupied.push(l as u8);
            }
            let mut previous = None;
            for (slot, &key) in self.keys.iter().enumerate().take(to).skip(from) {
                let cell = key >> (3 * l);
                if previous == Some(cell) {
                    continue;
                }
                previous = Some(cell);
                let leaf = start.len() as u32;
                start.push(slot as u32);
                let coord = morton_coord(cell);
                self.leaf_coord.push(coord);
                self.leaf_level.push(l as u8);
                let path = self.tree.insert_cell(coord.map(|c| c << l), l);
                if l == 0 {
                    self.tree.set_entry(path.slot(), leaf);
                } else {
                    let node = self.tree.entry((path.stack[l], path.index[l]));
                    self.node_leaf.resize(self.tree.node_count(), EMPTY);
                    self.node_leaf[node as usize] = leaf;
                }
            }
            from = to;
        }
        start.push(n as u32);
        self.node_leaf.resize(self.tree.node_count(), EMPTY);
        // A leaf above level 0 spans several leaf keys, each with its owned points first: the
        // whole leaf's owned points moved before its ghosts (the leaf loop relies on it).
        if (owned as usize) < n {
            for leaf in 0..self.leaf_level.len() {
                if self.leaf_level[leaf] > 0 {
                    let run = &mut self.order[start[leaf] as usize..start[leaf + 1] as usize];
                    owned_first(run, owned, &mut self.spare);
                }
            }
        }
        self.sorted.gather(binning, &self.order, parallel);
        let rho = &mut self.sorted.rho;
        rho.clear();
        rho.extend(self.order.iter().map(|&i| reach[i as usize]));
        cutoffs.gather(&self.order, &mut self.cutoffs);
        let (coords, levels) = (&self.leaf_coord, &self.leaf_level);
        self.sorted.bound_leaves(binning, |leaf| (coords[leaf], 1 << levels[leaf]));
    }

    /// The points' radii or types in the order of the sorted points, for the pair test.
    pub fn sorted_cutoffs(&self) -> &SortedCutoffs {
        &self.cutoffs
    }

    /// The leaf of a cell's entry (a leaf number at level 0, a node at higher levels).
    #[inline(always)]
    fn leaf_of(&self, level: usize, entry: u32) -> Option<u32> {
        if entry == EMPTY {
            return None;
        }
        let leaf = if level == 0 { entry } else { self.node_leaf[entry as usize] };
        (leaf != EMPTY).then_some(leaf)
    }

    /// The leaf of the level-`level` cell at offset `d` from the cell `coord` of that level,
    /// whose path (from `level` up) is `path`, with the leaf-level shift: Algorithm 2 at that
    /// depth inside the cube, a walk from the root for periodic wraps. Inlined, as
    /// `Octree::neighbor_slot`: its Option would come back through the stack.
    #[inline(always)]
    fn neighbor(
        &self,
        binning: &Binning,
        level: usize,
        path: &LeafPath,
        coord: [u32; 3],
        d: [i32; 3],
    ) -> Option<(u32, [i32; 3])> {
        let dims = self.dims[level];
        if d == [0; 3] {
            let entry = self.tree.entry((path.stack[level], path.index[level]));
            return self.leaf_of(level, entry).map(|leaf| (leaf, [0; 3]));
        }
        if let Some(d) = within_cube_step_in(dims, coord, d) {
            let slot = self.tree.adjacent_at(path, d, level)?;
            return self.leaf_of(level, self.tree.entry(slot)).map(|leaf| (leaf, [0; 3]));
        }
        let (t, shift) = binning.offset_leaf_in(dims, coord, d)?;
        let found = self.tree.find_cell(t.map(|c| c << level), level)?;
        let entry = self.tree.entry((found.stack[level], found.index[level]));
        self.leaf_of(level, entry).map(|leaf| (leaf, shift))
    }

    /// Tree nodes, their leaves, leaf starts, coordinates and levels: the part that follows
    /// space.
    pub fn cell_bytes(&self) -> usize {
        self.tree.bytes()
            + vec_bytes(&self.node_leaf)
            + vec_bytes(&self.sorted.start)
            + vec_bytes(&self.leaf_coord)
            + vec_bytes(&self.leaf_level)
    }

    pub fn search_bytes(&self) -> usize {
        self.cell_bytes()
            + self.sorted.point_bytes()
            + vec_bytes(&self.order)
            + vec_bytes(&self.keys)
            + vec_bytes(&self.dims)
            + vec_bytes(&self.spare)
            + self.cutoffs.bytes()
    }
}

impl LeafSet for LevelLeaves {
    fn sorted(&self) -> &SortedPoints {
        &self.sorted
    }

    /// The leaf's 13 half-stencil neighbours of its own level, then, at each coarser level that
    /// holds points, the cells around its ancestor that come within the two levels' reach of
    /// the leaf: of the 27, those that meet the leaf's box grown by that reach (often 1 to 8).
    #[inline]
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        cache: &mut CoarseCells,
        mut f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let level = self.leaf_level[leaf] as usize;
        let coord = self.leaf_coord[leaf];
        let path = self.tree.find_cell(coord.map(|c| c << level), level).expect("every leaf is in the tree");
        let reach = self.sorted.leaf_rho[leaf] + self.largest[level];
        self.sorted.for_each_near_direction(leaf, reach, &binning.half_stencil, |d| {
            match self.neighbor(binning, level, &path, coord, d) {
                Some((b, shift)) => f(b, shift),
                None => ControlFlow::Continue(()),
            }
        })?;
        for &coarse in self.occupied.iter().filter(|&&l| l as usize > level) {
            let coarse = coarse as usize;
            let ancestor = coord.map(|c| c >> (coarse - level));
            // The leaf's span in leaves, grown by the reach (and a millionth of a leaf for the
            // rounding of the binning), in cells of the coarser level, relative to the
            // ancestor. The reach is at most the coarser cell, so the span never leaves the 27.
            let reach = self.largest[level] + self.largest[coarse];
            let mut span = [(0i32, 0i32); 3];
            for k in 0..3 {
                let grow = reach / binning.leaf_width[k] + 1e-6;
                let cell = |leaf: f64| floor(leaf / (1u64 << coarse) as f64) as i64 - ancestor[k] as i64;
                let low = ((coord[k] as u64) << level) as f64 - grow;
                let high = ((coord[k] as u64 + 1) << level) as f64 + grow;
                span[k] = (cell(low).max(-1) as i32, cell(high).min(1) as i32);
            }
            if cache.cells.len() < self.dims.len() {
                cache.cells.resize(self.dims.len(), None);
            }
            let cells = match &mut cache.cells[coarse] {
                Some((at, cells)) if *at == ancestor => cells,
                entry => {
                    let mut cells = [(EMPTY, [0; 3]); 27];
                    for (cell, d) in cells.iter_mut().zip(FULL_STENCIL) {
                        if let Some(found) = self.neighbor(binning, coarse, &path, ancestor, d) {
                            *cell = found;
                        }
                    }
                    &mut entry.insert((ancestor, cells)).1
                }
            };
            // The span's cells in the order of FULL_STENCIL (index 9 (d0 + 1) + 3 (d1 + 1) + d2 + 1).
            for d0 in span[0].0..=span[0].1 {
                for d1 in span[1].0..=span[1].1 {
                    for d2 in span[2].0..=span[2].1 {
                        let (b, shift) = cells[(9 * (d0 + 1) + 3 * (d1 + 1) + d2 + 1) as usize];
                        if b != EMPTY {
                            f(b, shift)?;
                        }
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_puts_each_point_at_the_finest_level_that_holds_its_reach() {
        let basis = Basis::new(&crate::SimulationBox::open()).unwrap();
        assert_eq!(LevelPlan::new(&[0.5, 0.9], &basis), None, "radii within a factor 2: one level");
        let plan = LevelPlan::new(&[0.1, 1.0, 0.0, 0.3], &basis).unwrap();
        assert_eq!(plan.levels, 5); // 0.2, 0.4, 0.8, 1.6, 3.2
        assert!((plan.leaf_cutoff - 0.2).abs() < 1e-15);
        let levels: Vec<u8> = [0.0, 0.1, 0.15, 0.2, 0.4, 1.0].iter().map(|&r| plan.level_of(r)).collect();
        assert_eq!(levels, [0, 0, 1, 1, 2, 4]);
        // The coarsest cells (3.2) do not fit a periodic face of 3: one level.
        let small = Basis::new(&crate::SimulationBox::cubic(3.0)).unwrap();
        assert_eq!(LevelPlan::new(&[0.1, 1.0], &small), None);
        assert_eq!(FULL_STENCIL[0], [-1, -1, -1]);
        assert_eq!(FULL_STENCIL[13], [0, 0, 0]);
        assert_eq!(FULL_STENCIL[26], [1, 1, 1]);
    }
}
