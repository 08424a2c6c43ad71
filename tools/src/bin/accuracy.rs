//! What accuracy costs: float32 against float64 distance tests, and leaves of r_e against
//! leaves of r_e / 2. Prints one CSV table per study (read by scripts/accuracy.py).
//!
//! ```text
//! `cargo run --release -p octocell-tools --bin accuracy`
//! ```

use octocell::{neighbor_list, Algorithm, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::HashSet;
use std::time::Instant;

/// A Lennard-Jones liquid: an fcc lattice at density 0.8442 in a periodic cube, every site
/// jittered by up to 0.2 sigma.
fn dense_liquid(cells: usize) -> (Vec<[f64; 3]>, SimulationBox) {
    let a = (4.0 / 0.8442f64).cbrt();
    let mut rng = StdRng::seed_from_u64(5);
    let mut rand = move || rng.random::<f64>();
    let mut x = Vec::new();
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                for b in [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]] {
                    let p = [(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a];
                    x.push(p.map(|c| c + 0.2 * (rand() - 0.5)));
                }
            }
        }
    }
    (x, SimulationBox::cubic(cells as f64 * a))
}

/// A ball of liquid-density points (0.8) centred at `centre` in vacuum.
fn droplet(n: usize, centre: f64) -> Vec<[f64; 3]> {
    let radius = (3.0 * n as f64 / (4.0 * std::f64::consts::PI * 0.8)).cbrt();
    let mut rng = StdRng::seed_from_u64(9);
    let mut rand = move || rng.random::<f64>();
    let mut x = Vec::with_capacity(n);
    while x.len() < n {
        let p = [0; 3].map(|_| (2.0 * rand() - 1.0) * radius);
        if p.iter().map(|c| c * c).sum::<f64>() <= radius * radius {
            x.push(p.map(|c| c + centre));
        }
    }
    x
}

/// Best of `repeat` timings of `f`, in ms.
fn best_ms(repeat: usize, mut f: impl FnMut()) -> f64 {
    (0..repeat)
        .map(|_| {
            let t = Instant::now();
            f();
            1e3 * t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// float32 against float64 on the candidates of a slightly larger cutoff: the pairs each
/// precision accepts and the time of the distance tests alone.
fn precision(name: &str, x: &[[f64; 3]], simbox: &SimulationBox, cutoff: f64) {
    let o = Options::new(cutoff).cutoff(cutoff * 1.05).n_threads(1).algorithm(Algorithm::Octree);
    let candidates = neighbor_list(x, simbox, &o).unwrap();
    let rows = simbox.rows();
    let shift_of = |s: [i32; 3]| [0, 1, 2].map(|c| (0..3).map(|k| s[k] as f64 * rows[k][c]).sum::<f64>());
    let shifts: Vec<[f64; 3]> = candidates.shifts().unwrap().iter().map(|&s| shift_of(s)).collect();
    let pairs = candidates.pairs();
    let x32: Vec<[f32; 3]> = x.iter().map(|p| p.map(|c| c as f32)).collect();
    let s32: Vec<[f32; 3]> = shifts.iter().map(|s| s.map(|c| c as f32)).collect();
    let (c64, c32) = (cutoff * cutoff, (cutoff * cutoff) as f32);
    let mut keep64 = Vec::new();
    let mut keep32 = Vec::new();
    let t64 = best_ms(5, || {
        keep64.clear();
        for (k, (&[i, j], s)) in pairs.iter().zip(&shifts).enumerate() {
            let (a, b) = (x[i as usize], x[j as usize]);
            let r = [b[0] - a[0] + s[0], b[1] - a[1] + s[1], b[2] - a[2] + s[2]];
            if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < c64 {
                keep64.push(k as u32);
            }
        }
    });
    let t32 = best_ms(5, || {
        keep32.clear();
        for (k, (&[i, j], s)) in pairs.iter().zip(&s32).enumerate() {
            let (a, b) = (x32[i as usize], x32[j as usize]);
            let r = [b[0] - a[0] + s[0], b[1] - a[1] + s[1], b[2] - a[2] + s[2]];
            if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < c32 {
                keep32.push(k as u32);
            }
        }
    });
    let a: HashSet<u32> = keep64.iter().copied().collect();
    let b: HashSet<u32> = keep32.iter().copied().collect();
    let missed = a.difference(&b).count();
    let added = b.difference(&a).count();
    println!("{name},{},{},{t64:.3},{t32:.3},{missed},{added}", x.len(), keep64.len());
}

/// Leaves of r_e / k: distance tests, leaf visits, cell memory and time of one search.
fn leaf_side(name: &str, x: &[[f64; 3]], simbox: &SimulationBox, cutoff: f64) {
    for divisions in [1, 2] {
        for algorithm in [Algorithm::Octree, Algorithm::Grid] {
            let o = Options::new(cutoff).n_threads(1).algorithm(algorithm).leaf_divisions(divisions);
            let mut search = NeighborSearch::new();
            let ms = best_ms(5, || {
                search.compute(x, simbox, &o).unwrap();
            });
            let list = search.list();
            println!(
                "{name},{algorithm:?},{divisions},{},{},{},{},{ms:.3}",
                list.len(),
                list.distance_tests(),
                list.leaf_visits(),
                list.cell_bytes()
            );
        }
    }
}

fn main() {
    let (liquid, cube) = dense_liquid(20);
    let open = SimulationBox::open();
    println!("# precision");
    println!("system,points,pairs_f64,f64_ms,f32_ms,missed_by_f32,added_by_f32");
    precision("dense liquid", &liquid, &cube, 2.5);
    for centre in [0.0, 1e3, 1e4, 1e5] {
        precision(&format!("droplet at {centre:e}"), &droplet(20000, centre), &open, 2.5);
    }
    println!("# leaf side");
    println!("system,algorithm,leaf_divisions,pairs,distance_tests,leaf_visits,cell_bytes,ms");
    leaf_side("dense liquid", &liquid, &cube, 2.5);
    leaf_side("droplet", &droplet(20000, 0.0), &open, 2.5);
}
