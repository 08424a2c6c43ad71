#!/usr/bin/env python3
"""Cutoffs per pair, every code in one run: a bidisperse granular mixture at 1:5 and 1:10, a
polydisperse colloid and an SPH scene with two resolutions. Writes the section between the
`cutoffs` markers of docs/benchmarks.md.

Codes, one thread each:
- octocell natively (tools' bench_native, LTO): the octree with leaves at several levels
  (`octree`), the grid at the largest cutoff (`grid`), and the one-cutoff search at the
  largest cutoff followed by a filter of its rows at r_i + r_j (`single`);
- octocell through Python: `NeighborList(None).compute(..., radii=r)`;
- LAMMPS (serial `lmp`, `pair_style zero` with a cutoff per pair of types, `neighbor 0.0
  multi` and `neighbor 0.0 bin`, a list every step): its Neigh time per build. LAMMPS takes
  cutoffs per type, not per atom: the polydisperse colloid is given 8 types by radius, each
  pair of types at the sum of their largest radii, so LAMMPS lists a superset there;
- matscipy and ASE with their per-atom cutoffs (a radius per atom, as here).
vesin and freud take one cutoff only.

`python3 scripts/cutoff_benchmarks.py [--quick]`
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import benchmarks  # noqa: E402  (the native build, the child runner)

START, END = "<!-- cutoffs:start -->", "<!-- cutoffs:end -->"
ASE_POINTS = 60_000


def bidisperse(n_small, n_large, ratio, fraction=0.3, seed=3):
    """Small grains of radius 0.5 and large ones of radius 0.5 * ratio, placed at random in a
    periodic cube filled to `fraction` by volume."""
    radii = np.concatenate([np.full(n_small, 0.5), np.full(n_large, 0.5 * ratio)])
    side = (4.0 / 3.0 * np.pi * np.sum(radii**3) / fraction) ** (1.0 / 3.0)
    rng = np.random.default_rng(seed)
    return rng.random((len(radii), 3)) * side, np.eye(3) * side, [True] * 3, radii, (radii > 0.5).astype(int)


def polydisperse(n, ratio=4.0, fraction=0.3, seed=4, classes=8):
    """A colloid of radii log-uniform over 1:ratio from 0.5, periodic."""
    rng = np.random.default_rng(seed)
    radii = 0.5 * ratio ** rng.random(n)
    side = (4.0 / 3.0 * np.pi * np.sum(radii**3) / fraction) ** (1.0 / 3.0)
    edges = 0.5 * ratio ** (np.arange(1, classes) / classes)
    return rng.random((n, 3)) * side, np.eye(3) * side, [True] * 3, radii, np.searchsorted(edges, radii)


def sph_two_resolutions(side=40.0, spacing=0.5, seed=5):
    """An open SPH block: a fine half (particle spacing `spacing`, smoothing length 1.3 times
    it) beside a coarse half at twice the spacing. A pair interacts within h_i + h_j (the
    support 2 h_ij of the mean smoothing length)."""
    rng = np.random.default_rng(seed)
    parts, radii = [], []
    for k, dx in enumerate((spacing, 2 * spacing)):
        axis = np.arange(dx / 2, side / 2, dx)
        grid = np.stack(np.meshgrid(axis + k * side / 2, np.arange(dx / 2, side, dx), np.arange(dx / 2, side, dx),
                                    indexing="ij"), -1).reshape(-1, 3)
        parts.append(grid + rng.normal(0, 0.05 * dx, grid.shape))
        radii.append(np.full(len(grid), 1.3 * dx))
    radii = np.concatenate(radii)
    return np.concatenate(parts), np.zeros((3, 3)), [False] * 3, radii, (radii > 1.3 * spacing).astype(int)


def write(directory, points, rows, periodic, radii):
    benchmarks.write_system(directory, points, rows, periodic, float(2.0 * radii.max()))
    radii.astype("<f8").tofile(os.path.join(directory, "radii.f64"))


def run_native(directory, code, repeats):
    command = [benchmarks.NATIVE, directory, code, "1", str(repeats)]
    return benchmarks.run_child(command, 600, pinned=True)


def run_python(code, points, rows, periodic, radii, repeats):
    times, pairs = [], 0
    if code == "octocell-python":
        import octocell
        nl = octocell.NeighborList(None, n_threads=1)
        call = lambda: len(nl.compute(points, rows, periodic, "i", radii=radii)[0])  # noqa: E731
    else:
        from ase import Atoms
        # An open system in a cell that holds it (matscipy needs a cell).
        cell = rows if any(periodic) else np.diag(points.max(0) - points.min(0) + 1.0)
        atoms = Atoms(positions=points - (0 if any(periodic) else points.min(0)), cell=cell, pbc=periodic)
        if code == "matscipy":
            from matscipy.neighbours import neighbour_list
            call = lambda: len(neighbour_list("i", atoms, radii)) // 2  # noqa: E731
        else:
            from ase.neighborlist import neighbor_list
            call = lambda: len(neighbor_list("i", atoms, list(radii))) // 2  # noqa: E731
    for _ in range(repeats):
        t = time.perf_counter()
        pairs = call()
        times.append(1e3 * (time.perf_counter() - t))
    return {"code": code, "ms": times, "pairs": int(pairs)}


def run_lammps(points, rows, periodic, radii, types, mode, workdir):
    """Serial LAMMPS with a cutoff per pair of types (the sum of the types' largest radii)."""
    n_types = int(types.max()) + 1
    largest = [float(radii[types == t].max()) if np.any(types == t) else 0.0 for t in range(n_types)]
    data = os.path.join(workdir, "lammps.data")
    boundary = benchmarks.write_lammps_data(data, points, rows, periodic, types)
    coeffs = "".join(f"pair_coeff {a + 1} {b + 1} {largest[a] + largest[b]!r}\n"
                     for a in range(n_types) for b in range(a, n_types))
    script = os.path.join(workdir, f"in.{mode}")
    with open(script, "w") as f:
        f.write(f"units lj\natom_style atomic\nboundary {boundary}\nread_data {data}\n"
                f"pair_style zero {2 * max(largest)!r}\n{coeffs}neighbor 0.0 {mode}\n"
                "neigh_modify every 1 delay 0 check no\nfix 1 all nve\nrun 5\n")
    log = os.path.join(workdir, f"log.{mode}")
    done = subprocess.run(["lmp", "-in", script, "-log", log, "-screen", "none", "-nocite"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=1200,
                          preexec_fn=benchmarks.on_one_core)
    text = open(log).read() if os.path.exists(log) else ""
    if done.returncode != 0 or "ERROR" in text:
        error = next((line for line in text.splitlines() if "ERROR" in line), f"exit {done.returncode}")
        return {"code": f"lammps-{mode}", "skipped": error.strip()[:200]}
    per_build, pairs, _ = benchmarks.lammps_per_build(text)
    return {"code": f"lammps-{mode}", "ms": [per_build], "pairs": pairs, "inclusive": True}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="systems 10 times smaller, no report")
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    systems = [
        ("bidisperse 1:5, 100,000 + 1,000", bidisperse(100_000 // scale, 1_000 // scale, 5)),
        ("bidisperse 1:10, 100,000 + 1,000", bidisperse(100_000 // scale, 1_000 // scale, 10)),
        ("polydisperse colloid 1:4, 50,000", polydisperse(50_000 // scale)),
        ("SPH, two resolutions", sph_two_resolutions(40.0 / scale ** (1 / 3))),
    ]
    for build in (["--profile", "lto", "--bin", "bench_native", "-p", "octocell-tools"], ["--release", "-p", "octocell-c"]):
        subprocess.run(["cargo", "build", "--quiet", *build], cwd=ROOT, check=True)
    started = time.time()
    rows_out = []
    with tempfile.TemporaryDirectory() as work:
        for name, (points, rows, periodic, radii, types) in systems:
            directory = os.path.join(work, str(len(rows_out)))
            os.makedirs(directory)
            write(directory, points, rows, periodic, radii)
            results = [run_native(directory, code, 5) for code in ("octree", "grid", "single")]
            results += [run_python(code, points, rows, periodic, radii, r)
                        for code, r in (("octocell-python", 5), ("matscipy", 2))]
            # ASE's pure-Python search takes minutes beyond some 60,000 points.
            results.append(run_python("ase", points, rows, periodic, radii, 1) if len(points) <= ASE_POINTS
                           else {"code": "ase", "skipped": f"not run above {ASE_POINTS:,} points (minutes per call)"})
            results += [run_lammps(points, rows, periodic, radii, types, mode, work) for mode in ("multi", "bin")]
            print(name, json.dumps([{k: v for k, v in r.items() if k != "ms"} | {"best": min(r.get("ms", [0]))}
                                    for r in results]), flush=True)
            rows_out.append((name, len(points), results))
    if not args.quick:
        report(rows_out, time.time() - started)


def report(rows, seconds):
    best = lambda r: min(r["ms"]) if "ms" in r else None  # noqa: E731
    lines = [START, "", "## Cutoffs per pair",
             "", f"`python3 scripts/cutoff_benchmarks.py` ({seconds / 60:.0f} minutes, every code in one run, one "
             "thread, fastest of 5 calls natively and through Python, 2 for matscipy, 1 for ASE; LAMMPS: Neigh "
             "time per build). A pair counts within r_i + r_j. octree: leaves at several levels (docs/levels.md); "
             "grid: the grid at the largest cutoff; single: the one-cutoff octree search at the largest cutoff, "
             "then its rows filtered. LAMMPS lists pairs per type at the sum of the types' largest radii "
             "(`pair_style zero`, `pair_coeff` per pair of types).", "",
             "| system | points | code | ms | pairs | cell bytes | distance tests |", "|---|---|---|---|---|---|---|"]
    targets = []
    for name, n, results in rows:
        by = {r["code"]: r for r in results}
        for r in results:
            ms = best(r)
            text = f"{ms:.2f}" if ms is not None else r.get("skipped", "")
            lines.append(f"| {name} | {n:,} | {r['code']} | {text} | {r.get('pairs', '')} | "
                         f"{r.get('cell_bytes', '')} | {r.get('distance_tests', '')} |")
        octree, multi, single = best(by["octree"]), best(by.get("lammps-multi", {})), best(by["single"])
        if octree and multi:
            targets.append(f"- {name}: octree / LAMMPS multi = {octree / multi:.2f}; octree / single = "
                           f"{octree / single:.2f}; octree / LAMMPS bin = {octree / best(by['lammps-bin']):.2f}")
    lines += ["", "Ratios of this run (targets of the 1:10 mixture: <= 0.5 against LAMMPS multi, <= 0.25 against "
              "the single-cutoff search):", ""] + targets + ["", END]
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    text = open(path).read()
    section = "\n".join(lines)
    if START in text:
        text = text[:text.index(START)] + section + text[text.index(END) + len(END):]
    else:
        text = text.rstrip() + "\n\n" + section + "\n"
    open(path, "w").write(text)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
