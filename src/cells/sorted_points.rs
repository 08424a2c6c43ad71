//! Points sorted by leaf, contiguously (structure of arrays), and the trait every leaf set
//! (octree leaves, grid cells) offers the leaf-pair search.

use crate::cells::levels::CoarseCells;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use rayon::prelude::*;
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
    /// The reach radius of each sorted point when cutoffs differ from pair to pair and the
    /// leaves sit at several levels (`cells/levels.rs`); empty otherwise. The distance tests
    /// then take (rho_i + rho_j)^2 as the limit of each candidate.
    pub rho: Vec<f64>,
}

impl SortedPoints {
    /// Counting sort of the binned points by `cell[i]` (values below `cells`); within a cell
    /// the points keep their input order. `parallel` as in [`gather`](Self::gather).
    pub fn sort(&mut self, binning: &Binning, cell: &[u32], cells: usize, parallel: bool) {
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
        resize_exact(&mut self.x, n, 0.0);
        resize_exact(&mut self.y, n, 0.0);
        resize_exact(&mut self.z, n, 0.0);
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
        let (x, y, z, order) = (&mut self.x, &mut self.y, &mut self.z, &self.order);
        if parallel && n >= 4 * CHUNK {
            let chunks = x.par_chunks_mut(CHUNK).zip(y.par_chunks_mut(CHUNK)).zip(z.par_chunks_mut(CHUNK));
            chunks.zip(order.par_chunks(CHUNK)).for_each(coordinates);
            self.image.par_chunks_mut(CHUNK).zip(order.par_chunks(CHUNK)).for_each(images);
        } else {
            coordinates((((x, y), z), order));
            images((&mut self.image, order));
        }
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
        vec_bytes(&self.order)
            + vec_bytes(&self.x)
            + vec_bytes(&self.y)
            + vec_bytes(&self.z)
            + vec_bytes(&self.image)
            + vec_bytes(&self.rho)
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
}
