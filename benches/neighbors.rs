//! Criterion benchmarks of one search: octree, grid and auto on the systems of the benchmark
//! issue (dense liquid, dilute gas, a droplet in a large box, two droplets in a very large box,
//! a dam-break tank, a floor of wall particles under a falling sheet), sizes from 1e3 to 1e6
//! particles, 1 and 2 threads. Half lists with shifts, cutoff 2.5 (1.0 for the floor scene).
//!
//! `cargo bench --bench neighbors` runs all; `cargo bench --bench neighbors -- droplet` a subset.
//! The largest sizes take minutes: the grid is skipped where it would exceed its cell limit.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::Duration;

/// n points on a jittered fcc lattice filling a ball of the given density around `centre`.
fn ball(n: usize, density: f64, centre: [f64; 3], seed: u64) -> Vec<[f64; 3]> {
    let a = (4.0 / density).cbrt();
    let radius = (3.0 * n as f64 / (4.0 * std::f64::consts::PI * density)).cbrt();
    let m = (radius / a) as i64 + 2;
    let mut sites = Vec::new();
    for i in -m..=m {
        for j in -m..=m {
            for k in -m..=m {
                for b in [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]] {
                    let p = [(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a];
                    sites.push((p[0] * p[0] + p[1] * p[1] + p[2] * p[2], p));
                }
            }
        }
    }
    sites.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut rng = StdRng::seed_from_u64(seed);
    let mut r = move || rng.random::<f64>();
    sites[..n].iter().map(|(_, p)| [0, 1, 2].map(|c| centre[c] + p[c] + 0.1 * (r() - 0.5))).collect()
}

struct System {
    name: &'static str,
    points: Vec<[f64; 3]>,
    simbox: SimulationBox,
    cutoff: f64,
}

fn systems(n: usize) -> Vec<System> {
    let mut rng = StdRng::seed_from_u64(n as u64);
    let mut r = move || rng.random::<f64>();
    let dense_side = (n as f64 / 0.8442).cbrt();
    let gas_side = (n as f64 / 0.01).cbrt();
    // Dam-break tank: a water column (density 1 in units of the spacing) in a corner of a tank
    // of wall particles; floor scene: a wall floor with a thin falling sheet above it.
    let tank = {
        let water = n * 2 / 3;
        let w = (water as f64).cbrt();
        let mut p: Vec<[f64; 3]> = (0..water).map(|_| [w * r(), w * r(), 2.0 * w * r()]).collect();
        let side = (3.0 * w) as usize;
        'walls: for x in 0..side {
            for y in 0..side {
                if p.len() >= n {
                    break 'walls;
                }
                p.push([x as f64, y as f64, -1.0]);
            }
        }
        while p.len() < n {
            p.push([3.0 * w * r(), -1.0, 3.0 * w * r()]);
        }
        p
    };
    let floor = {
        let walls = n * 3 / 4;
        let side = (walls as f64).sqrt() as usize + 1;
        let mut p: Vec<[f64; 3]> =
            (0..walls).map(|k| [(k % side) as f64 * 0.5, (k / side) as f64 * 0.5, 0.0]).collect();
        let sheet = n - walls;
        let len = side as f64 * 0.5;
        p.extend((0..sheet).map(|_| [len * 0.5 + 0.5 * r(), len * r(), 5.0 + 20.0 * r()]));
        p
    };
    vec![
        System {
            name: "dense liquid",
            points: (0..n).map(|_| [dense_side * r(), dense_side * r(), dense_side * r()]).collect(),
            simbox: SimulationBox::cubic(dense_side),
            cutoff: 2.5,
        },
        System {
            name: "dilute gas",
            points: (0..n).map(|_| [gas_side * r(), gas_side * r(), gas_side * r()]).collect(),
            simbox: SimulationBox::cubic(gas_side),
            cutoff: 2.5,
        },
        System {
            name: "droplet in a box of 1000",
            points: ball(n, 0.8442, [500.0; 3], 1),
            simbox: SimulationBox::cubic(1000.0),
            cutoff: 2.5,
        },
        System {
            name: "two droplets in a box of 2000",
            points: [ball(n / 2, 0.8442, [500.0; 3], 2), ball(n - n / 2, 0.8442, [1500.0; 3], 3)].concat(),
            simbox: SimulationBox::cubic(2000.0),
            cutoff: 2.5,
        },
        System { name: "dam-break tank", points: tank, simbox: SimulationBox::open(), cutoff: 2.5 },
        System { name: "floor and falling sheet", points: floor, simbox: SimulationBox::open(), cutoff: 1.0 },
    ]
}

fn bench(c: &mut Criterion) {
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        for system in systems(n) {
            let mut group = c.benchmark_group(format!("{} n={n}", system.name));
            group.throughput(Throughput::Elements(n as u64));
            group.sample_size(if n >= 100_000 { 10 } else { 30 });
            group.measurement_time(Duration::from_secs(if n >= 100_000 { 10 } else { 3 }));
            for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::Auto] {
                for n_threads in [1usize, 2] {
                    let options = Options::new(system.cutoff).algorithm(algorithm).n_threads(n_threads);
                    let mut search = NeighborSearch::new();
                    // The grid refuses boxes over its cell limit: nothing to time then.
                    if search.compute(&system.points, &system.simbox, &options).is_err() {
                        continue;
                    }
                    let id = BenchmarkId::new(format!("{algorithm:?}"), format!("{n_threads} thread(s)"));
                    group.bench_function(id, |b| {
                        b.iter(|| search.compute(&system.points, &system.simbox, &options).unwrap().len())
                    });
                }
            }
            group.finish();
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
