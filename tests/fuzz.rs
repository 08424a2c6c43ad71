//! A time-bounded fuzzer over the public API: arbitrary systems (lattice-snapped coordinates that
//! tie at the cutoff and sit on leaf boundaries, far offsets, clusters, skewed cells, every
//! periodicity, cutoffs from a hair to several boxes) with octree and grid, both traversals,
//! half and full lists, checked against the brute force.
//!
//! Run by the test command as
//! `FUZZ_SECONDS=120 cargo test --release --test fuzz -- --ignored`. A failure is shrunk and
//! saved by proptest in tests/fuzz.proptest-regressions (committed), which every later run
//! replays first; the shrunk system also belongs in tests/hard_cases.rs.

mod common;

use common::*;
use octocell::{neighbor_list, Algorithm, Options, SimulationBox, Traversal};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use std::time::{Duration, Instant};

#[derive(Debug, Clone)]
struct Case {
    points: Vec<[f64; 3]>,
    rows: [[f64; 3]; 3],
    periodic: [bool; 3],
    cutoff: f64,
    inclusive: bool,
    full: bool,
}

fn case() -> impl Strategy<Value = Case> {
    let row = prop::array::uniform3(-3.0f64..3.0);
    (
        prop::array::uniform3(1.0f64..12.0),
        prop::array::uniform3(row),
        0.0f64..1.0, // skew strength
        prop::array::uniform3(any::<bool>()),
        prop::collection::vec(prop::array::uniform3(-0.7f64..1.7), 0..90),
        prop_oneof![Just(0.0), 0.25f64..4.0], // snap step in units of the cutoff (0: none)
        prop_oneof![Just(0.0), Just(1e6), Just(-3e7)], // far offset
        prop_oneof![0.01f64..0.3, 0.3f64..1.0, 1.0f64..3.5], // cutoff over the smallest edge
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(lengths, tilt, skew, periodic, fractions, snap, offset, rel_cutoff, inclusive, full)| {
            let mut rows = [[lengths[0], 0.0, 0.0], [0.0, lengths[1], 0.0], [0.0, 0.0, lengths[2]]];
            for k in 0..3 {
                for c in 0..3 {
                    if c != k {
                        rows[k][c] = skew * tilt[k][c] * lengths[k] / 3.0;
                    }
                }
            }
            let smallest = lengths.iter().cloned().fold(f64::MAX, f64::min);
            let cutoff = rel_cutoff * smallest;
            let points = fractions
                .iter()
                .map(|f| {
                    let mut x = [offset; 3];
                    for k in 0..3 {
                        for c in 0..3 {
                            x[c] += f[k] * rows[k][c];
                        }
                    }
                    if snap > 0.0 {
                        // Exact multiples of a step: ties at the cutoff, points on leaf faces.
                        let step = snap * cutoff;
                        x = x.map(|v| (v / step).round() * step);
                    }
                    x
                })
                .collect();
            Case { points, rows, periodic, cutoff, inclusive, full }
        })
}

fn check(case: &Case) -> Result<(), TestCaseError> {
    let simbox = SimulationBox::new(case.rows, case.periodic);
    let options = |algorithm, traversal| {
        Options::new(case.cutoff)
            .algorithm(algorithm)
            .traversal(traversal)
            .full(case.full)
            .inclusive(case.inclusive)
            .return_distances(true)
    };
    let brute = match neighbor_list(&case.points, &simbox, &options(Algorithm::BruteForce, Traversal::LeafPairs)) {
        Ok(list) => list,
        // Refused input (a singular box, too many images) must be refused by all.
        Err(e) => {
            for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::Auto] {
                let other = neighbor_list(&case.points, &simbox, &options(algorithm, Traversal::LeafPairs));
                prop_assert!(other.is_err(), "{algorithm:?} accepted what the brute force refused: {e}");
            }
            return Ok(());
        }
    };
    // A half list may orient a pair either way: compare those as unordered pairs.
    let pairs = |list: &octocell::NeighborList| if case.full { oriented(list) } else { keys(list) };
    let want = pairs(&brute);
    for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::Auto] {
        for traversal in [Traversal::LeafPairs, Traversal::PerParticle] {
            let list = match neighbor_list(&case.points, &simbox, &options(algorithm, traversal)) {
                Ok(list) => list,
                // The dense grid may refuse a huge sparse box; nothing else may fail here.
                Err(octocell::Error::GridTooLarge { .. }) if algorithm == Algorithm::Grid => continue,
                Err(e) => return Err(TestCaseError::fail(format!("{algorithm:?} {traversal:?}: {e}"))),
            };
            prop_assert_eq!(pairs(&list), want.clone(), "{:?} {:?}", algorithm, traversal);
        }
    }
    Ok(())
}

#[test]
#[ignore = "time-bounded fuzzing: run with -- --ignored (FUZZ_SECONDS, default 120)"]
fn octree_and_grid_match_brute_force_on_arbitrary_systems() {
    let seconds: u64 = std::env::var("FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(120);
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let config = Config {
        cases: 256,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct("tests/fuzz.proptest-regressions"))),
        ..Config::default()
    };
    let mut batches = 0u64;
    while Instant::now() < deadline {
        let mut runner = TestRunner::new_with_rng(
            config.clone(),
            proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm),
        );
        if batches > 0 {
            // A fresh random stream for each batch after the first (which replays the saved
            // failures and a fixed stream).
            runner = TestRunner::new(config.clone());
        }
        if let Err(e) = runner.run(&case(), |c| check(&c)) {
            panic!("fuzzing found a failure (saved in tests/fuzz.proptest-regressions): {e}");
        }
        batches += 1;
    }
    println!("fuzz: {} cases in {seconds} s, no failure", batches * config.cases as u64);
}
