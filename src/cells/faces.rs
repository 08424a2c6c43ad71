//! Which half-stencil entries of a cell stay inside the binning's leaves: those find their
//! neighbours by a fixed step each (the grid's linear offsets, the octree's table steps), and
//! only the entries that cross a periodic face wrap their coordinates; those that cross an open
//! face are dropped.

use crate::geometry::binning::Binning;
use std::ops::Range;

#[derive(Debug, Default, Clone)]
pub(crate) struct StencilFaces {
    /// Per axis, the cells whose entries `entries` tells apart: every cell where the stencil
    /// reaches one cell (13 entries), else those whose stencil crosses no face
    /// (reach..dims - reach), all of whose entries stay inside.
    interior: [Range<u32>; 3],
    /// Per axis, the half-stencil entries (a bit each) that step down and up out of the
    /// leaves from the first and last cell. On an open floor or slab a third of the cells lie
    /// on a face, and the wrapping of all 13 entries cost them 4% of the search; on the gas's
    /// periodic faces, where half of the merged leaves lie, a fifth of the octree's search.
    leaving: [[u32; 2]; 3],
    /// Per axis, all bits where the axis is periodic (its leaving entries wrap), none where it
    /// is open (they are dropped).
    wraps: [u32; 3],
    dims: [u32; 3],
}

/// The half-stencil entries of one cell, a bit each (entry e at bit e).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entries {
    /// The entries whose cell lies inside the leaves, unshifted.
    pub inside: u32,
    /// The entries that cross a periodic face and no open one: their cell is found by
    /// [`Binning::offset_leaf`], with a shift that is never zero.
    pub wrapped: u32,
}

impl StencilFaces {
    pub fn new(binning: &Binning) -> Self {
        let dims = binning.dims;
        let adjacent = binning.reach == [1; 3];
        let periodic = binning.basis().periodic;
        let interior = [0, 1, 2].map(|k| {
            let reach = binning.reach[k].unsigned_abs();
            if adjacent {
                0..dims[k]
            } else {
                reach..dims[k].saturating_sub(reach)
            }
        });
        let leaving = [0, 1, 2].map(|k| {
            if !adjacent {
                return [0; 2];
            }
            let mask = |leaves: fn(i32) -> bool| {
                let entries = binning.half_stencil.iter().enumerate();
                entries.filter(|(_, d)| leaves(d[k])).fold(0, |mask, (e, _)| mask | 1 << e)
            };
            [mask(|d| d < 0), mask(|d| d > 0)]
        });
        let wraps = periodic.map(|p| if p { u32::MAX } else { 0 });
        StencilFaces { interior, leaving, wraps, dims }
    }

    /// The entries of the half stencil from cell `c`, or None where the cell's entries are not
    /// told apart (a stencil that reaches beyond the adjacent cells, from a cell near a face).
    #[inline(always)]
    pub fn entries(&self, c: [u32; 3]) -> Option<Entries> {
        if !(0..3).all(|k| self.interior[k].contains(&c[k])) {
            return None;
        }
        let (mut leaving, mut dropped) = (0, 0);
        for k in 0..3 {
            let [down, up] = self.leaving[k];
            let out = (down & 0u32.wrapping_sub(u32::from(c[k] == 0)))
                | (up & 0u32.wrapping_sub(u32::from(c[k] + 1 == self.dims[k])));
            leaving |= out;
            dropped |= out & !self.wraps[k];
        }
        Some(Entries { inside: !leaving, wrapped: leaving & !dropped })
    }
}

/// Calls `f` with the index of each set bit of `bits`, lowest first.
#[inline(always)]
pub(crate) fn for_each_bit(mut bits: u32, mut f: impl FnMut(usize)) {
    while bits != 0 {
        f(bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}
