//! Layer 2, cells: the structures that group binned points by leaf. The octree of the paper's
//! Algorithm 1 with the adjacent-leaf tables of its Algorithm 2, and the dense grid baseline.

pub(crate) mod adjacency;
pub(crate) mod grid;
pub(crate) mod octree;
