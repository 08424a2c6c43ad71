//! What callers really pass, at the edges of the number range and of memory: every case is
//! either exact (checked against a brute force written here) or a specific error, and an error
//! never costs the next call anything.

use octocell::{neighbor_list, Algorithm, Error, NeighborSearch, Options, SimulationBox, MAX_CUTOFF, MIN_CUTOFF};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Pairs (i < j) of an open system within `cutoff`, with the distance computed in scaled
/// coordinates (exact at any scale): the oracle.
fn open_pairs(points: &[[f64; 3]], cutoff: f64, scale: f64) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            let r: Vec<f64> = (0..3).map(|k| (points[j][k] - points[i][k]) / scale).collect();
            let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() * scale;
            if d < cutoff {
                out.push((i as u32, j as u32, d));
            }
        }
    }
    out
}

fn sorted_pairs(points: &[[f64; 3]], options: &Options) -> Vec<(u32, u32, f64)> {
    let options = (*options).return_distances(true);
    let list = neighbor_list(points, &SimulationBox::open(), &options).unwrap();
    let mut got: Vec<_> =
        list.pairs().iter().zip(list.distances().unwrap()).map(|(&[i, j], &d)| (i.min(j), i.max(j), d)).collect();
    got.sort_by_key(|a| (a.0, a.1));
    got
}

/// Random points in a cube of side 4 around the origin, times `scale`.
fn cloud(n: usize, scale: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n).map(|_| [0; 3].map(|_| (rng.random::<f64>() * 4.0 - 2.0) * scale)).collect()
}

#[test]
fn cutoffs_whose_square_is_not_a_normal_double_are_refused() {
    let points = [[0.0; 3], [0.0; 3]];
    for cutoff in [1e-300, 1e-160, MIN_CUTOFF.next_down(), 1e155, 1e300, MAX_CUTOFF.next_up()] {
        let err = neighbor_list(&points, &SimulationBox::open(), &Options::new(cutoff)).unwrap_err();
        assert_eq!(err, Error::CutoffOutOfRange(cutoff));
        assert!(err.to_string().contains("normal double"), "{err}");
    }
    // At the ends of the range the identical pair is found.
    for cutoff in [MIN_CUTOFF, MAX_CUTOFF] {
        assert_eq!(neighbor_list(&points, &SimulationBox::open(), &Options::new(cutoff)).unwrap().len(), 1);
    }
}

#[test]
fn distances_at_extreme_scales_are_exact() {
    // Coordinates and cutoffs of 1e-150, 1e-300 (squares underflow to subnormals or 0) and
    // 1e150 (squares near the top of the range): the same pairs as at scale 1, the distances
    // exact to rounding.
    for (scale, cutoff_scale) in [(1e-150, 1e-150), (1e-300, 1e-153), (1e150, 1e150), (1.0f64, 1.0f64)] {
        let points = cloud(200, scale, 7);
        let cutoff = (0.8 * cutoff_scale).max(MIN_CUTOFF);
        let want = open_pairs(&points, cutoff, scale);
        for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::BruteForce] {
            let got = sorted_pairs(&points, &Options::new(cutoff).algorithm(algorithm));
            assert_eq!(got.len(), want.len(), "scale {scale:e} {algorithm:?}");
            for (g, w) in got.iter().zip(&want) {
                assert_eq!((g.0, g.1), (w.0, w.1), "scale {scale:e}");
                assert!((g.2 - w.2).abs() <= 1e-14 * w.2, "scale {scale:e}: {} against {}", g.2, w.2);
            }
        }
    }
}

#[test]
fn huge_boxes_are_overflow_or_leaves_not_singular() {
    // Rows of 2^500 (3.3e150): their determinant (2^1500) overflows, yet the box is fine. The
    // same system at scale 1, scaled by a power of two, is the oracle: the same pairs and
    // shifts, distances scaled exactly.
    let scale = 2f64.powi(500);
    let unit: Vec<[f64; 3]> = cloud(300, 0.25, 5).iter().map(|p| p.map(|c| c + 0.5)).collect();
    let big: Vec<[f64; 3]> = unit.iter().map(|p| p.map(|c| c * scale)).collect();
    let options = Options::new(0.15).return_distances(true);
    let small = neighbor_list(&unit, &SimulationBox::cubic(1.0), &options).unwrap();
    let large = neighbor_list(&big, &SimulationBox::cubic(scale), &options.cutoff(0.15 * scale)).unwrap();
    let rows = |l: &octocell::NeighborList, s: f64| {
        let mut r: Vec<_> = (0..l.len())
            .map(|n| (l.pairs()[n], l.shifts().unwrap()[n], (l.distances().unwrap()[n] / s).to_bits()))
            .collect();
        r.sort();
        r
    };
    assert!(small.len() > 100);
    assert_eq!(rows(&small, 1.0), rows(&large, scale));
    let points = &big[..3];
    // Rows of 1e200: at any cutoff in range the leaves overflow the octree's budget, which the
    // error says, with the cutoff that would fit (one beyond the range here).
    let err = neighbor_list(points, &SimulationBox::cubic(1e200), &Options::new(1.0)).unwrap_err();
    let Error::ExtentTooLarge { min_cutoff, .. } = err else { panic!("{err:?}") };
    assert!(min_cutoff > 1e190 && min_cutoff < 1e191, "{min_cutoff:e}");
    assert!(err.to_string().contains("depth") && err.to_string().contains("raise the cutoff"), "{err}");
    // A row whose length itself overflows.
    let overflow = SimulationBox::new([[1.5e308, 1.5e308, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [true; 3]);
    let err = neighbor_list(points, &overflow, &Options::new(1.0)).unwrap_err();
    assert_eq!(err, Error::BoxOverflow { row: 0, largest: 1.5e308 });
    // A small box still is what it was.
    let tiny = SimulationBox::cubic(1e-200);
    let err = neighbor_list(&[[0.0; 3]], &tiny, &Options::new(1.0)).unwrap_err();
    assert!(matches!(err, Error::TooManyImages { .. }), "{err:?}");
}

#[test]
fn cutoff_plus_skin_out_of_range_is_reported_as_such() {
    let options = Options::new(5e153).skin(5e153);
    let err = NeighborSearch::new().compute(&[[0.0; 3]], &SimulationBox::open(), &options).unwrap_err();
    assert_eq!(err, Error::SkinOutOfRange { cutoff: 5e153, skin: 5e153 });
    assert!(err.to_string().contains("skin"), "{err}");
}

#[test]
fn max_pairs_refuses_and_the_next_call_works() {
    // 30,000 identical points: 449,985,000 pairs.
    let same = vec![[1.0, 2.0, 3.0]; 30_000];
    let mut search = NeighborSearch::new();
    let few = cloud(100, 1.0, 3);
    let before = search.compute(&few, &SimulationBox::open(), &Options::new(1.0)).unwrap().len();
    assert!(before > 0);
    for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::BruteForce] {
        for (threads, full) in [(1, false), (2, true)] {
            let options = Options::new(1.0).algorithm(algorithm).max_pairs(100_000).n_threads(threads).full(full);
            let err = search.compute(&same, &SimulationBox::open(), &options).unwrap_err();
            assert_eq!(err, Error::TooManyPairs { limit: 100_000 });
            assert!(search.list().is_empty());
            // The same search state serves the next call.
            assert_eq!(search.compute(&few, &SimulationBox::open(), &Options::new(1.0)).unwrap().len(), before);
        }
    }
    // A limit the list fits in is no limit; with a skin it bounds the filtered list only.
    let exact = Options::new(1.0).max_pairs(before);
    assert_eq!(search.compute(&few, &SimulationBox::open(), &exact).unwrap().len(), before);
    let skin = Options::new(1.0).skin(0.5).max_pairs(before);
    assert_eq!(search.compute(&few, &SimulationBox::open(), &skin).unwrap().len(), before);
    let tight = skin.max_pairs(before - 1);
    assert_eq!(
        search.compute(&few, &SimulationBox::open(), &tight).unwrap_err(),
        Error::TooManyPairs { limit: before - 1 }
    );
}

/// Threads of this process, from the kernel.
fn threads_now() -> usize {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    status.lines().find_map(|l| l.strip_prefix("Threads:")).unwrap().trim().parse().unwrap()
}

#[test]
fn small_inputs_start_no_threads_whatever_n_threads_says() {
    let before = threads_now();
    let points = cloud(3, 1.0, 1);
    let options = Options::new(1.0).n_threads(10_000);
    let mut search = NeighborSearch::new();
    for _ in 0..3 {
        search.compute(&points, &SimulationBox::cubic(4.0), &options).unwrap();
    }
    // Other tests may start threads meanwhile, but not 10,000.
    assert!(threads_now() < before + 100, "{} threads after, {before} before", threads_now());
}

#[test]
fn a_cutoff_many_times_the_box_gathers_its_images_in_batches() {
    // 300 points in a periodic box of 1 with cutoff 3.2: each leaf meets 364 images of itself,
    // 109,200 points, gathered in two batches. Every algorithm against the brute force.
    let mut rng = StdRng::seed_from_u64(11);
    let points: Vec<[f64; 3]> = (0..300).map(|_| [0; 3].map(|_| rng.random::<f64>())).collect();
    let simbox = SimulationBox::new([[1.0, 0.0, 0.0], [0.2, 1.0, 0.0], [0.1, 0.3, 1.0]], [true; 3]);
    let keys = |algorithm| {
        let list = neighbor_list(&points, &simbox, &Options::new(3.2).algorithm(algorithm)).unwrap();
        let mut keys: Vec<_> = list
            .pairs()
            .iter()
            .zip(list.shifts().unwrap())
            .map(|(&[i, j], &s)| if (i, j, s) <= (j, i, s.map(|v| -v)) { (i, j, s) } else { (j, i, s.map(|v| -v)) })
            .collect();
        keys.sort_unstable();
        keys
    };
    let want = keys(Algorithm::BruteForce);
    assert!(want.len() > 5_000_000, "{}", want.len());
    assert_eq!(keys(Algorithm::Octree), want);
    assert_eq!(keys(Algorithm::Grid), want);
}
