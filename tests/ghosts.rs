//! Ghost atoms: against an independent oracle of the ghost rule, and the union property of a
//! system split into 2 and 4 spatial domains with ghost layers, as an MPI code would split it.

mod common;

use common::{canonical, naive_pairs, Key, ALL_FORMS};
use octocell::{Error, NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The ghost rule written out again from its documentation: no ghost-ghost pair, owned-ghost
/// pairs as (owned, ghost), with newton only those whose vector owned -> ghost is
/// lexicographically positive in (z, y, x).
fn oracle(points: &[[f64; 3]], ghosts: usize, newton: bool, cutoff: f64) -> Vec<(u32, u32)> {
    let n_local = points.len() - ghosts;
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            if i >= n_local && j >= n_local {
                continue;
            }
            let (a, b) = if i < n_local { (i, j) } else { (j, i) };
            let r = [0, 1, 2].map(|c| points[b][c] - points[a][c]);
            if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] >= cutoff * cutoff {
                continue;
            }
            if newton && b >= n_local {
                let above = r[2] > 0.0 || r[2] == 0.0 && (r[1] > 0.0 || r[1] == 0.0 && r[0] > 0.0);
                if !above {
                    continue;
                }
            }
            out.push((a as u32, b as u32));
        }
    }
    out.sort();
    out
}

/// Every form, newton off and on, half and full, with and without a skin, along a trajectory.
#[test]
fn ghost_pairs_match_the_oracle_for_every_form() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut rand = move || rng.random::<f64>();
    let n = 300;
    let cutoff = 1.2;
    for &(algorithm, traversal) in &ALL_FORMS {
        for ghosts in [0, 1, 120, 299, 300] {
            for (newton, full, skin) in [(false, false, 0.0), (true, false, 0.0), (true, true, 0.3), (false, true, 0.3)]
            {
                let mut points: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 7.0 * rand())).collect();
                let velocity: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 0.04 * (rand() - 0.5))).collect();
                let options = Options::new(cutoff)
                    .algorithm(algorithm)
                    .traversal(traversal)
                    .ghosts(ghosts)
                    .newton(newton)
                    .full(full)
                    .skin(skin);
                let mut search = NeighborSearch::new();
                for step in 0..12 {
                    let list = search.compute(&points, &SimulationBox::open(), &options).unwrap();
                    let want = oracle(&points, ghosts, newton, cutoff);
                    // Owned-owned pairs of a half list may come in either orientation.
                    let n_local = (n - ghosts) as u32;
                    let orient = |(a, b): (u32, u32)| if b < n_local && a > b { (b, a) } else { (a, b) };
                    let mut got: Vec<(u32, u32)> =
                        list.pairs().iter().map(|p| if full { (p[0], p[1]) } else { orient((p[0], p[1])) }).collect();
                    got.sort();
                    let what =
                        format!("{algorithm:?} {traversal:?} ghosts {ghosts} newton {newton} skin {skin} step {step}");
                    if full {
                        // Both orientations of every pair of the half list.
                        let mut both: Vec<(u32, u32)> = want.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
                        both.sort();
                        assert_eq!(got, both, "{what}");
                    } else {
                        assert_eq!(got, want, "{what}");
                    }
                    let mut visited = Vec::new();
                    let _ = NeighborSearch::new()
                        .for_each_pair(&points, &SimulationBox::open(), &options.full(false), |p| {
                            visited.push(orient((p.i as u32, p.j as u32)));
                            std::ops::ControlFlow::Continue(())
                        })
                        .unwrap();
                    visited.sort();
                    assert_eq!(visited, want, "{what}: for_each_pair");
                    for (x, v) in points.iter_mut().zip(&velocity) {
                        (0..3).for_each(|c| x[c] += v[c]);
                    }
                }
                if skin > 0.0 {
                    assert!(search.builds() < 12, "the skin was used: {} builds", search.builds());
                }
            }
        }
    }
}

/// One spatial domain of a decomposed periodic system: its owned points and its ghosts, each
/// local point named by (global index, image shift).
struct Domain {
    local: Vec<(usize, [i32; 3])>,
    owned: usize,
}

impl Domain {
    fn positions(&self, points: &[[f64; 3]], rows: &[[f64; 3]; 3]) -> Vec<[f64; 3]> {
        self.local
            .iter()
            .map(|&(g, s)| [0, 1, 2].map(|c| points[g][c] + (0..3).map(|k| s[k] as f64 * rows[k][c]).sum::<f64>()))
            .collect()
    }
}

/// Splits `fractional` positions into `split[k]` slabs per axis; ghosts are every image
/// (x_j + S . box, S in {-1, 0, 1}^3) within `margin[k]` (fractional) of the domain, except
/// the domain's own points unshifted.
fn decompose(fractional: &[[f64; 3]], split: [usize; 3], margin: [f64; 3]) -> Vec<Domain> {
    let cell = |s: &[f64; 3]| [0, 1, 2].map(|k| ((s[k] * split[k] as f64) as usize).min(split[k] - 1));
    let mut domains = Vec::new();
    for a in 0..split[0] {
        for b in 0..split[1] {
            for c in 0..split[2] {
                let me = [a, b, c];
                let mut local: Vec<(usize, [i32; 3])> =
                    (0..fractional.len()).filter(|&g| cell(&fractional[g]) == me).map(|g| (g, [0; 3])).collect();
                let owned = local.len();
                for (g, s) in fractional.iter().enumerate() {
                    for shift in (0..27).map(|m| [m % 3 - 1, m / 3 % 3 - 1, m / 9 - 1]) {
                        if shift == [0; 3] && cell(s) == me {
                            continue;
                        }
                        let inside = (0..3).all(|k| {
                            let (lo, hi) = (me[k] as f64 / split[k] as f64, (me[k] + 1) as f64 / split[k] as f64);
                            let v = s[k] + shift[k] as f64;
                            v >= lo - margin[k] && v < hi + margin[k]
                        });
                        if inside {
                            local.push((g, shift));
                        }
                    }
                }
                domains.push(Domain { local, owned });
            }
        }
    }
    domains
}

/// The pairs of one domain's list in global terms (i, j, S).
fn global_pairs(domain: &Domain, pairs: &[[u32; 2]]) -> Vec<Key> {
    pairs
        .iter()
        .map(|p| {
            let (gi, si) = domain.local[p[0] as usize];
            let (gj, sj) = domain.local[p[1] as usize];
            canonical(gi as u32, gj as u32, [0, 1, 2].map(|k| sj[k] - si[k]))
        })
        .collect()
}

/// A triclinic periodic system split into 2 and 4 domains with ghost layers, moving: with
/// newton on, the union of the domains' lists is the serial list, each pair once, at every
/// step, although each domain has its own skin and rebuilds at its own steps; with newton off
/// every pair that crosses a domain boundary (or joins a point to an image) comes twice.
#[test]
fn domains_with_ghost_layers_give_the_serial_list_once_with_newton() {
    let rows = [[8.0, 0.0, 0.0], [1.5, 7.5, 0.0], [-0.8, 1.0, 7.0]];
    let simbox = SimulationBox::new(rows, [true; 3]);
    let cutoff = 1.4;
    let max_skin = 0.5;
    let volume = 8.0 * 7.5 * 7.0;
    // Heights of the cell over each face: volume / |a_l x a_m|.
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let heights = [
        volume / norm(cross(rows[1], rows[2])),
        volume / norm(cross(rows[2], rows[0])),
        volume / norm(cross(rows[0], rows[1])),
    ];
    let margin = heights.map(|h| (cutoff + max_skin) / h * 1.001);
    let mut rng = StdRng::seed_from_u64(5);
    let mut rand = move || rng.random::<f64>();
    let n = 700;
    let fractional: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| rand())).collect();
    let to_cartesian = |s: &[f64; 3]| [0, 1, 2].map(|c| (0..3).map(|k| s[k] * rows[k][c]).sum::<f64>());
    let points: Vec<[f64; 3]> = fractional.iter().map(to_cartesian).collect();
    // Small enough that no point travels further than the ghost margin's skin allowance.
    let velocity: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 0.012 * (rand() - 0.5))).collect();
    // The serial list at each step, from the independent oracle.
    let steps = 10;
    let mut trajectory = vec![points.clone()];
    for _ in 1..steps {
        let mut next = trajectory.last().unwrap().clone();
        for (x, v) in next.iter_mut().zip(&velocity) {
            (0..3).for_each(|c| x[c] += v[c]);
        }
        trajectory.push(next);
    }
    let serial: Vec<Vec<Key>> = trajectory.iter().map(|p| naive_pairs(p, &simbox, cutoff, false)).collect();
    for split in [[2, 1, 1], [2, 2, 1]] {
        let domains = decompose(&fractional, split, margin);
        let mut owner = vec![0; n];
        for (d, domain) in domains.iter().enumerate() {
            domain.local[..domain.owned].iter().for_each(|&(g, _)| owner[g] = d);
        }
        for &(algorithm, traversal) in &ALL_FORMS {
            let skins = [0.05, 0.5, 0.2, 0.0];
            let mut on: Vec<NeighborSearch> = domains.iter().map(|_| NeighborSearch::new()).collect();
            let mut off: Vec<NeighborSearch> = domains.iter().map(|_| NeighborSearch::new()).collect();
            for (step, (moving, serial)) in trajectory.iter().zip(&serial).enumerate() {
                let mut union_on = Vec::new();
                let mut union_off = Vec::new();
                for (d, domain) in domains.iter().enumerate() {
                    let local = domain.positions(moving, &rows);
                    let ghosts = local.len() - domain.owned;
                    let options =
                        Options::new(cutoff).algorithm(algorithm).traversal(traversal).ghosts(ghosts).skin(skins[d]);
                    let with = options.newton(true);
                    let list = on[d].compute(&local, &SimulationBox::open(), &with).unwrap();
                    union_on.extend(global_pairs(domain, list.pairs()));
                    let list = off[d].compute(&local, &SimulationBox::open(), &options).unwrap();
                    union_off.extend(global_pairs(domain, list.pairs()));
                }
                union_on.sort();
                assert_eq!(&union_on, serial, "{split:?} {algorithm:?} {traversal:?} step {step}: newton on");
                // Newton off: the serial list plus a second copy of each pair across a boundary.
                let mut want_off = serial.clone();
                want_off
                    .extend(serial.iter().filter(|&&(i, j, s)| owner[i as usize] != owner[j as usize] || s != [0; 3]));
                want_off.sort();
                union_off.sort();
                assert_eq!(union_off, want_off, "{split:?} {algorithm:?} {traversal:?} step {step}: newton off");
            }
            let builds: Vec<u64> = on.iter().map(NeighborSearch::builds).collect();
            assert!(builds.windows(2).any(|w| w[0] != w[1]), "domains rebuilt at their own steps: {builds:?}");
        }
    }
}

#[test]
fn bad_ghost_input_is_refused_and_keeps_the_list() {
    let points = [[0.0; 3], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let mut search = NeighborSearch::new();
    let good = Options::new(0.7).ghosts(1);
    assert_eq!(search.compute(&points, &SimulationBox::open(), &good).unwrap().len(), 2);
    let too_many = good.ghosts(4);
    let err = search.compute(&points, &SimulationBox::open(), &too_many).unwrap_err();
    assert_eq!(err, Error::TooManyGhosts { ghosts: 4, points: 3 });
    assert_eq!(err.to_string(), "4 ghosts asked for among only 3 points");
    let err = search.compute(&points, &SimulationBox::cubic(10.0), &good).unwrap_err();
    assert_eq!(err, Error::GhostsInPeriodicBox);
    let verlet = too_many.skin(0.2);
    assert!(search.compute(&points, &SimulationBox::open(), &verlet).is_err());
    assert_eq!(search.list().len(), 2, "the list of the last good call is kept");
    let mut visited = 0;
    let r = search.for_each_pair(&points, &SimulationBox::cubic(10.0), &good, |_| {
        visited += 1;
        std::ops::ControlFlow::Continue(())
    });
    assert_eq!((r.unwrap_err(), visited), (Error::GhostsInPeriodicBox, 0));
}

/// Enough points for the parallel paths (binning and leaf chunks): 2 threads give the oracle's
/// pairs too, with and without a skin.
#[test]
fn ghosts_on_two_threads_match_the_oracle() {
    let mut rng = StdRng::seed_from_u64(17);
    let mut rand = move || rng.random::<f64>();
    let n = 20_000;
    let points: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| 40.0 * rand())).collect();
    for (newton, skin) in [(false, 0.0), (true, 0.4)] {
        let want = oracle(&points, 8_000, newton, 1.5);
        let options = Options::new(1.5).ghosts(8_000).newton(newton).skin(skin).n_threads(2);
        for algorithm in [octocell::Algorithm::Octree, octocell::Algorithm::Grid] {
            let mut search = NeighborSearch::new();
            for _ in 0..2 {
                let list = search.compute(&points, &SimulationBox::open(), &options.algorithm(algorithm)).unwrap();
                let n_local = (n - 8_000) as u32;
                let mut got: Vec<(u32, u32)> = list
                    .pairs()
                    .iter()
                    .map(|p| if p[1] < n_local && p[0] > p[1] { (p[1], p[0]) } else { (p[0], p[1]) })
                    .collect();
                got.sort();
                assert_eq!(got, want, "{algorithm:?} newton {newton} skin {skin}");
            }
        }
    }
}
