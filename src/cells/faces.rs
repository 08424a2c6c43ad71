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
    /// on a face, and the wrapping of all 13 entries cost the grid 4% of the search; on the
    /// 10,000 gas, half of whose merged leaves lie on a periodic face, it cost the octree 5%.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::grid::{grid_cells, Grid};
    use crate::cells::levels::CoarseCells;
    use crate::cells::morton::MortonSort;
    use crate::cells::octree::OctreeLeaves;
    use crate::cells::sorted_points::{collect_half_neighbors, LeafSet};
    use crate::geometry::simulation_box::SimulationBox;

    /// Points spread over a box of `lengths` (boxes of every periodicity, tilted or not), and
    /// the binning at cutoff 1 (a reach of one leaf).
    fn binnings() -> Vec<(Binning, String)> {
        let mut random = crate::test_random::unit_random(11);
        let mut out = Vec::new();
        for periodic in 0..8 {
            let periodic = [0, 1, 2].map(|k| periodic >> k & 1 == 1);
            for (lengths, tilt, n) in
                [([1.5, 2.5, 5.5], 0.0, 40), ([3.5, 1.2, 4.5], 0.3, 30), ([9.5, 8.5, 7.5], 0.0, 150)]
            {
                let rows = [[lengths[0], 0.0, 0.0], [tilt, lengths[1], 0.0], [0.0, tilt, lengths[2]]];
                let points: Vec<[f64; 3]> = (0..n)
                    .map(|_| {
                        let f = [random(), random(), random()];
                        [0, 1, 2].map(|k| (0..3).map(|r| f[r] * rows[r][k]).sum())
                    })
                    .collect();
                let mut binning = Binning::default();
                binning.prepare(&points, &SimulationBox::new(rows, periodic), 1.0, false, 1, 1, false).unwrap();
                out.push((binning, format!("periodic {periodic:?}, lengths {lengths:?}, tilt {tilt}")));
            }
        }
        out
    }

    /// Each entry of each cell is told apart as `Binning::offset_leaf` finds it: inside where
    /// it gives an unshifted leaf, wrapped where a shifted one, dropped where none.
    #[test]
    fn entries_are_what_offset_leaf_finds() {
        for (binning, case) in binnings() {
            assert_eq!(binning.reach, [1; 3], "{case}");
            let faces = StencilFaces::new(&binning);
            let d = binning.dims;
            for c in (0..d[0]).flat_map(|x| (0..d[1]).flat_map(move |y| (0..d[2]).map(move |z| [x, y, z]))) {
                let entries = faces.entries(c).expect("a reach of one leaf tells every cell's entries apart");
                for (e, &step) in binning.half_stencil.iter().enumerate() {
                    let bits = (entries.inside >> e & 1, entries.wrapped >> e & 1);
                    let want = match binning.offset_leaf(c, step) {
                        None => (0, 0),
                        Some((_, shift)) if shift == [0; 3] => (1, 0),
                        Some(_) => (0, 1),
                    };
                    assert_eq!(bits, want, "{case}, cell {c:?}, entry {step:?}");
                }
            }
        }
    }

    /// The octree's and the grid's own `half_neighbors` give the neighbours the general path
    /// (`for_each_half_neighbor`) gives, in the order the search gathers them: the unshifted
    /// ones in that path's order, then the shifted ones in its order.
    #[test]
    fn fixed_steps_give_the_general_paths_neighbours() {
        fn compare(set: &impl LeafSet, binning: &Binning, leaves: usize, case: &str) {
            let (mut fast, mut general) = (Vec::new(), Vec::new());
            let (mut a, mut b) = (CoarseCells::default(), CoarseCells::default());
            for leaf in 0..leaves {
                set.half_neighbors(binning, leaf, &mut a, &mut fast);
                collect_half_neighbors(set, binning, leaf, &mut b, &mut general);
                let (unshifted, shifted): (Vec<_>, Vec<_>) = general.iter().partition(|(_, s)| *s == [0; 3]);
                let want: Vec<_> = unshifted.into_iter().chain(shifted).collect();
                assert_eq!(fast, want, "{case}, leaf {leaf}");
            }
        }
        let mut compared = 0;
        for (binning, case) in binnings() {
            let mut morton = MortonSort::default();
            morton.sort(&binning.coords, binning.dims, false);
            let mut octree = OctreeLeaves::default();
            octree.build(&binning, &morton, false);
            compare(&octree, &binning, octree.sorted().start.len() - 1, &format!("octree, {case}"));
            let mut grid = Grid::default();
            let cells = grid_cells(&binning).unwrap();
            grid.build(&binning, cells, false);
            compare(&grid, &binning, cells, &format!("grid, {case}"));
            compared += 1;
        }
        assert_eq!(compared, 24);
    }
}
