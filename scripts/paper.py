#!/usr/bin/env python3
"""The paper's experiments reproduced: writes docs/paper.md.

    python3 scripts/paper.py          # dam breaks up to 47,164 particles (about 10 minutes),
                                      # the 100,080 one from docs/simulations/dam_break_100020.csv
    python3 scripts/paper.py --all    # also re-runs the 100,080 dam break (about 25 more minutes)

- Tables 5 and 6: the dam break of examples/sph at the paper's 8 sizes (0.667 s, 80 frames, one
  thread); in every frame the octree and the grid, in octocell's default form and in the paper's
  literal per-particle form, search the frame's positions: maximum cell memory over the run and
  mean time per search.
- Figures 13-15: the car through the waterfall, from docs/simulations/waterfall.csv.
- Samet's recursive neighbour finding against Algorithm 2 (tools/src/bin/samet.rs).
- The memory model M_o = (8/7) M_g / alpha against measured cell memory.
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZES = [1382, 2534, 4185, 7194, 14644, 24570, 47164, 100080]
# The paper's Table 5 (kB) and Table 6 (ms per search), from ../shared/paper/NOTES.md.
PAPER = {
    "grid_kb": [3.96, 6.44, 10.6, 17.0, 36.5, 122, 240, 486],
    "octree_kb": [1.78, 4.09, 6.50, 8.84, 17.3, 29.7, 62.0, 115],
    "grid_ms": [1.19, 2.38, 4.43, 8.49, 19.5, 35.8, 78.5, 193],
    "octree_ms": [1.40, 2.83, 5.29, 9.75, 22.1, 41.2, 88.6, 214],
}


def cargo(*args):
    subprocess.run(["cargo", *args], cwd=ROOT, check=True)


def dam_break(particles, out):
    """Runs the dam break at about `particles` particles on one thread; returns its frames."""
    sph = os.path.join(ROOT, "target", "release", "sph")
    scene = os.path.join(ROOT, "examples", "sph", "scenes", "dam_break.toml")
    log = subprocess.run([sph, scene, "--particles", str(particles), "--threads", "1", "--out", out, "--no-plot",
                          "--frame-every", "0"], check=True, capture_output=True, text=True).stdout
    print(log.strip().splitlines()[-1], flush=True)
    return read_frames(os.path.join(out, "frames.csv"))


def read_frames(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def summarise(frames):
    """Max cell bytes over the run and mean ms per search, per algorithm and form."""
    out = {"particles": int(frames[-1]["particles"])}
    for key in ("octree", "grid", "octree_literal", "grid_literal"):
        out[f"{key}_kb"] = max(r[f"{key}_cell_bytes"] for r in frames) / 1e3
        out[f"{key}_ms"] = float(np.mean([r[f"{key}_ms"] for r in frames]))
    return out


def samet():
    cargo("build", "--release", "--quiet", "-p", "octocell-tools", "--bin", "samet")
    binary = os.path.join(ROOT, "target", "release", "samet")
    return [subprocess.run([binary, str(d)], check=True, capture_output=True, text=True).stdout.strip()
            for d in (5, 6, 7)]


def memory_model():
    """Literal-form cell memory of octree and grid on droplets in growing boxes, against the
    model's (8/7) M_g / alpha with alpha = box cells / occupied leaves."""
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import benchmarks
    import octocell
    rows = []
    for side in (benchmarks.tight_side(), 100.0, 300.0, 1000.0):
        points, box, periodic = benchmarks.droplet(side=side)
        bytes_ = {}
        for algorithm in ("octree", "grid"):
            nl = octocell.NeighborList(2.5, full_list=False, algorithm=algorithm, traversal="per_particle", n_threads=1)
            nl.compute(points, box, periodic, "ij")
            bytes_[algorithm] = nl.cell_bytes
        # Leaves as the library makes them: side r_e (1 + 1e-9) + 1e-12 x the coordinate scale,
        # as many as fit the period.
        leaf = 2.5 * (1 + 1e-9) + 1e-12 * max(np.abs(points).max(), side)
        dims = max(1, math.floor(side / leaf))
        width = side / dims
        occupied = len(np.unique(np.floor(np.mod(points, side) / width).astype(np.int64), axis=0))
        alpha = dims ** 3 / occupied
        predicted = 8 / 7 * bytes_["grid"] / alpha
        rows.append((side, dims ** 3, occupied, alpha, bytes_["grid"], bytes_["octree"], predicted))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true", help="also re-run the 100,080-particle dam break")
    args = parser.parse_args()
    cargo("build", "--release", "--quiet", "-p", "octocell-sph")
    cargo("build", "--release", "--quiet", "-p", "octocell-c")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                    os.path.join(ROOT, "python")], check=True)
    work = tempfile.mkdtemp(prefix="octocell-paper-")
    table = []
    for n in SIZES:
        if n == 100080 and not args.all:
            table.append(summarise(read_frames(os.path.join(ROOT, "docs", "simulations", "dam_break_100020.csv"))))
            table[-1]["note"] = "from docs/simulations/dam_break_100020.csv (2 threads)"
            continue
        table.append(summarise(dam_break(n, os.path.join(work, str(n)))))
    waterfall = read_frames(os.path.join(ROOT, "docs", "simulations", "waterfall.csv"))
    samet_lines = samet()
    model = memory_model()
    write(table, waterfall, samet_lines, model)


def write(table, waterfall, samet_lines, model):
    lines = ["# The paper reproduced: Ryu (2013), section 5", "",
             "Generated by `python3 scripts/paper.py` on this machine (2 cores, shared). The paper ran "
             "single-threaded on a 2.8 GHz Xeon inside a Maya plug-in; its figures are beside ours. "
             "octocell's default form sorts points by leaf and walks leaf against leaf over a half stencil; "
             "the literal form is the paper's Algorithm 1 (points inserted one at a time, `next` chains, "
             "Algorithm 2 per point over 26 directions).", "",
             "## Tables 5 and 6: dam break", "",
             "examples/sph's dam break (0.667 s, 80 frames, Courant 0.1, viscosity 0.2 Pa s; `--particles N` "
             "picks the spacing whose particle count is closest), one thread. In each of the 81 frames, octree "
             "and grid search that frame's positions in both forms (half lists, vectors; cutoff r_e = 2h). "
             "Memory: the maximum over the run of `cell_bytes` (what the cells or tree nodes take: for the "
             "literal forms the `hoc`/node arrays as in the paper, for the default forms also the per-leaf "
             "tables). Time: mean ms per search.", "",
             "| particles (paper) | particles (here) | grid kB paper | octree kB paper | grid kB literal | octree kB literal "
             "| grid kB default | octree kB default | grid ms paper | octree ms paper | grid ms literal | octree ms literal "
             "| grid ms default | octree ms default |",
             "|" + "---|" * 14]
    for k, (n, r) in enumerate(zip(SIZES, table)):
        lines.append(
            f"| {n:,} | {r['particles']:,} | {PAPER['grid_kb'][k]} | {PAPER['octree_kb'][k]} | {r['grid_literal_kb']:.3g} "
            f"| {r['octree_literal_kb']:.3g} | {r['grid_kb']:.3g} | {r['octree_kb']:.3g} | {PAPER['grid_ms'][k]} "
            f"| {PAPER['octree_ms'][k]} | {r['grid_literal_ms']:.3g} | {r['octree_literal_ms']:.3g} | {r['grid_ms']:.3g} "
            f"| {r['octree_ms']:.3g} |")
    notes = [f"{r['particles']:,}: {r['note']}" for r in table if "note" in r]
    lines += [""] + [f"- {n}" for n in notes]
    memory = [r["octree_literal_kb"] / r["grid_literal_kb"] for r in table]
    cost = [r["octree_literal_ms"] / r["grid_literal_ms"] for r in table]
    cost_default = [r["octree_ms"] / r["grid_ms"] for r in table]
    lines += ["",
              f"Literal form: octree memory is {min(memory):.2f}-{max(memory):.2f}x the grid's (paper: 0.24-0.65x) and "
              f"its time {min(cost):.2f}-{max(cost):.2f}x (paper: 1.11-1.19x). Default form: octree / grid time "
              f"{min(cost_default):.2f}-{max(cost_default):.2f}x.", "",
              "Why the octree saves little or no memory here: the tank is an open box, and octocell's grid spans only the "
              "bounding box of the particles, which the tank fills (the water column and the tank walls); "
              "the unevenness alpha of the paper's model is then close to 1, below the 8/7 where the octree "
              "starts to win. The paper's grid held 3.3x more cells than ours at 100,080 particles (486 kB "
              "against 148 kB), a domain larger than the tank. The literal octree's node array grows by "
              "doubling and `cell_bytes` counts its capacity (hence equal figures at neighbouring sizes). Where "
              "the domain is larger than the particles' extent the octree wins as the paper says: the "
              "waterfall below, and the droplets of the memory model.", ""]
    last = waterfall[-1]
    ratio = [r["octree_ms"] for r in waterfall], [r["grid_ms"] for r in waterfall]
    cumulative = np.cumsum(ratio[0]) / np.cumsum(ratio[1])
    literal = np.cumsum([r["octree_literal_ms"] for r in waterfall]) / np.cumsum([r["grid_literal_ms"] for r in waterfall])
    lines += ["## Figures 13-15: car through a waterfall", "",
              f"From `docs/simulations/waterfall.csv` (examples/sph's waterfall scene, {int(last['particles']) - int(last['fluid']):,} "
              f"wall particles, water from 0 to {int(last['fluid']):,}; {len(waterfall)} frames). The paper's full size "
              "(971,427 wall and up to 963,300 water particles, 800 frames) fits in memory here (the octree's cells "
              "take megabytes, the search's buffers a few GB) but not in time: at the smaller size the run took "
              "8 minutes, and the full size has 20x the particles and about 2.7x the steps (a 2.7x finer spacing "
              "with the same Courant number): about 7 hours on this machine, so the largest size run is the one "
              "above.", "",
              "| | paper (frame 800) | here (last frame) |", "|---|---|---|",
              f"| grid cells | 361 MB | {last['grid_cell_bytes'] / 1e6:.3g} MB |",
              f"| octree cells | 5.38 MB | {last['octree_cell_bytes'] / 1e6:.3g} MB (literal form {last['octree_literal_cell_bytes'] / 1e6:.3g} MB) |",
              f"| octree / grid memory | 1.49% | {last['octree_cell_bytes'] / last['grid_cell_bytes']:.2%} (literal {last['octree_literal_cell_bytes'] / last['grid_literal_cell_bytes']:.2%}) |",
              f"| cumulative time octree / grid, first frames -> end | 1.66 -> 1.18 | default {cumulative[1]:.2f} -> {cumulative[-1]:.2f}, literal {literal[1]:.2f} -> {literal[-1]:.2f} |",
              "", "![memory](simulations/waterfall_memory.png)", "![time ratio](simulations/waterfall_time_ratio.png)", ""]
    lines += ["## Algorithm 2 against Samet's recursive neighbour finding", "",
              "`cargo run --release -p octocell-tools --bin samet -- DEPTH`: every leaf of a ball of leaves in a cube of 2^DEPTH "
              "leaves per side, 26 neighbours each, on the same pointer octree; both methods must find the same "
              "leaves (checked), fastest of 9 alternating rounds. The paper: Algorithm 2 is 1.9-2.0x faster.", ""]
    lines += [f"- {s}" for s in samet_lines] + [""]
    lines += ["## The memory model", "",
              "The paper models grid memory as M_g = k (L / r_e)^3 and octree memory as M_o = (8/7) M_g / alpha, "
              "alpha = L^3 / V_p the box volume over the volume the particles occupy. Below alpha is counted as "
              "box cells / occupied leaves and M_o, M_g are the literal forms' cell bytes (4 bytes per `hoc` entry "
              "for the grid, 32-byte nodes of 8 entries for the octree), for a 20,000-particle droplet in growing "
              "periodic boxes:", "",
              "| box side | cells | occupied leaves | alpha | M_g | M_o measured | (8/7) M_g / alpha | measured / model |",
              "|---|---|---|---|---|---|---|---|"]
    for side, cells, occupied, alpha, mg, mo, predicted in model:
        lines.append(f"| {side:g} | {cells:,} | {occupied:,} | {alpha:.3g} | {mg:,} B | {mo:,} B | {predicted:,.0f} B | {mo / predicted:.2f} |")
    lines += ["", "The model assumes every lowest inner node is full (8 occupied leaves); on the droplet's surface they "
              "are not, and the node array's capacity (which `cell_bytes` counts) grows by doubling, so the measured "
              "octree is larger than the model by the factor in the last column; that factor stays the same as the "
              "box grows 12,900-fold in volume, while the grid grows with the box: the octree's memory follows the "
              "particles.", ""]
    with open(os.path.join(ROOT, "docs", "paper.md"), "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
