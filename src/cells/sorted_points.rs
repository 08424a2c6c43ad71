//! Points sorted by leaf, contiguously (structure of arrays), and the trait every leaf set
//! (octree leaves, grid cells) offers the leaf-pair search.

use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use std::ops::{ControlFlow, Range};

/// Points sorted by leaf: leaf `c` holds sorted slots `start[c]..start[c + 1]`.
#[derive(Debug, Default)]
pub(crate) struct SortedPoints {
    pub start: Vec<u32>,
    /// Original index of each sorted slot.
    pub order: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// Whole cell vectors removed from each sorted point (empty when no axis is periodic):
    /// kept in sorted order so that the shift of an accepted pair needs no random access.
    pub image: Vec<[i32; 3]>,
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
        resize_exact(&mut self.image, if binning.image.is_empty() { 0 } else { n }, [0; 3]);
        // Fill each leaf in input order, using `start[c]` as the cursor and restoring it after.
        for (i, &c) in cell.iter().enumerate() {
            let slot = self.start[c as usize] as usize;
            self.start[c as usize] += 1;
            let p = binning.wrapped[i];
            self.order[slot] = i as u32;
            self.x[slot] = p[0];
            self.y[slot] = p[1];
            self.z[slot] = p[2];
            if !self.image.is_empty() {
                self.image[slot] = binning.image[i];
            }
        }
        for c in (1..=cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    /// Fills the arrays from points already grouped by leaf: `order[s]` is the point of sorted
    /// slot s, `leaf[i]` the leaf of point i, leaves numbered 0.. in the order of `order`.
    pub fn gather(&mut self, binning: &Binning, order: &[u32], leaf: &[u32], cells: usize) {
        let n = order.len();
        resize_exact(&mut self.start, cells + 1, 0);
        resize_exact(&mut self.order, n, 0);
        resize_exact(&mut self.x, n, 0.0);
        resize_exact(&mut self.y, n, 0.0);
        resize_exact(&mut self.z, n, 0.0);
        resize_exact(&mut self.image, if binning.image.is_empty() { 0 } else { n }, [0; 3]);
        let mut next_leaf = 0;
        for (slot, &i) in order.iter().enumerate() {
            let i = i as usize;
            if leaf[i] == next_leaf {
                self.start[next_leaf as usize] = slot as u32;
                next_leaf += 1;
            }
            debug_assert!(leaf[i] + 1 == next_leaf, "points grouped by leaf, leaves in order");
            let p = binning.wrapped[i];
            self.order[slot] = i as u32;
            self.x[slot] = p[0];
            self.y[slot] = p[1];
            self.z[slot] = p[2];
            if !self.image.is_empty() {
                self.image[slot] = binning.image[i];
            }
        }
        debug_assert_eq!(next_leaf as usize, cells);
        self.start[cells] = n as u32;
    }

    #[inline(always)]
    pub fn range(&self, c: usize) -> Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    #[inline(always)]
    pub fn point(&self, s: usize) -> [f64; 3] {
        [self.x[s], self.y[s], self.z[s]]
    }

    /// Bytes of the per-point arrays (the `start` array is counted with the cells).
    pub fn point_bytes(&self) -> usize {
        vec_bytes(&self.order) + vec_bytes(&self.x) + vec_bytes(&self.y) + vec_bytes(&self.z) + vec_bytes(&self.image)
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
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()>;
}
