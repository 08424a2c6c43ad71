#!/usr/bin/env python3
"""What the Python front end adds to a call of the C ABI, in one process, in interleaved rounds.

    python3 scripts/python_overhead.py [--rounds 20] [--points 32768]

For the dense liquid of scripts/benchmarks.py (jittered simple cubic at density 0.8442,
periodic cube, cutoff 2.5, AUTO, one thread), each round makes one raw `octocell_neighbors` call
through ctypes (the C ABI's defaults: 32-bit indices; its list kept), the same call with
`wide_indices` (64-bit indices), and one `NeighborList.compute(..., copy=False)` per set of
quantities (its list kept too), in turn. Prints the fastest of each over the rounds and the
front end's ratio to the default call. The front end asks for 64-bit indices when i, j or P are
wanted (intp, as ASE and vesin return them) and returns views of library memory: what it adds
beyond the wider indices is the call's Python and numpy bookkeeping.
"""
import argparse
import ctypes
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchmarks  # noqa: E402  (the dense liquid)

import octocell  # noqa: E402
from octocell import _ffi  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--points", type=int, default=32768)
    args = parser.parse_args()
    points, rows, periodic = benchmarks.dense(args.points)
    points = np.ascontiguousarray(points, dtype=np.float64)
    cell = np.ascontiguousarray(rows, dtype=np.float64)
    pbc = (ctypes.c_bool * 3)(*[bool(p) for p in periodic])
    cases = ["P", "ij", "ijS", "ijSd"]
    raw = {(q, wide): _ffi.LibraryList() for q in cases for wide in (False, True)}
    fronts = {q: octocell.NeighborList(2.5, n_threads=1) for q in cases}
    best = {(q, code): float("inf") for q in cases for code in ("c", "c64", "python")}
    for _ in range(args.rounds):
        for q in cases:
            for wide, code in ((False, "c"), (True, "c64")):
                options = _ffi.default_options(2.5)
                options.n_threads = 1
                options.return_shifts = "S" in q
                options.return_distances = "d" in q
                options.wide_indices = wide
                start = time.perf_counter()
                status = _ffi.lib.octocell_neighbors(points.ctypes.data, len(points), cell.ctypes.data, pbc,
                                                     ctypes.byref(options), ctypes.byref(raw[q, wide].c))
                best[q, code] = min(best[q, code], time.perf_counter() - start)
                assert status == 0
            start = time.perf_counter()
            out = fronts[q].compute(points, cell, periodic, q, copy=False)
            best[q, "python"] = min(best[q, "python"], time.perf_counter() - start)
            assert len(out[0]) == raw[q, False].c.length
            del out
    print(f"{len(points)} points, {raw['P', False].c.length} pairs, fastest of {args.rounds} interleaved rounds")
    print("| quantities | C ABI ms | C ABI, 64-bit indices ms | Python ms | Python / C |")
    print("|---|---|---|---|---|")
    for q in cases:
        c, c64, py = (1e3 * best[q, code] for code in ("c", "c64", "python"))
        print(f"| {q} | {c:.2f} | {c64:.2f} | {py:.2f} | {py / c:.2f} |")


if __name__ == "__main__":
    main()
