#!/usr/bin/env python3
"""The figures of docs/packaging.md: what sorting costs in the library (ASE-style calls, sorted
against unsorted), and the bytes per row of the per-atom layout against the pairs, on a copper
crystal of 10,976 atoms (fcc, 14 x 14 x 14 cubic cells, cutoff 5 A). Best of 7 calls each,
alternating, in one run."""
import time

import numpy as np
from ase.build import bulk

import octocell

atoms = bulk("Cu", "fcc", a=3.61, cubic=True) * (14, 14, 14)
rng = np.random.default_rng(0)
atoms.positions += rng.normal(scale=0.05, size=atoms.positions.shape)
cutoff = 5.0


def best(call, rounds=7):
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times)


results = {}
for _ in range(3):  # alternate the two, keep the best of all rounds
    for sort in (False, True):
        t = best(lambda: octocell.neighbor_list("ijdDS", atoms, cutoff, sort=sort))
        results[sort] = min(results.get(sort, t), t)
n_rows = len(octocell.neighbor_list("i", atoms, cutoff))
print(f"{len(atoms)} atoms, cutoff {cutoff}, full list of {n_rows} rows, quantities ijdDS, n_threads 0:")
print(f"  neighbor_list sort=False: {results[False]:.1f} ms; sort=True (the library's radix sort): {results[True]:.1f} ms")
nl = octocell.NeighborList(cutoff, full_list=False)
i, j = nl.compute(atoms, quantities="ij")
offsets, j2 = nl.compute_per_atom(atoms)
pairs_bytes = 8 * len(i)
atom_bytes = 4 * len(j2) + 8 * len(offsets)
print(f"half list of {len(i)} rows: (i, j) pairs {pairs_bytes / len(i):.2f} bytes per row, "
      f"per-atom offsets + neighbours {atom_bytes / len(i):.2f} bytes per row")
