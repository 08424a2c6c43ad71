//! Points sorted by leaf, contiguously (structure of arrays), and the trait every leaf set
//! (octree leaves, grid cells) offers the leaf-pair search.

use crate::cells::levels::CoarseCells;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use crate::search::lanes::LANES;

/// Entries past the last point of each coordinate column: two groups of lanes, the most a run
/// is tested in at once (`point_against_slots`).
pub(crate) const PADDING: usize = 2 * LANES;
use rayon::prelude::*;
use std::ops::{ControlFlow, Range};

/// From this many points the counting sort runs on the threads of a parallel call.
const PARALLEL_SORT_POINTS: usize = 1 << 14;

/// The order column the blocks of `sort_blocks` scatter into, shared by the threads.
struct Order(*mut u32);
// SAFETY: the threads write disjoint slots (see `sort_blocks`).
#[allow(unsafe_code)]
unsafe impl Sync for Order {}

/// Points sorted by leaf: leaf `c` holds sorted slots `start[c]..start[c + 1]`.
#[derive(Debug, Default)]
pub(crate) struct SortedPoints {
    pub start: Vec<u32>,
    /// Original index of each sorted slot.
    pub order: Vec<u32>,
    /// Scratch of the parallel counting sort: each block's next slot in each cell.
    block_slots: Vec<u32>,
    /// The coordinate columns, with `PADDING` entries of NaN (never within a cutoff) past the
    /// last point: a short run of a leaf can be tested in a fixed number of lanes straight
    /// from them.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// Whole cell vectors removed from each sorted point (empty when no axis is periodic):
    /// kept in sorted order so that the shift of an accepted pair needs no random access.
    pub image: Vec<[i32; 3]>,
    /// The reach radius of each sorted point when cutoffs differ from pair to pair and the
    /// leaves sit at several levels (`cells/levels.rs`); empty otherwise. The distance tests
    /// then take (rho_i + rho_j)^2 as the limit of each candidate.
    pub rho: Vec<f64>,
    /// Each leaf's bounding box, when the leaf set bounds its leaves (`bound_leaves`: the
    /// octree's leaves, which are all occupied, where they are wide; not the dense grid's
    /// cells): the search skips
    /// a neighbour whose box is beyond the cutoff of the leaf's box, as GROMACS's cluster
    /// lists do, so that a sparse leaf gathers and tests fewer candidates.
    pub bounds: Vec<Bounds>,
    /// Each leaf's largest reach radius, when `rho` and `bounds` are filled.
    pub leaf_rho: Vec<f64>,
    /// Each leaf's points' distances to the faces of its cell, [low x, y, z, high x, y, z]
    /// (plane distances, 0 for a point a hair outside): a neighbour cell across faces that
    /// every point is farther from than the cutoff is not even looked up. Empty where the
    /// search reaches beyond the adjacent cells.
    pub margins: Vec<[f64; 6]>,
    orthogonal: bool,
    /// An absolute margin the box test adds to every limit: far above the rounding of the
    /// distances (1e-9 of the largest coordinate), so that no pair within the cutoff is lost.
    pub slack: f64,
}

/// The bounding box of a leaf's points.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

/// A leaf's distances to the faces of its cell, by axis and step (-1, 0, +1), squared in an
/// orthorhombic box, and the limit they are tested against: a table, so that the test of each
/// direction takes no branch (the directions' steps mispredicted a branch per axis).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceGaps {
    gaps: [[f64; 3]; 3],
    limit: f64,
    orthogonal: bool,
}

impl FaceGaps {
    /// Whether no point of the same-size cell one step in direction `d` (components -1, 0, 1)
    /// can lie within the reach of any point of the leaf: its points' distances to the faces
    /// crossed, added in squares in an orthorhombic box, the largest of them otherwise (a cell
    /// beyond several faces lies beyond each).
    #[inline(always)]
    pub fn beyond(&self, d: [i32; 3]) -> bool {
        let gap = |k: usize| self.gaps[k][(d[k] + 1) as usize];
        if self.orthogonal {
            gap(0) + gap(1) + gap(2) > self.limit
        } else {
            gap(0).max(gap(1)).max(gap(2)) > self.limit
        }
    }
}

impl Bounds {
    /// The squared distance between this box and `other` moved by `v`.
    #[inline(always)]
    pub fn gap2(&self, other: &Bounds, v: [f64; 3]) -> f64 {
        let mut sum = 0.0;
        for k in 0..3 {
            let gap = (other.lo[k] + v[k] - self.hi[k]).max(self.lo[k] - (other.hi[k] + v[k])).max(0.0);
            sum += gap * gap;
        }
        sum
    }
}

impl SortedPoints {
    /// Counting sort of the binned points by `cell[i]` (values below `cells`); within a cell
    /// the points keep their input order. `parallel` lets the sort and the columns run on
    /// rayon's threads.
    pub fn sort(&mut self, binning: &Binning, cell: &[u32], cells: usize, parallel: bool) {
        let n = cell.len();
        self.start.clear();
        self.start.resize(cells + 1, 0);
        resize_exact(&mut self.order, n, 0);
        let blocks = rayon::current_num_threads();
        // Its blocks' counts are summed on one thread: it pays where the cells are few beside
        // the points (a dense grid), not for leaves of one or two points (a gas's octree).
        if parallel && n >= PARALLEL_SORT_POINTS && blocks * cells <= n / 4 {
            self.sort_blocks(cell, cells, blocks);
            return self.fill_columns(binning, parallel);
        }
        for &c in cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        // Each cell filled in input order, `start[c]` the cursor, restored after.
        for (i, &c) in cell.iter().enumerate() {
            let slot = &mut self.start[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..=cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
        self.fill_columns(binning, parallel);
    }

    /// The counting sort of `sort` in `blocks` contiguous blocks of the points, on rayon's
    /// threads: each block counts its points per cell, the counts become each block's first
    /// slot in each cell (the blocks in input order within a cell: the order of the one-thread
    /// sort), and each block places its points. Its counts are `blocks` times the cells.
    fn sort_blocks(&mut self, cell: &[u32], cells: usize, blocks: usize) {
        let per_block = cell.len().div_ceil(blocks);
        resize_exact(&mut self.block_slots, blocks * cells, 0);
        let counts = self.block_slots.par_chunks_mut(cells).zip(cell.par_chunks(per_block));
        counts.for_each(|(counts, cell)| {
            counts.fill(0);
            cell.iter().for_each(|&c| counts[c as usize] += 1);
        });
        let mut next = 0;
        for c in 0..cells {
            self.start[c] = next;
            for b in 0..blocks {
                let slot = &mut self.block_slots[b * cells + c];
                (next, *slot) = (next + *slot, next);
            }
        }
        self.start[cells] = next;
        let order = Order(self.order.as_mut_ptr());
        let blocks = self.block_slots.par_chunks_mut(cells).zip(cell.par_chunks(per_block)).enumerate();
        blocks.for_each(|(b, (slots, cell))| {
            let order = &order;
            for (k, &c) in cell.iter().enumerate() {
                let slot = &mut slots[c as usize];
                // SAFETY: the (cell, block) ranges of slots partition 0..n, each block writes
                // only its own, and `slot` stays inside it.
                #[allow(unsafe_code)]
                unsafe {
                    order.0.add(*slot as usize).write((b * per_block + k) as u32)
                };
                *slot += 1;
            }
        });
    }

    /// Takes points already sorted: `order[s]` is the point of sorted slot s, and `start`
    /// (the slot where each leaf begins, and n) is filled by the caller. `parallel` lets the
    /// columns be filled on rayon's threads.
    pub fn gather(&mut self, binning: &Binning, order: &[u32], parallel: bool) {
        self.order.clear();
        self.order.extend_from_slice(order);
        self.fill_columns(binning, parallel);
    }

    /// Fills the coordinate and image columns in the order of `self.order`: reads of the
    /// binned points at random, split over rayon's threads when `parallel`.
    fn fill_columns(&mut self, binning: &Binning, parallel: bool) {
        const CHUNK: usize = 8192;
        let n = self.order.len();
        for column in [&mut self.x, &mut self.y, &mut self.z] {
            resize_exact(column, n + PADDING, 0.0);
            column[n..].fill(f64::NAN);
        }
        resize_exact(&mut self.image, if binning.image.is_empty() { 0 } else { n }, [0; 3]);
        let wrapped = &binning.wrapped;
        type Columns<'a> = (((&'a mut [f64], &'a mut [f64]), &'a mut [f64]), &'a [u32]);
        let coordinates = |(((x, y), z), order): Columns| {
            for (k, &i) in order.iter().enumerate() {
                let p = wrapped[i as usize];
                (x[k], y[k], z[k]) = (p[0], p[1], p[2]);
            }
        };
        let images = |(image, order): (&mut [[i32; 3]], &[u32])| {
            for (m, &i) in image.iter_mut().zip(order) {
                *m = binning.image[i as usize];
            }
        };
        let (x, y, z, order) = (&mut self.x[..n], &mut self.y[..n], &mut self.z[..n], &self.order);
        if parallel && n >= 4 * CHUNK {
            let chunks = x.par_chunks_mut(CHUNK).zip(y.par_chunks_mut(CHUNK)).zip(z.par_chunks_mut(CHUNK));
            chunks.zip(order.par_chunks(CHUNK)).for_each(coordinates);
            self.image.par_chunks_mut(CHUNK).zip(order.par_chunks(CHUNK)).for_each(images);
        } else {
            coordinates((((x, y), z), order));
            images((&mut self.image, order));
        }
    }

    /// No boxes or margins: the search tests every neighbour of a leaf.
    pub fn unbound_leaves(&mut self) {
        self.bounds.clear();
        self.leaf_rho.clear();
        self.margins.clear();
    }

    /// Fills `bounds`, `leaf_rho` when the points have reach radii, and `margins`, from the
    /// sorted columns and `start`; `cell(leaf)` is the leaf's cell coordinate and its width
    /// in leaves of the binning (2^level for leaves at several levels).
    pub fn bound_leaves(&mut self, binning: &Binning, cell: impl Fn(usize) -> ([u32; 3], u32)) {
        let leaves = self.start.len() - 1;
        let basis = binning.basis();
        let with_margins = binning.reach == [1; 3];
        self.bounds.clear();
        self.leaf_rho.clear();
        self.margins.clear();
        self.orthogonal = basis.orthogonal;
        let mut largest = 0.0f64;
        for leaf in 0..leaves {
            let run = self.range(leaf);
            let mut b = Bounds { lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3] };
            // One pass over the leaf's points, with comparisons rather than `f64::min`, which
            // adds instructions for NaN (there is none here).
            for s in run.clone() {
                for (k, c) in self.point(s).into_iter().enumerate() {
                    b.lo[k] = if c < b.lo[k] { c } else { b.lo[k] };
                    b.hi[k] = if c > b.hi[k] { c } else { b.hi[k] };
                }
            }
            for k in 0..3 {
                largest = largest.max(b.lo[k].abs()).max(b.hi[k].abs());
            }
            self.bounds.push(b);
            if !self.rho.is_empty() {
                self.leaf_rho.push(self.rho[run.clone()].iter().fold(0.0f64, |m, &r| m.max(r)));
            }
            if with_margins {
                let (coord, width) = cell(leaf);
                let mut faces = [[0.0; 2]; 3];
                for (k, face) in faces.iter_mut().enumerate() {
                    let w = binning.leaf_width[k] * width as f64;
                    let mut high = binning.origin[k] + (coord[k] + 1) as f64 * w;
                    if basis.periodic[k] {
                        // The last merged leaf of a period may be narrower.
                        high = high.min(basis.face_distance[k]);
                    }
                    *face = [binning.origin[k] + coord[k] as f64 * w, high];
                }
                // Each point's distance from the planes s_k = 0: its coordinates in a diagonal
                // box (the box bounds then serve), s_k times the face distance otherwise.
                let (mut low, mut high) = (b.lo, b.hi);
                if !basis.axis_aligned {
                    (low, high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                    for s in run {
                        let f = basis.fractional(self.point(s));
                        for k in 0..3 {
                            let t = f[k] * basis.face_distance[k];
                            (low[k], high[k]) = (low[k].min(t), high[k].max(t));
                        }
                    }
                }
                let m = [0, 1, 2].map(|k| (low[k] - faces[k][0]).max(0.0));
                let n = [0, 1, 2].map(|k| (faces[k][1] - high[k]).max(0.0));
                self.margins.push([m[0], m[1], m[2], n[0], n[1], n[2]]);
            }
        }
        self.slack = 1e-9 * largest;
    }

    /// Calls `f` with each direction of `stencil` whose same-size cell may hold a point within
    /// `reach` of a point of `leaf` (not [`FaceGaps::beyond`]), all of them where the leaves
    /// keep no margins. The directions are all tested first, into a mask, and then only the
    /// near ones visited: a branch per direction on its test mispredicted half the time.
    #[inline(always)]
    pub fn for_each_near_direction(
        &self,
        leaf: usize,
        reach: f64,
        stencil: &[[i32; 3]],
        mut f: impl FnMut([i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let Some(mut near) = self.near_directions(leaf, reach, stencil) else {
            return stencil.iter().try_for_each(|&d| f(d));
        };
        while near != 0 {
            let k = near.trailing_zeros() as usize;
            near &= near - 1;
            f(stencil[k])?;
        }
        ControlFlow::Continue(())
    }

    /// The entries of `stencil` (a bit each, entry e at bit e) whose same-size cell may hold a
    /// point within `reach` of a point of `leaf`, or None where the leaves keep no margins.
    #[inline(always)]
    pub fn near_directions(&self, leaf: usize, reach: f64, stencil: &[[i32; 3]]) -> Option<u32> {
        let gaps = self.face_gaps(leaf, reach)?;
        // Margins are kept only where the stencil is the 13 adjacent cells.
        debug_assert!(stencil.len() <= 32);
        let mut near = 0u32;
        for (k, &d) in stencil.iter().enumerate() {
            near |= (!gaps.beyond(d) as u32) << k;
        }
        Some(near)
    }

    /// The test of the adjacent same-size cells of `leaf` against `reach`
    /// ([`FaceGaps::beyond`]), or None where the leaves keep no margins (a search that reaches
    /// beyond the adjacent cells).
    #[inline(always)]
    pub fn face_gaps(&self, leaf: usize, reach: f64) -> Option<FaceGaps> {
        let m = self.margins.get(leaf)?;
        let limit = reach + self.slack;
        let gaps = if self.orthogonal {
            [0, 1, 2].map(|k| [m[k] * m[k], 0.0, m[3 + k] * m[3 + k]])
        } else {
            [0, 1, 2].map(|k| [m[k], 0.0, m[3 + k]])
        };
        Some(FaceGaps { gaps, limit: if self.orthogonal { limit * limit } else { limit }, orthogonal: self.orthogonal })
    }

    #[inline(always)]
    pub fn range(&self, c: usize) -> Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    #[inline(always)]
    pub fn point(&self, s: usize) -> [f64; 3] {
        [self.x[s], self.y[s], self.z[s]]
    }

    /// The image of sorted slot `s` (zero where there are none).
    #[inline(always)]
    pub fn image(&self, s: usize) -> [i32; 3] {
        self.image.get(s).copied().unwrap_or([0; 3])
    }

    /// Bytes of the per-point arrays (the `start` array is counted with the cells).
    pub fn point_bytes(&self) -> usize {
        vec_bytes(&self.order)
            + vec_bytes(&self.block_slots)
            + vec_bytes(&self.x)
            + vec_bytes(&self.y)
            + vec_bytes(&self.z)
            + vec_bytes(&self.image)
            + vec_bytes(&self.rho)
            + vec_bytes(&self.bounds)
            + vec_bytes(&self.leaf_rho)
            + vec_bytes(&self.margins)
    }
}

/// A set of leaves (octree leaves or grid cells) whose points are sorted by leaf, and that can
/// list each leaf's half-stencil neighbours.
pub(crate) trait LeafSet: Sync {
    fn sorted(&self) -> &SortedPoints;
    /// Number of leaves (cells), empty ones included for the dense grid.
    fn leaves(&self) -> usize {
        self.sorted().start.len() - 1
    }
    /// Calls `f` with each half-stencil neighbour of leaf `leaf` as (leaf, leaf-level shift).
    /// `cache` is scratch the set may keep from leaf to leaf within one search (emptied when
    /// the search starts).
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        cache: &mut CoarseCells,
        f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()>;
    /// Leaf `leaf`'s half-stencil neighbours into `out`, in the order of
    /// [`for_each_half_neighbor`](Self::for_each_half_neighbor): the leaf loop gathers
    /// candidates from them in more than one pass.
    #[inline(always)]
    fn half_neighbors(&self, binning: &Binning, leaf: usize, cache: &mut CoarseCells, out: &mut Vec<(u32, [i32; 3])>) {
        collect_half_neighbors(self, binning, leaf, cache, out);
    }
}

/// [`LeafSet::half_neighbors`] from [`LeafSet::for_each_half_neighbor`]: the default, and the
/// path of the leaves that a leaf set's own form does not serve.
#[inline(always)]
pub(crate) fn collect_half_neighbors<L: LeafSet + ?Sized>(
    set: &L,
    binning: &Binning,
    leaf: usize,
    cache: &mut CoarseCells,
    out: &mut Vec<(u32, [i32; 3])>,
) {
    out.clear();
    let _ = set.for_each_half_neighbor(binning, leaf, cache, |b, shift| {
        out.push((b, shift));
        ControlFlow::Continue(())
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box gap never exceeds the distance of any pair of points of the two boxes, so a
    /// neighbour culled by it holds no pair within the cutoff; and it is exact for two points.
    #[test]
    fn the_gap_of_two_boxes_bounds_every_pair_distance() {
        let mut random = crate::test_random::unit_random(5);
        for case in 0..2000 {
            let n = 1 + case % 4;
            let spread = if case % 3 == 0 { 1e-3 } else { 3.0 };
            let a: Vec<[f64; 3]> = (0..n).map(|_| [0.0; 3].map(|_| spread * random())).collect();
            let b: Vec<[f64; 3]> = (0..n).map(|_| [0.0; 3].map(|_| spread * random() + 2.0 * random())).collect();
            let v = [0.0; 3].map(|_| if case % 2 == 0 { 0.0 } else { 4.0 * random() - 2.0 });
            let bound = |p: &[[f64; 3]]| {
                let mut b = Bounds { lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3] };
                for q in p {
                    for k in 0..3 {
                        b.lo[k] = b.lo[k].min(q[k]);
                        b.hi[k] = b.hi[k].max(q[k]);
                    }
                }
                b
            };
            let gap2 = bound(&a).gap2(&bound(&b), v);
            let closest = a
                .iter()
                .flat_map(|p| b.iter().map(move |q| (0..3).map(|k| (q[k] + v[k] - p[k]).powi(2)).sum::<f64>()))
                .fold(f64::INFINITY, f64::min);
            assert!(gap2 <= closest * (1.0 + 1e-12), "case {case}: gap^2 {gap2} above the closest pair {closest}");
            if n == 1 {
                assert!((gap2 - closest).abs() <= 1e-12 * closest.max(1.0), "case {case}: one point each");
            }
        }
    }
}
