"""What bounding-box culling of clusters, as GROMACS's nbnxm does, would save octocell's grid on
the dense liquids of scripts/benchmarks.py: the distance tests left when each leaf's points are
cut into i-clusters and each neighbour leaf's points into j-groups (a j-group is one register of
candidates, padded to its width), and a cluster pair is tested only where the two boxes are
closer than the cutoff. Points keep their order in the leaf, or are sorted along a Morton curve
within it first (compact clusters). Then clusters built as nbnxm builds them, whatever the
leaves: columns in x and y as wide as a cluster's share of the volume, each sorted along z and
cut into clusters, every cluster pair of the half list whose boxes are closer than the cutoff
tested whole. No octocell code runs: this is the estimate that decides whether the kernel is
worth rebuilding around clusters.

    python3 scripts/cluster_culling.py [--points 1000 32768]
"""

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parent))
import benchmarks  # noqa: E402

CUTOFF = 2.5
# The half stencil: 13 of the 26 neighbours.
HALF = [d for d in itertools.product((-1, 0, 1), repeat=3) if d > (0, 0, 0)]


def morton(q, bits):
    """Morton code of points q in [0, 1)^3 at `bits` levels."""
    g = np.floor(np.clip(q, 0.0, 1.0 - 1e-12) * (1 << bits)).astype(np.int64)
    code = np.zeros(len(q), dtype=np.int64)
    for b in range(bits):
        for a in range(3):
            code |= ((g[:, a] >> b) & 1) << (3 * b + a)
    return code


def boxes(points, size):
    """Lower and upper corners of consecutive groups of `size` points."""
    starts = np.arange(0, len(points), size)
    return np.minimum.reduceat(points, starts), np.maximum.reduceat(points, starts), np.diff(np.r_[starts, len(points)])


def tests(points, side, cells, i_size, j_size, bits):
    """(tests of the neighbour leaves as they are, tests left by the culling)."""
    index = np.floor(points / side).astype(np.int64) % cells
    keys = (index[:, 0] * cells + index[:, 1]) * cells + index[:, 2]
    members = [np.flatnonzero(keys == k) for k in range(cells**3)]
    local = {}
    for k, m in enumerate(members):
        c = np.array(np.unravel_index(k, (cells,) * 3))
        # Positions relative to the cell's corner, unwrapped (points a little outside the box).
        q = points[m] - c * side
        q -= np.round((q - side / 2) / (cells * side)) * cells * side
        order = np.argsort(morton(q / side, bits), kind="stable") if bits else np.arange(len(m))
        local[k] = q[order]
    now = left = 0
    for k in range(cells**3):
        c = np.array(np.unravel_index(k, (cells,) * 3))
        lo_i, hi_i, n_i = boxes(local[k], i_size)
        for d in HALF:
            b = np.ravel_multi_index(tuple((c + d) % cells), (cells,) * 3)
            pj = local[b] + np.array(d) * side
            if len(pj) == 0 or len(local[k]) == 0:
                continue
            lo_j, hi_j, _ = boxes(pj, j_size)
            gap = np.maximum(0.0, np.maximum(lo_j[None] - hi_i[:, None], lo_i[:, None] - hi_j[None]))
            near = (gap**2).sum(-1) < CUTOFF**2
            now += len(local[k]) * len(pj)
            left += int((near * n_i[:, None]).sum()) * j_size
    return now, left


def column_clusters(points, length, columns, size):
    """Corners of clusters of `size` points: points in `columns`^2 columns in x and y, each
    column sorted along z and cut in order."""
    width = length / columns
    column = (np.floor(points[:, 0] / width) % columns) * columns + np.floor(points[:, 1] / width) % columns
    lo, hi = [], []
    for c in range(columns * columns):
        members = np.flatnonzero(column == c)
        if len(members):
            members = members[np.argsort(points[members, 2], kind="stable")]
            low, high, _ = boxes(points[members], size)
            lo.extend(low)
            hi.extend(high)
    return np.array(lo), np.array(hi)


def nbnxm_tests(points, length, i_size, j_size):
    """Distance tests of a half list of nbnxm's clusters: i-clusters of `i_size`, j-clusters of
    `j_size` (columns sized for the j-clusters), each pair whose boxes are within the cutoff
    tested whole, i_size x j_size, counted once of its two orders."""
    points = points % length
    columns = max(1, int(length / (j_size * length**3 / len(points)) ** (1 / 3)))
    lo_i, hi_i = column_clusters(points, length, columns, i_size)
    lo_j, hi_j = column_clusters(points, length, columns, j_size)
    reach = CUTOFF + (np.linalg.norm(hi_i - lo_i, axis=1).max() + np.linalg.norm(hi_j - lo_j, axis=1).max()) / 2
    centre_i, centre_j = (lo_i + hi_i) / 2, (lo_j + hi_j) / 2
    near = cKDTree(centre_i, boxsize=length).query_ball_tree(cKDTree(centre_j, boxsize=length), reach)
    pairs = 0
    for a, js in enumerate(near):
        js = np.array(js, dtype=np.int64)
        image = -length * np.round((centre_j[js] - centre_i[a]) / length)
        gap = np.maximum(0.0, np.maximum(lo_j[js] + image - hi_i[a], lo_i[a] - hi_j[js] - image))
        pairs += int(((gap**2).sum(-1) < CUTOFF**2).sum())
    return pairs * i_size * j_size // 2


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--points", type=int, nargs="+", default=[1000, 32768])
    args = parser.parse_args()
    for n in args.points:
        points, box, _ = benchmarks.dense(n)
        length = box[0][0]
        cells = int(length // CUTOFF)
        side = length / cells
        print(f"{n} points, {cells}^3 leaves of {side:.3f} ({n / cells**3:.1f} points each), cutoff {CUTOFF}")
        neighbour_tests = None
        for bits in (0, 1):
            for i_size, j_size in ((4, 8), (2, 8), (4, 4), (8, 8)):
                now, left = tests(points, side, cells, i_size, j_size, bits)
                neighbour_tests = now
                curve = "Morton order" if bits else "input order "
                print(
                    f"  {curve}, i-clusters of {i_size}, j-groups of {j_size}: "
                    f"neighbour tests {now} -> {left} ({left / now:.2f})"
                )
        for i_size, j_size in ((4, 4), (4, 8), (8, 8)):
            tested = nbnxm_tests(points, length, i_size, j_size)
            print(f"  nbnxm's clusters, {i_size} x {j_size}: {tested} tests (the leaves' neighbours: {neighbour_tests})")


if __name__ == "__main__":
    main()
