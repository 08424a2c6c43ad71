//! Property tests: on random systems (open, orthorhombic, triclinic, every mixed periodicity,
//! cutoffs above half the box, clusters, points outside the box) every algorithm and traversal
//! returns exactly the pairs of the brute force, which itself matches an independent oracle.

mod common;

use common::*;
use octocell::{neighbor_list, Algorithm, NeighborList, NeighborSearch, Options, SimulationBox, Traversal};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

#[derive(Debug, Clone)]
struct System {
    points: Vec<[f64; 3]>,
    simbox: SimulationBox,
    cutoff: f64,
    inclusive: bool,
}

fn system() -> impl Strategy<Value = System> {
    let shape = prop_oneof![
        Just(0u8), // orthorhombic
        Just(1u8), // triclinic
        Just(2u8), // rotated triclinic (no zero entries)
    ];
    (
        shape,
        prop::array::uniform3(2.0f64..8.0),
        prop::array::uniform3(-0.6f64..0.6),
        prop::array::uniform3(any::<bool>()),
        0usize..48,
        any::<bool>(), // clustered
        0.05f64..1.3,  // cutoff relative to the smallest edge
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(|(shape, lengths, tilt, periodic, n, clustered, rel_cutoff, inclusive, seed)| {
            let mut rows = [[lengths[0], 0.0, 0.0], [0.0, lengths[1], 0.0], [0.0, 0.0, lengths[2]]];
            if shape >= 1 {
                rows[1][0] = tilt[0] * lengths[0];
                rows[2][0] = tilt[1] * lengths[0];
                rows[2][1] = tilt[2] * lengths[1];
            }
            if shape == 2 {
                // Rotate the whole cell about a skew axis.
                let (c, s) = (0.8f64, 0.6f64);
                for r in rows.iter_mut() {
                    let (x, y, z) = (r[0], r[1], r[2]);
                    *r = [c * x - s * y, s * c * x + c * c * y - s * z, s * s * x + s * c * y + c * z];
                }
            }
            let mut rng = StdRng::seed_from_u64(seed | 1);
            let mut rng = move || rng.random::<f64>();
            let mut points = Vec::with_capacity(n);
            let centre = [rng(), rng(), rng()];
            for _ in 0..n {
                // Fractional coordinates from -0.5 to 1.5: outside the box too.
                let f = if clustered {
                    [centre[0] + 0.1 * rng(), centre[1] + 0.1 * rng(), centre[2] + 0.1 * rng()]
                } else {
                    [2.0 * rng() - 0.5, 2.0 * rng() - 0.5, 2.0 * rng() - 0.5]
                };
                let mut x = [0.0; 3];
                for k in 0..3 {
                    for c in 0..3 {
                        x[c] += f[k] * rows[k][c];
                    }
                }
                points.push(x);
            }
            if n > 3 {
                points[1] = points[0]; // coincident points: the r = 0 pair
            }
            let smallest = lengths.iter().cloned().fold(f64::MAX, f64::min);
            let cutoff = rel_cutoff * smallest;
            System { points, simbox: SimulationBox::new(rows, periodic), cutoff, inclusive }
        })
}

/// Every algorithm but the brute force, which is the reference here.
const ALGORITHMS: [(Algorithm, Traversal); 5] = [ALL_FORMS[0], ALL_FORMS[1], ALL_FORMS[2], ALL_FORMS[3], ALL_FORMS[4]];

/// The pairs of a list without their shifts, sorted: (i, j) as listed in a full list, the
/// smaller first in a half one.
fn pairs_only(list: &NeighborList, full: bool) -> Vec<[u32; 2]> {
    let mut p: Vec<[u32; 2]> =
        list.pairs().iter().map(|&[i, j]| if full || i <= j { [i, j] } else { [j, i] }).collect();
    p.sort();
    p
}

fn options(sys: &System, algorithm: Algorithm, traversal: Traversal, full: bool) -> Options {
    Options::new(sys.cutoff)
        .full(full)
        .inclusive(sys.inclusive)
        .algorithm(algorithm)
        .traversal(traversal)
        .return_distances(true)
        .return_vectors(true)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn brute_force_matches_the_independent_oracle(sys in system()) {
        let o = options(&sys, Algorithm::BruteForce, Traversal::LeafPairs, false);
        let list = neighbor_list(&sys.points, &sys.simbox, &o).unwrap();
        prop_assert_eq!(keys(&list), naive_pairs(&sys.points, &sys.simbox, sys.cutoff, sys.inclusive));
        check_columns(&list, &sys.points, &sys.simbox, sys.cutoff, sys.inclusive, 1e-12);
    }

    #[test]
    fn every_algorithm_matches_brute_force(sys in system()) {
        let brute = neighbor_list(&sys.points, &sys.simbox, &options(&sys, Algorithm::BruteForce, Traversal::LeafPairs, false)).unwrap();
        let want = keys(&brute);
        let brute_full = neighbor_list(&sys.points, &sys.simbox, &options(&sys, Algorithm::BruteForce, Traversal::LeafPairs, true)).unwrap();
        let want_full = oriented(&brute_full);
        prop_assert_eq!(want_full.len(), 2 * want.len());
        let mut search = NeighborSearch::new();
        for (algorithm, traversal) in ALGORITHMS {
            for n_threads in [1, 2] {
                let mut o = options(&sys, algorithm, traversal, false);
                o.n_threads = n_threads;
                let list = search.compute(&sys.points, &sys.simbox, &o).unwrap();
                prop_assert_eq!(keys(list), want.clone(), "{:?} {:?} {} threads", algorithm, traversal, n_threads);
                check_columns(list, &sys.points, &sys.simbox, sys.cutoff, sys.inclusive, 1e-12);
                o.full = true;
                let list = search.compute(&sys.points, &sys.simbox, &o).unwrap();
                prop_assert_eq!(oriented(list), want_full.clone(), "full {:?} {:?}", algorithm, traversal);
                // Without distances or vectors the leaf pairs are written straight into the
                // list, once for each form: half or full, with or without shifts.
                for (full, shifts) in [(false, true), (false, false), (true, true), (true, false)] {
                    let o = o.full(full).return_shifts(shifts).return_distances(false).return_vectors(false);
                    let list = search.compute(&sys.points, &sys.simbox, &o).unwrap();
                    let label = format!("{algorithm:?} {traversal:?} {n_threads} threads, full {full}, shifts {shifts}");
                    prop_assert_eq!(list.shifts().is_some(), shifts, "{}", &label);
                    match (full, shifts) {
                        (false, true) => prop_assert_eq!(keys(list), want.clone(), "{}", &label),
                        (true, true) => prop_assert_eq!(oriented(list), want_full.clone(), "{}", &label),
                        _ => prop_assert_eq!(
                            pairs_only(list, full),
                            pairs_only(if full { &brute_full } else { &brute }, full),
                            "{}",
                            &label
                        ),
                    }
                }
            }
        }
    }

    #[test]
    fn distances_are_identical_across_algorithms(sys in system()) {
        // The same pair gets the same bits from every algorithm.
        let mut by_pair = std::collections::BTreeMap::new();
        let brute = neighbor_list(&sys.points, &sys.simbox, &options(&sys, Algorithm::BruteForce, Traversal::LeafPairs, false)).unwrap();
        for (n, p) in brute.pairs().iter().enumerate() {
            by_pair.insert(canonical(p[0], p[1], brute.shifts().unwrap()[n]), brute.distances().unwrap()[n].to_bits());
        }
        for (algorithm, traversal) in ALGORITHMS {
            let list = neighbor_list(&sys.points, &sys.simbox, &options(&sys, algorithm, traversal, false)).unwrap();
            for (n, p) in list.pairs().iter().enumerate() {
                let key = canonical(p[0], p[1], list.shifts().unwrap()[n]);
                prop_assert_eq!(by_pair.get(&key).copied(), Some(list.distances().unwrap()[n].to_bits()));
            }
        }
    }
}

/// Gases sparse enough that the leaves are merged by one or two levels (into leaves of 2 or 4
/// cutoffs), in boxes whose leaf counts are not multiples of 4 so that the last merged leaf of
/// a periodic axis is narrower than the others: every algorithm returns the brute force's
/// pairs, with the same distance bits.
#[test]
fn merged_sparse_leaves_give_the_brute_force_pairs() {
    let cutoff = 1.0;
    let cells = [
        ([[23.3, 0.0, 0.0], [0.0, 21.7, 0.0], [0.0, 0.0, 18.2]], [true; 3]),
        ([[23.3, 0.0, 0.0], [6.1, 21.7, 0.0], [-4.0, 3.3, 18.2]], [true; 3]),
        ([[23.3, 0.0, 0.0], [6.1, 21.7, 0.0], [-4.0, 3.3, 18.2]], [true, false, true]),
        ([[23.3, 0.0, 0.0], [0.0, 21.7, 0.0], [0.0, 0.0, 18.2]], [false; 3]),
    ];
    for (density, seed) in [(0.01, 1), (0.04, 2), (0.15, 3)] {
        for (rows, periodic) in cells {
            let simbox = SimulationBox::new(rows, periodic);
            let volume = 23.3 * 21.7 * 18.2;
            let n = (density * volume) as usize;
            let mut rng = StdRng::seed_from_u64(seed);
            let points: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    let f = [rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()];
                    [0, 1, 2].map(|c| (0..3).map(|k| f[k] * rows[k][c]).sum())
                })
                .collect();
            for inclusive in [false, true] {
                let base = Options::new(cutoff).inclusive(inclusive).return_distances(true).return_vectors(true);
                let brute = neighbor_list(&points, &simbox, &base.algorithm(Algorithm::BruteForce)).unwrap();
                let mut want = std::collections::BTreeMap::new();
                for (k, p) in brute.pairs().iter().enumerate() {
                    let s = brute.shifts().map_or([0; 3], |s| s[k]);
                    want.insert(canonical(p[0], p[1], s), brute.distances().unwrap()[k].to_bits());
                }
                for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::Auto] {
                    for n_threads in [1, 2] {
                        let o = base.algorithm(algorithm).n_threads(n_threads);
                        let list = neighbor_list(&points, &simbox, &o).unwrap();
                        let label = format!("density {density} {periodic:?} {algorithm:?} {n_threads} threads");
                        assert_eq!(keys(&list), want.keys().copied().collect::<Vec<_>>(), "{label}");
                        for (k, p) in list.pairs().iter().enumerate() {
                            let s = list.shifts().map_or([0; 3], |s| s[k]);
                            assert_eq!(
                                want[&canonical(p[0], p[1], s)],
                                list.distances().unwrap()[k].to_bits(),
                                "{label}"
                            );
                        }
                        check_columns(&list, &points, &simbox, cutoff, inclusive, 1e-12);
                        if density < 0.05 && algorithm == Algorithm::Grid {
                            // 23 x 21 x 18 leaves of one cutoff, 4-byte cell starts: merged
                            // leaves are 8 or 64 times fewer.
                            let unmerged = 4 * 23 * 21 * 18;
                            assert!(list.cell_bytes() <= unmerged / 8, "{label}: {} cell bytes", list.cell_bytes());
                        }
                    }
                }
            }
        }
    }
}
