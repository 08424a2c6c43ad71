//! The Rust API's contract: errors name the problem and leave an earlier list untouched, small
//! sizes work, the visitor sees the list's pairs, threads change nothing.

mod common;

use common::*;
use octocell::{
    neighbor_list, Algorithm, Error, Layout, NeighborList, NeighborSearch, Options, SimulationBox, Traversal,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::ops::ControlFlow;

const ALL: [(Algorithm, Traversal); 6] = ALL_FORMS;

fn random_points(n: usize, side: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut r = move || rng.random::<f64>();
    (0..n).map(|_| [side * r(), side * r(), side * r()]).collect()
}

#[test]
fn bad_input_gives_a_specific_error_and_keeps_the_list() {
    let cube = SimulationBox::cubic(10.0);
    let good = [[0.0; 3], [1.0, 0.0, 0.0]];
    for (algorithm, traversal) in ALL {
        let o = Options::new(1.5).algorithm(algorithm).traversal(traversal);
        let mut search = NeighborSearch::new();
        assert_eq!(search.compute(&good, &cube, &o).unwrap().len(), 1);
        let before: Vec<[u32; 2]> = search.list().pairs().to_vec();

        let cases: Vec<(Vec<[f64; 3]>, SimulationBox, f64, &str)> = vec![
            (vec![[0.0; 3], [f64::NAN, 0.0, 0.0]], cube, 1.5, "point 1 has a non-finite coordinate x = NaN"),
            (vec![[0.0, f64::INFINITY, 0.0]], cube, 1.5, "point 0 has a non-finite coordinate y = inf"),
            (vec![[0.0, 0.0, f64::NEG_INFINITY]], cube, 1.5, "coordinate z = -inf"),
            (good.to_vec(), cube, 0.0, "cutoff must be finite and positive, got 0"),
            (good.to_vec(), cube, -2.0, "got -2"),
            (good.to_vec(), cube, f64::NAN, "got NaN"),
            (good.to_vec(), cube, f64::INFINITY, "got inf"),
            (
                good.to_vec(),
                SimulationBox::new([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [true; 3]),
                1.5,
                "singular",
            ),
            (
                good.to_vec(),
                SimulationBox::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [f64::NAN, 0.0, 1.0]], [true; 3]),
                1.5,
                "periodic box row 2 has a non-finite entry",
            ),
            (vec![[1e300, 0.0, 0.0], [-1e300, 0.0, 0.0]], SimulationBox::open(), 1.0, "leaves along axis 0"),
            (vec![[1e12, 0.0, 0.0]], SimulationBox::cubic(1.0), 1.0, "periods outside"),
            (good.to_vec(), SimulationBox::cubic(1e-3), 1.5, "images"),
        ];
        for (points, simbox, cutoff, words) in cases {
            let o = o.cutoff(cutoff);
            let err = search.compute(&points, &simbox, &o).unwrap_err();
            assert!(err.to_string().contains(words), "{algorithm:?}: '{err}' should say '{words}'");
            assert_eq!(search.list().pairs(), &before[..], "{algorithm:?}: list changed by '{err}'");
            let mut called = false;
            let visit = search.for_each_pair(&points, &simbox, &o, |_| {
                called = true;
                ControlFlow::Continue(())
            });
            assert!(visit.is_err() && !called);
        }
    }
}

#[test]
fn the_grid_refuses_a_huge_sparse_box_and_the_octree_does_not() {
    let points = [[0.0; 3], [1.0, 0.0, 0.0], [5000.0, 5000.0, 5000.0]];
    let simbox = SimulationBox::cubic(10000.0);
    let grid = Options::new(2.0).algorithm(Algorithm::Grid);
    match neighbor_list(&points, &simbox, &grid).unwrap_err() {
        Error::GridTooLarge { cells, .. } => assert!(cells > 1.2e11, "{cells}"),
        e => panic!("{e}"),
    }
    for algorithm in [Algorithm::Octree, Algorithm::Auto] {
        let list = neighbor_list(&points, &simbox, &grid.algorithm(algorithm)).unwrap();
        assert_eq!(list.len(), 1);
        assert_ne!(list.algorithm(), Algorithm::Grid);
        assert!(list.cell_bytes() < 10_000, "{}", list.cell_bytes());
    }
}

/// AUTO's rule 2 (`Algorithm::Auto`): the grid for a dense liquid, the octree for a gas whose
/// leaves merge by two levels, both with the brute force's pairs.
#[test]
fn auto_takes_the_grid_for_a_liquid_and_the_octree_for_a_gas() {
    let mut state = 11u64;
    let mut random = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for (n, side, want) in [(2000, 12.0, Algorithm::Grid), (2000, 100.0, Algorithm::Octree)] {
        let points: Vec<[f64; 3]> = (0..n).map(|_| [side * random(), side * random(), side * random()]).collect();
        let simbox = SimulationBox::cubic(side);
        let list = neighbor_list(&points, &simbox, &Options::new(2.5)).unwrap();
        assert_eq!(list.algorithm(), want, "{n} points in a box of side {side}");
        assert_eq!(list.len(), naive_pairs(&points, &simbox, 2.5, false).len(), "side {side}");
    }
}

#[test]
fn zero_one_and_two_points() {
    let boxes = [SimulationBox::open(), SimulationBox::cubic(3.0), SimulationBox::cubic(0.7)];
    for simbox in boxes {
        for (algorithm, traversal) in ALL {
            let o = Options::new(1.0).algorithm(algorithm).traversal(traversal).full(true);
            for n in 0..=2 {
                let points: Vec<[f64; 3]> = (0..n).map(|k| [0.1 + 0.3 * k as f64, 0.2, 0.2]).collect();
                let list = neighbor_list(&points, &simbox, &o).unwrap();
                let want = naive_pairs(&points, &simbox, 1.0, false).len() * 2;
                assert_eq!(list.len(), want, "{n} points {algorithm:?} {traversal:?} {simbox:?}");
            }
        }
    }
    // One point in a box narrower than the cutoff sees its own images: (0, 0, S != 0).
    let list = neighbor_list(&[[0.1, 0.1, 0.1]], &SimulationBox::cubic(0.7), &Options::new(1.0)).unwrap();
    assert_eq!(list.len(), 9); // 18 images within 1.0 of a 0.7 cubic lattice (6 + 12), halved
    assert!(list.pairs().iter().all(|p| p == &[0, 0]));
}

#[test]
fn the_visitor_sees_the_pairs_of_the_list() {
    let points = random_points(800, 8.0, 11);
    let simbox = SimulationBox::new([[8.0, 0.0, 0.0], [1.0, 8.0, 0.0], [-0.5, 2.0, 8.0]], [true, false, true]);
    for (algorithm, traversal) in ALL {
        for full in [false, true] {
            let o = Options::new(1.1).algorithm(algorithm).traversal(traversal).full(full);
            let mut search = NeighborSearch::new();
            let want = oriented(search.compute(&points, &simbox, &o).unwrap());
            let mut got = Vec::new();
            let flow = search
                .for_each_pair(&points, &simbox, &o, |p| {
                    got.push((p.i as u32, p.j as u32, p.shift));
                    ControlFlow::Continue(())
                })
                .unwrap();
            assert_eq!(flow, ControlFlow::Continue(()));
            got.sort();
            assert_eq!(got, want, "{algorithm:?} {traversal:?} full {full}");
            let mut count = 0;
            let flow = search
                .for_each_pair(&points, &simbox, &o, |_| {
                    count += 1;
                    if count == 5 {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                })
                .unwrap();
            assert_eq!((flow, count), (ControlFlow::Break(()), 5));
        }
    }
}

#[test]
fn a_kept_search_on_two_threads_gives_the_one_thread_list_as_the_list_grows_and_shrinks() {
    // The chunks found on several threads are appended in order into the kept list: every
    // call must give the one-thread list row for row, whether the list grew past what the
    // last call held or shrank, through the direct search and the Verlet filter.
    let points = random_points(30_000, 30.0, 8);
    let simbox = SimulationBox::new([[30.0, 0.0, 0.0], [2.0, 30.0, 0.0], [0.0, -3.0, 30.0]], [true, true, false]);
    for skin in [0.0, 0.3] {
        let mut kept = NeighborSearch::new();
        let mut moved = points.clone();
        for (step, cutoff) in [1.5, 2.5, 1.0, 2.5, 2.0].into_iter().enumerate() {
            for p in moved.iter_mut() {
                p[0] += 0.01 * step as f64;
            }
            let o = Options::new(cutoff).skin(skin).return_distances(true).full(step % 2 == 1);
            let want = neighbor_list(&moved, &simbox, &o.n_threads(1)).unwrap();
            let got = kept.compute(&moved, &simbox, &o.n_threads(2)).unwrap();
            let label = format!("skin {skin} cutoff {cutoff}");
            assert!(want.len() > 10_000, "{label}");
            assert_eq!(got.pairs(), want.pairs(), "{label}");
            assert_eq!(got.shifts(), want.shifts(), "{label}");
            assert_eq!(got.distances(), want.distances(), "{label}");
        }
    }
}

#[test]
fn two_threads_hold_the_pairs_once() {
    // Chunk buffers of a few chunks, not a second copy of the list: the search holds at most
    // 1.25 times what one thread holds (issue 12).
    let side = 34.0;
    let points = random_points(40_000, side, 9);
    let simbox = SimulationBox::cubic(side);
    for algorithm in [Algorithm::Octree, Algorithm::Grid] {
        let o = Options::new(2.5).algorithm(algorithm);
        let (mut one, mut two) = (NeighborSearch::new(), NeighborSearch::new());
        for _ in 0..3 {
            let (a, b) = (
                one.compute(&points, &simbox, &o.n_threads(1)).unwrap(),
                two.compute(&points, &simbox, &o.n_threads(2)).unwrap(),
            );
            assert_eq!(a.len(), b.len());
        }
        let (a, b) = (one.list(), two.list());
        assert!(a.len() > 1_000_000);
        let ratio = b.search_bytes() as f64 / a.search_bytes() as f64;
        assert!(ratio <= 1.25, "{algorithm:?}: 2 threads hold {} B, 1 thread {} B", b.search_bytes(), a.search_bytes());
        // Rows of (i, j) and a shift, grown by doubling on either thread count.
        for list in [a, b] {
            assert!(list.output_bytes() <= 2 * list.len() * 20, "{algorithm:?}: {} B", list.output_bytes());
        }
    }
}

#[test]
fn one_and_two_threads_give_the_same_list() {
    // Large enough that the leaf-pair search is split into parallel chunks.
    let points = random_points(40_000, 34.0, 5);
    let simbox = SimulationBox::new([[34.0, 0.0, 0.0], [3.0, 34.0, 0.0], [2.0, -4.0, 34.0]], [true; 3]);
    let mut lists = Vec::new();
    for algorithm in [Algorithm::Octree, Algorithm::Grid] {
        for n_threads in [1, 2, 0] {
            let o = Options::new(2.5).algorithm(algorithm).n_threads(n_threads).return_vectors(true);
            let list = neighbor_list(&points, &simbox, &o).unwrap();
            lists.push((algorithm, n_threads, list));
        }
    }
    let (_, _, first) = &lists[0];
    assert!(first.len() > 1_000_000);
    for (algorithm, n_threads, list) in &lists {
        assert_eq!(keys(list), keys(first), "{algorithm:?} {n_threads} threads");
    }
    // Same algorithm: the same order too, whatever the thread count.
    for w in lists.chunks(3) {
        for (_, _, l) in w {
            assert_eq!(l.pairs(), w[0].2.pairs());
            assert_eq!(l.vectors(), w[0].2.vectors());
        }
    }
    // The per-particle form agrees on the same system.
    let o = Options::new(2.5).algorithm(Algorithm::Octree).traversal(Traversal::PerParticle);
    assert_eq!(keys(&neighbor_list(&points, &simbox, &o).unwrap()), keys(first));
}

/// A call runs on a pool of its threads, the first running the call and the others taking its
/// phases' work: the same list from inside a rayon pool (of its size, then of another), on more
/// threads than cores, from several callers at once, and call after call of one search.
#[test]
fn calls_on_every_kind_of_pool_give_the_one_thread_list() {
    use rayon::prelude::*;
    let points = random_points(20_000, 27.0, 8);
    let simbox = SimulationBox::cubic(27.0);
    let options = |n_threads| Options::new(2.5).algorithm(Algorithm::Grid).n_threads(n_threads).return_vectors(true);
    let want = neighbor_list(&points, &simbox, &options(1)).unwrap();
    assert!(want.len() > 300_000, "{}", want.len());
    let same = |list: &octocell::NeighborList, how: &str| {
        assert_eq!(list.pairs(), want.pairs(), "{how}");
        assert_eq!(list.vectors(), want.vectors(), "{how}");
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for n_threads in [3, 2, 4 * cores] {
        let list = pool.install(|| neighbor_list(&points, &simbox, &options(n_threads)).unwrap());
        same(&list, &format!("{n_threads} threads from a pool of 3"));
    }
    let lists: Vec<_> = (0..4).into_par_iter().map(|_| neighbor_list(&points, &simbox, &options(2)).unwrap()).collect();
    lists.iter().for_each(|list| same(list, "4 calls at once"));
    let callers: Vec<_> = (0..3)
        .map(|_| {
            std::thread::spawn({
                let points = points.clone();
                move || neighbor_list(&points, &simbox, &options(2)).unwrap()
            })
        })
        .collect();
    callers.into_iter().for_each(|c| same(&c.join().unwrap(), "3 threads calling at once"));
    let mut search = NeighborSearch::new();
    same(search.compute(&points, &simbox, &options(2)).unwrap(), "a kept search");
    same(search.compute(&points, &simbox, &options(2)).unwrap(), "a kept search, again");
}

/// Leaves of a half, a third, a quarter of the cutoff (LAMMPS bins at half): the same pairs
/// for every form, in open, periodic and triclinic boxes, with fewer distance tests.
#[test]
fn leaf_divisions_give_the_same_pairs_with_fewer_tests() {
    let mut rng = StdRng::seed_from_u64(21);
    let mut rand = move || rng.random::<f64>();
    let boxes = [
        SimulationBox::open(),
        SimulationBox::cubic(6.0),
        SimulationBox::new([[6.0, 0.0, 0.0], [1.5, 5.5, 0.0], [-1.0, 0.8, 6.2]], [true, false, true]),
    ];
    for simbox in boxes {
        let points: Vec<[f64; 3]> = (0..400).map(|_| [0; 3].map(|_| 6.0 * rand())).collect();
        for cutoff in [0.9, 1.7] {
            let want = common::naive_pairs(&points, &simbox, cutoff, false);
            let mut tests = Vec::new();
            for divisions in 1..=4 {
                for (algorithm, traversal) in common::ALL_FORMS {
                    let o = Options::new(cutoff).algorithm(algorithm).traversal(traversal).leaf_divisions(divisions);
                    let list = neighbor_list(&points, &simbox, &o).unwrap();
                    assert_eq!(common::keys(&list), want, "{divisions} {algorithm:?} {traversal:?} {simbox:?}");
                    if (algorithm, traversal) == (Algorithm::Octree, Traversal::LeafPairs) {
                        tests.push(list.distance_tests());
                    }
                }
            }
            assert!(tests[1] < tests[0], "halving the leaves should test fewer pairs: {tests:?}");
        }
    }
    let err = neighbor_list(&[[0.0; 3]], &SimulationBox::open(), &Options::new(1.0).leaf_divisions(0));
    assert_eq!(err.unwrap_err(), Error::InvalidLeafDivisions(0));
}

/// The sorted and per-atom layouts hold the rows of the pair layout, in (i, j, S) order, with
/// their columns: half and full lists, a triclinic box with self-images, a Verlet skin kept
/// over moves, ghosts, and a list reused from one layout to the next.
#[test]
fn sorted_and_per_atom_layouts_are_the_pairs_in_order() {
    let n = 300;
    let mut points = random_points(n, 6.0, 21);
    let simbox = SimulationBox::new([[6.0, 0.0, 0.0], [1.0, 5.0, 0.0], [0.5, -0.3, 6.5]], [true, true, false]);
    let mut search = NeighborSearch::new();
    for step in 0..6 {
        for (full, skin, ghosts) in [(false, 0.0, 0), (true, 0.0, 0), (false, 0.3, 0), (true, 0.0, 40)] {
            let (simbox, cutoff) = if ghosts > 0 { (SimulationBox::open(), 1.5) } else { (simbox, 2.6) };
            let base =
                Options::new(cutoff).full(full).skin(skin).ghosts(ghosts).return_distances(true).return_vectors(true);
            let pairs = neighbor_list(&points, &simbox, &base).unwrap();
            let mut want: Vec<_> = (0..pairs.len())
                .map(|r| {
                    let [i, j] = pairs.pairs()[r];
                    (i, j, pairs.shifts().unwrap()[r], pairs.distances().unwrap()[r], pairs.vectors().unwrap()[r])
                })
                .collect();
            want.sort_by_key(|w| (w.0, w.1, w.2));
            for layout in [Layout::SortedPairs, Layout::PerAtom] {
                let list = search.compute(&points, &simbox, &base.layout(layout)).unwrap();
                assert_eq!((list.len(), list.layout()), (want.len(), layout));
                let rows: Vec<u32> = match list.offsets() {
                    Some(offsets) => {
                        assert!(list.pairs().is_empty() && offsets.len() == n + 1 && offsets[n] == want.len());
                        (0..n).flat_map(|i| (offsets[i]..offsets[i + 1]).map(move |_| i as u32)).collect()
                    }
                    None => list.pairs().iter().map(|p| p[0]).collect(),
                };
                for (r, w) in want.iter().enumerate() {
                    let j = list.neighbors().map_or_else(|| list.pairs()[r][1], |nb| nb[r]);
                    let got = (
                        rows[r],
                        j,
                        list.shifts().unwrap()[r],
                        list.distances().unwrap()[r],
                        list.vectors().unwrap()[r],
                    );
                    assert_eq!(got, *w, "step {step}, {layout:?}, full {full}, skin {skin}, ghosts {ghosts}, row {r}");
                }
            }
            // Sorted without shifts asked: the order is the same, the column absent.
            let list =
                search.compute(&points, &simbox, &base.layout(Layout::SortedPairs).return_shifts(false)).unwrap();
            assert!(list.shifts().is_none());
            assert!(list.pairs().iter().zip(&want).all(|(p, w)| (p[0], p[1]) == (w.0, w.1)));
        }
        for p in points.iter_mut() {
            p[0] += 0.02;
        }
    }
}

/// A list's rows as 64-bit indices and the other columns, from a list of either width: the
/// wide columns as they are, the 32-bit ones widened.
type WideRow = (u64, u64, Option<[i32; 3]>, Option<u64>);

fn wide_rows(list: &NeighborList) -> Vec<WideRow> {
    let n = list.len();
    let (i, j): (Vec<u64>, Vec<u64>) = match (list.offsets(), list.wide_pairs()) {
        (Some(offsets), _) => {
            let i = (0..offsets.len() - 1).flat_map(|i| (offsets[i]..offsets[i + 1]).map(move |_| i as u64)).collect();
            let j = match list.wide_neighbors() {
                Some(wide) => wide.to_vec(),
                None => list.neighbors().unwrap().iter().map(|&j| j as u64).collect(),
            };
            (i, j)
        }
        (None, Some(wide)) => wide.iter().map(|p| (p[0], p[1])).unzip(),
        (None, None) => list.pairs().iter().map(|p| (p[0] as u64, p[1] as u64)).unzip(),
    };
    assert_eq!((i.len(), j.len()), (n, n));
    (0..n).map(|r| (i[r], j[r], list.shifts().map(|s| s[r]), list.distances().map(|d| d[r].to_bits()))).collect()
}

/// `wide_indices`: the list the 32-bit search gives, row for row, with 64-bit indices, in
/// every form that writes rows: each algorithm and traversal, half and full, with and without
/// shifts and distances (the search's two ways of storing a block), the three layouts, a
/// Verlet list (built, then filtered), ghosts, one and two threads (chunks widened as they are
/// copied), one search switching width from call to call; and the pairs are the oracle's.
#[test]
fn wide_indices_are_the_32_bit_list_widened() {
    let check = |narrow: &NeighborList, wide: &NeighborList, what: &str| {
        assert_eq!(wide.len(), narrow.len(), "{what}");
        assert!(wide.pairs().is_empty() && wide.neighbors().is_none(), "{what}");
        assert!(narrow.wide_pairs().is_none() && narrow.wide_neighbors().is_none(), "{what}");
        assert_eq!(wide.offsets(), narrow.offsets(), "{what}");
        assert_eq!(wide_rows(wide), wide_rows(narrow), "{what}");
    };
    let (mut narrow_search, mut wide_search, mut switching) =
        (NeighborSearch::new(), NeighborSearch::new(), NeighborSearch::new());
    // A small triclinic system, periodic on two axes.
    let mut points = random_points(400, 7.0, 31);
    let simbox = SimulationBox::new([[7.0, 0.0, 0.0], [1.0, 6.5, 0.0], [0.5, -0.3, 7.0]], [true, true, false]);
    for (algorithm, traversal) in ALL {
        for (full, shifts, distances) in
            [(false, true, false), (true, true, false), (false, false, false), (true, true, true)]
        {
            for layout in [Layout::Pairs, Layout::SortedPairs, Layout::PerAtom] {
                for skin in [0.0, 0.4] {
                    let o = Options::new(2.1)
                        .algorithm(algorithm)
                        .traversal(traversal)
                        .full(full)
                        .return_shifts(shifts)
                        .return_distances(distances)
                        .layout(layout)
                        .skin(skin);
                    let what = format!(
                        "{algorithm:?} {traversal:?} full {full} shifts {shifts} d {distances} {layout:?} skin {skin}"
                    );
                    for step in 0..2 {
                        let narrow = narrow_search.compute(&points, &simbox, &o).unwrap();
                        let wide = wide_search.compute(&points, &simbox, &o.wide_indices(true)).unwrap();
                        check(narrow, wide, &format!("{what} step {step}"));
                        let again = switching.compute(&points, &simbox, &o.wide_indices(step == 0)).unwrap();
                        assert_eq!(wide_rows(again), wide_rows(narrow), "{what} step {step}, switching");
                        points[7][0] += 0.05;
                    }
                }
            }
        }
    }
    // The pairs are the oracle's.
    let o = Options::new(2.1).wide_indices(true);
    let wide = neighbor_list(&points, &simbox, &o).unwrap();
    let mut got: Vec<Key> = wide_rows(&wide).iter().map(|r| canonical(r.0 as u32, r.1 as u32, r.2.unwrap())).collect();
    got.sort();
    assert_eq!(got, naive_pairs(&points, &simbox, 2.1, false));
    // Ghosts (an open box), newton off and on.
    let ghosts = 100;
    for newton in [false, true] {
        let o = Options::new(1.8).ghosts(ghosts).newton(newton).full(true);
        let narrow = neighbor_list(&points, &SimulationBox::open(), &o).unwrap();
        let wide = neighbor_list(&points, &SimulationBox::open(), &o.wide_indices(true)).unwrap();
        check(&narrow, &wide, &format!("ghosts, newton {newton}"));
    }
    // Two threads: the chunks hold 32-bit rows, widened as they are copied into the list.
    let points = random_points(40_000, 34.0, 5);
    let simbox = SimulationBox::cubic(34.0);
    for (n_threads, skin) in [(1, 0.0), (2, 0.0), (2, 0.3)] {
        let o = Options::new(2.5).n_threads(n_threads).skin(skin);
        let narrow = neighbor_list(&points, &simbox, &o).unwrap();
        assert!(narrow.len() > 1_000_000);
        let mut search = NeighborSearch::new();
        for step in 0..2 {
            let wide = search.compute(&points, &simbox, &o.wide_indices(true)).unwrap();
            check(&narrow, wide, &format!("{n_threads} threads, skin {skin}, step {step}"));
        }
    }
    // A bound on the pairs fails the same way at either width, the list left empty.
    let mut search = NeighborSearch::new();
    let bounded = Options::new(2.5).max_pairs(1000).wide_indices(true);
    assert!(matches!(search.compute(&points, &simbox, &bounded), Err(Error::TooManyPairs { limit: 1000 })));
    assert!(search.list().is_empty() && search.list().wide_pairs().is_none_or(|w| w.is_empty()));
}
