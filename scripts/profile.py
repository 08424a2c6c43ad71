#!/usr/bin/env python3
"""Where the time of the dense search goes: writes docs/profile.md.

    python3 scripts/profile.py

Runs tools/src/bin/profile_dense.rs (output storage measured by difference) and `perf record` on the
same search (bench_native, octree, one thread, 60 calls), then groups perf's samples by phase:
binning (wrapping, leaf coordinates), building the octree and sorting the points by leaf,
finding neighbour leaves (Algorithm 2 and the root lookups across periodic faces), gathering
candidates, and the leaf loop itself (distance tests, the accepted-pair mask, the output).
"""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PHASES = [
    ("binning: fractional coordinates, wrapping, leaf of each point", ("Binning::prepare", "bin_point", "floor", "validate")),
    ("octree build: the Morton sort, Algorithm 1's tree, points in leaf order",
     ("OctreeLeaves::build", "Octree::insert", "renumber", "SortedPoints::sort", "SortedPoints::gather", "Octree::reset",
      "MortonSort", "DirectSearch::prepare")),
    ("neighbour leaves: Algorithm 2, root lookups across periodic faces",
     ("neighbor_slot", "for_each_half_neighbor", "half_neighbors", "Octree::find", "adjacent", "offset_leaf")),
    ("gathering each leaf's candidates", ("Neighborhood::extend", "memmove", "memcpy")),
    ("leaf loop: distance tests, accepted-pair masks, output", ("search_leaves",)),
]


# Candidates a pair that GROMACS nbnxm's 4 x 4 clusters with bounding boxes test on this liquid:
# 4,178,056 tests for 939,865 pairs, counted by scripts/cluster_culling.py (ANCHORS.md says
# about 2.1).
CLUSTER_TESTS = 4.45


def floor_section(timing):
    """The floor: each per-pair figure of the timing beside what this CPU allows."""
    import re
    number = lambda pattern: float(re.search(pattern, timing).group(1))
    tests, bytes_per_pair = number(r"per pair: ([0-9.]+) candidates"), number(r"tested, ([0-9]+) bytes")
    ns, visitor_ns = number(r"bytes written, ([0-9.]+) ns"), number(r"\(visitor ([0-9.]+) ns\)")
    whole_ms, pairs_only_ms = number(r"shifts stored: +([0-9.]+) ms"), number(r"no shifts: +([0-9.]+) ms")
    shift_ns = ns * (whole_ms - pairs_only_ms) / whole_ms
    store_ns, gbs = number(r"GB/s, ([0-9.]+) ns per pair"), number(r"\(([0-9.]+) GB/s")
    path = re.search(r"on the (\w+) path", timing).group(1)
    lanes = {"Avx512": 8, "Avx2": 4}.get(path, 1)
    ghz = cpu_ghz()
    # One register of candidates: 3 loads, 3 subtractions, 3 products, 2 sums, a compare and a
    # mask move, 13 instructions on a core that issues 4 per cycle.
    tests_per_ns = lanes / (13 / 4) * ghz
    test_ns = tests / tests_per_ns
    return [
        "## The floor", "",
        f"What this CPU allows, per pair of the half list, beside what the search spends (CPU at {ghz:.2f} GHz; "
        f"the {path} path, {lanes} doubles per register):", "",
        "| per pair | measured | what the CPU allows | how far |", "|---|---|---|---|",
        f"| candidates tested | {tests:.2f} | {CLUSTER_TESTS} with nbnxm's 4x4 clusters and bounding-box culling "
        f"(scripts/cluster_culling.py; ANCHORS.md says about 2.1); 1 for an exact list | "
        f"{tests / CLUSTER_TESTS:.1f}x the cluster count |",
        f"| time of the tests | not separable (estimated {test_ns:.2f} ns: {tests:.2f} tests at about "
        f"{tests_per_ns:.1f} per ns, a register of {lanes} every 13/4 cycles) | {CLUSTER_TESTS / tests_per_ns:.2f} ns with "
        f"clusters | |",
        f"| search handing each pair to a closure that keeps nothing (the visitor; its vector computed) | "
        f"{visitor_ns:.2f} ns | {test_ns:.2f} ns, the tests alone | {visitor_ns / test_ns:.1f}x |",
        f"| bytes written | {bytes_per_pair:.0f} (i and j as u32, the shift as 3 i32) | 8 (i, j) to 12 (a compact "
        f"shift index) | |",
        f"| time of storing the shifts, 12 of the 20 bytes | {shift_ns:.2f} ns (the search with shifts minus the "
        f"search without) | {store_ns * 12 / 20:.2f} ns: 12 bytes of the plain loop below | "
        f"{shift_ns / (store_ns * 12 / 20):.1f}x |",
        f"| time of all the stores | not separable (the visitor hands the closure what a list stores) | {store_ns:.2f} "
        f"ns: the same bytes written in a plain loop ({gbs:.1f} GB/s) | |",
        f"| ns per pair, whole search | {ns:.2f} | about {test_ns * CLUSTER_TESTS / tests + store_ns:.2f} (cluster "
        f"tests and the store floor) | {ns / (test_ns * CLUSTER_TESTS / tests + store_ns):.1f}x |", "",
        f"Read from the table: the search tests {tests / CLUSTER_TESTS:.1f}x the candidates a cluster list would; "
        f"handing "
        f"the pairs to a closure that keeps nothing, it spends {visitor_ns / test_ns:.1f}x what its tests alone "
        f"would cost, so most of the time goes to the work around the tests (per point and per leaf: gathering "
        f"the runs, the masks, the accepted pairs' rows); storing the shifts costs {shift_ns:.2f} ns per pair, "
        f"{shift_ns / (store_ns * 12 / 20):.1f}x writing their bytes in a plain loop. The list lends the leaf loop the room "
        f"after its last row, and each block's pairs are written there directly (`PairSink::spare_rows`). Clusters of 4 with bounding "
        f"boxes would test {tests / CLUSTER_TESTS:.1f}x fewer candidates, in registers of 4 doubles, "
        + ("half the width of this path's; at 4 x 8, which fills them, no fewer (scripts/cluster_culling.py)."
           if lanes > 4 else "this path's width (scripts/cluster_culling.py)."), ""]


def cpu_ghz():
    """The clock lscpu names, or else the kernel's current figure (virtual machines name none)."""
    import re
    text = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    found = re.search(r"@ ([0-9.]+)GHz", text)
    if found:
        return float(found.group(1))
    with open("/proc/cpuinfo") as f:
        found = re.search(r"cpu MHz\s*:\s*([0-9.]+)", f.read())
    return float(found.group(1)) / 1000 if found else 2.0


def main():
    subprocess.run(["cargo", "build", "--profile", "lto", "--quiet", "-p", "octocell-tools", "--bin", "profile_dense",
                    "--bin", "bench_native"], cwd=ROOT, check=True)
    timing = subprocess.run([os.path.join(ROOT, "target/lto/profile_dense")], check=True,
                            capture_output=True, text=True).stdout.strip()
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import benchmarks
    work = tempfile.mkdtemp(prefix="octocell-profile-")
    benchmarks.write_system(work, *benchmarks.dense(32768), 2.5)
    data = os.path.join(work, "perf.data")
    subprocess.run(["perf", "record", "-q", "-o", data, os.path.join(ROOT, "target/lto/bench_native"),
                    work, "octree", "1", "60"], check=True, capture_output=True)
    report = subprocess.run(["perf", "report", "-i", data, "--no-children", "--stdio", "--sort", "symbol"],
                            check=True, capture_output=True, text=True).stdout
    shares = {label: 0.0 for label, _ in PHASES}
    other = 0.0
    for line in report.splitlines():
        parts = line.split()
        if not parts or not parts[0].endswith("%"):
            continue
        share, symbol = float(parts[0][:-1]), " ".join(parts[2:])
        for label, keys in PHASES:
            if any(k in symbol for k in keys):
                shares[label] += share
                break
        else:
            other += share
    lines = ["# Where the time of a dense search goes", "",
             "Generated by `python3 scripts/profile.py`: a dense liquid like that of docs/benchmarks.md (32,768 points, "
             "density 0.8442, cutoff 2.5, periodic cube, half list with shifts), octree, one thread.", "",
             "```", timing, "```", "", "perf's samples over 60 searches, by phase:", "",
             "| phase | share of the time |", "|---|---|"]
    lines += [f"| {label} | {share:.1f}% |" for label, share in shares.items()]
    lines += [f"| everything else (allocator, kernel, rayon) | {other:.1f}% |", "",
              "The leaf loop's share holds the distance tests (`src/search/lanes.rs`, the path named above), the "
              "bit masks of accepted candidates, and storing the pairs; the timings above separate the shifts' storing "
              "by difference.", ""]
    lines += floor_section(timing)
    with open(os.path.join(ROOT, "docs", "profile.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
