//! Every instruction-set path of the distance tests (AVX-512, AVX2, portable: those this CPU
//! has) gives the same list, row for row and bit for bit, on dense, sparse, triclinic and open
//! systems, half and full, strict and inclusive, with every choice of columns (a list of pairs
//! and shifts alone, or of pairs alone, is written straight into the list's columns). One test
//! in its own binary: the cap it sets holds for the whole process.

use octocell::{Algorithm, NeighborList, NeighborSearch, Options, Simd, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn points_in(rows: [[f64; 3]; 3], n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let f = [rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()];
            [0, 1, 2].map(|c| (0..3).map(|k| f[k] * rows[k][c]).sum())
        })
        .collect()
}

/// `points` moved by whole and odd multiples of the box side `side`, some far outside it.
fn outside(points: Vec<[f64; 3]>, side: f64) -> Vec<[f64; 3]> {
    points.into_iter().enumerate().map(|(k, p)| p.map(|c| c + side * ((k % 7) as f64 - 3.0))).collect()
}

/// A simple cubic lattice of spacing 1 filling a periodic cube of side 6.
fn lattice() -> Vec<[f64; 3]> {
    (0..216).map(|k| [(k % 6) as f64, ((k / 6) % 6) as f64, (k / 36) as f64]).collect()
}

/// One row of a list: i, j, shift, and the bits of the distance and of the vector.
type Row = (u32, u32, [i32; 3], u64, [u64; 3]);

/// Every column of the list, as bits.
fn rows(list: &NeighborList) -> Vec<Row> {
    (0..list.len())
        .map(|k| {
            let p = list.pairs()[k];
            let s = list.shifts().map_or([0; 3], |s| s[k]);
            let d = list.distances().map_or(0, |d| d[k].to_bits());
            let v = list.vectors().map_or([0; 3], |v| v[k].map(f64::to_bits));
            (p[0], p[1], s, d, v)
        })
        .collect()
}

#[test]
fn every_simd_path_gives_the_same_list_bit_for_bit() {
    let best = Simd::detect();
    let paths: Vec<Simd> = [Simd::Portable, Simd::Avx2, Simd::Avx512].into_iter().filter(|&s| s <= best).collect();
    eprintln!("paths compared: {paths:?}");
    let cube = [[9.0, 0.0, 0.0], [0.0, 9.0, 0.0], [0.0, 0.0, 9.0]];
    let tilted = [[9.0, 0.0, 0.0], [2.5, 8.0, 0.0], [-1.5, 3.0, 8.5]];
    let large = [[60.0, 0.0, 0.0], [0.0, 60.0, 0.0], [0.0, 0.0, 60.0]];
    let systems = [
        ("dense cube", points_in(cube, 700, 1), SimulationBox::new(cube, [true; 3]), 2.5),
        ("dense triclinic", points_in(tilted, 600, 2), SimulationBox::new(tilted, [true, false, true]), 2.2),
        ("gas", points_in(large, 2000, 3), SimulationBox::new(large, [true; 3]), 2.5),
        ("open", points_in(cube, 500, 4), SimulationBox::open(), 1.7),
        // Pairs exactly at the cutoff: the inclusive test decides them.
        ("lattice", lattice(), SimulationBox::cubic(6.0), 1.0),
        // A cutoff above half the box: a leaf meets its own images.
        ("small box", points_in(cube, 60, 5), SimulationBox::new(cube, [true; 3]), 6.0),
        // Points outside the box: each pair's shift takes the points' images.
        ("images", outside(points_in(cube, 700, 6), 9.0), SimulationBox::new(cube, [true; 3]), 2.5),
    ];
    for (name, points, simbox, cutoff) in &systems {
        for algorithm in [Algorithm::Octree, Algorithm::Grid] {
            let forms = [(false, false), (true, false), (false, true)];
            // Every column, pairs and shifts alone, and pairs alone.
            let columns = [(true, true), (true, false), (false, false)];
            for ((full, inclusive), (shifts, geometry)) in forms.into_iter().flat_map(|f| columns.map(|c| (f, c))) {
                let options = Options::new(*cutoff)
                    .algorithm(algorithm)
                    .full(full)
                    .inclusive(inclusive)
                    .return_shifts(shifts)
                    .return_distances(geometry)
                    .return_vectors(geometry)
                    .n_threads(1);
                let mut lists = Vec::new();
                for &path in &paths {
                    assert_eq!(Simd::cap(path), path);
                    lists.push(rows(NeighborSearch::new().compute(points, simbox, &options).unwrap()));
                }
                // (The lattice's pairs all lie at the cutoff or beyond: none is strictly closer.)
                assert_eq!(lists[0].is_empty(), *name == "lattice" && !inclusive, "{name}: pairs");
                for (path, list) in paths.iter().zip(&lists) {
                    assert!(
                        list == &lists[0],
                        "{name} {algorithm:?} full {full} inclusive {inclusive} shifts {shifts} geometry \
                         {geometry}: {path:?} differs"
                    );
                }
            }
        }
    }
    Simd::cap(Simd::Avx512);
}
