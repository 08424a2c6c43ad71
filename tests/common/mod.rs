//! Shared helpers of the integration tests: an independent oracle and canonical pair sets.
#![allow(dead_code)]

use octocell::{Algorithm, NeighborList, SimulationBox, Traversal};

/// Every algorithm and traversal; the brute force last.
pub const ALL_FORMS: [(Algorithm, Traversal); 6] = [
    (Algorithm::Auto, Traversal::LeafPairs),
    (Algorithm::Octree, Traversal::LeafPairs),
    (Algorithm::Octree, Traversal::PerParticle),
    (Algorithm::Grid, Traversal::LeafPairs),
    (Algorithm::Grid, Traversal::PerParticle),
    (Algorithm::BruteForce, Traversal::LeafPairs),
];

/// A pair as (i, j, S) oriented canonically: the smaller of (i, j, S) and (j, i, -S).
pub type Key = (u32, u32, [i32; 3]);

pub fn canonical(i: u32, j: u32, s: [i32; 3]) -> Key {
    let a = (i, j, s);
    let b = (j, i, [-s[0], -s[1], -s[2]]);
    if a <= b {
        a
    } else {
        b
    }
}

/// The half list's pairs, canonical and sorted (duplicates kept, so that they are caught).
pub fn keys(list: &NeighborList) -> Vec<Key> {
    let shifts = list.shifts().expect("shifts requested");
    let mut k: Vec<Key> = list.pairs().iter().zip(shifts).map(|(p, s)| canonical(p[0], p[1], *s)).collect();
    k.sort();
    k
}

/// Every oriented pair of a list, sorted, with its distance: for comparing full lists.
pub fn oriented(list: &NeighborList) -> Vec<(u32, u32, [i32; 3])> {
    let shifts = list.shifts().expect("shifts requested");
    let mut k: Vec<_> = list.pairs().iter().zip(shifts).map(|(p, s)| (p[0], p[1], *s)).collect();
    k.sort();
    k
}

/// An oracle that shares no code with the library: every i <= j and every shift in a range
/// wide enough for the unwrapped input, testing x_j - x_i + S . box directly.
pub fn naive_pairs(points: &[[f64; 3]], simbox: &SimulationBox, cutoff: f64, inclusive: bool) -> Vec<Key> {
    let c2 = cutoff * cutoff;
    naive_pairs_by(points, simbox, cutoff, |_, _, d2| d2 < c2 || inclusive && d2 <= c2)
}

/// The oracle with a test per pair: `keep(i, j, d2)` for every i <= j and shift within
/// `reach`, the largest cutoff of any pair.
pub fn naive_pairs_by(
    points: &[[f64; 3]],
    simbox: &SimulationBox,
    cutoff: f64,
    keep: impl Fn(usize, usize, f64) -> bool,
) -> Vec<Key> {
    let rows = simbox.rows();
    let periodic = simbox.periodic();
    // |S . box| <= |x_j - x_i| + cutoff <= diameter + cutoff, and |S . box| >= |S_k| h_k with
    // h_k the height of row k over the other periodic rows (from Gram determinants).
    let mut range = [0i32; 3];
    let periodic_rows: Vec<usize> = (0..3).filter(|&k| periodic[k]).collect();
    let gram_det = |set: &[usize]| -> f64 {
        let n = set.len();
        let mut g = nalgebra::DMatrix::<f64>::zeros(n, n);
        for (a, &p) in set.iter().enumerate() {
            for (b, &q) in set.iter().enumerate() {
                g[(a, b)] = (0..3).map(|c| rows[p][c] * rows[q][c]).sum();
            }
        }
        if n == 0 {
            1.0
        } else {
            g.determinant()
        }
    };
    let mut lo = [f64::MAX; 3];
    let mut hi = [f64::MIN; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let diameter = if points.is_empty() { 0.0 } else { (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt() };
    for &k in &periodic_rows {
        let others: Vec<usize> = periodic_rows.iter().copied().filter(|&q| q != k).collect();
        let h = (gram_det(&periodic_rows) / gram_det(&others)).sqrt();
        range[k] = ((diameter + cutoff) / h).ceil() as i32 + 1;
    }
    let mut out = Vec::new();
    for sx in -range[0]..=range[0] {
        for sy in -range[1]..=range[1] {
            for sz in -range[2]..=range[2] {
                let s = [sx, sy, sz];
                let mut v = [0.0; 3];
                for k in 0..3 {
                    for c in 0..3 {
                        v[c] += s[k] as f64 * rows[k][c];
                    }
                }
                for i in 0..points.len() {
                    for j in i..points.len() {
                        if i == j && s <= [0, 0, 0] {
                            continue;
                        }
                        let r = [
                            points[j][0] - points[i][0] + v[0],
                            points[j][1] - points[i][1] + v[1],
                            points[j][2] - points[i][2] + v[2],
                        ];
                        let d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                        if keep(i, j, d2) {
                            out.push(canonical(i as u32, j as u32, s));
                        }
                    }
                }
            }
        }
    }
    out.sort();
    out
}

/// Checks every column of a list against the input: r_ij = x_j - x_i + S . box to `tol`
/// relative, |r_ij| matching, and the cutoff respected.
pub fn check_columns(
    list: &NeighborList,
    points: &[[f64; 3]],
    simbox: &SimulationBox,
    cutoff: f64,
    inclusive: bool,
    tol: f64,
) {
    let rows = simbox.rows();
    let shifts = list.shifts().expect("shifts");
    let vectors = list.vectors().expect("vectors");
    let distances = list.distances().expect("distances");
    let scale = points.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()))
        + rows.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())) * 4.0;
    for (n, p) in list.pairs().iter().enumerate() {
        let (i, j) = (p[0] as usize, p[1] as usize);
        let s = shifts[n];
        for c in 0..3 {
            let mut want = points[j][c] - points[i][c];
            for k in 0..3 {
                want += s[k] as f64 * rows[k][c];
            }
            let got = vectors[n][c];
            assert!((got - want).abs() <= tol * scale, "pair {n} ({i},{j},{s:?}) axis {c}: {got} vs {want}");
        }
        let r = vectors[n];
        let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        assert_eq!(distances[n], d, "distance of pair {n}");
        assert!(d < cutoff || inclusive && d <= cutoff * (1.0 + 1e-15), "pair {n} at {d} beyond the cutoff {cutoff}");
    }
}
