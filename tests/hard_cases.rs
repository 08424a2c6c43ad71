//! Hard cases: pairs exactly at the cutoff, points on leaf boundaries and box faces, huge and
//! negative coordinates, huge boxes, cutoffs far above the box, near-singular cells,
//! coincident points, and the invariances under permutation and whole-cell translation. Each
//! is checked for every algorithm against the independent oracle of tests/common.

mod common;

use common::*;
use octocell::{
    neighbor_list, neighbor_list_with_cutoffs, Algorithm, Error, NeighborList, Options, PairCutoffs, SimulationBox,
    Traversal,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const ALL: [(Algorithm, Traversal); 6] = ALL_FORMS;

fn run(
    points: &[[f64; 3]],
    simbox: &SimulationBox,
    cutoff: f64,
    inclusive: bool,
    form: (Algorithm, Traversal),
) -> Result<NeighborList, Error> {
    let o = Options::new(cutoff)
        .algorithm(form.0)
        .traversal(form.1)
        .inclusive(inclusive)
        .return_distances(true)
        .return_vectors(true);
    neighbor_list(points, simbox, &o)
}

/// Every algorithm returns exactly the oracle's pairs, with consistent columns; so do cutoffs
/// per pair that all equal the cutoff (radii of half of it, and a one-type matrix).
fn agrees(points: &[[f64; 3]], simbox: &SimulationBox, cutoff: f64, inclusive: bool) -> usize {
    let want = naive_pairs(points, simbox, cutoff, inclusive);
    let radii = vec![cutoff / 2.0; points.len()];
    let types = vec![0; points.len()];
    let per_pair = [PairCutoffs::Radii(&radii), PairCutoffs::Types { types: &types, matrix: &[cutoff] }];
    for form in ALL {
        let list = run(points, simbox, cutoff, inclusive, form).unwrap_or_else(|e| panic!("{form:?}: {e}"));
        assert_eq!(keys(&list), want, "{form:?} inclusive {inclusive}");
        check_columns(&list, points, simbox, cutoff, inclusive, 1e-12);
        for cutoffs in per_pair {
            let o = Options::new(cutoff).algorithm(form.0).traversal(form.1).inclusive(inclusive);
            let list = neighbor_list_with_cutoffs(points, simbox, &o, cutoffs).unwrap();
            assert_eq!(keys(&list), want, "{form:?} inclusive {inclusive} {cutoffs:?}");
        }
    }
    want.len()
}

fn cubic_lattice(side: usize, spacing: f64) -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for a in 0..side {
        for b in 0..side {
            for c in 0..side {
                v.push([a as f64 * spacing, b as f64 * spacing, c as f64 * spacing]);
            }
        }
    }
    v
}

#[test]
fn pairs_exactly_at_the_cutoff_follow_the_convention() {
    let points = cubic_lattice(6, 1.0);
    let n = points.len();
    let simbox = SimulationBox::cubic(6.0);
    // Spacing 1: every nearest neighbour sits exactly at r = 1.
    assert_eq!(agrees(&points, &simbox, 1.0, false), 0);
    assert_eq!(agrees(&points, &simbox, 1.0, true), 3 * n);
    // Cutoff 2: 6 + 12 + 8 neighbours below, 6 more exactly at 2.
    assert_eq!(agrees(&points, &simbox, 2.0, false), 13 * n);
    assert_eq!(agrees(&points, &simbox, 2.0, true), 16 * n);
    // Open: the same lattice without images.
    agrees(&points, &SimulationBox::open(), 2.0, true);
}

#[test]
fn points_on_leaf_boundaries_and_box_faces() {
    let l = 10.0f64;
    let below = f64::from_bits(l.to_bits() - 1); // one ulp below L
    let mut points = vec![
        [0.0, 0.0, 0.0],
        [-0.0, -0.0, -0.0],
        [l, l, l],
        [below, below, below],
        [l, 0.0, below],
        [-0.0, l, 5.0],
        [2.5, 5.0, 7.5], // on leaf boundaries for cutoffs 2.5 and 1.25
        [5.0, 2.5, 7.5],
        [7.5, 7.5, 2.5],
    ];
    for k in 0..40 {
        points.push([k as f64 * 0.25, (k % 8) as f64 * 1.25, below - k as f64 * 2.5 % l]);
    }
    for periodic in [[true; 3], [false; 3], [true, false, true]] {
        let simbox = SimulationBox::new([[l, 0.0, 0.0], [0.0, l, 0.0], [0.0, 0.0, l]], periodic);
        for cutoff in [1.25, 2.5, 5.0, 3.3] {
            for inclusive in [false, true] {
                agrees(&points, &simbox, cutoff, inclusive);
            }
        }
    }
}

#[test]
fn coordinates_near_1e8_and_all_negative() {
    let mut rng = StdRng::seed_from_u64(3);
    let mut r = move || rng.random::<f64>();
    let far: Vec<[f64; 3]> = (0..300).map(|_| [1e8 + 20.0 * r(), 1e8 + 20.0 * r(), -1e8 + 20.0 * r()]).collect();
    assert!(agrees(&far, &SimulationBox::open(), 2.5, false) > 100);
    // A periodic box far from the points: wrapping removes ten million periods.
    agrees(&far, &SimulationBox::cubic(20.0), 2.5, false);
    let negative: Vec<[f64; 3]> = (0..300).map(|_| [-50.0 - 15.0 * r(), -15.0 * r(), -3.0 - 15.0 * r()]).collect();
    agrees(&negative, &SimulationBox::open(), 2.5, true);
    agrees(&negative, &SimulationBox::orthorhombic([15.0, 15.0, 15.0]), 2.5, true);
}

#[test]
fn a_small_cluster_in_a_periodic_box_of_side_1e7() {
    let mut rng = StdRng::seed_from_u64(4);
    let mut r = move || rng.random::<f64>();
    let l = 1e7;
    // The cluster straddles the periodic corner.
    let points: Vec<[f64; 3]> =
        (0..200).map(|_| [(10.0 * r() - 5.0).rem_euclid(l), 10.0 * r() - 5.0, 10.0 * r()]).collect();
    let simbox = SimulationBox::cubic(l);
    let want = naive_pairs(&points, &simbox, 2.0, false);
    assert!(!want.is_empty());
    for form in ALL {
        match run(&points, &simbox, 2.0, false, form) {
            Ok(list) => assert_eq!(keys(&list), want, "{form:?}"),
            Err(Error::GridTooLarge { .. }) => assert_eq!(form.0, Algorithm::Grid),
            Err(e) => panic!("{form:?}: {e}"),
        }
    }
    let octree = run(&points, &simbox, 2.0, false, ALL[1]).unwrap();
    assert!(octree.cell_bytes() < 1 << 20, "the octree holds {} B", octree.cell_bytes());
}

#[test]
fn cutoff_several_times_a_skewed_triclinic_cell() {
    let simbox = SimulationBox::new([[1.0, 0.0, 0.0], [0.9, 1.0, 0.0], [-0.6, 0.7, 1.1]], [true; 3]);
    let mut rng = StdRng::seed_from_u64(5);
    let mut r = move || rng.random::<f64>();
    let points: Vec<[f64; 3]> = (0..5).map(|_| [r(), r(), r()]).collect();
    let n = agrees(&points, &simbox, 3.5, false);
    assert!(n > 500, "{n} images");
}

#[test]
fn every_periodicity_in_a_rotated_triclinic_cell() {
    // A triclinic cell rotated so that no entry is zero.
    let (c, s) = (0.6f64, 0.8f64);
    let base = [[6.0, 0.0, 0.0], [1.5, 5.0, 0.0], [-1.0, 2.0, 5.5]];
    let rows = base
        .map(|v| [c * v[0] - s * v[1], s * c * v[0] + c * c * v[1] - s * v[2], s * s * v[0] + s * c * v[1] + c * v[2]]);
    let mut rng = StdRng::seed_from_u64(6);
    let mut r = move || rng.random::<f64>();
    let points: Vec<[f64; 3]> = (0..120)
        .map(|_| {
            let f = [1.4 * r() - 0.2, 1.4 * r() - 0.2, 1.4 * r() - 0.2];
            [0, 1, 2].map(|x| f[0] * rows[0][x] + f[1] * rows[1][x] + f[2] * rows[2][x])
        })
        .collect();
    for mask in 0..8 {
        let periodic = [mask & 1 != 0, mask & 2 != 0, mask & 4 != 0];
        for cutoff in [1.5, 3.2] {
            agrees(&points, &SimulationBox::new(rows, periodic), cutoff, false);
        }
    }
}

#[test]
fn coincident_points_give_the_zero_distance_pair() {
    let points = [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]];
    for simbox in [SimulationBox::open(), SimulationBox::cubic(50.0)] {
        for form in ALL {
            let list = run(&points, &simbox, 0.5, false, form).unwrap();
            assert_eq!(list.len(), 3, "{form:?}");
            assert!(list.distances().unwrap().iter().all(|&d| d == 0.0));
        }
        agrees(&points, &simbox, 0.5, true);
    }
}

#[test]
fn near_singular_cells_give_an_error_or_the_exact_answer() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut r = move || rng.random::<f64>();
    let points: Vec<[f64; 3]> = (0..40).map(|_| [4.0 * r(), 4.0 * r(), 4.0 * r()]).collect();
    for eps in [1e-13, 1e-11, 1e-9, 1e-6, 1e-3, 1e-2] {
        // The third row nearly in the plane of the first two: every face distance is tiny, so
        // a cutoff of 1 spans thousands of images. The library's brute force (itself checked
        // against the independent oracle above and in the property tests) is the reference:
        // the independent oracle's image bound is far too loose here.
        let simbox = SimulationBox::new([[4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [2.0, 2.0, 4.0 * eps]], [true; 3]);
        let brute = run(&points, &simbox, 0.3, false, (Algorithm::BruteForce, Traversal::LeafPairs));
        for form in ALL {
            match (run(&points, &simbox, 0.3, false, form), &brute) {
                (Ok(list), Ok(want)) => assert_eq!(keys(&list), keys(want), "{form:?} eps {eps}"),
                (Err(Error::SingularBox { .. } | Error::TooManyImages { .. }), _) => {
                    assert!(eps <= 1e-6, "eps {eps} refused by {form:?}")
                }
                (Ok(_), Err(e)) => panic!("{form:?} eps {eps}: accepted what the brute force refused: {e}"),
                (Err(e), _) => panic!("{form:?} eps {eps}: unexpected {e}"),
            }
        }
        if eps < 1e-10 {
            assert!(matches!(brute, Err(Error::SingularBox { .. })), "eps {eps}");
        }
    }
}

#[test]
fn permuting_the_points_permutes_the_pairs() {
    let mut rng = StdRng::seed_from_u64(8);
    let mut r = move || rng.random::<f64>();
    let points: Vec<[f64; 3]> = (0..500).map(|_| [9.0 * r(), 9.0 * r(), 9.0 * r()]).collect();
    let simbox = SimulationBox::new([[9.0, 0.0, 0.0], [2.0, 9.0, 0.0], [0.0, -3.0, 9.0]], [true, true, false]);
    let mut perm: Vec<usize> = (0..points.len()).collect();
    for k in (1..perm.len()).rev() {
        perm.swap(k, (r() * (k + 1) as f64) as usize);
    }
    let permuted: Vec<[f64; 3]> = perm.iter().map(|&p| points[p]).collect();
    for form in ALL {
        let base = keys(&run(&points, &simbox, 1.7, false, form).unwrap());
        let list = run(&permuted, &simbox, 1.7, false, form).unwrap();
        let mut back: Vec<Key> = list
            .pairs()
            .iter()
            .zip(list.shifts().unwrap())
            .map(|(p, s)| canonical(perm[p[0] as usize] as u32, perm[p[1] as usize] as u32, *s))
            .collect();
        back.sort();
        assert_eq!(back, base, "{form:?}");
    }
}

#[test]
fn translating_a_point_by_cell_vectors_changes_only_its_shifts() {
    let mut rng = StdRng::seed_from_u64(9);
    let mut r = move || rng.random::<f64>();
    let rows = [[7.0, 0.0, 0.0], [1.0, 6.0, 0.0], [-1.5, 0.5, 8.0]];
    let simbox = SimulationBox::new(rows, [true; 3]);
    let points: Vec<[f64; 3]> = (0..300).map(|_| [7.0 * r(), 6.0 * r(), 8.0 * r()]).collect();
    let moved_index = 17;
    let n = [2i32, -3, 1];
    let mut moved = points.clone();
    for k in 0..3 {
        for c in 0..3 {
            moved[moved_index][c] += n[k] as f64 * rows[k][c];
        }
    }
    for form in ALL {
        let base = run(&points, &simbox, 2.2, false, form).unwrap();
        let list = run(&moved, &simbox, 2.2, false, form).unwrap();
        // Undo the translation in the shifts: x_i moved by n . box means S_ij = S + n.
        let mut fixed: Vec<Key> = list
            .pairs()
            .iter()
            .zip(list.shifts().unwrap())
            .map(|(p, s)| {
                let mut s = *s;
                for k in 0..3 {
                    if p[0] as usize == moved_index {
                        s[k] -= n[k];
                    }
                    if p[1] as usize == moved_index {
                        s[k] += n[k];
                    }
                }
                canonical(p[0], p[1], s)
            })
            .collect();
        fixed.sort();
        assert_eq!(fixed, keys(&base), "{form:?}");
        check_columns(&list, &moved, &simbox, 2.2, false, 1e-12);
    }
}
