"""Plots of an SPH run: its side views, its energy budget, and the search's memory and
octree/grid time ratio per frame.

    python3 examples/sph/plot.py OUT_DIR

writes OUT_DIR/frame_NNNN.png for every side view frame_NNNN.csv, OUT_DIR/energy.png, and, when
the run timed octree and grid side by side, OUT_DIR/memory.png and OUT_DIR/time_ratio.png.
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


def side_view(path):
    """Draws one side view (written by the solver's output.rs) beside it as a PNG."""
    with open(path) as f:
        words = f.readline().split()
        rows = list(csv.DictReader(f))
    def after(key, n=1):
        i = words.index(key)
        return words[i + 1:i + 1 + n]
    time, view, dx = float(after("time")[0]), after("view")[0], float(after("spacing")[0])
    x0, z0, x1, z1 = (float(w) for w in after("bounds", 4))
    width = 9.0
    fig, ax = plt.subplots(figsize=(width, max(2.5, width * (z1 - z0) / (x1 - x0) + 0.8)))
    # Marker area of one particle spacing at the figure's scale (points^2).
    size = max(0.3, (dx / (x1 - x0) * width * 0.7 * 72) ** 2)
    for kind, colour in [("wall", "0.6"), ("moving", "tab:orange")]:
        pts = [(float(r["h"]), float(r["z"])) for r in rows if r["kind"] == kind]
        if pts:
            ax.scatter(*zip(*pts), s=size, c=colour, linewidths=0, label=f"{kind} particles")
    fluid = [(float(r["h"]), float(r["z"]), float(r["speed"])) for r in rows if r["kind"] == "fluid"]
    if fluid:
        h, z, speed = zip(*fluid)
        dots = ax.scatter(h, z, s=size, c=speed, cmap="viridis", vmin=0.0, linewidths=0)
        fig.colorbar(dots, ax=ax, label="fluid speed (m/s)", fraction=0.04, pad=0.02)
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{view[0]} (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"t = {time:.3f} s, {len(fluid)} fluid particles")
    legend = ax.legend(loc="upper right", fontsize=7)
    for handle in legend.legend_handles:
        handle.set_sizes([20])
    fig.tight_layout()
    png = path.with_suffix(".png")
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def energy(rows, out):
    """Kinetic, potential and elastic energy per frame, stacked, with what was supplied."""
    t = column(rows, "time")
    parts = [("kinetic", "kinetic"), ("potential", "potential (gravity)"), ("elastic", "elastic (pressure)")]
    supplied = [column(rows, "kinetic")[0] + column(rows, "potential")[0] + column(rows, "elastic")[0] + a + b
                for a, b in zip(column(rows, "inflow_energy"), column(rows, "wall_work"))]
    fig, ax = plt.subplots(figsize=(7, 4))
    styles = [("tab:red", "o"), ("tab:blue", "s"), ("tab:green", "^"), ("tab:purple", "v")]
    for (name, label), (colour, marker) in zip(parts + [("dissipated", "dissipated (the rest)")], styles):
        ax.plot(t, column(rows, name), color=colour, marker=marker, markevery=max(1, len(t) // 10), label=label)
    ax.plot(t, supplied, color="black", linestyle="--", label="supplied (start + inflow + wall work)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("energy (J)")
    ax.set_title("Energy budget")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=120)
    plt.close(fig)


def main(out):
    rows = list(csv.DictReader(open(out / "frames.csv")))
    frame = column(rows, "frame")
    views = [side_view(p) for p in sorted(out.glob("frame_*.csv"))]
    energy(rows, out)
    print(f"wrote {out / 'energy.png'} and {len(views)} side views")
    if not any(math.isfinite(v) for v in column(rows, "octree_ms")):
        print(f"{out}: no side-by-side comparison in frames.csv (search.compare = false): no search plots")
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
