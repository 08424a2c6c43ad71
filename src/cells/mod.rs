//! Layer 2, cells: the structures that group binned points by leaf. The octree of the paper's
//! Algorithm 1 with the adjacent-leaf tables of its Algorithm 2, its leaves at several depths
//! for cutoffs per pair, and the dense grid baseline.

pub(crate) mod adjacency;
pub(crate) mod chains;
pub(crate) mod faces;
pub(crate) mod grid;
pub(crate) mod levels;
pub(crate) mod morton;
pub(crate) mod octree;
pub(crate) mod sorted_points;

/// An absent child node, an empty leaf, or the end of a point chain.
pub(crate) const EMPTY: u32 = u32::MAX;
