//! Layer 4, output: where the pairs go. The neighbour list, the visitor, the rules of which
//! pairs are kept (cutoffs per pair, the ghost rule of domain-decomposed codes), the sorted and
//! per-atom layouts, the Verlet candidates kept between calls, and the threads that fill a list
//! in parallel chunks.

pub(crate) mod ghosts;
pub(crate) mod layout;
pub(crate) mod list;
pub(crate) mod pair_rule;
pub(crate) mod parallel;
pub(crate) mod verlet;
