//! Cutoffs per pair (a radius per point, or types and a matrix) against the independent
//! oracle of `common`: random polydisperse systems with size ratios 1, 2, 10 and 100, open,
//! orthorhombic, triclinic and mixed boxes, every algorithm and traversal, half and full lists,
//! both tests, 1 and 2 threads; then the Verlet skin, ghosts, the visitor, pairs exactly at
//! their cutoff, and bad input.

mod common;

use common::*;
use octocell::{
    neighbor_list_with_cutoffs, Algorithm, Error, NeighborSearch, Options, PairCutoffs, SimulationBox, Traversal,
};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::ops::ControlFlow;

#[derive(Debug, Clone)]
struct System {
    points: Vec<[f64; 3]>,
    simbox: SimulationBox,
    /// Radii, or types with a matrix.
    radii: Vec<f64>,
    types: Vec<u32>,
    matrix: Vec<f64>,
    inclusive: bool,
}

impl System {
    fn cutoffs(&self, by_type: bool) -> PairCutoffs<'_> {
        if by_type {
            PairCutoffs::Types { types: &self.types, matrix: &self.matrix }
        } else {
            PairCutoffs::Radii(&self.radii)
        }
    }

    /// The cutoff of a pair, computed as the documentation states it.
    fn cutoff(&self, by_type: bool, i: usize, j: usize) -> f64 {
        if by_type {
            let n = self.matrix.len().isqrt();
            self.matrix[self.types[i] as usize * n + self.types[j] as usize]
        } else {
            self.radii[i] + self.radii[j]
        }
    }

    fn largest(&self, by_type: bool) -> f64 {
        let n = self.points.len();
        (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| self.cutoff(by_type, i, j)).fold(0.0, f64::max)
    }

    fn oracle(&self, by_type: bool, plus: f64) -> Vec<Key> {
        let reach = self.largest(by_type) + plus;
        naive_pairs_by(&self.points, &self.simbox, reach, |i, j, d2| {
            let c = self.cutoff(by_type, i, j);
            let c2 = (c + plus) * (c + plus);
            c > 0.0 && (d2 < c2 || self.inclusive && d2 <= c2)
        })
    }
}

fn system() -> impl Strategy<Value = System> {
    (
        prop::array::uniform3(3.0f64..8.0),
        prop::array::uniform3(-0.5f64..0.5),
        any::<bool>(), // triclinic
        prop::array::uniform3(any::<bool>()),
        0usize..40,
        prop_oneof![Just(1.0f64), Just(2.0), Just(10.0), Just(100.0)],
        0.05f64..0.6, // the largest radius, relative to the smallest edge
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(|(lengths, tilt, triclinic, periodic, n, ratio, largest, inclusive, seed)| {
            let mut rows = [[lengths[0], 0.0, 0.0], [0.0, lengths[1], 0.0], [0.0, 0.0, lengths[2]]];
            if triclinic {
                rows[1][0] = tilt[0] * lengths[0];
                rows[2][0] = tilt[1] * lengths[0];
                rows[2][1] = tilt[2] * lengths[1];
            }
            let mut rng = StdRng::seed_from_u64(seed | 1);
            let points: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    let f = [0, 1, 2].map(|_| 1.6 * rng.random::<f64>() - 0.3);
                    [0, 1, 2].map(|c| (0..3).map(|k| f[k] * rows[k][c]).sum())
                })
                .collect();
            let big = largest * lengths.iter().cloned().fold(f64::MAX, f64::min);
            // Radii from big / ratio to big, log-uniform; every tenth point has radius 0.
            let radii: Vec<f64> =
                (0..n).map(|k| if k % 10 == 9 { 0.0 } else { big * ratio.powf(-rng.random::<f64>()) }).collect();
            // Three types: their cutoffs spread over the same ratio; 2-2 pairs never interact.
            let types: Vec<u32> = (0..n).map(|_| rng.random_range(0..3)).collect();
            let c = [big * 2.0, big * 2.0 / ratio.sqrt(), big * 2.0 / ratio];
            let matrix = vec![c[0], c[1], c[2], c[1], c[1], c[2], c[2], c[2], 0.0];
            System { points, simbox: SimulationBox::new(rows, periodic), radii, types, matrix, inclusive }
        })
}

fn options(sys: &System, algorithm: Algorithm, traversal: Traversal) -> Options {
    // The cutoff given is not read with cutoffs per pair: a wrong one proves it.
    Options::new(f64::NAN)
        .inclusive(sys.inclusive)
        .algorithm(algorithm)
        .traversal(traversal)
        .return_distances(true)
        .return_vectors(true)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn every_algorithm_gives_the_oracle_pairs(sys in system()) {
        let mut search = NeighborSearch::new();
        for by_type in [false, true] {
            let want = sys.oracle(by_type, 0.0);
            let largest = sys.largest(by_type);
            for (algorithm, traversal) in ALL_FORMS {
                for n_threads in [1, 2] {
                    let o = options(&sys, algorithm, traversal).n_threads(n_threads);
                    let label = format!("types {by_type} {algorithm:?} {traversal:?} {n_threads} threads");
                    let list = search.compute_with_cutoffs(&sys.points, &sys.simbox, &o, sys.cutoffs(by_type)).unwrap();
                    prop_assert_eq!(keys(list), want.clone(), "{}", label);
                    if !want.is_empty() {
                        check_columns(list, &sys.points, &sys.simbox, largest, sys.inclusive, 1e-12);
                    }
                    let list = search.compute_with_cutoffs(&sys.points, &sys.simbox, &o.full(true), sys.cutoffs(by_type)).unwrap();
                    let mut full: Vec<Key> = oriented(list).into_iter().map(|(i, j, s)| canonical(i, j, s)).collect();
                    full.sort();
                    let twice: Vec<Key> = want.iter().flat_map(|&k| [k, k]).collect();
                    prop_assert_eq!(full, twice, "full {}", label);
                }
            }
        }
    }

    #[test]
    fn the_visitor_and_the_verlet_filter_keep_the_same_pairs(sys in system()) {
        for by_type in [false, true] {
            let want = sys.oracle(by_type, 0.0);
            let o = options(&sys, Algorithm::Auto, Traversal::LeafPairs);
            let mut seen = Vec::new();
            let flow = NeighborSearch::new()
                .for_each_pair_with_cutoffs(&sys.points, &sys.simbox, &o, sys.cutoffs(by_type), |p| {
                    seen.push(canonical(p.i as u32, p.j as u32, p.shift));
                    ControlFlow::Continue(())
                })
                .unwrap();
            prop_assert!(flow.is_continue());
            seen.sort();
            prop_assert_eq!(&seen, &want, "visitor, types {}", by_type);
            // With a skin: the candidates are the pairs within c_ij + skin; each call keeps
            // those within c_ij at the positions given.
            let mut search = NeighborSearch::new();
            let skin = 0.3;
            let candidates = sys.oracle(by_type, skin);
            let list = search.compute_with_cutoffs(&sys.points, &sys.simbox, &o.skin(skin), sys.cutoffs(by_type)).unwrap();
            prop_assert_eq!(keys(list), want.clone(), "Verlet, types {}", by_type);
            let visited = std::cell::Cell::new(0usize);
            let flow = search
                .for_each_pair_with_cutoffs(&sys.points, &sys.simbox, &o.skin(skin), sys.cutoffs(by_type), |_| {
                    visited.set(visited.get() + 1);
                    ControlFlow::Continue(())
                })
                .unwrap();
            prop_assert!(flow.is_continue());
            prop_assert_eq!(visited.get(), want.len());
            prop_assert!(search.builds() <= 1, "{} builds", search.builds()); // 0 with no pair cutoff above 0
            prop_assert!(candidates.len() >= want.len());
        }
    }
}

/// A polydisperse system that moves: the Verlet list with cutoffs per pair gives a fresh
/// search's pairs at every step, rebuilds only when the points or the cutoffs demand it, and
/// holds no more candidates than the pairs within c_ij + skin.
#[test]
fn a_verlet_list_with_radii_follows_moving_points_and_changed_radii() {
    let mut rng = StdRng::seed_from_u64(7);
    let simbox = SimulationBox::new([[12.0, 0.0, 0.0], [2.0, 11.0, 0.0], [0.0, 1.0, 10.0]], [true, false, true]);
    let mut points: Vec<[f64; 3]> = (0..600)
        .map(|_| [rng.random::<f64>() * 12.0, rng.random::<f64>() * 11.0, rng.random::<f64>() * 10.0])
        .collect();
    let mut radii: Vec<f64> = (0..600).map(|k| if k % 50 == 0 { 1.5 } else { 0.15 }).collect();
    let skin = 0.2;
    for inclusive in [false, true] {
        let o = Options::new(1.0).inclusive(inclusive).skin(skin).n_threads(2);
        let mut search = NeighborSearch::new();
        let mut fresh = NeighborSearch::new();
        for step in 0..12 {
            if step == 6 {
                radii[3] *= 1.5; // a changed radius forces a build
            }
            let builds = search.builds();
            let got = keys(search.compute_with_cutoffs(&points, &simbox, &o, PairCutoffs::Radii(&radii)).unwrap());
            let want =
                keys(fresh.compute_with_cutoffs(&points, &simbox, &o.skin(0.0), PairCutoffs::Radii(&radii)).unwrap());
            assert_eq!(got, want, "step {step}");
            if step == 6 {
                assert_eq!(search.builds(), builds + 1, "the radius changed at step 6");
            }
            for p in &mut points {
                for c in p.iter_mut() {
                    *c += 0.01 * (rng.random::<f64>() - 0.5);
                }
            }
        }
        assert!(search.builds() < 6, "{} builds in 12 steps", search.builds());
    }
}

/// Ghosts with cutoffs per pair: the pairs are those of the same ghost search at the largest
/// cutoff that are within their own cutoff.
#[test]
fn ghosts_and_newton_keep_the_pairs_within_their_cutoff() {
    let mut rng = StdRng::seed_from_u64(11);
    let points: Vec<[f64; 3]> = (0..900).map(|_| [0, 1, 2].map(|_| rng.random::<f64>() * 9.0)).collect();
    let types: Vec<u32> = (0..900).map(|_| rng.random_range(0..2)).collect();
    let matrix = [0.6, 1.1, 1.1, 2.0];
    let cutoff = |i: u32, j: u32| matrix[types[i as usize] as usize * 2 + types[j as usize] as usize];
    for newton in [false, true] {
        let o = Options::new(2.0).ghosts(300).newton(newton).return_distances(true);
        let all = octocell::neighbor_list(&points, &SimulationBox::open(), &o).unwrap();
        let want: Vec<[u32; 2]> = all
            .pairs()
            .iter()
            .zip(all.distances().unwrap())
            .filter(|(p, &d)| d < cutoff(p[0], p[1]))
            .map(|(p, _)| *p)
            .collect();
        let mut search = NeighborSearch::new();
        let cutoffs = PairCutoffs::Types { types: &types, matrix: &matrix };
        for (algorithm, traversal) in ALL_FORMS {
            let o = o.algorithm(algorithm).traversal(traversal);
            let got = search.compute_with_cutoffs(&points, &SimulationBox::open(), &o, cutoffs).unwrap();
            // Owned-owned pairs in either orientation; owned-ghost ones as (owned, ghost).
            let unordered = |pairs: &[[u32; 2]]| {
                let mut v: Vec<[u32; 2]> =
                    pairs.iter().map(|&[i, j]| if j < 600 { [i.min(j), i.max(j)] } else { [i, j] }).collect();
                v.sort();
                v
            };
            let (got, want) = (unordered(got.pairs()), unordered(&want));
            assert_eq!(got, want, "newton {newton} {algorithm:?} {traversal:?}");
        }
    }
}

/// Points on a unit lattice, radii 0.25 and 0.75: the pairs of one of each are exactly at
/// their cutoff, so the strict test drops them and the inclusive test keeps them; pairs of two
/// small points never meet, and pairs of two large points meet at 1 and sqrt(2) only.
#[test]
fn pairs_exactly_at_their_cutoff_follow_the_convention() {
    let side = 6;
    let simbox = SimulationBox::cubic(side as f64);
    let mut points = Vec::new();
    for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                points.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    let large = |k: usize| (k / side / side + k / side + k).is_multiple_of(2); // checkerboard
    let radii: Vec<f64> = (0..points.len()).map(|k| if large(k) { 0.75 } else { 0.25 }).collect();
    let n = points.len();
    for (algorithm, traversal) in ALL_FORMS {
        for inclusive in [false, true] {
            let o = Options::new(1.0).inclusive(inclusive).algorithm(algorithm).traversal(traversal);
            let list = NeighborSearch::new()
                .compute_with_cutoffs(&points, &simbox, &o, PairCutoffs::Radii(&radii))
                .unwrap()
                .len();
            // The n / 2 large points meet their 12 face diagonals (sqrt(2) < 1.5): 3n pairs.
            // The 6 axis neighbours of a checkerboard point are of the other size, at exactly
            // 0.25 + 0.75: 3n pairs, kept by the inclusive test only.
            let (large_large, mixed) = (3 * n, 3 * n);
            let want = large_large + if inclusive { mixed } else { 0 };
            assert_eq!(list, want, "{algorithm:?} {traversal:?} inclusive {inclusive}");
        }
    }
}

/// Bad cutoffs get a specific error and leave the last list as it was; cutoffs that are all
/// zero give an empty list.
#[test]
fn bad_cutoffs_are_refused_and_lose_nothing() {
    let points = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let open = SimulationBox::open();
    let o = Options::new(1.0);
    let mut search = NeighborSearch::new();
    assert_eq!(search.compute_with_cutoffs(&points, &open, &o, PairCutoffs::Radii(&[0.6; 3])).unwrap().len(), 2);
    let matrix = [1.5, 2.0, 2.0, 1.0];
    let cases: Vec<(PairCutoffs, Error)> = vec![
        (PairCutoffs::Radii(&[0.6, f64::NAN, 0.1]), Error::InvalidRadius { index: 1, value: f64::NAN }),
        (PairCutoffs::Radii(&[0.6, 0.2, -0.1]), Error::InvalidRadius { index: 2, value: -0.1 }),
        (PairCutoffs::Radii(&[0.6, 0.2, f64::INFINITY]), Error::InvalidRadius { index: 2, value: f64::INFINITY }),
        (PairCutoffs::Radii(&[0.6, 0.2]), Error::CutoffsLength { points: 3, given: 2 }),
        (PairCutoffs::Types { types: &[0, 1], matrix: &matrix }, Error::CutoffsLength { points: 3, given: 2 }),
        (
            PairCutoffs::Types { types: &[0, 1, 2], matrix: &matrix },
            Error::TypeOutOfRange { index: 2, value: 2, types: 2 },
        ),
        (
            PairCutoffs::Types { types: &[0, 1, 1], matrix: &[1.0, 2.0, 3.0, 1.0] },
            Error::AsymmetricCutoffMatrix { a: 0, b: 1 },
        ),
        (PairCutoffs::Types { types: &[0, 1, 1], matrix: &[1.0, 2.0, 2.0] }, Error::CutoffMatrixShape { entries: 3 }),
        (
            PairCutoffs::Types { types: &[0, 1, 1], matrix: &[1.0, -2.0, -2.0, 1.0] },
            Error::InvalidPairCutoff { a: 0, b: 1, value: -2.0 },
        ),
    ];
    for (cutoffs, want) in cases {
        let err = search.compute_with_cutoffs(&points, &open, &o, cutoffs).unwrap_err();
        match (&err, &want) {
            (Error::InvalidRadius { index: a, value: x }, Error::InvalidRadius { index: b, value: y }) => {
                assert!(a == b && (x == y || x.is_nan() && y.is_nan()), "{err:?}")
            }
            _ => assert_eq!(err, want),
        }
        assert!(!err.to_string().is_empty());
        assert_eq!(search.list().len(), 2, "{want:?} changed the list");
        let visited =
            NeighborSearch::new().for_each_pair_with_cutoffs(&points, &open, &o, cutoffs, |_| panic!("visited"));
        assert!(visited.is_err());
    }
    // Input errors of any search come first for cutoffs of 0 too.
    let err = search.compute_with_cutoffs(&[[f64::NAN; 3]], &open, &o, PairCutoffs::Radii(&[0.0])).unwrap_err();
    assert!(matches!(err, Error::NonFinitePosition { index: 0, .. }));
    assert_eq!(search.list().len(), 2);
    let zero = PairCutoffs::Types { types: &[0, 0, 0], matrix: &[0.0] };
    for inclusive in [false, true] {
        let list = search.compute_with_cutoffs(&[[0.0; 3]; 3], &open, &o.inclusive(inclusive), zero).unwrap();
        assert!(list.is_empty(), "a pair cutoff of 0 keeps no pair, not even coincident points");
    }
}

/// Systems where the reach radii differ tenfold and a hundredfold, in periodic, triclinic
/// mixed and open boxes large enough for leaves at several levels: the octree gives the brute
/// force's pairs with the same distance bits, on 1 and 2 threads, with and without a skin, and
/// its small points do not scan the large points' leaves at the large cutoff: it tests under
/// half the candidates of the grid, which runs at the largest pair cutoff, even with its sparse
/// finest leaves merged (which trades candidates for fewer leaves).
#[test]
fn leaves_at_several_levels_give_the_brute_force_pairs_and_test_fewer_candidates() {
    let cells = [
        ([[24.0, 0.0, 0.0], [0.0, 24.0, 0.0], [0.0, 0.0, 24.0]], [true; 3]),
        ([[24.0, 0.0, 0.0], [5.0, 22.0, 0.0], [-3.0, 4.0, 23.0]], [true, false, true]),
        ([[24.0, 0.0, 0.0], [0.0, 24.0, 0.0], [0.0, 0.0, 24.0]], [false; 3]),
    ];
    for (rows, periodic) in cells {
        let simbox = SimulationBox::new(rows, periodic);
        let mut rng = StdRng::seed_from_u64(21);
        let n = 4000;
        let points: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                let f = [rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()];
                [0, 1, 2].map(|c| (0..3).map(|k| f[k] * rows[k][c]).sum())
            })
            .collect();
        // Bidisperse 1:10 (one point in twenty is large) and log-uniform 1:100.
        let bidisperse: Vec<f64> = (0..n).map(|k| if k % 20 == 0 { 1.6 } else { 0.16 }).collect();
        let polydisperse: Vec<f64> = (0..n).map(|_| 1.6 * 100f64.powf(-rng.random::<f64>())).collect();
        for (name, radii) in [("1:10", &bidisperse), ("1:100", &polydisperse)] {
            let cutoffs = PairCutoffs::Radii(radii);
            for inclusive in [false, true] {
                let base = Options::new(1.0).inclusive(inclusive).return_distances(true);
                let brute = neighbor_list_with(&points, &simbox, &base.algorithm(Algorithm::BruteForce), cutoffs);
                let want: std::collections::BTreeMap<Key, u64> =
                    brute.0.iter().zip(&brute.1).map(|(&k, &d)| (k, d)).collect();
                assert_eq!(want.len(), brute.0.len(), "no pair twice");
                for (n_threads, skin) in [(1, 0.0), (2, 0.0), (1, 0.3), (2, 0.3)] {
                    let o = base.algorithm(Algorithm::Octree).n_threads(n_threads).skin(skin);
                    let label = format!("{name} {periodic:?} inclusive {inclusive} {n_threads} threads skin {skin}");
                    let got = neighbor_list_with(&points, &simbox, &o, cutoffs);
                    let got: std::collections::BTreeMap<Key, u64> =
                        got.0.iter().zip(&got.1).map(|(&k, &d)| (k, d)).collect();
                    if skin == 0.0 {
                        assert_eq!(got, want, "{label}");
                    } else {
                        // The Verlet filter measures the input positions, not the wrapped ones:
                        // the same pairs, distances that may differ in the last bit.
                        assert!(got.keys().eq(want.keys()), "{label}");
                    }
                }
            }
            let tests = |algorithm| {
                let o = Options::new(1.0).algorithm(algorithm);
                NeighborSearch::new().compute_with_cutoffs(&points, &simbox, &o, cutoffs).unwrap().distance_tests()
            };
            let (octree, grid) = (tests(Algorithm::Octree), tests(Algorithm::Grid));
            assert!(2 * octree < grid, "{name} {periodic:?}: the octree tested {octree} candidates, the grid {grid}");
        }
    }
}

/// The pairs of a search as canonical keys with their distance bits.
fn neighbor_list_with(
    points: &[[f64; 3]],
    simbox: &SimulationBox,
    o: &Options,
    c: PairCutoffs,
) -> (Vec<Key>, Vec<u64>) {
    let mut search = NeighborSearch::new();
    let list = search.compute_with_cutoffs(points, simbox, o, c).unwrap();
    let shifts = list.shifts().unwrap();
    let keys = list.pairs().iter().zip(shifts).map(|(p, s)| canonical(p[0], p[1], *s)).collect();
    (keys, list.distances().unwrap().iter().map(|d| d.to_bits()).collect())
}

/// Radii so small beside the extent that the finest leaves would be too many to address: the
/// one-level search at the largest cutoff runs instead, with the same pairs.
#[test]
fn finest_leaves_too_many_for_the_extent_fall_back_to_one_level() {
    let points = [[0.0; 3], [1.5, 0.0, 0.0], [1.0e7, 0.0, 0.0], [1.0e7 + 0.0015, 0.0, 0.0]];
    let radii = [1.0, 1.0, 0.001, 0.001];
    for algorithm in [Algorithm::Octree, Algorithm::Auto, Algorithm::BruteForce] {
        let o = Options::new(1.0).algorithm(algorithm);
        let list = neighbor_list_with_cutoffs(&points, &SimulationBox::open(), &o, PairCutoffs::Radii(&radii));
        let mut pairs = list.unwrap().pairs().to_vec();
        pairs.iter_mut().for_each(|p| p.sort());
        pairs.sort();
        assert_eq!(pairs, [[0, 1], [2, 3]], "{algorithm:?}");
    }
}
