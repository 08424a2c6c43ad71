#!/usr/bin/env python3
"""Draws docs/levels.png: leaves at several depths of one tree (a 2-D slice), and how a small
point's leaf meets the large points' leaves. `python3 scripts/levels_figure.py`"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    rng = np.random.default_rng(7)
    side, fine = 16.0, 1.0  # level 0 cells of 1, level 2 cells of 4 (the large points' level)
    small = rng.random((70, 2)) * side
    large = np.array([[3.1, 12.2], [9.5, 5.3], [13.0, 13.4], [6.2, 2.1]])
    r_small, r_large = 0.45, 1.9
    fig, ax = plt.subplots(figsize=(7.5, 7.5))
    for x in np.arange(0, side + 1e-9, 4 * fine):
        ax.plot([x, x], [0, side], color="0.35", lw=1.4)
        ax.plot([0, side], [x, x], color="0.35", lw=1.4)
    # The occupied small leaves (level 0) and the large leaves (level 2), in one tree.
    for p in small:
        c = np.floor(p / fine) * fine
        ax.add_patch(Rectangle(c, fine, fine, facecolor="#cfe3f7", edgecolor="#6a9fd4", lw=0.6))
    for p in large:
        c = np.floor(p / (4 * fine)) * 4 * fine
        ax.add_patch(Rectangle(c, 4 * fine, 4 * fine, facecolor="#fbe0c4", edgecolor="#d9822b", lw=1.2, alpha=0.6))
    for p in large:
        ax.add_patch(Circle(p, r_large, facecolor="#d9822b", alpha=0.35, edgecolor="#a35b12"))
    ax.scatter(small[:, 0], small[:, 1], s=14, color="#1f5fa8", zorder=3)
    # One small point's leaf, its box grown by r_small + r_large, and the large cells it meets.
    p = np.array([7.4, 6.6])
    ax.scatter([p[0]], [p[1]], s=40, color="#c0392b", zorder=4)
    leaf = np.floor(p / fine) * fine
    ax.add_patch(Rectangle(leaf, fine, fine, facecolor="#f5b7b1", edgecolor="#c0392b", lw=1.5, zorder=2))
    reach = r_small + r_large
    grown = Rectangle(leaf - reach, fine + 2 * reach, fine + 2 * reach, fill=False, edgecolor="#c0392b", ls="--",
                      lw=1.5, zorder=4)
    ax.add_patch(grown)
    lo, hi = np.floor((leaf - reach) / 4), np.floor((leaf + fine + reach) / 4)
    for cx in range(int(lo[0]), int(hi[0]) + 1):
        for cy in range(int(lo[1]), int(hi[1]) + 1):
            ax.add_patch(Rectangle((4 * cx, 4 * cy), 4, 4, fill=False, edgecolor="#c0392b", lw=2.6, zorder=5))
    ancestor = np.floor(p / 4) * 4
    ax.annotate("ancestor of the red leaf\nat the large points' level", ancestor + [0.2, 3.5], xytext=(0.4, 17.2),
                arrowprops=dict(arrowstyle="->", color="#c0392b"), color="#c0392b", fontsize=9)
    ax.annotate("leaf grown by r_small + r_large:\nthe large cells it meets (thick)", leaf + fine + reach,
                xytext=(10.6, 17.2), arrowprops=dict(arrowstyle="->", color="#c0392b"), color="#c0392b", fontsize=9)
    ax.set_xlim(-0.3, side + 0.3)
    ax.set_ylim(-0.3, side + 2.6)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title("Leaves at two depths of one octree (a 2-D slice): small points (blue) in leaves of their\n"
                 "own reach, large ones (orange discs) in leaves four times wider, higher in the tree", fontsize=10)
    out = os.path.join(ROOT, "docs", "levels.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
