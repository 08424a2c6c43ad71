//! Layer 1, geometry: the periodic box and its coordinate basis, and the binning of positions
//! into leaf coordinates that every search starts from.

pub(crate) mod binning;
pub(crate) mod simulation_box;
