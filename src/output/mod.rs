//! Layer 4, output: where the pairs go. The neighbour list, the visitor, the ghost rule of
//! domain-decomposed codes, and the Verlet candidates kept between calls.

pub(crate) mod ghosts;
pub(crate) mod list;
pub(crate) mod verlet;
