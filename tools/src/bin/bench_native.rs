//! The native half of `scripts/benchmarks.py`: times one code on one system and prints one JSON
//! line. Codes: octocell's `octree`, `grid`, `auto` (natively, as a Rust caller would) and the
//! `linkcell` crate's `pairs_within` (the fastest dense peer; periodic boxes only).
//!
//! `cargo run --release -p octocell-tools --bin bench_native -- SYSTEM_DIR CODE THREADS REPEATS`
//!
//! SYSTEM_DIR holds `positions.f64` (n x 3 little-endian doubles) and `system.txt` (`cutoff c`,
//! `periodic a b c` as 0/1, `box` and the 9 entries, rows first), and for cutoffs per pair
//! `radii.f64` (a radius per point: pairs within r_i + r_j; `cutoff` is then the largest, twice
//! the largest radius). With radii, `octree`, `grid` and `auto` search with them
//! (`compute_with_cutoffs`), and `single` is the one-cutoff search at the largest cutoff
//! followed by a filter of its rows at r_i + r_j. Every call is a half list with shifts. Reported: every call's milliseconds, the pair count (strict r < cutoff, and for
//! octocell also r <= cutoff), octocell's cell and search bytes, and the growth of the peak
//! resident set over the calls.
use octocell::{Algorithm, NeighborSearch, Options, PairCutoffs, SimulationBox};
use std::time::Instant;

struct System {
    points: Vec<[f64; 3]>,
    rows: [[f64; 3]; 3],
    periodic: [bool; 3],
    cutoff: f64,
    radii: Option<Vec<f64>>,
}

fn read_system(dir: &str) -> System {
    let bytes = std::fs::read(format!("{dir}/positions.f64")).expect("positions.f64");
    let values: Vec<f64> = bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect();
    let points = values.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let text = std::fs::read_to_string(format!("{dir}/system.txt")).expect("system.txt");
    let radii = std::fs::read(format!("{dir}/radii.f64"))
        .ok()
        .map(|b| b.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect());
    let mut system = System { points, rows: [[0.0; 3]; 3], periodic: [false; 3], cutoff: 0.0, radii };
    for line in text.lines() {
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("");
        let numbers: Vec<f64> = words.map(|w| w.parse().expect("a number")).collect();
        match key {
            "cutoff" => system.cutoff = numbers[0],
            "periodic" => system.periodic = [0, 1, 2].map(|k| numbers[k] != 0.0),
            "box" => system.rows = [0, 1, 2].map(|r| [0, 1, 2].map(|c| numbers[3 * r + c])),
            _ => {}
        }
    }
    system
}

/// (VmRSS, VmHWM) of this process in bytes.
fn memory() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0)
            * 1024
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: bench_native SYSTEM_DIR octree|grid|auto|single|linkcell THREADS REPEATS");
        std::process::exit(2);
    }
    let system = read_system(&args[1]);
    let code = args[2].as_str();
    let threads: usize = args[3].parse().expect("THREADS");
    let repeats: usize = args[4].parse().expect("REPEATS");
    rayon::ThreadPoolBuilder::new().num_threads(threads).build_global().expect("the thread pool");
    let (rss_before, _) = memory();
    let mut ms = Vec::new();
    let mut extra = String::new();
    let pairs;
    match code {
        "octree" | "grid" | "auto" => {
            let algorithm = match code {
                "octree" => Algorithm::Octree,
                "grid" => Algorithm::Grid,
                _ => Algorithm::Auto,
            };
            let simbox = SimulationBox::new(system.rows, system.periodic);
            let options = Options::new(system.cutoff).algorithm(algorithm).n_threads(threads);
            let mut search = NeighborSearch::new();
            let radii = system.radii.as_deref();
            for _ in 0..repeats {
                let t = Instant::now();
                let result = match radii {
                    Some(r) => search.compute_with_cutoffs(&system.points, &simbox, &options, PairCutoffs::Radii(r)),
                    None => search.compute(&system.points, &simbox, &options),
                };
                ms.push(t.elapsed().as_secs_f64() * 1e3);
                if let Err(e) = result {
                    println!("{{\"code\": \"{code}\", \"threads\": {threads}, \"skipped\": \"{e}\"}}");
                    return;
                }
            }
            let list = search.list();
            pairs = list.len();
            let ran = format!("{:?}", list.algorithm()).to_lowercase();
            let (cell, bytes, tests) = (list.cell_bytes(), list.search_bytes(), list.distance_tests());
            let mut again = NeighborSearch::new();
            let inclusive = match radii {
                Some(r) => {
                    again.compute_with_cutoffs(&system.points, &simbox, &options.inclusive(true), PairCutoffs::Radii(r))
                }
                None => again.compute(&system.points, &simbox, &options.inclusive(true)),
            }
            .map(|l| l.len())
            .unwrap_or(0);
            extra = format!(
                ", \"ran\": \"{ran}\", \"cell_bytes\": {cell}, \"search_bytes\": {bytes}, \
                 \"pairs_inclusive\": {inclusive}, \"distance_tests\": {tests}"
            );
        }
        "single" => {
            // The one-cutoff search at the largest cutoff, then its rows filtered at r_i + r_j
            // (with distances, which the filter needs).
            let radii = system.radii.as_deref().expect("single needs radii.f64");
            let simbox = SimulationBox::new(system.rows, system.periodic);
            let options = Options::new(system.cutoff).n_threads(threads).return_distances(true);
            let mut search = NeighborSearch::new();
            let mut kept = Vec::new();
            for _ in 0..repeats {
                let t = Instant::now();
                let list = search.compute(&system.points, &simbox, &options).expect("a search");
                kept.clear();
                let distances = list.distances().expect("distances");
                for (k, p) in list.pairs().iter().enumerate() {
                    if distances[k] < radii[p[0] as usize] + radii[p[1] as usize] {
                        kept.push(k as u32);
                    }
                }
                ms.push(t.elapsed().as_secs_f64() * 1e3);
            }
            pairs = kept.len();
            let list = search.list();
            extra = format!(
                ", \"ran\": \"{:?}\", \"cell_bytes\": {}, \"search_bytes\": {}, \"distance_tests\": {}",
                list.algorithm(),
                list.cell_bytes(),
                list.search_bytes(),
                list.distance_tests()
            )
            .to_lowercase();
        }
        "linkcell" => {
            if system.periodic != [true; 3] {
                println!(
                    "{{\"code\": \"linkcell\", \"threads\": {threads}, \"skipped\": \"every axis must be periodic\"}}"
                );
                return;
            }
            let cell = linkcell::Cell::from_ase(system.rows).expect("a linkcell box");
            let mut n = 0;
            for _ in 0..repeats {
                let t = Instant::now();
                let result = linkcell::pairs_within(&system.points, &cell, system.cutoff, None, None, true);
                ms.push(t.elapsed().as_secs_f64() * 1e3);
                match result {
                    Ok(list) => n = list.len(),
                    Err(e) => {
                        println!("{{\"code\": \"linkcell\", \"threads\": {threads}, \"skipped\": \"{e:?}\"}}");
                        return;
                    }
                }
            }
            pairs = n;
        }
        other => panic!("unknown code {other}"),
    }
    let (_, peak) = memory();
    let list: Vec<String> = ms.iter().map(|t| format!("{t:.4}")).collect();
    println!(
        "{{\"code\": \"{code}\", \"threads\": {threads}, \"ms\": [{}], \"pairs\": {pairs}, \"rss_growth\": {}{extra}}}",
        list.join(", "),
        peak.saturating_sub(rss_before)
    );
}
