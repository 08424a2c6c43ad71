//! Verlet lists along trajectories: every call must return exactly the brute-force pairs at the
//! positions it was given, whatever the skin, while rebuilding only when needed.

mod common;

use common::{canonical, check_columns, keys, naive_pairs, Key, ALL_FORMS};
use octocell::{Error, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::ops::ControlFlow;

fn triclinic(side: f64, periodic: [bool; 3]) -> SimulationBox {
    SimulationBox::new([[side, 0.0, 0.0], [0.2 * side, side, 0.0], [-0.1 * side, 0.15 * side, side]], periodic)
}

/// Points moving in straight lines (never wrapped back), checked at every step.
#[test]
fn ballistic_trajectories_match_brute_force_at_every_step() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut rand = move || rng.random::<f64>();
    let periodicities = [[true; 3], [true, false, true], [false; 3]];
    for (p, &periodic) in periodicities.iter().enumerate() {
        let simbox = triclinic(6.0, periodic);
        for (f, &(algorithm, traversal)) in ALL_FORMS.iter().enumerate() {
            for (s, &skin) in [0.0, 0.1, 0.4, 1.0].iter().enumerate() {
                let cutoff = 1.3;
                let n = 150;
                let mut points: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 6.0 * rand())).collect();
                let velocity: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 0.06 * (rand() - 0.5))).collect();
                let full = (p + f + s) % 2 == 1;
                let options = Options::new(cutoff)
                    .algorithm(algorithm)
                    .traversal(traversal)
                    .skin(skin)
                    .full(full)
                    .return_distances(true)
                    .return_vectors(true);
                let mut search = NeighborSearch::new();
                let steps = 40;
                for step in 0..steps {
                    let list = search.compute(&points, &simbox, &options).unwrap();
                    let want = naive_pairs(&points, &simbox, cutoff, false);
                    let mut got = keys(list);
                    if full {
                        assert_eq!(got.len(), 2 * want.len());
                        got.dedup();
                    }
                    assert_eq!(got, want, "{periodic:?} {algorithm:?} {traversal:?} skin {skin} step {step}");
                    check_columns(list, &points, &simbox, cutoff, false, 1e-13);
                    for (x, v) in points.iter_mut().zip(&velocity) {
                        for c in 0..3 {
                            x[c] += v[c];
                        }
                    }
                }
                let builds = search.builds();
                if skin == 0.0 {
                    assert_eq!(builds, steps);
                } else {
                    assert!(builds < steps, "skin {skin}: {builds} builds in {steps} steps");
                }
                if skin == 1.0 {
                    // Largest speed 0.052 per step: two points close at most 0.104 per step.
                    assert!(builds <= 5, "skin 1: {builds} builds");
                }
            }
        }
    }
}

/// A real trajectory: Lennard-Jones atoms integrated with velocity Verlet, the forces computed
/// from the Verlet list itself; the list is compared with brute force at every step.
#[test]
fn lennard_jones_trajectory_matches_brute_force_at_every_step() {
    let (cells, a) = (4, 1.7);
    let side = cells as f64 * a;
    let simbox = SimulationBox::cubic(side);
    let mut rng = StdRng::seed_from_u64(11);
    let mut rand = move || rng.random::<f64>();
    let mut x = Vec::new();
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                for b in [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]] {
                    x.push([(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a]);
                }
            }
        }
    }
    let n = x.len();
    let mut v: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 2.0 * (rand() - 0.5))).collect();
    let (cutoff, skin, dt) = (2.5, 0.3, 0.004);
    let options = Options::new(cutoff).skin(skin);
    let mut search = NeighborSearch::new();
    let forces = |x: &[[f64; 3]], search: &mut NeighborSearch| {
        let mut f = vec![[0.0; 3]; x.len()];
        let _ = search
            .for_each_pair(x, &simbox, &options, |p| {
                let inv2 = 1.0 / p.distance2;
                let inv6 = inv2 * inv2 * inv2;
                let scale = 24.0 * inv6 * (2.0 * inv6 - 1.0) * inv2;
                for c in 0..3 {
                    f[p.i][c] -= scale * p.vector[c];
                    f[p.j][c] += scale * p.vector[c];
                }
                ControlFlow::Continue(())
            })
            .unwrap();
        f
    };
    let mut f = forces(&x, &mut search);
    let steps = 150;
    for step in 0..steps {
        for i in 0..n {
            for c in 0..3 {
                v[i][c] += 0.5 * dt * f[i][c];
                x[i][c] += dt * v[i][c];
            }
        }
        let list = search.compute(&x, &simbox, &options).unwrap();
        assert_eq!(keys(list), naive_pairs(&x, &simbox, cutoff, false), "step {step}");
        f = forces(&x, &mut search);
        for i in 0..n {
            for c in 0..3 {
                v[i][c] += 0.5 * dt * f[i][c];
            }
        }
    }
    let builds = search.builds();
    assert!((2..steps / 3).contains(&builds), "{builds} builds in {steps} steps of a liquid");
}

#[test]
fn a_changed_box_or_a_wrapped_point_forces_a_build() {
    let mut rng = StdRng::seed_from_u64(3);
    let mut rand = move || rng.random::<f64>();
    let points: Vec<[f64; 3]> = (0..200).map(|_| [0; 3].map(|_| 5.0 * rand())).collect();
    let options = Options::new(1.0).skin(0.5);
    let mut search = NeighborSearch::new();
    let cube = SimulationBox::cubic(5.0);
    search.compute(&points, &cube, &options).unwrap();
    assert!(!search.compute(&points, &cube, &options).unwrap().rebuilt());
    // A box 1% smaller: the same positions give other pairs.
    let smaller = SimulationBox::cubic(4.95);
    let list = search.compute(&points, &smaller, &options).unwrap();
    assert!(list.rebuilt());
    assert_eq!(keys(list), naive_pairs(&points, &smaller, 1.0, false));
    // Wrapping a point by a box vector moves it by a whole period.
    let mut wrapped = points.clone();
    wrapped[17][0] += 4.95;
    let list = search.compute(&wrapped, &smaller, &options).unwrap();
    assert!(list.rebuilt());
    assert_eq!(keys(list), naive_pairs(&wrapped, &smaller, 1.0, false));
    // Changing only the output columns, `full` or `inclusive` reuses the candidates.
    let other = options.full(true).inclusive(true).return_distances(true);
    let list = search.compute(&wrapped, &smaller, &other).unwrap();
    assert!(!list.rebuilt());
    assert_eq!(list.len(), 2 * naive_pairs(&wrapped, &smaller, 1.0, true).len());
    assert_eq!(search.builds(), 3);
}

#[test]
fn bad_input_on_a_reused_list_is_refused_and_keeps_the_list() {
    let points = vec![[0.0; 3], [0.5, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let options = Options::new(1.0).skin(0.2);
    let mut search = NeighborSearch::new();
    let open = SimulationBox::open();
    assert_eq!(search.compute(&points, &open, &options).unwrap().len(), 1);
    let mut bad = points.clone();
    bad[2][1] = f64::NAN;
    let err = search.compute(&bad, &open, &options).unwrap_err();
    assert!(matches!(err, Error::NonFinitePosition { index: 2, axis: 1, .. }), "{err}");
    for skin in [-0.1, f64::NAN, f64::INFINITY] {
        let err = search.compute(&points, &open, &options.skin(skin)).unwrap_err();
        assert!(matches!(err, Error::InvalidSkin(_)), "{err}");
        assert!(err.to_string().contains("skin"));
    }
    // A negative cutoff is refused even when cutoff + skin would be positive.
    let err = search.compute(&points, &open, &options.cutoff(-0.1).skin(1.0)).unwrap_err();
    assert_eq!(err, Error::InvalidCutoff(-0.1));
    let list = search.list();
    assert_eq!(list.pairs().len(), 1);
    let [i, j] = list.pairs()[0];
    let want: Key = (0, 1, [0; 3]);
    assert_eq!(canonical(i, j, [0; 3]), want);
    // And the next good call is still exact.
    let moved = vec![[0.0; 3], [0.5, 0.0, 0.0], [1.4, 0.0, 0.0]];
    let list = search.compute(&moved, &open, &options).unwrap();
    assert_eq!(keys(list), naive_pairs(&moved, &open, 1.0, false));
}
