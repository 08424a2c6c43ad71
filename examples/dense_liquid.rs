//! Times one search of a dense Lennard-Jones liquid (32,000 particles on a jittered fcc
//! lattice, density 0.8442, cutoff 2.5, periodic cube, half list with shifts) with the octree
//! and the grid, 1 and 2 threads: the median of 7 searches each.
//!
//! cargo run --release --example dense_liquid
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox};
use std::time::Instant;

fn main() {
    let cells = 20usize; // fcc: 4 * 20^3 = 32,000 sites
    let a = (4.0f64 / 0.8442).cbrt();
    let side = cells as f64 * a;
    let mut s = 1u64;
    let mut r = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut points = Vec::new();
    for x in 0..cells {
        for y in 0..cells {
            for z in 0..cells {
                for b in [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]] {
                    points.push([
                        (x as f64 + b[0]) * a + 0.3 * r(),
                        (y as f64 + b[1]) * a + 0.3 * r(),
                        (z as f64 + b[2]) * a + 0.3 * r(),
                    ]);
                }
            }
        }
    }
    let simbox = SimulationBox::cubic(side);
    println!("{} points, box {side:.3}", points.len());
    for algorithm in [Algorithm::Octree, Algorithm::Grid] {
        for n_threads in [1, 2] {
            let mut search = NeighborSearch::new();
            let options = Options { algorithm, n_threads, ..Options::new(2.5) };
            let mut times = Vec::new();
            for _ in 0..7 {
                let t = Instant::now();
                search.compute(&points, &simbox, &options).unwrap();
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            let list = search.list();
            println!(
                "{algorithm:?} {n_threads} thread(s): {} pairs, median {:.2} ms, cell_bytes {}, search_bytes {}",
                list.len(),
                times[3],
                list.cell_bytes(),
                list.search_bytes()
            );
        }
    }
}
