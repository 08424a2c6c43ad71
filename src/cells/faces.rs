//! Which half-stencil entries of a cell stay inside the binning's leaves: a cell whose entries
//! all do, or leave only through open faces, finds its neighbours by a fixed step each (the
//! grid's linear offsets, the octree's table steps) instead of wrapping every coordinate.

use crate::geometry::binning::Binning;
use std::ops::Range;

#[derive(Debug, Default, Clone)]
pub(crate) struct StencilFaces {
    /// Per axis, the cells that take the fixed steps: those whose stencil crosses no face
    /// (reach..dims - reach), and on an open axis of adjacent cells every cell, the entries
    /// that leave the grid dropped (`leaving`).
    interior: [Range<u32>; 3],
    /// Per axis, the half-stencil entries (a bit each) that step down and up out of the
    /// leaves from the first and last cell: on an open axis such a cell drops them and keeps
    /// the fixed steps. On an open floor or slab a third of the cells lie on a face, and the
    /// wrapping path cost them 4% of the search.
    leaving: [[u32; 2]; 3],
    dims: [u32; 3],
}

impl StencilFaces {
    pub fn new(binning: &Binning) -> Self {
        let dims = binning.dims;
        // Faces are told apart by the first and last cell only where the stencil reaches one
        // cell (13 entries); periodic faces wrap, on the general path.
        let adjacent = binning.reach == [1; 3];
        let periodic = binning.basis().periodic;
        let interior = [0, 1, 2].map(|k| {
            let reach = binning.reach[k].unsigned_abs();
            if adjacent && !periodic[k] {
                0..dims[k]
            } else {
                reach..dims[k].saturating_sub(reach)
            }
        });
        let leaving = [0, 1, 2].map(|k| {
            if !adjacent || periodic[k] {
                return [0; 2];
            }
            let mask = |leaves: fn(i32) -> bool| {
                let entries = binning.half_stencil.iter().enumerate();
                entries.filter(|(_, d)| leaves(d[k])).fold(0, |mask, (e, _)| mask | 1 << e)
            };
            [mask(|d| d < 0), mask(|d| d > 0)]
        });
        StencilFaces { interior, leaving, dims }
    }

    /// The entries of the half stencil (a bit each, entry e at bit e) that stay inside the
    /// leaves from cell `c`, or None where an entry would wrap or reach past a face.
    #[inline(always)]
    pub fn inside(&self, c: [u32; 3]) -> Option<u32> {
        if !(0..3).all(|k| self.interior[k].contains(&c[k])) {
            return None;
        }
        let mut inside = u32::MAX;
        for k in 0..3 {
            let [down, up] = self.leaving[k];
            inside &= !(down & 0u32.wrapping_sub(u32::from(c[k] == 0)));
            inside &= !(up & 0u32.wrapping_sub(u32::from(c[k] + 1 == self.dims[k])));
        }
        Some(inside)
    }
}
