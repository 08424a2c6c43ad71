#!/usr/bin/env python3
"""octocell's pair lists against ASE and LAMMPS, every algorithm, half and full lists.

Writes docs/validation.md, or the file given as its argument (a table of system x reference x algorithm x list with missing, extra
and duplicate pair counts) and exits non-zero on any difference. ASE is compared with the strict
test r < cutoff, LAMMPS with the inclusive one (it builds lists with rsq <= cutneighsq). A
reference that cannot represent or fit a system is said so in the table.

Run from the repository root: python3 tests/python/validation.py [REPORT]
"""
import multiprocessing as mp
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
import octocell  # noqa: E402

ALGORITHMS = ["octree", "grid", "auto"]
RNG = np.random.default_rng(2013)


# ---------------------------------------------------------------- systems
def gas(n, density):
    side = (n / density) ** (1 / 3)
    return RNG.random((n, 3)) * side, np.eye(3) * side, [True] * 3


def fcc_ball(n, density, centre, jitter=0.05):
    a = (4 / density) ** (1 / 3)
    radius = (3 * n / (4 * np.pi * density)) ** (1 / 3)
    m = int(radius / a) + 2
    g = np.arange(-m, m + 1)
    cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = (cells[:, None, :] + basis[None]).reshape(-1, 3) * a
    sites = sites[np.argsort((sites ** 2).sum(1), kind="stable")][:n]
    return sites + centre + RNG.uniform(-jitter, jitter, sites.shape)


def droplet(n, side, periodic=True):
    # Open: no cell at all, as an isolated droplet is given to ASE.
    return fcc_ball(n, 0.8442, np.full(3, side / 2)), np.eye(3) * side if periodic else np.zeros((3, 3)), [periodic] * 3


def two_droplets(n, side):
    a = fcc_ball(n // 2, 0.8442, np.full(3, side * 0.25))
    b = fcc_ball(n - n // 2, 0.8442, np.full(3, side * 0.75))
    return np.vstack([a, b]), np.eye(3) * side, [True] * 3


def dense_liquid(n):
    side = (n / 0.8442) ** (1 / 3)
    a = (4 / 0.8442) ** (1 / 3)
    k = round(side / a)
    g = np.arange(k)
    cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = (cells[:, None, :] + basis[None]).reshape(-1, 3) * a
    side = k * a
    x = (sites + RNG.uniform(-0.3, 0.3, sites.shape)) % side
    return x, np.eye(3) * side, [True] * 3


def slab(n):
    lx = 20.0
    x = RNG.random((n, 3)) * [lx, lx, 6.0] + [0, 0, 20.0]
    return x, np.diag([lx, lx, 60.0]), [True, True, False]


def small_triclinic():
    cell = np.array([[4.0, 0, 0], [1.5, 4.0, 0], [0.8, -1.2, 4.5]])
    return RNG.random((24, 3)) @ cell, cell, [True] * 3


def lattice():
    g = np.arange(8.0)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return x, np.eye(3) * 8.0, [True] * 3


SYSTEMS = [
    ("gas rho 0.002", lambda: gas(2000, 0.002), 2.5),
    ("gas rho 0.01", lambda: gas(2000, 0.01), 2.5),
    ("gas rho 0.05", lambda: gas(2000, 0.05), 2.5),
    ("droplet, periodic box 500", lambda: droplet(3000, 500.0), 2.5),
    ("droplet, open", lambda: droplet(3000, 500.0, periodic=False), 2.5),
    ("two droplets, periodic box 2000", lambda: two_droplets(3000, 2000.0), 2.5),
    ("dense liquid rho 0.8442", lambda: dense_liquid(4000), 2.5),
    ("slab, periodic x y", lambda: slab(1500), 2.5),
    ("small triclinic, cutoff 3.0 > half width", small_triclinic, 3.0),
    ("simple cubic lattice, cutoff 1.0 = spacing", lattice, 1.0),
    ("simple cubic lattice, cutoff 2.0", lattice, 2.0),
]


# ---------------------------------------------------------------- comparison
def canonical(i, j, s):
    """Half-list keys: the smaller of (i, j, S) and (j, i, -S)."""
    a = (int(i), int(j), tuple(int(v) for v in s))
    b = (int(j), int(i), tuple(-int(v) for v in s))
    return min(a, b)


def compare(reference, ours):
    """Counts of pairs missing from ours, extra in ours, and duplicated in ours."""
    ref, got = Counter(reference), Counter(ours)
    missing = sum((ref - got).values())
    extra = sum((got - ref).values())
    duplicates = sum(c - 1 for c in got.values() if c > 1)
    return missing, extra, duplicates


def octocell_keys(x, cell, pbc, cutoff, algorithm, full, inclusive):
    i, j, S, d, D = octocell.neighbor_list("ijSdD", positions=x, cell=cell, pbc=pbc, cutoff=cutoff, full=full,
                                           inclusive=inclusive, algorithm=algorithm, sort=False)
    if full:
        keys = [(int(a), int(b), tuple(int(v) for v in s)) for a, b, s in zip(i, j, S)]
    else:
        keys = [canonical(a, b, s) for a, b, s in zip(i, j, S)]
    return keys, (i, j, S, d, D)


# ---------------------------------------------------------------- ASE
def _ase_worker(x, cell, pbc, cutoff, queue):
    import resource

    limit = 6 << 30  # ASE's bins over a huge box would take the machine down: cap it
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        from ase import Atoms
        from ase.neighborlist import neighbor_list

        atoms = Atoms("X%d" % len(x), positions=x, cell=cell, pbc=pbc)
        queue.put(("ok", neighbor_list("ijdDS", atoms, cutoff)))
    except MemoryError:
        queue.put(("fail", "out of memory (over 6 GiB)"))
    except Exception as e:  # noqa: BLE001 - the table reports whatever ASE says
        queue.put(("fail", f"{type(e).__name__}: {e}"[:120]))


def in_child(worker, args, timeout=600):
    """Runs worker(*args, queue) in a forked process; returns what it put in the queue, or None
    if it died first. The queue is read before joining: a large result would otherwise block
    the child from exiting."""
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    p = ctx.Process(target=worker, args=(*args, queue))
    p.start()
    result = None
    deadline = time.time() + timeout
    while result is None and time.time() < deadline and (p.is_alive() or not queue.empty()):
        try:
            result = queue.get(timeout=0.5)
        except Exception:  # noqa: BLE001 - queue.Empty
            pass
    p.join(5)
    if p.is_alive():
        p.kill()
    return result, p.exitcode


def run_ase(x, cell, pbc, cutoff):
    result, code = in_child(_ase_worker, (x, cell, pbc, cutoff))
    return result if result is not None else ("fail", f"did not finish (exit code {code})")


# ---------------------------------------------------------------- LAMMPS
def run_lammps(x, cell, pbc, cutoff, full):
    """LAMMPS's own list with its default bins (half the cutoff); when LAMMPS refuses a huge
    box for too many bins, again with bins of 10 cutoffs, said so in the note."""
    result = run_lammps_binned(x, cell, pbc, cutoff, full, None)
    if result[0] != "ok" and "Too many neighbor bins" in result[1]:
        retry = run_lammps_binned(x, cell, pbc, cutoff, full, 10 * cutoff)
        if retry[0] == "ok":
            return ("ok", retry[1], retry[2], f"LAMMPS refused its default bins ({result[1]}); bins of {10 * cutoff}")
        return result
    return result


def run_lammps_binned(x, cell, pbc, cutoff, full, binsize, types=None):
    """LAMMPS's own neighbour list in a child process: Debian's LAMMPS is built without C++
    exceptions, so an error of LAMMPS ends the process; its screen output says why."""
    import tempfile

    screen = tempfile.NamedTemporaryFile(suffix=".lammps.txt", delete=False).name
    result, code = in_child(_lammps_worker, (x, cell, pbc, cutoff, full, binsize, screen, types))
    if result is None:
        text = Path(screen).read_text(errors="replace") if Path(screen).exists() else ""
        errors = [line for line in text.splitlines() if "ERROR" in line]
        result = ("fail", errors[0].strip()[:120] if errors else f"exited with code {code}")
    Path(screen).unlink(missing_ok=True)
    return result


def _lammps_worker(x, cell, pbc, cutoff, full, binsize, screen, types, queue):
    queue.put(_lammps_list(x, cell, pbc, cutoff, full, binsize, screen, types))


def _lammps_list(x, cell, pbc, cutoff, full, binsize, screen, types=None):
    """LAMMPS's own neighbour list of pair style zero, ghosts mapped back to (owner, shift).
    With `types` = (a type per point from 0, a symmetric matrix), a cutoff per pair of types
    (`pair_coeff I J cutoff`) and `cutoff` the largest. (`neighbor multi` crashes Debian's 2021
    LAMMPS when its list is read through the Python module: the bins are LAMMPS's default.)"""
    sys.path.append("/usr/lib/python3/dist-packages")  # Debian's lammps module, after our numpy
    try:
        from lammps import lammps
    except ImportError as e:
        return "fail", f"lammps module not importable: {e}"
    if abs(cell[0, 1]) + abs(cell[0, 2]) + abs(cell[1, 2]) > 0:
        return "fail", "cell is not lower triangular"
    lmp = lammps(cmdargs=["-log", "none", "-screen", screen, "-nocite"])
    try:
        lo = np.zeros(3)
        hi = np.diag(cell).copy() if any(pbc) else np.zeros(3)
        for k in range(3):
            if not pbc[k]:  # open axes: a fixed boundary around the points
                lo[k], hi[k] = x[:, k].min() - 1.0, x[:, k].max() + 1.0
        xy, xz, yz = cell[1, 0], cell[2, 0], cell[2, 1]
        # An orthogonal box as a block: a prism, even untilted, round-trips positions through
        # fractional coordinates.
        region = f"prism {lo[0]} {hi[0]} {lo[1]} {hi[1]} {lo[2]} {hi[2]} {xy} {xz} {yz}"
        if xy == xz == yz == 0:
            region = f"block {lo[0]} {hi[0]} {lo[1]} {hi[1]} {lo[2]} {hi[2]}"
        boundary = " ".join("p" if p else "f" for p in pbc)
        n_types = 1 if types is None else len(types[1])
        if types is None:
            coeffs, style, type_of = "pair_coeff * *", "bin", [1] * len(x)
        else:
            m = types[1]
            coeffs = "\n".join(f"pair_coeff {a + 1} {b + 1} {m[a][b]!r}" for a in range(n_types)
                               for b in range(a, n_types))
            style, type_of = "bin", [int(t) + 1 for t in types[0]]
        lmp.commands_string(f"""
            units lj
            atom_style atomic
            atom_modify map array sort 0 0.0
            boundary {boundary}
            region box {region}
            create_box {n_types} box
            mass * 1.0
            pair_style zero {cutoff}
            {coeffs}
            compute full all coord/atom cutoff {cutoff}
            neighbor 0.0 {style}
            neigh_modify every 1 delay 0 check no {f"binsize {binsize}" if binsize else ""}
            comm_modify cutoff {cutoff + 1.0}
        """)
        n = len(x)
        lmp.create_atoms(n, list(range(1, n + 1)), type_of, x.reshape(-1).tolist())
        lmp.command("run 0 post no")
        nlocal = lmp.extract_global("nlocal")
        nghost = lmp.extract_global("nghost")
        pos = np.array(lmp.numpy.extract_atom("x", nelem=nlocal + nghost, dim=3), dtype=float)
        tag = np.array(lmp.numpy.extract_atom("id", nelem=nlocal + nghost), dtype=int)
        owner = np.empty(n, dtype=int)
        owner[tag[:nlocal] - 1] = np.arange(nlocal)
        moved = float(np.abs(pos[owner] - x).max())
        if moved > 1e-9:
            return "fail", f"LAMMPS moved atoms by {moved:.1e} when creating them"
        h = np.array([[hi[0] - lo[0], 0, 0], [xy, hi[1] - lo[1], 0], [xz, yz, hi[2] - lo[2]]])
        hinv = np.linalg.inv(h)
        if full:
            # coord/atom asks for LAMMPS's full list (pair style zero of this LAMMPS version has
            # no 'full' keyword); extracting its values builds the list.
            from lammps import LMP_STYLE_ATOM, LMP_TYPE_VECTOR

            lmp.numpy.extract_compute("full", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)
            idx = lmp.find_compute_neighlist("full")
        else:
            idx = lmp.find_pair_neighlist("zero")
        nl = lmp.numpy.get_neighlist(idx)
        keys = []
        for ii in range(nl.size):
            iatom, neighbors = nl.get(ii)
            ti = tag[iatom] - 1
            for jatom in neighbors:
                tj = tag[jatom] - 1
                s = np.rint((pos[jatom] - pos[owner[tj]]) @ hinv).astype(int)
                keys.append((int(ti), int(tj), tuple(int(v) for v in s)) if full else canonical(ti, tj, s))
        return "ok", keys, moved
    except Exception as e:  # noqa: BLE001 - the table reports whatever LAMMPS says
        return "fail", str(e).splitlines()[0][:120] if str(e) else type(e).__name__
    finally:
        lmp.close()


# ---------------------------------------------------------------- cutoffs per type
def two_sizes(n, side, ratio, periodic, tilt=0.0):
    """Points of two types: one in ten of the larger size, a cutoff matrix of sums of radii."""
    cell = np.array([[side, 0, 0], [tilt * side, side, 0], [-tilt * side, tilt * side, side]])
    x = RNG.random((n, 3)) @ cell
    types = (np.arange(n) % 10 == 0).astype(int)
    r = np.array([0.6, 0.6 * ratio])
    return x, cell, periodic, types, r[:, None] + r[None, :]


def three_types(n, side):
    """Three types and a matrix that is no sum of radii (type 2 meets type 0 only)."""
    cell = np.eye(3) * side
    types = RNG.integers(0, 3, n)
    matrix = np.array([[1.2, 2.9, 4.0], [2.9, 1.0, 0.0], [4.0, 0.0, 0.5]])
    return RNG.random((n, 3)) * side, cell, [True, True, False], types, matrix


TYPE_SYSTEMS = [
    ("two sizes 1:5, periodic", lambda: two_sizes(3000, 40.0, 5, [True] * 3)),
    ("two sizes 1:10, triclinic", lambda: two_sizes(3000, 60.0, 10, [True] * 3, 0.2)),
    ("two sizes 1:5, open", lambda: two_sizes(2000, 40.0, 5, [False] * 3)),
    ("three types, non-additive matrix, periodic x y", lambda: three_types(3000, 30.0)),
]


def octocell_type_keys(x, cell, pbc, types, matrix, algorithm):
    """octocell's half list with a cutoff per pair of types, inclusive (LAMMPS's test)."""
    nl = octocell.NeighborList(None, algorithm=algorithm, inclusive=True, n_threads=1)
    i, j, S = nl.compute(x, cell, pbc, "ijS", types=types, type_cutoffs=matrix)
    return [canonical(a, b, s) for a, b, s in zip(i, j, S)]


def validate_types(rows):
    """LAMMPS's own half list with `pair_coeff` per pair of types against octocell's search with
    the same matrix."""
    failures = 0
    for name, build in TYPE_SYSTEMS:
        x, cell, pbc, types, matrix = build()
        cutoff = float(matrix.max())
        status, result, *_ = run_lammps_binned(x, cell, pbc, cutoff, False, None, (types, matrix.tolist()))
        for algorithm in ALGORITHMS + ["brute_force"]:
            if status != "ok":
                rows.append((name, len(x), "LAMMPS per type", algorithm, "half", None, result))
                continue
            counts = compare(result, octocell_type_keys(x, cell, pbc, types, matrix, algorithm))
            rows.append((name, len(x), "LAMMPS per type", algorithm, "half", counts, f"{len(result)} pairs"))
            failures += sum(counts) > 0
    return failures


# ---------------------------------------------------------------- main
def main():
    rows, failures = [], 0
    started = time.time()
    for name, build, cutoff in SYSTEMS:
        x, cell, pbc = build()
        # ASE: strict, full list; distances and vectors too.
        status, result = run_ase(x, cell, pbc, cutoff)
        if status == "ok":
            i, j, d, D, S = result
            ref_full = [(int(a), int(b), tuple(int(v) for v in s)) for a, b, s in zip(i, j, S)]
            ref_half = sorted(set(canonical(a, b, s) for a, b, s in zip(i, j, S)))
            ref_geom = {k: (dd, DD) for k, dd, DD in zip(ref_full, d, D)}
        for algorithm in ALGORITHMS:
            for full in (False, True):
                label = "full" if full else "half"
                if status != "ok":
                    rows.append((name, len(x), "ASE", algorithm, label, None, result))
                    continue
                keys, (oi, oj, oS, od, oD) = octocell_keys(x, cell, pbc, cutoff, algorithm, full, False)
                counts = compare(ref_full if full else ref_half, keys)
                worst = 0.0
                if full:
                    for k, dd, DD in zip(keys, od, oD):
                        if k in ref_geom:
                            rd, rD = ref_geom[k]
                            scale = max(rd, 1e-300)
                            worst = max(worst, abs(dd - rd) / scale, float(np.abs(DD - rD).max()) / scale)
                    if worst > 1e-12:
                        counts = counts + (f"distance/vector differ by {worst:.1e} relative",)
                rows.append((name, len(x), "ASE", algorithm, label, counts, f"max rel. diff {worst:.1e}" if full else ""))
                failures += sum(counts[:3]) > 0 or len(counts) > 3
        # LAMMPS: inclusive.
        lammps_half = None
        for full in (False, True):
            label = "full" if full else "half"
            status, result, *extra_info = run_lammps(x, cell, pbc, cutoff, full)
            moved = extra_info[:1]
            binned = extra_info[1] if len(extra_info) > 1 else ""
            if status == "ok" and not full:
                lammps_half = set(result)
            for algorithm in ALGORITHMS:
                if status != "ok":
                    rows.append((name, len(x), "LAMMPS", algorithm, label, None, result))
                    continue
                try:
                    keys, (_, _, _, od, _) = octocell_keys(x, cell, pbc, cutoff, algorithm, full, True)
                except ValueError as e:
                    # The dense grid's documented limit (2^28 cells); anything else is a failure.
                    if algorithm != "grid" or "dense grid would need" not in str(e):
                        raise
                    rows.append((name, len(x), "LAMMPS", algorithm, label, None, f"octocell's GRID refuses: {e}"))
                    continue
                missing, extra, duplicates = compare(result, keys)
                note = f"{len(result)} pairs" + (f"; LAMMPS rounded positions by {moved[0]:.0e}" if moved[0] else "")
                note += f"; {binned}" if binned else ""
                if full and extra and lammps_half is not None:
                    # LAMMPS's full (occasional) list drops some pairs lying exactly at r = cutoff
                    # that its own half list holds: count those apart, they are not ours.
                    got = Counter(result)
                    quirk = sum(1 for k, d in zip(keys, od) if got[k] == 0 and d == cutoff
                                and canonical(k[0], k[1], k[2]) in lammps_half)
                    extra -= quirk
                    note += (f"; {quirk} pairs at exactly r = cutoff are in LAMMPS's half list but not in its "
                             f"full list (not counted as extra)")
                counts = (missing, extra, duplicates)
                rows.append((name, len(x), "LAMMPS", algorithm, label, counts, note))
                failures += sum(counts) > 0
        print(f"{name}: done after {time.time() - started:.0f} s", flush=True)
    failures += validate_types(rows)

    # The report goes where the first argument says (the test command compares it with the
    # committed docs/validation.md), else to docs/validation.md itself.
    out = Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else ROOT / "docs" / "validation.md"
    with open(out, "w") as f:
        f.write("# Validation against ASE and LAMMPS\n\n")
        f.write("Generated by `python3 tests/python/validation.py` (run by `scripts/test-all.sh`). ")
        f.write("ASE `neighbor_list('ijdDS')` is compared with octocell's strict test (r < cutoff), ")
        f.write("LAMMPS's own list of `pair_style zero` (read through `lammps_find_pair_neighlist`, ")
        f.write("ghosts mapped back to their owner and image shift) with the inclusive test ")
        f.write("(LAMMPS builds lists with rsq <= cutneighsq). Pairs are (i, j, S) triples; a half ")
        f.write("list is compared as unordered pairs. Distances and vectors of full lists are compared ")
        f.write("with ASE's to 1e-12 relative. Systems with a cutoff per type are compared with LAMMPS's ")
        f.write("half list of `pair_style zero` with `pair_coeff I J cutoff` per pair of types ")
        f.write("against octocell's search with the same matrix (`types=`, ")
        f.write("`type_cutoffs=`, inclusive).\n\n")
        f.write("| system | N | cutoff | reference | algorithm | list | missing | extra | duplicates | note |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|\n")
        cutoffs = {name: c for name, _, c in SYSTEMS} | {name: "per type" for name, _ in TYPE_SYSTEMS}
        for name, n, ref, algorithm, label, counts, note in rows:
            if counts is None:
                who = "" if note.startswith("octocell") else f"{ref} cannot: "
                f.write(f"| {name} | {n} | {cutoffs[name]} | {ref} | {algorithm} | {label} | - | - | - | "
                        f"{who}{note} |\n")
            else:
                f.write(f"| {name} | {n} | {cutoffs[name]} | {ref} | {algorithm} | {label} | {counts[0]} | "
                        f"{counts[1]} | {counts[2]} | {note} |\n")
    compared = sum(1 for r in rows if r[5] is not None)
    print(f"wrote {out}: {compared} comparisons, {failures} with differences in {time.time() - started:.0f} s")
    print(f"validation: {compared - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
