"""Plots of an SPH run's frames.csv: search memory and octree/grid time ratio vs frame.

    python3 examples/sph/plot.py OUT_DIR     (writes OUT_DIR/memory.png and OUT_DIR/time_ratio.png)
"""
import csv
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def column(rows, name):
    out = []
    for r in rows:
        try:
            out.append(float(r[name]))
        except (ValueError, KeyError):
            out.append(math.nan)
    return out


def main(out):
    rows = list(csv.DictReader(open(out / "frames.csv")))
    frame = column(rows, "frame")
    if not any(math.isfinite(v) for v in column(rows, "octree_ms")):
        print(f"{out}: no side-by-side comparison in frames.csv (search.compare = false): no plots")
        return
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, label in [("octree_cell_bytes", "octree"), ("grid_cell_bytes", "grid")]:
        ax.plot(frame, [v / 1e6 if v > 0 else math.nan for v in column(rows, name)], label=label)
    ax.set_yscale("log")
    ax.set_xlabel("frame")
    ax.set_ylabel("cell memory (MB)")
    ax.set_title("Cell memory of the neighbour search")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "memory.png", dpi=120)

    fig, ax = plt.subplots(figsize=(7, 4))
    for prefix, label in [("", "default form"), ("_literal", "paper's per-particle form")]:
        o, g = column(rows, f"octree{prefix}_ms"), column(rows, f"grid{prefix}_ms")
        ratio = [a / b if b > 0 else math.nan for a, b in zip(o, g)]
        co = cg = 0.0
        cumulative = []
        for a, b in zip(o, g):
            if math.isfinite(a) and math.isfinite(b):
                co, cg = co + a, cg + b
            cumulative.append(co / cg if cg > 0 else math.nan)
        ax.plot(frame, ratio, alpha=0.4, label=f"per frame, {label}")
        ax.plot(frame, cumulative, label=f"cumulative, {label}")
    ax.axhline(1.0, color="black", linewidth=0.8)
    ax.set_xlabel("frame")
    ax.set_ylabel("octree time / grid time")
    ax.set_title("Search time ratio, octree over grid")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "time_ratio.png", dpi=120)
    print(f"wrote {out / 'memory.png'} and {out / 'time_ratio.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
