//! A weakly compressible SPH solver driven by scene files, on octocell's neighbour search:
//! the example of octocell inside a simulation loop, and the source of the paper's scenes.

pub mod geometry;
pub mod output;
pub mod run;
pub mod scene;
pub mod solver;
