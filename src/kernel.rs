//! The leaf-against-leaf distance tests shared by the octree and the grid: points stored
//! contiguously per leaf (structure of arrays), each leaf tested against itself and against
//! its half-stencil neighbours, every pair handed to a `PairSink`.

use crate::binning::Binning;
use crate::memory::vec_bytes;
use std::ops::{ControlFlow, Range};

/// Receives each pair found: original indices, shift of the input positions, r_ij, |r_ij|^2.
pub(crate) trait PairSink {
    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d2: f64) -> ControlFlow<()>;
}

/// The vector between two wrapped points under a leaf-level shift vector `v`, computed as
/// (x_j - x_i) + v: swapping i and j and negating v negates it exactly, so both orientations of
/// a pair (and every algorithm) see the same squared distance.
#[inline(always)]
pub(crate) fn pair_vector(xi: [f64; 3], xj: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [(xj[0] - xi[0]) + v[0], (xj[1] - xi[1]) + v[1], (xj[2] - xi[2]) + v[2]]
}

#[inline(always)]
pub(crate) fn norm2(r: [f64; 3]) -> f64 {
    r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
}

/// Points sorted by leaf: leaf `c` holds sorted slots `start[c]..start[c + 1]`.
#[derive(Debug, Default)]
pub(crate) struct SortedPoints {
    pub start: Vec<u32>,
    /// Original index of each sorted slot.
    pub order: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl SortedPoints {
    /// Counting sort of the binned points by `cell[i]` (values below `cells`).
    pub fn sort(&mut self, binning: &Binning, cell: &[u32], cells: usize) {
        let n = cell.len();
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for &c in cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        resize_exact(&mut self.order, n, 0);
        resize_exact(&mut self.x, n, 0.0);
        resize_exact(&mut self.y, n, 0.0);
        resize_exact(&mut self.z, n, 0.0);
        // Fill each leaf in input order, using `start[c]` as the cursor and restoring it after.
        for (i, &c) in cell.iter().enumerate() {
            let slot = self.start[c as usize] as usize;
            self.start[c as usize] += 1;
            let p = binning.wrapped[i];
            self.order[slot] = i as u32;
            self.x[slot] = p[0];
            self.y[slot] = p[1];
            self.z[slot] = p[2];
        }
        for c in (1..=cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    #[inline(always)]
    pub fn range(&self, c: usize) -> Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    #[inline(always)]
    fn point(&self, s: usize) -> [f64; 3] {
        [self.x[s], self.y[s], self.z[s]]
    }

    /// Bytes of the per-point arrays (the `start` array is counted with the cells).
    pub fn point_bytes(&self) -> usize {
        vec_bytes(&self.order) + vec_bytes(&self.x) + vec_bytes(&self.y) + vec_bytes(&self.z)
    }
}

/// Resizes without the doubling slack of `Vec::resize`, so that reported bytes are what the
/// search needs.
pub(crate) fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    if v.capacity() < n {
        v.clear();
        v.reserve_exact(n);
    }
    v.resize(n, value);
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
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()>;
}

/// Tests the leaves in `leaves` against themselves and their half-stencil neighbours.
pub(crate) fn search_leaves<L: LeafSet + ?Sized, S: PairSink>(
    binning: &Binning,
    set: &L,
    leaves: Range<usize>,
    sink: &mut S,
) -> ControlFlow<()> {
    let sorted = set.sorted();
    let frame = binning.frame();
    for a in leaves {
        let ra = sorted.range(a);
        if ra.is_empty() {
            continue;
        }
        // The leaf against itself, i < j.
        for si in ra.clone() {
            let xi = sorted.point(si);
            for sj in si + 1..ra.end {
                let r = pair_vector(xi, sorted.point(sj), [0.0; 3]);
                test(binning, sorted, si, sj, [0; 3], r, sink)?;
            }
        }
        set.for_each_half_neighbor(binning, a, |b, shift| {
            let rb = sorted.range(b as usize);
            let v = frame.shift_vector(shift);
            // A leaf may be its own periodic image: then i = j is a pair too.
            for si in ra.clone() {
                let xi = sorted.point(si);
                for sj in rb.clone() {
                    let r = pair_vector(xi, sorted.point(sj), v);
                    test(binning, sorted, si, sj, shift, r, sink)?;
                }
            }
            ControlFlow::Continue(())
        })?;
    }
    ControlFlow::Continue(())
}

#[inline(always)]
fn test<S: PairSink>(
    binning: &Binning,
    sorted: &SortedPoints,
    si: usize,
    sj: usize,
    shift: [i32; 3],
    r: [f64; 3],
    sink: &mut S,
) -> ControlFlow<()> {
    let d2 = norm2(r);
    if binning.accepts(d2) {
        let (i, j) = (sorted.order[si], sorted.order[sj]);
        sink.pair(i, j, binning.input_shift(i as usize, j as usize, shift), r, d2)
    } else {
        ControlFlow::Continue(())
    }
}
