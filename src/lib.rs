//! # octocell
//!
//! Neighbour lists for particle simulations: given positions, an optional periodic box
//! (orthorhombic or triclinic, periodic per axis) and a cutoff, every pair closer than the
//! cutoff, with periodic shifts, distances and vectors on request.
//!
//! The core is the octree linked-list cell list of K. Ryu, "Utilization of Octree for
//! Linked-list Method Used by Nearest Neighboring Particle Searching in Particle Methods"
//! (IPSJ, 2013): leaves of side r_e all at one depth, created only where points are, and the
//! table-driven adjacent-leaf search of its Algorithm 2 (module `adjacency`), so that memory
//! follows the points rather than the volume of the box.
//!
//! ## Conventions
//! - A pair is (i, j, S) with r_ij = x_j - x_i + S . box, x the positions as given (not
//!   wrapped), S . box = sum_k S_k row_k; S_k = 0 on open axes.
//! - Half list: one of (i, j, S) and (j, i, -S); full list: both. (i, i, 0) never appears;
//!   (i, i, S != 0) does when within the cutoff.
//! - Cutoff test on squared distances: d^2 < cutoff^2 by default, d^2 <= cutoff^2 when
//!   `inclusive`.
//!
//! ```
//! use octocell::{neighbor_list, Options, SimulationBox};
//! let points = [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [9.6, 0.5, 0.5]];
//! let list = neighbor_list(&points, &SimulationBox::cubic(10.0), &Options::new(1.2)).unwrap();
//! assert_eq!(list.len(), 2); // 0-1, and 0-2 through the periodic face
//! ```
#![deny(missing_docs)]
#![deny(unsafe_code)]

mod cells;
mod direct_search;
mod error;
mod geometry;
#[cfg(feature = "chemfiles")]
pub mod io;
mod memory;
mod neighbor_search;
mod options;
mod output;
mod search;

pub use cells::grid::GRID_CELL_LIMIT;
pub use error::{Error, SINGULAR_BOX_TOLERANCE};
pub use geometry::simulation_box::SimulationBox;
pub use neighbor_search::NeighborSearch;
pub use options::{Algorithm, Options, Traversal};
pub use output::ghosts::ghost_is_above;
pub use output::list::{NeighborList, Pair};

/// The paper's adjacent-leaf tables (Table A.1), generated from the rule that defines them,
/// its Algorithm 2 over them, and Samet's recursive method it is measured against
/// (`tools/src/bin/samet.rs`).
pub mod tables {
    pub use crate::cells::adjacency::{
        adjacent_leaf, block_direction, direction_block, samet_adjacent_leaf, MAX_DEPTH, POS, TABLE_LEN, UPPER,
    };
}

/// One search with fresh state. A simulation loop should keep a [`NeighborSearch`] instead.
///
/// # Errors
/// See [`NeighborSearch::compute`].
///
/// ```
/// use octocell::{neighbor_list, Options, SimulationBox};
/// let list = neighbor_list(&[[0.0; 3], [0.0, 0.0, 0.9]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
/// assert_eq!(list.pairs().len(), 1);
/// ```
pub fn neighbor_list(points: &[[f64; 3]], simbox: &SimulationBox, options: &Options) -> Result<NeighborList, Error> {
    let mut search = NeighborSearch::new();
    search.compute(points, simbox, options)?;
    Ok(search.into_list())
}
