#!/usr/bin/env python3
"""octocell against the codes users would otherwise pick, on the same systems in one run.

    python3 scripts/benchmarks.py            # writes docs/benchmarks.md and docs/benchmarks/*.png
    python3 scripts/benchmarks.py --quick    # the small systems only (a smoke run)

Every code runs in its own process on positions written once per system, so that its peak
resident set growth is its own: octocell natively (tools/src/bin/bench_native.rs: octree, grid, auto;
1 and 2 threads) and through its C ABI from Python; the linkcell crate natively (same Rust
harness); LAMMPS (serial `lmp`, `neighbor 0.0 bin`, `neigh_modify every 1 delay 0 check no`, its
Neigh time per build over 20 steps, in the same rounds); vesin, matscipy, matscipy-neighbours, scipy's cKDTree, freud and ASE from
Python. Times: native codes 15 calls (100 below 10,000 points, 1,000 below 500) in each of 3 alternating rounds, Python codes 5 whole calls with output arrays (ASE 3, or 1
above 11,000 points); the tables give the median and the fastest, the targets use the fastest. Half-pair counts are compared: r < cutoff for every code but LAMMPS and scipy, which
count r <= cutoff (octocell reports both). Every one-thread run is pinned to one core, the same for
every code (`OCTOCELL_BENCH_CORE`, default the last core the script may use); two-thread runs and
freud get every core. ASE and matscipy get the box's rows on periodic axes and
the points' extent on open ones; scipy a box size of 0 on open axes.
"""
import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Native codes (octocell and linkcell) are built with LTO and one codegen unit (Cargo.toml's
# `lto` profile), as users who build for speed would.
NATIVE = os.path.join(ROOT, "target", "lto", "bench_native")
DENSITY = 0.8442
PYTHON_CODES = ["octocell-python", "vesin", "matscipy", "matscipy-neighbours", "scipy", "freud", "ase"]
# One core for every one-thread run: on the 2-core machines here one core ran the same calls up
# to 1.55x slower than the other for minutes at a time, and a child landed on either.
ONE_CORE = int(os.environ.get("OCTOCELL_BENCH_CORE", max(os.sched_getaffinity(0))))
if ONE_CORE not in os.sched_getaffinity(0):
    raise SystemExit(f"OCTOCELL_BENCH_CORE={ONE_CORE}: not a core this script may run on "
                     f"({sorted(os.sched_getaffinity(0))})")


def on_one_core():
    os.sched_setaffinity(0, {ONE_CORE})


# ---------------------------------------------------------------- systems
def rng(seed):
    return np.random.default_rng(seed)


def dense(n, seed=1):
    """Jittered simple cubic lattice at density 0.8442 in a periodic cube (n = m^3)."""
    m = round(n ** (1 / 3))
    a = (1 / DENSITY) ** (1 / 3)
    grid = np.stack(np.meshgrid(*[np.arange(m)] * 3, indexing="ij"), -1).reshape(-1, 3)
    points = (grid + 0.3 * (rng(seed).random(grid.shape) - 0.5)) * a
    return points, np.eye(3) * m * a, [True] * 3


def gas(n=10_000, density=0.01, seed=2):
    side = (n / density) ** (1 / 3)
    return rng(seed).random((n, 3)) * side, np.eye(3) * side, [True] * 3


def ball(n, centre, seed):
    """n points of a jittered fcc lattice at density 0.8442 filling a ball around `centre`."""
    a = (4 / DENSITY) ** (1 / 3)
    radius = (3 * n / (4 * np.pi * DENSITY)) ** (1 / 3)
    m = int(radius / a) + 2
    r = np.arange(-m, m + 1)
    cells = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = (cells[:, None, :] + basis[None]).reshape(-1, 3) * a
    sites = sites[np.argsort(np.einsum("ij,ij->i", sites, sites), kind="stable")[:n]]
    return sites + 0.1 * (rng(seed).random(sites.shape) - 0.5) + centre


def droplet_radius(n):
    return (3 * n / (4 * np.pi * DENSITY)) ** (1 / 3)


def droplet(n=20_000, side=1000.0):
    return ball(n, np.full(3, side / 2), 3), np.eye(3) * side, [True] * 3


def tight_side(n=20_000, cutoff=2.5):
    """The box that just holds the droplet: no pair through a periodic face."""
    return float(np.ceil(2 * droplet_radius(n) + 2 * cutoff + 2))


def two_droplets(n=20_000, side=2000.0):
    a = ball(n // 2, np.full(3, side / 4), 4)
    b = ball(n - n // 2, np.full(3, 3 * side / 4), 5)
    return np.concatenate([a, b]), np.eye(3) * side, [True] * 3


def floor_and_sheet(seed=6):
    """Open box, cutoff 1.0: a floor of wall particles (3 layers of a square lattice of spacing
    1.0, so that many pairs lie exactly at the cutoff) under a falling sheet of 30,000 points."""
    g = np.stack(np.meshgrid(np.arange(100), np.arange(100), np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    floor = g * 1.0 - [0, 0, 3.0]
    sheet = rng(seed).random((30_000, 3)) * [100, 100, 2.0] + [0, 0, 20.0]
    points = np.concatenate([floor, sheet]).astype(float)
    return points, np.zeros((3, 3)), [False] * 3


def slab(n=2000, seed=7):
    """Periodic in x and y, open in z: a liquid-dense slab of random points, 20 x 20 x 6, in a
    cell 60 high (the mixed box of the validation's slab, tests/python/validation.py)."""
    points = rng(seed).random((n, 3)) * [20.0, 20.0, 6.0] + [0, 0, 20.0]
    return points, np.diag([20.0, 20.0, 60.0]), [True, True, False]


def dam_break_frame(workdir, particles=14644, duration=0.25):
    """A real SPH frame: examples/sph's dam break after `duration` seconds. Returns the system
    and the cutoff r_e the simulation searched with (open box)."""
    out = os.path.join(workdir, "sph")
    command = ["cargo", "run", "--release", "--quiet", "-p", "octocell-sph", "--",
               os.path.join(ROOT, "examples", "sph", "scenes", "dam_break.toml"), "--particles", str(particles),
               "--duration", str(duration), "--out", out, "--no-plot", "--no-compare"]
    log = subprocess.run(command, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    cutoff = float(re.search(r"r_e ([0-9.]+) m", log).group(1))
    # The last frame of the XYZ trajectory: n, a comment, then n lines "element x y z ...".
    with open(os.path.join(out, "frames.xyz")) as f:
        lines = f.read().splitlines()
    n = int(lines[0])
    last = lines[-n:]
    positions = np.array([[float(v) for v in line.split()[1:4]] for line in last])
    return (positions, np.zeros((3, 3)), [False] * 3), cutoff


# ---------------------------------------------------------------- one code, one system
def write_system(directory, points, rows, periodic, cutoff):
    os.makedirs(directory, exist_ok=True)
    np.ascontiguousarray(points, dtype="<f8").tofile(os.path.join(directory, "positions.f64"))
    with open(os.path.join(directory, "system.txt"), "w") as f:
        f.write(f"cutoff {cutoff!r}\nperiodic {' '.join(str(int(p)) for p in periodic)}\n")
        f.write("box " + " ".join(repr(float(v)) for v in np.asarray(rows).ravel()) + "\n")


def read_system(directory):
    points = np.fromfile(os.path.join(directory, "positions.f64"), dtype="<f8").reshape(-1, 3)
    info = {}
    for line in open(os.path.join(directory, "system.txt")):
        key, *values = line.split()
        info[key] = [float(v) for v in values]
    return points, np.array(info["box"]).reshape(3, 3), [bool(p) for p in info["periodic"]], info["cutoff"][0]


def rss_now():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    return 0


def cell_on_every_axis(points, rows, periodic, cutoff):
    """The cell and positions for a code that wants a cell on every axis (ASE, matscipy): the
    box's rows on periodic axes; on open ones the points' extent and the cutoff on either side,
    the points moved inside it. A mixed box must be orthorhombic."""
    if all(periodic):
        return rows, points
    if any(periodic) and np.count_nonzero(rows - np.diag(np.diag(rows))):
        raise SystemExit("a mixed box must be orthorhombic here")
    low = points.min(0) - cutoff
    extent = points.max(0) - points.min(0) + 2 * cutoff
    cell = np.diag(np.where(periodic, np.diag(rows), extent))
    return cell, np.where(periodic, points, points - low)


def run_python_code(code, directory, repeats):
    """Runs in a child process: times `code` and prints one JSON line."""
    points, rows, periodic, cutoff = read_system(directory)
    result = {"code": code, "threads": 1}
    if code == "octocell-python":
        import octocell
        nl = octocell.NeighborList(cutoff, full_list=False, n_threads=1)
        call = lambda: len(nl.compute(points, rows, periodic, "ij")[0])  # noqa: E731
    elif code == "vesin":
        import vesin
        nl = vesin.NeighborList(cutoff=cutoff, full_list=False, n_threads=1)
        call = lambda: len(nl.compute(points, rows, periodic, "ij")[0])  # noqa: E731
    elif code in ("matscipy", "matscipy-neighbours", "ase"):
        if code == "matscipy":
            from matscipy.neighbours import neighbour_list
        elif code == "matscipy-neighbours":
            from matscipy_neighbours import neighbour_list
        cell, points = cell_on_every_axis(points, rows, periodic, cutoff)
        if code == "ase":
            bins = np.prod(np.diag(cell) / cutoff)
            if bins > 1e5 or len(points) > 40_000:
                return {**result, "skipped": f"{bins:.1e} bins, {len(points)} points: ASE would take minutes "
                        "or run out of memory"}
            repeats = 1 if len(points) > 11_000 else 3
            from ase import Atoms
            from ase.neighborlist import neighbor_list
            atoms = Atoms(positions=points, cell=cell, pbc=periodic)
            call = lambda: len(neighbor_list("i", atoms, cutoff)) // 2  # noqa: E731
        else:
            call = lambda: len(neighbour_list("i", positions=points, cell=cell, pbc=periodic,  # noqa: E731
                                              cutoff=cutoff)) // 2
    elif code == "scipy":
        from scipy.spatial import cKDTree
        if any(periodic):
            # A box size of 0 leaves an axis open.
            side = np.where(periodic, np.diag(rows), 0.0)
            wrapped = np.where(periodic, np.mod(points, np.where(periodic, side, 1.0)), points)
            call = lambda: len(cKDTree(wrapped, boxsize=side).query_pairs(cutoff, output_type="ndarray"))  # noqa
        else:
            call = lambda: len(cKDTree(points).query_pairs(cutoff, output_type="ndarray"))  # noqa: E731
        result["inclusive"] = True
    elif code == "freud":
        if not all(periodic):
            return {**result, "skipped": "freud has no pair queries in an open box"}
        import freud
        box = freud.box.Box.from_box(np.diag(rows))
        wrapped = (np.mod(points, np.diag(rows)) - np.diag(rows) / 2).astype(np.float32)
        query = freud.locality.AABBQuery(box, wrapped)
        args = dict(r_max=cutoff, exclude_ii=True)
        call = lambda: len(query.query(wrapped, args).toNeighborList()) // 2  # noqa: E731
        result["note"] = "float32, minimum image"
    else:
        raise SystemExit(f"unknown code {code}")
    before = rss_now()
    times = []
    try:
        for _ in range(repeats):
            t = time.perf_counter()
            pairs = call()
            times.append(1e3 * (time.perf_counter() - t))
    except (MemoryError, ValueError, RuntimeError) as e:
        return {**result, "skipped": f"{type(e).__name__}: {e}"[:200]}
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {**result, "ms": times, "pairs": int(pairs), "rss_growth": max(0, peak - before)}


def run_child(command, timeout, pinned):
    """Runs a child (`pinned` to `ONE_CORE`) and returns its last stdout line as JSON (it
    reports its own memory)."""
    preexec = on_one_core if pinned else None
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          preexec_fn=preexec) as child:
        try:
            out, err = child.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            child.kill()
            child.communicate()
            return {"skipped": f"over {timeout} s"}
    lines = [line for line in out.splitlines() if line.startswith("{")]
    if child.returncode != 0 or not lines:
        return {"skipped": f"exit {child.returncode}: {(err or out).strip().splitlines()[-1:] }"[:200]}
    return json.loads(lines[-1])


def run_lammps(directory, workdir):
    """Serial LAMMPS: a data file, `pair_style zero` at the cutoff, no skin, a list every step;
    its Neigh time per build, its neighbour count, and its peak RSS growth over reading the data."""
    points, rows, periodic, cutoff = read_system(directory)
    data = os.path.join(workdir, "lammps.data")
    boundary = write_lammps_data(data, points, rows, periodic)
    steps = 20
    results = {}
    for mode in ("baseline", "run"):
        script = os.path.join(workdir, f"in.{mode}")
        with open(script, "w") as f:
            f.write(f"units lj\natom_style atomic\nboundary {boundary}\nread_data {data}\n")
            if mode == "run":
                f.write(f"pair_style zero {cutoff!r}\npair_coeff * *\nneighbor 0.0 bin\n"
                        f"neigh_modify every 1 delay 0 check no\nfix 1 all nve\nrun {steps}\n")
        log = os.path.join(workdir, f"log.{mode}")
        command = ["lmp", "-in", script, "-log", log, "-screen", "none", "-nocite"]
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                 preexec_fn=on_one_core)
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        text = open(log).read() if os.path.exists(log) else ""
        if child.returncode != 0 or "ERROR" in text:
            error = next((line for line in text.splitlines() if "ERROR" in line), f"exit {child.returncode}")
            return {"code": "lammps", "threads": 1, "skipped": error.strip()[:200]}
        results[mode] = (text, usage.ru_maxrss * 1024)
    per_build, pairs, builds = lammps_per_build(results["run"][0])
    return {"code": "lammps", "threads": 1, "ms": [per_build], "pairs": pairs, "inclusive": True,
            "rss_growth": max(0, results["run"][1] - results["baseline"][1]), "builds": builds}


def write_lammps_data(path, points, rows, periodic, types=None):
    """A LAMMPS data file of the points (`atom_style atomic`, every type of mass 1; `types` from
    0, or all of type 1): open axes get a fixed boundary 1 beyond the points. Returns the
    `boundary` command's arguments."""
    types = np.zeros(len(points), dtype=int) if types is None else np.asarray(types)
    n_types = int(types.max()) + 1 if len(types) else 1
    # Periodic axes keep their period; open ones reach 1 beyond the points.
    lo = np.where(periodic, 0.0, points.min(0) - 1.0) if len(points) else np.zeros(3)
    hi = np.where(periodic, np.diag(rows), points.max(0) + 1.0) if len(points) else np.diag(rows)
    with open(path, "w") as f:
        f.write(f"octocell benchmark\n\n{len(points)} atoms\n{n_types} atom types\n\n")
        for k, axis in enumerate("xyz"):
            f.write(f"{float(lo[k])!r} {float(hi[k])!r} {axis}lo {axis}hi\n")
        f.write("\nMasses\n\n" + "".join(f"{t + 1} 1.0\n" for t in range(n_types)) + "\nAtoms # atomic\n\n")
        np.savetxt(f, np.column_stack([np.arange(1, len(points) + 1), types + 1, points]),
                   fmt=["%d", "%d", "%.17g", "%.17g", "%.17g"])
    return " ".join("p" if p else "f" for p in periodic)


def lammps_per_build(text):
    """(ms of Neigh time per build, neighbour count, builds) from the log of a `run` that builds
    every step. The Neigh time and "Neighbor list builds" both cover the run's steps only: the
    build at setup is neither timed nor counted (`run 1` reports 1 build, `run 20` 20)."""
    neigh = float(re.search(r"^Neigh\s+\|\s+\S+\s+\|\s*([0-9.eE+-]+)", text, re.M).group(1))
    builds = int(re.search(r"Neighbor list builds = (\d+)", text).group(1))
    pairs = int(re.search(r"Total # of neighbors = (\d+)", text).group(1))
    return 1e3 * neigh / builds, pairs, builds


# Native codes run in alternating rounds (each a process of its own): the first process on a
# system ran up to 1.5x slower than the same code later (AUTO running the octree took 1.44 ms on
# the 10,000 gas, the octree before it 2.25 ms), which one round charged to whichever code ran
# first.
NATIVE_ROUNDS = 3


def native_calls(n):
    """Calls of a native code on n points: 15, and more for small inputs, whose first calls run
    slower than the steady speed (five calls of the 1,000-point liquid ran 1.5x slower than the
    next fifty)."""
    return 15 if n >= 10_000 else 100 if n >= 500 else 1000


def merge_rounds(kept, row):
    """One native code's calls over the rounds: every call's time, the largest memory figures."""
    if kept is None or "ms" not in kept:
        return row
    if "ms" not in row:
        return kept
    merged = {**kept, "ms": kept["ms"] + row["ms"]}
    for key in ("rss_growth", "search_bytes", "cell_bytes"):
        if key in kept and key in row:
            merged[key] = max(kept[key], row[key])
    return merged


def measure(name, system, cutoff, codes, workdir, timeout):
    directory = os.path.join(workdir, name)
    write_system(directory, *system, cutoff)
    rows = []
    native = {}
    # LAMMPS runs in the rounds too: its fastest per-build time of the rounds, as the native
    # codes get their fastest call.
    for _ in range(NATIVE_ROUNDS):
        for code, threads in codes:
            if code == "lammps":
                row = run_lammps(directory, directory)
            elif code not in PYTHON_CODES:
                command = [NATIVE, directory, code, str(threads), str(native_calls(len(system[0])))]
                row = run_child(command, timeout, pinned=threads == 1)
            else:
                continue
            native[code, threads] = merge_rounds(native.get((code, threads)), row)
    for code, threads in codes:
        if code in PYTHON_CODES:
            row = run_child([sys.executable, __file__, "--run", code, directory, "5"], timeout, pinned=code != "freud")
        else:
            row = native[code, threads]
        row.setdefault("code", code)
        row.setdefault("threads", threads)
        if "ms" in row:
            row["median_ms"] = float(np.median(row["ms"]))
            row["fastest_ms"] = float(np.min(row["ms"]))
        rows.append(row)
        shown = f"{row['median_ms']:.3f} ms, {row['pairs']} pairs" if "ms" in row else row.get("skipped")
        print(f"  {name}: {code} x{threads}: {shown}", flush=True)
    return {"name": name, "n": len(system[0]), "cutoff": cutoff, "box": float(np.asarray(system[1])[0, 0]),
            "periodic": system[2], "rows": rows}


# ---------------------------------------------------------------- the report
def fmt_bytes(b):
    if b is None:
        return ""
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b} B"


def box_words(result):
    periodic = result["periodic"]
    if all(periodic):
        return f"periodic box of side {result['box']:g}"
    if not any(periodic):
        return "open box"
    axes = lambda flag: " and ".join("xyz"[k] for k in range(3) if periodic[k] == flag)  # noqa: E731
    return f"periodic in {axes(True)}, open in {axes(False)}"


def table(result):
    lines = [f"### {result['label']}",
             f"{result['n']:,} points, cutoff {result['cutoff']:g}, "
             f"{box_words(result)}.",
             "", "| code | threads | ms (median) | ms (fastest) | half pairs | cell_bytes | search_bytes | peak RSS growth | note |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        if "ms" not in r:
            lines.append(f"| {r['code']} | {r['threads']} | - | - | - | | | | {r.get('skipped', '')} |")
            continue
        pairs = f"{r['pairs']:,}"
        if "pairs_inclusive" in r and r["pairs_inclusive"] != r["pairs"]:
            pairs += f" (r <= cutoff: {r['pairs_inclusive']:,})"
        note = []
        if r.get("inclusive"):
            note.append("counts r <= cutoff")
        if r.get("ran") and r["code"] == "auto":
            note.append(f"ran {r['ran']}")
        if r.get("note"):
            note.append(r["note"])
        if r["code"] == "lammps":
            note.append("Neigh time per build")
        lines.append(f"| {r['code']} | {r['threads']} | {r['median_ms']:.3f} | {r['fastest_ms']:.3f} | {pairs} | {fmt_bytes(r.get('cell_bytes'))} "
                     f"| {fmt_bytes(r.get('search_bytes'))} | {fmt_bytes(r.get('rss_growth'))} | {'; '.join(note)} |")
    return "\n".join(lines) + "\n"


def pick(result, code, threads=1):
    for r in result["rows"]:
        if r["code"] == code and r["threads"] == threads and "ms" in r:
            return r
    return None


def check_counts(result):
    """Half-pair counts must agree, each code in its own convention."""
    octree = pick(result, "octree")
    if octree is None:
        return []
    problems = []
    for r in result["rows"]:
        if "ms" not in r:
            continue
        want = octree["pairs_inclusive"] if r.get("inclusive") else octree["pairs"]
        if r["pairs"] != want:
            problems.append(f"{result['label']}: {r['code']} x{r['threads']} counted {r['pairs']:,}, octocell {want:,}")
    return problems


MARKERS = "osD^vP*Xh<>pH8dx+"


def styles(keys):
    """A colour and a marker of its own for each series (tab20's 20 colours, 17 markers)."""
    import matplotlib
    colours = matplotlib.colormaps["tab20"].colors
    return {k: dict(color=colours[2 * (n % 10) + n // 10 % 2], marker=MARKERS[n % len(MARKERS)])
            for n, k in enumerate(keys)}


def outside_legend(ax):
    """The legend beside the axes, where it hides no data."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def plot(results, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(out, exist_ok=True)
    figures = []
    series = [r for r in results if r["name"].startswith("dense_")]
    if series:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        codes = [c for c in dict.fromkeys((r["code"], r["threads"]) for s in series for r in s["rows"])]
        style = styles(codes)
        for code, threads in codes:
            xs, ys = [], []
            for s in series:
                r = pick(s, code, threads)
                if r:
                    xs.append(s["n"])
                    ys.append(r["median_ms"])
            if xs:
                ax.loglog(xs, ys, "-", label=f"{code}" + (f" x{threads}" if threads > 1 else ""),
                          **style[code, threads])
        ax.set_xlabel("particles (dense liquid, cutoff 2.5)")
        ax.set_ylabel("ms per search")
        outside_legend(ax)
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "time_vs_n.png"), dpi=120, bbox_inches="tight")
        figures.append("time_vs_n.png")
    series = sorted([r for r in results if r["name"].startswith("droplet_")], key=lambda r: r["box"])
    if series:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.5))
        codes = [c for c, t in dict.fromkeys((r["code"], r["threads"]) for s in series for r in s["rows"]) if t == 1]
        style = styles(codes + [f"{c} cell_bytes" for c in ("octree", "grid")])
        for code in codes:
            pts = [(s["box"] ** 3, pick(s, code)) for s in series]
            pts = [(v, r) for v, r in pts if r]
            if pts:
                a1.loglog([v for v, _ in pts], [r["median_ms"] for _, r in pts], "-", label=code, **style[code])
                a2.loglog([v for v, _ in pts], [max(r["rss_growth"], 1e5) for _, r in pts], "-", label=code,
                          **style[code])
        for code in ("octree", "grid"):
            pts = [(s["box"] ** 3, pick(s, code)) for s in series]
            pts = [(v, r) for v, r in pts if r]
            a2.loglog([v for v, _ in pts], [r["cell_bytes"] for _, r in pts], "--", label=f"{code} cell_bytes",
                      **style[f"{code} cell_bytes"])
        a1.set_xlabel("box volume (20,000-particle droplet)")
        a1.set_ylabel("ms per search")
        a2.set_xlabel("box volume")
        a2.set_ylabel("bytes (peak RSS growth; octocell cell_bytes)")
        for a in (a1, a2):
            a.grid(True, which="both", alpha=0.3)
            outside_legend(a)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "droplet_vs_volume.png"), dpi=120, bbox_inches="tight")
        figures.append("droplet_vs_volume.png")
    return figures


def targets(results):
    """The issue's targets, as ratios measured side by side in this run."""
    by = {r["name"]: r for r in results}
    lines = []

    # Fastest calls: on a shared machine the medians carry other tenants' load.
    def ratio(a, b):
        return a["fastest_ms"] / b["fastest_ms"] if a and b else float("nan")

    d = by.get("dense_32768")
    if d:
        octree, grid, linkcell, lammps = pick(d, "octree"), pick(d, "grid"), pick(d, "linkcell"), pick(d, "lammps")
        two = pick(d, "octree", 2)
        auto = pick(d, "auto")
        best = min((r for r in (octree, grid, auto) if r), key=lambda r: r["fastest_ms"])
        lines += [
            f"| dense liquid: octocell ({best['code']}) / linkcell, one thread | <= 0.8 | {ratio(best, linkcell):.2f} |",
            f"| dense liquid: octocell ({best['code']}) / LAMMPS per build | <= 0.4 | {ratio(best, lammps):.2f} |",
            f"| dense liquid: octree / octocell's grid | <= 1.05 | {ratio(octree, grid):.2f} |",
            f"| dense liquid: octree, 1 thread / 2 threads | >= 1.7 | {ratio(octree, two):.2f} |",
        ]
    big, tight = by.get("droplet_1000"), next((r for n, r in by.items() if n.startswith("droplet_") and
                                               r["box"] == min(x["box"] for k, x in by.items() if k.startswith("droplet_"))), None)
    if big and tight:
        o_big, o_tight = pick(big, "octree"), pick(tight, "octree")
        peers = [r for r in big["rows"] if "ms" in r and r["code"] not in ("octree", "grid", "auto", "octocell-python")]
        fastest = min(peers, key=lambda r: r["fastest_ms"]) if peers else None
        lines += [
            f"| droplet: time in the 1000 box / in a box of side {tight['box']:g} (octree) | <= 1.2 | {ratio(o_big, o_tight):.2f} |",
            f"| droplet: search_bytes in the 1000 box / tight box | <= 1.2 | "
            f"{o_big['search_bytes'] / o_tight['search_bytes']:.2f} |",
        ]
        if fastest:
            lines.append(f"| droplet in the 1000 box: fastest peer ({fastest['code']}) / octree | >= 5 | "
                         f"{fastest['fastest_ms'] / o_big['fastest_ms']:.1f} |")
    return lines + performance_targets(by, ratio)


def performance_targets(by, ratio):
    """The performance issue's (12) targets: octocell's fastest algorithm on one thread against
    the fastest peer named, the octree against octocell's fastest, and two threads."""
    lines = []

    def fastest_octocell(system):
        rows = [r for r in (pick(system, c) for c in ("octree", "grid", "auto")) if r]
        return min(rows, key=lambda r: r["fastest_ms"]) if rows else None

    for name, peer, goal in [("dense_1000", "linkcell", 0.6), ("dense_32768", "linkcell", 0.6),
                             ("dense_250047", "linkcell", 0.6), ("gas", "lammps", 0.6),
                             ("gas_100000", "lammps", 0.6), ("floor", "lammps", 0.5), ("slab", "lammps", 0.5)]:
        system = by.get(name)
        if not system:
            continue
        best, octree = fastest_octocell(system), pick(system, "octree")
        label = system["label"]
        lines += [
            f"| {label}: octocell ({best['code']}) / {peer} | <= {goal} | {ratio(best, pick(system, peer)):.2f} |",
            f"| {label}: octree / octocell ({best['code']}) | <= 1.2 | {ratio(octree, best):.2f} |",
        ]
    for name in ("dense_32768", "dense_1000000"):
        system = by.get(name)
        one, two = (pick(system, "octree"), pick(system, "octree", 2)) if system else (None, None)
        if one and two:
            lines += [
                f"| {system['label']}: octree, 1 thread / 2 threads | >= 1.8 | {ratio(one, two):.2f} |",
                f"| {system['label']}: octree search_bytes, 2 threads / 1 | <= 1.25 | "
                f"{two['search_bytes'] / one['search_bytes']:.2f} |",
            ]
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", nargs=3, metavar=("CODE", "DIR", "REPEATS"), help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true", help="small systems only")
    parser.add_argument("--out", default=os.path.join(ROOT, "docs"))
    parser.add_argument("--timeout", type=float, default=600)
    args = parser.parse_args()
    if args.run:
        print(json.dumps(run_python_code(args.run[0], args.run[1], int(args.run[2]))))
        return
    subprocess.run(["cargo", "build", "--profile", "lto", "--quiet", "--bin", "bench_native", "-p", "octocell-tools"],
                   cwd=ROOT, check=True)
    for build in (["-p", "octocell-c"], ["-p", "octocell-sph"]):
        subprocess.run(["cargo", "build", "--release", "--quiet", *build], cwd=ROOT, check=True)
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check", os.path.join(ROOT, "python")],
                   check=True)
    native = [("octree", 1), ("octree", 2), ("grid", 1), ("grid", 2), ("auto", 1), ("linkcell", 1)]
    peers = [("octocell-python", 1), ("lammps", 1)] + [(c, 1) for c in PYTHON_CODES[1:]]
    everything = native + peers
    workdir = tempfile.mkdtemp(prefix="octocell-bench-")
    plan = []
    sizes = [64, 1000, 10648] if args.quick else [64, 1000, 10648, 32768, 97336, 250047, 1000000]
    for n in sizes:
        plan.append((f"dense_{n}", f"Dense liquid, {n:,} particles", dense(n), 2.5, everything))
    plan.append(("gas", "Dilute gas, 10,000 particles (density 0.01)", gas(), 2.5, everything))
    if not args.quick:
        plan.append(("gas_100000", "Dilute gas, 100,000 particles (density 0.005)", gas(100_000, 0.005), 2.5,
                     everything))
    sides = [tight_side(), 100.0] if args.quick else [tight_side(), 100.0, 300.0, 1000.0]
    for side in sides:
        plan.append((f"droplet_{side:g}", f"Droplet of 20,000 in a periodic box of side {side:g}", droplet(side=side),
                     2.5, everything))
    if not args.quick:
        plan.append(("two_droplets", "Two droplets of 10,000 in a periodic box of side 2000", two_droplets(), 2.5,
                     everything))
        plan.append(("floor", "Floor of wall particles under a falling sheet (open box)", floor_and_sheet(), 1.0,
                     everything))
        plan.append(("slab", "Slab of 2,000 particles, periodic in x and y, open in z", slab(), 2.5, everything))
        frame, cutoff = dam_break_frame(workdir)
        plan.append(("dam_break", "Dam-break tank, examples/sph frame at t = 0.25 s (14,643 particles)", frame,
                     cutoff, everything))
    results = []
    started = time.time()
    try:
        for name, label, system, cutoff, codes in plan:
            print(f"{label}:", flush=True)
            result = measure(name, system, cutoff, codes, workdir, args.timeout)
            result["label"] = label
            results.append(result)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    figures = plot(results, os.path.join(args.out, "benchmarks"))
    problems = [p for r in results for p in check_counts(r)]
    write_report(results, figures, problems, time.time() - started, args)
    with open(os.path.join(args.out, "benchmarks", "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    print("\n".join(problems) or "pair counts agree")


def write_report(results, figures, problems, seconds, args):
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "")
    lines = ["# Benchmarks: octocell and the codes users would otherwise pick", "",
             "Generated by `python3 scripts/benchmarks.py` "
             f"({'--quick, ' if args.quick else ''}{seconds / 60:.0f} minutes) on {os.cpu_count()} cores ({cpu}). "
             "Every code ran in its own process on the same positions; native codes: 15 calls (100 below 10,000 points, 1,000 below 500) in each of 3 alternating rounds, "
             "Python: 5 whole calls including output arrays (ASE fewer), LAMMPS: its Neigh time per build over 20 steps, in each of the 3 rounds "
             "(serial `lmp`, `neighbor 0.0 bin`, `neigh_modify every 1 delay 0 check no`, `pair_style zero`). "
             f"Every one-thread run was pinned to core {ONE_CORE}, the same for every code; two-thread runs and "
             "freud had every core. "
             "Half lists everywhere (full lists halved). `cell_bytes` is what octocell's cells take, "
             "`search_bytes` everything its search held; peak RSS growth is each process's peak resident "
             "set over its state before the calls (for LAMMPS: over a run that only reads the data file). "
             "The machine is shared: compare figures within this run only.", ""]
    lines += ["## Targets (ratios measured side by side in this run)", "",
              "Ratios of the fastest of each code's calls (medians are in the tables below).", "",
              "| target | goal | measured |", "|---|---|---|"]
    lines += targets(results) + [""]
    lines += ["## Pair counts", "", "Each count is compared with octocell's in the code's own convention (r < cutoff, "
              "or r <= cutoff for LAMMPS and scipy; octocell gives both)." + (" All agree." if not problems else
              " These differ:\n\n" + "\n".join(f"- {p}" for p in problems) + "\n\n"
              "freud computes in float32 (pairs within rounding of the cutoff come and go). On the floor, "
              "a lattice of spacing 1.0 with cutoff 1.0 puts 79,400 pairs exactly at r = cutoff (octocell: "
              "76,233 strict, 155,633 inclusive, matching ASE/vesin and LAMMPS/scipy); matscipy and "
              "matscipy-neighbours map positions to fractional coordinates of the cell they are given "
              "(here the bounding box), and the rounding puts part of those pairs on either side."), ""]
    lines += ["## Plots", ""] + [f"![{f}](benchmarks/{f})" for f in figures] + [""]
    lines += ["## Systems", ""] + [table(r) for r in results]
    with open(os.path.join(args.out, "benchmarks.md"), "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
