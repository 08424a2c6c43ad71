#!/usr/bin/env python3
"""octocell against LAMMPS and linkcell on the systems of the performance issue, in one run.

    python3 scripts/quick_ratios.py                      # 5 interleaved rounds, every system
    python3 scripts/quick_ratios.py --rounds 3 gas_10000 dense_32768
    python3 scripts/quick_ratios.py --baseline OTHER/bench_native   # and another build of octocell

A quicker companion of scripts/benchmarks.py (which times every peer and writes
docs/benchmarks.md): only the native codes and LAMMPS, but in interleaved rounds, so that a
machine whose speed drifts by 2x from minute to minute still gives ratios measured side by side.
Each round runs every code once per system (octocell's octree, grid and AUTO natively through
tools/src/bin/bench_native.rs, one thread, a half list with shifts, 5 to 100 calls on one kept search (`CALLS`);
linkcell 0.3.11 natively, as fast as its users build it; serial LAMMPS, its Neigh time per
build); the table gives each code's fastest call over the rounds.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchmarks  # noqa: E402  (the systems and the LAMMPS runner)

SYSTEMS = {
    "dense_1000": lambda: (benchmarks.dense(1000), 2.5),
    "dense_32768": lambda: (benchmarks.dense(32768), 2.5),
    "dense_250047": lambda: (benchmarks.dense(250047), 2.5),
    "gas_10000": lambda: (benchmarks.gas(10_000, 0.01), 2.5),
    "gas_100000": lambda: (benchmarks.gas(100_000, 0.005), 2.5),
    "floor": lambda: (benchmarks.floor_and_sheet(), 1.0),
    "slab": lambda: (benchmarks.slab(), 2.5),
}
CODES = ["octree", "grid", "auto", "linkcell"]
# Calls per code and round: enough for a small system to reach its steady speed (five calls
# of the 1,000-point liquid, half a millisecond each, still ran 1.5x slower than the next fifty).
CALLS = {"dense_1000": 100, "gas_10000": 25, "floor": 8, "slab": 100}


def fastest_call(native, directory, code, calls=5):
    row = benchmarks.run_child([native, directory, code, "1", str(calls)], 600, pinned=True)
    return (min(row["ms"]), row["pairs"]) if "ms" in row else (None, None)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("systems", nargs="*", default=list(SYSTEMS))
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--baseline", help="another build's bench_native, timed as 'baseline'")
    args = parser.parse_args()
    subprocess.run(["cargo", "build", "--profile", "lto", "--quiet", "--bin", "bench_native", "-p", "octocell-tools"],
                   cwd=benchmarks.ROOT, check=True)
    codes = [(c, benchmarks.NATIVE) for c in CODES]
    if args.baseline:
        codes.append(("baseline", args.baseline))
    work = tempfile.mkdtemp(prefix="octocell-ratios-")
    best = {}
    for name in args.systems:
        system, cutoff = SYSTEMS[name]()
        benchmarks.write_system(os.path.join(work, name), *system, cutoff)
    for _ in range(args.rounds):
        for name in args.systems:
            directory = os.path.join(work, name)
            for code, native in codes:
                calls = CALLS.get(name, 5)
                ms, pairs = fastest_call(native, directory, "octree" if code == "baseline" else code, calls)
                if ms is not None:
                    best[name, code] = min(best.get((name, code), np.inf), ms)
                    best[name, code, "pairs"] = pairs
            lammps = benchmarks.run_lammps(directory, directory)
            if "ms" in lammps:
                best[name, "lammps"] = min(best.get((name, "lammps"), np.inf), lammps["ms"][0])
    shown = [c for c, _ in codes] + ["lammps"]
    print(f"fastest of {args.rounds} interleaved rounds, ms (one thread, half list with shifts)\n")
    print("| system | pairs | " + " | ".join(shown) + " | octree / best peer | AUTO / best peer |")
    print("|---|---|" + "---|" * (len(shown) + 2))
    for name in args.systems:
        peers = [best[name, p] for p in ("linkcell", "lammps") if (name, p) in best]
        cells = [f"{best[name, c]:.3f}" if (name, c) in best else "-" for c in shown]
        ratio = lambda c: f"{best[name, c] / min(peers):.2f}" if peers and (name, c) in best else "-"
        print(f"| {name} | {best.get((name, 'octree', 'pairs'), '-')} | " + " | ".join(cells)
              + f" | {ratio('octree')} | {ratio('auto')} |")


if __name__ == "__main__":
    main()
