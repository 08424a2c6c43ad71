//! Where the time of a dense search goes (the benchmark issue's profile): the dense liquid of
//! scripts/benchmarks.py (32,768 points, jittered simple cubic at density 0.8442, cutoff 2.5,
//! periodic cube, octree, one thread), timed whole, with fewer output columns and through the
//! visitor that stores nothing; plus the distance tests and the fraction of candidates
//! accepted. Fastest of 25 rounds taken in turn. `scripts/profile.py` adds perf's breakdown.
//!
//! `cargo run --profile lto -p octocell-tools --bin profile_dense`
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::ops::ControlFlow;
use std::time::Instant;

fn main() {
    let m = 32;
    let a = (1.0f64 / 0.8442).cbrt();
    let mut rng = StdRng::seed_from_u64(1);
    let mut r = move || rng.random::<f64>() - 0.5;
    let mut points = Vec::new();
    for x in 0..m {
        for y in 0..m {
            for z in 0..m {
                points.push([x, y, z].map(|c| (c as f64 + 0.3 * r()) * a));
            }
        }
    }
    let simbox = SimulationBox::cubic(m as f64 * a);
    let full = Options::new(2.5).algorithm(Algorithm::Octree).n_threads(1);
    let pairs_only = full.return_shifts(false);
    let mut searches: Vec<NeighborSearch> = (0..3).map(|_| NeighborSearch::new()).collect();
    let mut best = [f64::INFINITY; 4];
    let mut visited = 0u64;
    // The store floor: writing as many (i, j) and shift rows as the list holds, into memory
    // already mapped, in a plain sequential loop.
    let rows = searches[0].compute(&points, &simbox, &full).unwrap().len();
    let mut pair_rows = vec![[0u32; 2]; rows];
    let mut shift_rows = vec![[0i32; 3]; rows];
    for _ in 0..25 {
        let t = Instant::now();
        for (k, (p, s)) in pair_rows.iter_mut().zip(shift_rows.iter_mut()).enumerate() {
            *p = [k as u32, (k >> 3) as u32];
            *s = [(k & 1) as i32, 0, -((k & 2) as i32)];
        }
        std::hint::black_box((&pair_rows, &shift_rows));
        best[3] = best[3].min(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        searches[0].compute(&points, &simbox, &full).unwrap();
        best[0] = best[0].min(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        searches[1].compute(&points, &simbox, &pairs_only).unwrap();
        best[1] = best[1].min(t.elapsed().as_secs_f64() * 1e3);
        visited = 0;
        let t = Instant::now();
        let _ = searches[2].for_each_pair(&points, &simbox, &full, |_| {
            visited += 1;
            ControlFlow::Continue(())
        });
        best[2] = best[2].min(t.elapsed().as_secs_f64() * 1e3);
    }
    let list = searches[0].list();
    let (tests, pairs) = (list.distance_tests(), list.len());
    println!(
        "{} points, {pairs} pairs, {tests} distance tests, {:.1}% accepted, {} leaf visits",
        points.len(),
        100.0 * pairs as f64 / tests as f64,
        list.leaf_visits()
    );
    println!("whole search, pairs and shifts stored: {:.2} ms", best[0]);
    println!("pairs stored, no shifts:               {:.2} ms", best[1]);
    println!("visitor, nothing stored:               {:.2} ms ({visited} pairs visited)", best[2]);
    println!("distance tests on the {:?} path", octocell::Simd::detect());
    // The visitor is not the list's search without its stores (it computes each pair's vector
    // and calls a closure), so only the shifts' share is read by difference.
    println!("storing the shifts: {:.2} ms (the first search minus the second)", best[0] - best[1]);
    let bytes = rows * (std::mem::size_of::<[u32; 2]>() + std::mem::size_of::<[i32; 3]>());
    println!(
        "per pair: {:.2} candidates tested, {} bytes written, {:.2} ns (visitor {:.2} ns)",
        tests as f64 / pairs as f64,
        bytes / rows,
        1e6 * best[0] / pairs as f64,
        1e6 * best[2] / pairs as f64
    );
    println!(
        "store floor: {:.2} ms to write the same {:.1} MB sequentially ({:.1} GB/s, {:.2} ns per pair)",
        best[3],
        bytes as f64 / 1e6,
        bytes as f64 / (best[3] * 1e6),
        1e6 * best[3] / rows as f64
    );
}
