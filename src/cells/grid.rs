//! The dense uniform grid, the paper's baseline: one cell per leaf position over the whole
//! bounding box, empty or not. Its memory follows the volume, which is what the octree avoids.

use crate::cells::faces::{for_each_bit, Entries, StencilFaces};
use crate::cells::levels::CoarseCells;
use crate::cells::morton::{cheapest_level, keys_hold, MergeShape, MAX_COARSENING, MAX_COARSENING_UNBOXED};
use crate::cells::octree::cube_depth;
use crate::cells::sorted_points::{collect_half_neighbors, LeafSet, SortedPoints};
use crate::error::Error;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Most cells the dense grid may allocate (1 GiB of `u32` cell heads).
///
/// ```
/// use octocell::{neighbor_list, Algorithm, Error, Options, SimulationBox};
/// let o = Options::new(1.0).algorithm(Algorithm::Grid);
/// let err = neighbor_list(&[[0.0; 3], [1e4; 3]], &SimulationBox::open(), &o).unwrap_err();
/// assert!(matches!(err, Error::GridTooLarge { limit: octocell::GRID_CELL_LIMIT, .. }));
/// ```
pub const GRID_CELL_LIMIT: usize = 1 << 28;

/// Cells the grid needs for a binning, or the error that it needs too many.
pub(crate) fn grid_cells(binning: &Binning) -> Result<usize, Error> {
    let cells: f64 = binning.dims.iter().map(|&d| d as f64).product();
    if cells > GRID_CELL_LIMIT as f64 {
        return Err(Error::GridTooLarge { cells, limit: GRID_CELL_LIMIT });
    }
    Ok(cells as usize)
}

#[inline(always)]
pub(crate) fn linear(dims: [u32; 3], c: [u32; 3]) -> usize {
    c[0] as usize + dims[0] as usize * (c[1] as usize + dims[1] as usize * c[2] as usize)
}

#[inline(always)]
fn coordinates(dims: [u32; 3], cell: usize) -> [u32; 3] {
    let (nx, ny) = (dims[0] as usize, dims[1] as usize);
    [(cell % nx) as u32, ((cell / nx) % ny) as u32, (cell / (nx * ny)) as u32]
}

/// Points per chunk of the cell indices computed on several threads.
const CELL_CHUNK: usize = 8192;

/// The levels `sparse_levels` counts: unmerged, and each merge it may choose.
const LEVELS: usize = MAX_COARSENING + 1;

/// The grid with points sorted by cell (counting sort), for the leaf-pair traversal.
#[derive(Debug, Default)]
pub(crate) struct Grid {
    sorted: SortedPoints,
    dims: [u32; 3],
    /// Cell of each point (scratch for the sort).
    cell: Vec<u32>,
    /// Points per cell of each level a merge may take (scratch of `sparse_levels`).
    counts: [Vec<u32>; LEVELS],
    /// Level 0's points per cell of each block of points after the first, counted on the
    /// threads (scratch of `sparse_levels`).
    block_counts: Vec<u32>,
    /// The half stencil as offsets of the linear cell index: a cell whose stencil stays
    /// inside the grid (`faces`) finds its neighbours by one addition each, without the
    /// wrap of every coordinate (half of a sparse gas's search went to that).
    deltas: Vec<usize>,
    /// The cells that find their neighbours by `deltas`, and the entries each of them keeps.
    faces: StencilFaces,
}

impl Grid {
    /// `parallel` lets the cell indices, the sort and the points' columns run on rayon's
    /// threads.
    pub fn build(&mut self, binning: &Binning, cells: usize, parallel: bool) {
        self.dims = binning.dims;
        let dims = self.dims.map(|d| d as isize);
        self.deltas.clear();
        self.deltas.extend(binning.half_stencil.iter().map(|d| {
            let linear = d[0] as isize + dims[0] * (d[1] as isize + dims[1] * d[2] as isize);
            linear as usize
        }));
        self.faces = StencilFaces::new(binning);
        resize_exact(&mut self.cell, binning.coords.len(), 0);
        let dims = self.dims;
        let cells_of = |(cell, coords): (&mut [u32], &[[u32; 3]])| {
            cell.iter_mut().zip(coords).for_each(|(c, coord)| *c = linear(dims, *coord) as u32);
        };
        if parallel {
            self.cell.par_chunks_mut(CELL_CHUNK).zip(binning.coords.par_chunks(CELL_CHUNK)).for_each(cells_of);
        } else {
            cells_of((&mut self.cell, &binning.coords));
        }
        self.sorted.sort(binning, &self.cell, cells, parallel);
    }

    /// The merge level the octree's Morton sort would find for `shape` ([`MortonSort::sparse_levels`]),
    /// from counts of the points per cell of `binning` and of the cells 2, 4 and 8 times wider
    /// (whose corners sit at multiples of 2, 4 and 8, as the octree's merged leaves do): a grid
    /// needs no Morton order.
    ///
    /// In a dense box (no more cells than points) level 0 is counted first: with its cost, the
    /// merged levels' floors before counting ([`MergeShape::uncounted_floor`]) rule them out
    /// without a pass over the points. Elsewhere, with the boxes, the merged levels are
    /// counted first. Level 0 holds at least level 1's leaves, and each point adds 1 at least
    /// to its squares: where that floor of its cost ([`MergeShape::cost_floor`]) is above a
    /// merged level's cost (a gas), level 0 cannot be the cheapest and is not counted. Its
    /// cells are the most, and their counts the slowest.
    ///
    /// [`MortonSort::sparse_levels`]: crate::cells::morton::MortonSort::sparse_levels
    /// `parallel` lets level 0 be counted in blocks on the threads of the current pool.
    pub fn sparse_levels(&mut self, binning: &Binning, shape: &MergeShape, parallel: bool) -> usize {
        let depth = cube_depth(binning.dims);
        if binning.coords.is_empty() || !keys_hold(depth) {
            return 0;
        }
        let mut occupancy = ([0u64; LEVELS], [0u64; LEVELS]);
        let cells = binning.dims.iter().map(|&d| d as u64).product::<u64>();
        if cells <= shape.points {
            // A dense box: level 0 first, whose cost and the merged levels' floors rule out
            // merging without counting them (`cheapest_level`); they are counted, in one pass,
            // only if asked.
            if parallel && binning.coords.len() >= 2 * CELL_CHUNK {
                self.count_level_0_in_blocks(binning, &mut occupancy);
            } else {
                self.count::<0, 1>(binning, &mut occupancy);
            }
            let mut merged = false;
            return cheapest_level(depth, shape, |j| {
                if j > 0 && !merged {
                    if shape.boxes {
                        self.count::<1, LEVELS>(binning, &mut occupancy);
                    } else {
                        self.count::<1, { MAX_COARSENING_UNBOXED + 1 }>(binning, &mut occupancy);
                    }
                    merged = true;
                }
                Some((occupancy.0[j], occupancy.1[j]))
            });
        }
        if !shape.boxes {
            self.count::<0, { MAX_COARSENING_UNBOXED + 1 }>(binning, &mut occupancy);
            let (leaves, squares) = occupancy;
            return cheapest_level(depth, shape, |j| Some((leaves[j], squares[j])));
        }
        self.count::<1, LEVELS>(binning, &mut occupancy);
        let (leaves, squares) = occupancy;
        let merged = 1..=MAX_COARSENING.min(depth - 1);
        let cheapest_merged = merged.map(|j| shape.level_cost(j, leaves[j], squares[j])).fold(f64::INFINITY, f64::min);
        if shape.cost_floor(0, leaves[1], binning.coords.len() as u64) > cheapest_merged {
            return cheapest_level(depth, shape, |j| (j > 0).then(|| (leaves[j], squares[j])));
        }
        self.count::<0, 1>(binning, &mut occupancy);
        cheapest_level(depth, shape, |j| Some((occupancy.0[j], occupancy.1[j])))
    }

    /// The levels from `FROM` to before `TO`: each one's occupied cells and the sum of its
    /// squared counts, into `occupancy`. The levels are counted in one pass over the points,
    /// so that their increments interleave: at the coarse levels consecutive points share a
    /// cell, and each level's increments alone wait on one another through memory.
    fn count<const FROM: usize, const TO: usize>(
        &mut self,
        binning: &Binning,
        (leaves, squares): &mut ([u64; LEVELS], [u64; LEVELS]),
    ) {
        let dims: [[u32; 3]; LEVELS] = std::array::from_fn(|j| binning.dims.map(|d| d.div_ceil(1 << j)));
        for j in FROM..TO {
            resize_exact(&mut self.counts[j], dims[j].iter().map(|&d| d as usize).product(), 0);
            self.counts[j].fill(0);
        }
        // The squares kept as the counts grow: (n + 1)^2 - n^2 = 2 n + 1.
        for c in &binning.coords {
            for j in FROM..TO {
                let n = &mut self.counts[j][linear(dims[j], c.map(|v| v >> j))];
                leaves[j] += (*n == 0) as u64;
                squares[j] += 2 * *n as u64 + 1;
                *n += 1;
            }
        }
    }

    /// `count::<0, 1>` in blocks of points, one a thread of the current pool, each into its
    /// own counts, summed after: the same integers.
    fn count_level_0_in_blocks(&mut self, binning: &Binning, (leaves, squares): &mut ([u64; LEVELS], [u64; LEVELS])) {
        let (dims, n) = (binning.dims, binning.coords.len());
        let cells = dims.iter().map(|&d| d as usize).product::<usize>();
        let blocks = rayon::current_num_threads().clamp(1, n.div_ceil(CELL_CHUNK));
        resize_exact(&mut self.counts[0], cells, 0);
        resize_exact(&mut self.block_counts, (blocks - 1) * cells, 0);
        let mut counts: Vec<&mut [u32]> = vec![&mut self.counts[0][..]];
        counts.extend(self.block_counts.chunks_mut(cells));
        counts.into_par_iter().zip(binning.coords.par_chunks(n.div_ceil(blocks))).for_each(|(count, coords)| {
            count.fill(0);
            for c in coords {
                count[linear(dims, *c)] += 1;
            }
        });
        for block in self.block_counts.chunks(cells) {
            self.counts[0].iter_mut().zip(block).for_each(|(n, m)| *n += m);
        }
        for n in &self.counts[0] {
            leaves[0] += (*n != 0) as u64;
            squares[0] += *n as u64 * *n as u64;
        }
    }

    /// The cell heads: the part that follows space.
    pub fn cell_bytes(&self) -> usize {
        vec_bytes(&self.sorted.start)
    }

    pub fn search_bytes(&self) -> usize {
        self.cell_bytes()
            + self.sorted.point_bytes()
            + vec_bytes(&self.cell)
            + self.counts.iter().map(vec_bytes).sum::<usize>()
            + vec_bytes(&self.block_counts)
            + vec_bytes(&self.deltas)
    }
}

impl LeafSet for Grid {
    fn sorted(&self) -> &SortedPoints {
        &self.sorted
    }

    #[inline]
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        _: &mut CoarseCells,
        mut f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let c = coordinates(self.dims, leaf);
        let start = &self.sorted.start;
        for &d in &binning.half_stencil {
            if let Some((t, shift)) = binning.offset_leaf(c, d) {
                let cell = linear(self.dims, t);
                if start[cell] != start[cell + 1] {
                    f(cell as u32, shift)?;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// A cell finds the neighbours inside the grid by one addition each, and keeps the
    /// occupied ones without a branch (in a gas most are empty, at random); the entries that
    /// cross a periodic face wrap.
    #[inline(always)]
    fn half_neighbors(&self, binning: &Binning, leaf: usize, cache: &mut CoarseCells, out: &mut Vec<(u32, [i32; 3])>) {
        let c = coordinates(self.dims, leaf);
        let Some(Entries { inside, wrapped }) = self.faces.entries(c) else {
            return collect_half_neighbors(self, binning, leaf, cache, out);
        };
        let start = &self.sorted.start;
        out.clear();
        out.resize(self.deltas.len(), (0, [0; 3]));
        let mut kept = 0;
        if inside == u32::MAX {
            for &delta in &self.deltas {
                let cell = leaf.wrapping_add(delta);
                out[kept].0 = cell as u32;
                kept += (start[cell] != start[cell + 1]) as usize;
            }
        } else {
            // An entry out of the grid reads the cell's own (occupied) bounds and is dropped.
            for (e, &delta) in self.deltas.iter().enumerate() {
                let within = inside >> e & 1 != 0;
                let cell = if within { leaf.wrapping_add(delta) } else { leaf };
                out[kept].0 = cell as u32;
                kept += usize::from(within) & usize::from(start[cell] != start[cell + 1]);
            }
        }
        out.truncate(kept);
        // The shifted entries after the unshifted ones, each part in stencil order: the order
        // the search gathers them in anyway.
        for_each_bit(wrapped, |e| {
            let (t, shift) = binning.offset_leaf(c, binning.half_stencil[e]).expect("a periodic face wraps");
            let cell = linear(self.dims, t);
            if start[cell] != start[cell + 1] {
                out.push((cell as u32, shift));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::morton::MortonSort;

    /// The cheapest level with every level counted, each cell's points counted in a map; and
    /// each level's floor before counting is below its cost.
    fn every_level_counted(binning: &Binning, shape: &MergeShape) -> usize {
        let depth = cube_depth(binning.dims);
        let most = if shape.boxes { MAX_COARSENING } else { MAX_COARSENING_UNBOXED };
        let mut best = (f64::INFINITY, 0);
        for j in 0..=most.min(depth - 1) {
            let mut cells = std::collections::HashMap::new();
            for c in &binning.coords {
                *cells.entry(c.map(|v| v >> j)).or_insert(0u64) += 1;
            }
            let squares = cells.values().map(|m| m * m).sum();
            let cost = shape.level_cost(j, cells.len() as u64, squares);
            assert!(shape.uncounted_floor(j) <= cost, "level {j}: floor above the cost {cost}");
            if cost < best.0 {
                best = (cost, j);
            }
        }
        best.1
    }

    /// A generator of integers below its argument, from `seed`.
    fn uniform(seed: u64) -> impl FnMut(u32) -> u32 {
        let mut next = crate::test_random::random_states(seed);
        move |below| ((next() >> 33) % below as u64) as u32
    }

    /// Both counts, the grid's and the Morton sort's, choose the level of every level counted,
    /// for the leaves of the points `coords` in `dims`, one cutoff wide (the merged ones take
    /// the boxes from 2 levels up), with and without the boxes; the choices go into `seen`.
    fn both_choose_the_cheapest(dims: [u32; 3], coords: Vec<[u32; 3]>, case: &str, seen: &mut [usize; LEVELS]) {
        let binning = Binning { dims, coords, leaf_width: [2.5; 3], cutoff2: 6.25, ..Binning::default() };
        let mut morton = MortonSort::default();
        morton.sort(&binning.coords, dims, false);
        for boxes in [false, true] {
            let shape = MergeShape::of(&binning, boxes);
            let want = every_level_counted(&binning, &shape);
            assert_eq!(morton.sparse_levels(&shape), want, "{case}, boxes {boxes}");
            assert_eq!(Grid::default().sparse_levels(&binning, &shape, false), want, "{case}, boxes {boxes}");
            let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("a pool");
            let parallel = pool.install(|| Grid::default().sparse_levels(&binning, &shape, true));
            assert_eq!(parallel, want, "{case}, boxes {boxes}, in blocks");
            seen[want] += 1;
        }
    }

    /// The counts per cell decide the merge the Morton sort's keys decide, on gases, dense
    /// boxes, a clustered scene and odd, non-cubic leaf counts.
    #[test]
    fn counted_levels_are_the_sorts() {
        let mut random = uniform(7);
        let mut seen = [0usize; LEVELS];
        for (n, dims) in [
            (0, [4, 4, 4]),
            (1, [1, 1, 1]),
            (300, [40, 40, 40]),
            (3000, [40, 40, 40]),
            (20_000, [9, 9, 9]),
            (5000, [100, 100, 25]),
            (2000, [7, 130, 3]),
            (10_000, [64, 64, 64]),
        ] {
            for clustered in [false, true] {
                let span = dims.map(|d: u32| if clustered { d.div_ceil(5) } else { d });
                let coords = (0..n).map(|_| span.map(&mut random)).collect();
                let case = format!("{n} points in {dims:?}, clustered {clustered}");
                both_choose_the_cheapest(dims, coords, &case, &mut seen);
            }
        }
        assert!(seen.iter().all(|&s| s > 0), "every level chosen at least once: {seen:?}");
    }

    /// Level 0 counted in blocks on 1 to 5 threads: the occupied cells and the sum of squared
    /// counts of the one pass, on dense, sparse and clustered points.
    #[test]
    fn level_0_in_blocks_is_the_one_pass() {
        let mut random = uniform(5);
        for (n, dims, span) in [(20_000, [9, 9, 9], 9), (40_000, [30, 30, 30], 30), (17_000, [20, 20, 20], 4)] {
            let coords = (0..n).map(|_| [span; 3].map(&mut random)).collect();
            let binning = Binning { dims, coords, ..Binning::default() };
            let mut want = ([0u64; LEVELS], [0u64; LEVELS]);
            Grid::default().count::<0, 1>(&binning, &mut want);
            for threads in 1..=5 {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
                let mut got = ([0u64; LEVELS], [0u64; LEVELS]);
                pool.install(|| Grid::default().count_level_0_in_blocks(&binning, &mut got));
                assert_eq!((got.0[0], got.1[0]), (want.0[0], want.1[0]), "{n} points in {dims:?}, {threads} threads");
            }
        }
    }

    /// Dense boxes, where the floors rule the merged levels out: the same choice as every
    /// level counted, down to the few points per cell where merging pays.
    #[test]
    fn dense_boxes_skip_the_merged_counts_and_choose_the_same() {
        let mut random = uniform(11);
        let mut seen = [0usize; LEVELS];
        for per_cell in [1, 2, 3, 4, 6, 13, 40] {
            for dims in [[4, 4, 4], [9, 9, 9], [16, 8, 5]] {
                let n = per_cell * dims.iter().product::<u32>();
                let coords = (0..n).map(|_| dims.map(&mut random)).collect();
                both_choose_the_cheapest(dims, coords, &format!("{n} points in {dims:?}"), &mut seen);
            }
        }
        assert!(seen[0] > 0 && seen[1..].iter().any(|&s| s > 0), "merged and unmerged choices: {seen:?}");
    }
}
