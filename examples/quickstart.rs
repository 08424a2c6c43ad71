//! The first program a Rust user writes with octocell: a small periodic system, its half
//! neighbour list with shifts and distances, and the same search kept across steps.
//!
//! cargo run --release --example quickstart
use octocell::{NeighborSearch, Options, SimulationBox};

fn main() -> Result<(), octocell::Error> {
    // A periodic cube of side 10 (rows are the cell vectors) and four points.
    let simbox = SimulationBox::cubic(10.0);
    let mut points = vec![[1.0, 1.0, 1.0], [2.0, 1.0, 1.0], [9.5, 1.0, 1.0], [5.0, 1.0, 1.0]];
    let options = Options::new(2.0).return_distances(true);

    // Keep the search: its buffers are reused at every step.
    let mut search = NeighborSearch::new();
    for step in 0..3 {
        let list = search.compute(&points, &simbox, &options)?;
        println!("step {step}: {} pairs ({:?} ran)", list.len(), list.algorithm());
        let (shifts, distances) = (list.shifts().expect("asked"), list.distances().expect("asked"));
        for (n, [i, j]) in list.pairs().iter().enumerate() {
            // r_ij = x_j - x_i + shift . box
            println!("  {i} {j} shift {:?} distance {:.3}", shifts[n], distances[n]);
        }
        points[3][0] -= 1.0; // point 3 comes within the cutoff of point 1 at step 2
    }
    Ok(())
}
