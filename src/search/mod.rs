//! Layer 3, searches: the walks over the cells that find the pairs. Leaf against leaf (the
//! fast form), one point at a time (the paper's literal Algorithm 1), and all pairs (the
//! oracle).

pub(crate) mod brute_force;
pub(crate) mod leaf_pairs;
pub(crate) mod per_particle;
