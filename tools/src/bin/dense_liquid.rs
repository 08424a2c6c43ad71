//! Times one search of a dense Lennard-Jones liquid (32,000 particles on a jittered fcc
//! lattice, density 0.8442, cutoff 2.5, periodic cube, half list with shifts) with the octree
//! and the grid, 1 and 2 threads, taking turns for 15 rounds: the fastest and the median.
//!
//! `cargo run --release -p octocell-tools --bin dense_liquid [ROUNDS]`
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn main() {
    let cells = 20usize; // fcc: 4 * 20^3 = 32,000 sites
    let a = (4.0f64 / 0.8442).cbrt();
    let side = cells as f64 * a;
    let mut rng = StdRng::seed_from_u64(1);
    let mut r = move || rng.random::<f64>() - 0.5;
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
    // The four configurations take turns, round after round, so that the machine's drifts
    // fall on all of them alike; the fastest and the median round of each are reported.
    let configs: Vec<(Algorithm, usize)> =
        [Algorithm::Octree, Algorithm::Grid].into_iter().flat_map(|a| [(a, 1), (a, 2)]).collect();
    let mut searches: Vec<NeighborSearch> = configs.iter().map(|_| NeighborSearch::new()).collect();
    let mut times = vec![Vec::new(); configs.len()];
    let rounds: usize = std::env::args().nth(1).and_then(|r| r.parse().ok()).unwrap_or(15);
    for _ in 0..rounds {
        for (k, &(algorithm, n_threads)) in configs.iter().enumerate() {
            let options = Options::new(2.5).algorithm(algorithm).n_threads(n_threads);
            let t = Instant::now();
            searches[k].compute(&points, &simbox, &options).unwrap();
            times[k].push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    for (k, &(algorithm, n_threads)) in configs.iter().enumerate() {
        times[k].sort_by(f64::total_cmp);
        let list = searches[k].list();
        println!(
            "{algorithm:?} {n_threads} thread(s): {} pairs, fastest {:.2} ms, median {:.2} ms, cell_bytes {}, search_bytes {}",
            list.len(),
            times[k][0],
            times[k][rounds / 2],
            list.cell_bytes(),
            list.search_bytes()
        );
    }
}
