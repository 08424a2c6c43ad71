//! The paper's literal Algorithm 1: build and search together, one point at a time.
//!
//! Step (2): for each point i in input order, step (3): find (creating it if needed) the leaf
//! that holds i, step (4): test the points already inserted in that leaf and in its adjacent
//! leaves, then chain i into its leaf (`next[i]` = old head). Every unordered pair is met
//! exactly once, when its later point is inserted.

use crate::cells::octree::{LeafPath, Octree, EMPTY};
use crate::geometry::binning::Binning;
use crate::search::leaf_pairs::{input_shift, norm2, pair_vector, resize_exact, PairSink};
use std::ops::ControlFlow;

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

/// `d` when Algorithm 2 can follow it: a step of at most one leaf per axis that stays inside
/// the leaves of the binning without wrapping. Otherwise the target is looked up from the root.
#[inline(always)]
pub(crate) fn within_cube_step(binning: &Binning, coord: [u32; 3], d: [i32; 3]) -> Option<[i32; 3]> {
    for k in 0..3 {
        let t = coord[k] as i64 + d[k] as i64;
        if d[k].abs() > 1 || t < 0 || t >= binning.dims[k] as i64 {
            return None;
        }
    }
    Some(d)
}

/// Runs Algorithm 1 over every point with `cells` as the leaf structure (already reset).
pub(crate) fn search_per_particle<C: ChainIndex, S: PairSink>(
    binning: &Binning,
    cells: &mut C,
    next: &mut Vec<u32>,
    sink: &mut S,
) -> ControlFlow<()> {
    let n = binning.wrapped.len();
    resize_exact(next, n, EMPTY);
    let frame = binning.frame();
    for i in 0..n {
        let coord = binning.coords[i];
        let (location, slot) = cells.insert(coord);
        // Chain i first so that its own periodic images are met too.
        next[i] = cells.head(slot);
        cells.set_head(slot, i as u32);
        let xi = binning.wrapped[i];
        let mut j = next[i];
        while j != EMPTY {
            visit(binning, i, j as usize, [0; 3], pair_vector(xi, binning.wrapped[j as usize], [0.0; 3]), sink)?;
            j = next[j as usize];
        }
        for d in binning.full_stencil() {
            let Some((slot, shift)) = cells.neighbor(binning, &location, coord, d) else {
                continue;
            };
            let v = frame.shift_vector(shift);
            let mut j = cells.head(slot);
            while j != EMPTY {
                // (i, i, S) and (i, i, -S) are one pair: keep the positive offset.
                if j as usize != i || d > [0, 0, 0] {
                    let r = pair_vector(xi, binning.wrapped[j as usize], v);
                    visit(binning, i, j as usize, shift, r, sink)?;
                }
                j = next[j as usize];
            }
        }
    }
    ControlFlow::Continue(())
}

#[inline(always)]
fn visit<S: PairSink>(
    binning: &Binning,
    i: usize,
    j: usize,
    shift: [i32; 3],
    r: [f64; 3],
    sink: &mut S,
) -> ControlFlow<()> {
    let d2 = norm2(r);
    if binning.accepts(d2) {
        sink.pair(i as u32, j as u32, input_shift(&binning.image, i, j, shift), r, d2)
    } else {
        ControlFlow::Continue(())
    }
}
