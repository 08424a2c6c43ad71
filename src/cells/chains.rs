//! The paper's linked-list form: one chain head per leaf (the octree's `hoc` entries, or a dense
//! array of grid cells), each point chained to the previous head through `next`.

use crate::cells::grid::linear;
use crate::cells::octree::{LeafPath, Octree};
use crate::cells::EMPTY;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};

/// A cell structure holding one chain head per leaf (octree `hoc` entries or grid cells).
pub(crate) trait ChainIndex {
    /// Where a head is stored.
    type Slot: Copy;
    /// What the structure keeps about a point's leaf to find its neighbours.
    type Location;
    /// Step (3): the leaf of `coord`, created if absent: its location and its head's slot.
    fn insert(&mut self, coord: [u32; 3]) -> (Self::Location, Self::Slot);
    /// The slot of the leaf at offset `d` from the leaf at `location`/`coord`, with the
    /// leaf-level periodic shift, or None when absent.
    fn neighbor(
        &self,
        binning: &Binning,
        location: &Self::Location,
        coord: [u32; 3],
        d: [i32; 3],
    ) -> Option<(Self::Slot, [i32; 3])>;
    fn head(&self, slot: Self::Slot) -> u32;
    fn set_head(&mut self, slot: Self::Slot, value: u32);
}

impl ChainIndex for Octree {
    type Slot = (u32, u8);
    type Location = LeafPath;

    fn insert(&mut self, coord: [u32; 3]) -> (LeafPath, (u32, u8)) {
        let path = Octree::insert(self, coord);
        (path, path.slot())
    }

    #[inline]
    fn neighbor(
        &self,
        binning: &Binning,
        path: &LeafPath,
        coord: [u32; 3],
        d: [i32; 3],
    ) -> Option<((u32, u8), [i32; 3])> {
        self.neighbor_slot(binning, path, coord, d)
    }

    fn head(&self, slot: (u32, u8)) -> u32 {
        self.entry(slot)
    }

    fn set_head(&mut self, slot: (u32, u8), value: u32) {
        self.set_entry(slot, value);
    }
}

/// The grid as the paper's linked-list method: a dense array of chain heads.
#[derive(Debug, Default)]
pub(crate) struct GridChains {
    dims: [u32; 3],
    heads: Vec<u32>,
}

impl GridChains {
    pub fn reset(&mut self, binning: &Binning, cells: usize) {
        self.dims = binning.dims;
        resize_exact(&mut self.heads, cells, 0);
        self.heads.fill(EMPTY);
    }

    pub fn bytes(&self) -> usize {
        vec_bytes(&self.heads)
    }
}

impl ChainIndex for GridChains {
    type Slot = usize;
    type Location = usize;

    fn insert(&mut self, coord: [u32; 3]) -> (usize, usize) {
        let c = linear(self.dims, coord);
        (c, c)
    }

    fn neighbor(&self, binning: &Binning, _: &usize, coord: [u32; 3], d: [i32; 3]) -> Option<(usize, [i32; 3])> {
        binning.offset_leaf(coord, d).map(|(t, shift)| (linear(self.dims, t), shift))
    }

    fn head(&self, slot: usize) -> u32 {
        self.heads[slot]
    }

    fn set_head(&mut self, slot: usize, value: u32) {
        self.heads[slot] = value;
    }
}
