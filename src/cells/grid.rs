//! The dense uniform grid, the paper's baseline: one cell per leaf position over the whole
//! bounding box, empty or not. Its memory follows the volume, which is what the octree avoids.

use crate::cells::levels::CoarseCells;
use crate::cells::sorted_points::{LeafSet, SortedPoints};
use crate::error::Error;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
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

/// The grid with points sorted by cell (counting sort), for the leaf-pair traversal.
#[derive(Debug, Default)]
pub(crate) struct Grid {
    sorted: SortedPoints,
    dims: [u32; 3],
    /// Cell of each point (scratch for the sort).
    cell: Vec<u32>,
}

impl Grid {
    /// `parallel` lets the points' columns be filled on rayon's threads.
    pub fn build(&mut self, binning: &Binning, cells: usize, parallel: bool) {
        self.dims = binning.dims;
        resize_exact(&mut self.cell, binning.coords.len(), 0);
        for (c, coord) in self.cell.iter_mut().zip(&binning.coords) {
            *c = linear(self.dims, *coord) as u32;
        }
        self.sorted.sort(binning, &self.cell, cells, parallel);
    }

    /// The cell heads: the part that follows space.
    pub fn cell_bytes(&self) -> usize {
        vec_bytes(&self.sorted.start)
    }

    pub fn search_bytes(&self) -> usize {
        self.cell_bytes() + self.sorted.point_bytes() + vec_bytes(&self.cell)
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
        for &d in &binning.half_stencil {
            if let Some((t, shift)) = binning.offset_leaf(c, d) {
                let cell = linear(self.dims, t);
                if self.sorted.start[cell] != self.sorted.start[cell + 1] {
                    f(cell as u32, shift)?;
                }
            }
        }
        ControlFlow::Continue(())
    }
}
