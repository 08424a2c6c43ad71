//! The memory figures are counted from the real allocations: a counting allocator sees exactly
//! what the search reports, and a search repeated on the same input allocates nothing.

mod common;

use common::ALL_FORMS;
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox, Traversal};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::sync::Mutex;

struct Counting;
static HELD: AtomicUsize = AtomicUsize::new(0);
/// Tests share the global counters: run them one at a time.
static SERIAL: Mutex<()> = Mutex::new(());
thread_local! {
    /// Allocations by this thread only: the test harness's other threads allocate meanwhile.
    static CALLS_HERE: Cell<usize> = const { Cell::new(0) };
}

fn count_here() {
    let _ = CALLS_HERE.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        HELD.fetch_add(layout.size(), Relaxed);
        count_here();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        HELD.fetch_sub(layout.size(), Relaxed);
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        HELD.fetch_add(new_size, Relaxed);
        HELD.fetch_sub(layout.size(), Relaxed);
        count_here();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn droplet(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut next = move || rng.random::<f64>();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = [next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.0];
        if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 1.0 {
            out.push([200.0 + 12.0 * p[0], 200.0 + 12.0 * p[1], 200.0 + 12.0 * p[2]]);
        }
    }
    out
}

/// Every algorithm and traversal but AUTO (which is one of them).
const FORMS: [(Algorithm, Traversal); 5] = [ALL_FORMS[1], ALL_FORMS[2], ALL_FORMS[3], ALL_FORMS[4], ALL_FORMS[5]];

#[test]
fn reported_bytes_are_what_the_search_holds() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Enough points for the parallel path to split the leaves into chunks; fewer for the
    // brute force.
    let large = droplet(20000, 1);
    let small = droplet(1500, 1);
    let simbox = SimulationBox::cubic(400.0);
    for (algorithm, traversal) in FORMS {
        let points = if algorithm == Algorithm::BruteForce { &small } else { &large };
        for n_threads in [1, 2] {
            let options =
                Options::new(2.5).algorithm(algorithm).traversal(traversal).n_threads(n_threads).return_distances(true);
            let before = HELD.load(Relaxed);
            let mut search = NeighborSearch::new();
            let list = search.compute(points, &simbox, &options).unwrap();
            let held = HELD.load(Relaxed) - before;
            let reported = list.search_bytes() + list.output_bytes();
            // The test harness's own threads allocate a little meanwhile; the thread pool of a
            // 2-thread run is the only allocation of the search not reported.
            let noise = 4096;
            let pool = if n_threads == 1 { 0 } else { 64 * 1024 };
            assert!(
                reported <= held + noise && held <= reported + noise + pool,
                "{algorithm:?} {traversal:?} {n_threads} threads: held {held} B, reported {reported} B"
            );
            assert!(list.cell_bytes() <= list.search_bytes());
            drop(search);
        }
    }
}

#[test]
fn octree_cells_follow_the_points_and_grid_cells_the_box() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let points = droplet(3000, 2);
    let mut bytes = Vec::new();
    for side in [400.0, 800.0] {
        let simbox = SimulationBox::cubic(side);
        let mut row = Vec::new();
        for algorithm in [Algorithm::Octree, Algorithm::Grid] {
            let options = Options::new(2.5).algorithm(algorithm).n_threads(1);
            row.push(NeighborSearch::new().compute(&points, &simbox, &options).unwrap().cell_bytes());
        }
        bytes.push(row);
    }
    // Doubling the box side: the grid's cells grow eightfold, the octree's by one level at most.
    assert!(bytes[1][1] as f64 > 7.5 * bytes[0][1] as f64, "{bytes:?}");
    assert!((bytes[1][0] as f64) < 1.1 * bytes[0][0] as f64, "{bytes:?}");
    assert!(bytes[0][0] * 100 < bytes[0][1], "{bytes:?}");
}

#[test]
fn a_repeated_search_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let points = droplet(3000, 3);
    let simbox = SimulationBox::cubic(400.0);
    for (algorithm, traversal) in FORMS {
        let options =
            Options::new(2.5).algorithm(algorithm).traversal(traversal).n_threads(1).full(true).return_vectors(true);
        let mut search = NeighborSearch::new();
        let moved: Vec<[f64; 3]> = points.iter().map(|p| [p[0] + 0.01, p[1], p[2] - 0.01]).collect();
        // Once through both configurations: the buffers reach the larger of their sizes.
        search.compute(&points, &simbox, &options).unwrap();
        search.compute(&moved, &simbox, &options).unwrap();
        let calls = CALLS_HERE.with(Cell::get);
        search.compute(&points, &simbox, &options).unwrap();
        search.compute(&moved, &simbox, &options).unwrap();
        let allocations = CALLS_HERE.with(Cell::get) - calls;
        assert_eq!(allocations, 0, "{algorithm:?} {traversal:?}: allocations in steady state");
    }
}
