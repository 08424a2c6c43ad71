//! Ghost atoms of a domain-decomposed MPI code: the first points are owned by this process,
//! the last `Options::ghosts` are copies of atoms owned elsewhere (periodic images included),
//! supplied by the caller.
//!
//! Which pairs a search returns then:
//! - owned-owned pairs as always (one orientation in a half list);
//! - no ghost-ghost pair;
//! - owned-ghost pairs oriented (owned, ghost): all of them with `newton` off (each process
//!   computes the pairs that cross its boundary, LAMMPS's `newton off`), or with `newton` on
//!   only those where the ghost lies above the owned point by [`ghost_is_above`]: the vector
//!   from owned to ghost is then the negative of the one the other process sees, so exactly
//!   one of the two processes keeps the pair and the union over processes holds it once.
//!
//! One sink does it all (`output/pair_rule.rs`), wrapped around every search and every Verlet
//! filter, so every algorithm and traversal follows the same rule.

use crate::error::Error;
use crate::geometry::simulation_box::SimulationBox;
use crate::options::Options;

/// The newton-on rule of an owned-ghost pair with vector r = x_ghost - x_owned: the ghost is
/// kept when r is lexicographically positive in (z, y, x), the rule of LAMMPS's
/// `half/bin/newton` lists. The other process sees -r, so exactly one side keeps a pair unless
/// r = 0 (coincident points, which neither keeps).
///
/// ```
/// use octocell::ghost_is_above;
/// assert!(ghost_is_above([-1.0, -1.0, 0.5]));
/// assert!(!ghost_is_above([1.0, 1.0, -0.5]));
/// assert!(ghost_is_above([-1.0, 0.5, 0.0]) && ghost_is_above([0.5, 0.0, 0.0]));
/// assert!(!ghost_is_above([0.0; 3]));
/// ```
#[inline(always)]
pub fn ghost_is_above(r: [f64; 3]) -> bool {
    if r[2] != 0.0 {
        return r[2] > 0.0;
    }
    if r[1] != 0.0 {
        return r[1] > 0.0;
    }
    r[0] > 0.0
}

/// The ghost checks: no more ghosts than points, and no periodic axis (images arrive as
/// ghosts).
pub(crate) fn validate_ghosts(points: usize, simbox: &SimulationBox, options: &Options) -> Result<(), Error> {
    if options.ghosts == 0 {
        return Ok(());
    }
    if options.ghosts > points {
        return Err(Error::TooManyGhosts { ghosts: options.ghosts, points });
    }
    if simbox.periodic().iter().any(|&p| p) {
        return Err(Error::GhostsInPeriodicBox);
    }
    Ok(())
}
