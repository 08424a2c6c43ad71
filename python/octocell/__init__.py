"""octocell from Python: neighbour lists with the octree linked-list cell list of Ryu (2013).

Two entry points, each a drop-in for the call users already make:

- `neighbor_list(quantities, a, cutoff)`: ASE's `ase.neighborlist.neighbor_list`.
- `NeighborList(cutoff, full_list, sorted=False).compute(points, box, periodic, quantities)`:
  vesin's `NeighborList`, keeping its library state between calls.

    >>> import numpy as np, octocell
    >>> i, j, d = octocell.neighbor_list("ijd", positions=np.zeros((1, 3)), cell=np.eye(3) * 0.9,
    ...                                  pbc=True, cutoff=1.0)
    >>> len(i)  # the point's own images at 0.9 along the six faces (full list)
    6

The library is found, in order, at $OCTOCELL_LIBRARY, inside this package (a wheel has it), or
in the cargo target folder of the source tree this package sits in.
"""

from __future__ import annotations

import ctypes
import numbers
import sys
import threading
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from ._ffi import (
    ALGORITHMS,
    LAYOUT_PAIRS,
    LAYOUT_PER_ATOM,
    LAYOUT_SORTED_PAIRS,
    TRAVERSALS,
    LibraryList,
    OctocellError,
    OctocellInternalError,
    default_options,
    lib as _lib,
    raise_status,
)

__version__ = "0.2.0"
__all__ = [
    "neighbor_list",
    "NeighborList",
    "OctocellError",
    "OctocellInternalError",
    "library_version",
    "ALGORITHMS",
    "__version__",
]

ArrayLike = Any  # anything numpy.asarray takes
Pbc = Union[bool, Sequence[bool], np.ndarray, None]

_QUANTITIES = "ijPSdD"


def _count(value: Any, name: str, *, minimum: int = 0, maximum: int = 2**64 - 1) -> int:
    """An integer argument, checked: no bool, no float, within [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise OctocellError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if not minimum <= value <= maximum:
        raise OctocellError(f"{name} must be between {minimum} and {maximum}, got {value}")
    return value


def _threads(n_threads: int) -> int:
    """n_threads: 0 or -1 (joblib's idiom) for all cores, else a positive count."""
    n = _count(n_threads, "n_threads", minimum=-1, maximum=2**32 - 1)
    return 0 if n == -1 else n


def _real(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise OctocellError(f"{name} must be a real number, got {value!r}")
    return float(value)


def _pbc(pbc: Pbc) -> np.ndarray:
    """pbc: one bool for all axes, or three (bools, numpy bools, or the integers 0 and 1)."""
    if pbc is None:
        return np.zeros(3, dtype=bool)
    flags = [pbc] * 3 if np.ndim(pbc) == 0 else list(np.asarray(pbc, dtype=object).ravel())
    if np.ndim(pbc) > 1 or len(flags) != 3:
        raise OctocellError(f"pbc must be a bool or 3 bools, got {pbc!r}")
    for f in flags:
        if not (isinstance(f, (bool, np.bool_)) or (isinstance(f, numbers.Integral) and int(f) in (0, 1))):
            raise OctocellError(f"pbc must be a bool or 3 bools, got {pbc!r}")
    return np.array([bool(f) for f in flags])


def _is_atoms(value: Any) -> bool:
    """ASE Atoms (or anything with their three accessors), without importing ASE."""
    return all(hasattr(value, m) for m in ("get_positions", "get_cell", "get_pbc"))


def _system(points: Any, cell: Any, pbc: Pbc) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, cell rows and pbc from ASE Atoms or plain arrays, as contiguous float64."""
    if _is_atoms(points):
        if cell is not None or pbc is not None:
            raise OctocellError("give either Atoms or positions with a box and periodicity, not both")
        points, cell, pbc = points.get_positions(), np.asarray(points.get_cell()), points.get_pbc()
    if points is None:
        raise OctocellError("positions (or Atoms) are required")
    # Aligned and C-contiguous float64: the library reads them as rows of three doubles.
    positions = np.require(points, dtype=np.float64, requirements=["C", "A"])
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise OctocellError(f"positions must be an N x 3 array, got shape {positions.shape}")
    flags = _pbc(pbc)
    if cell is None:
        if flags.any():
            raise OctocellError("a periodic axis needs a cell")
        cell = np.zeros((3, 3))
    cell = np.require(cell, dtype=np.float64, requirements=["C", "A"])
    if cell.shape != (3, 3):
        raise OctocellError(f"cell must be 3 x 3 (rows are cell vectors), got shape {cell.shape}")
    return positions, cell, flags


def library_version() -> str:
    """The version of the loaded liboctocell (the same as `__version__` in a wheel)."""
    return _lib.octocell_version().decode()


class NeighborList:
    """A neighbour search that keeps its library state between calls: vesin's `NeighborList`.

    >>> import numpy as np, octocell
    >>> nl = octocell.NeighborList(cutoff=1.5, full_list=False)
    >>> i, j, S = nl.compute(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.eye(3) * 10, True, "ijS")
    >>> (int(i[0]) + int(j[0]), S.tolist())
    (1, [[0, 0, 0]])
    """

    def __init__(
        self,
        cutoff: float,
        full_list: bool = False,
        sorted: bool = False,
        *,
        inclusive: bool = False,
        algorithm: str = "auto",
        n_threads: int = 0,
        traversal: str = "leaf_pairs",
        skin: float = 0.0,
        newton: bool = False,
        max_pairs: Optional[int] = None,
    ) -> None:
        """`full_list`: both (i, j, S) and (j, i, -S) (default False: each pair once, as in
        Rust and C). `sorted`: pairs ordered by i, then j, then S, by the library (vesin's
        `sorted=True` orders by i only). `inclusive`: r <= cutoff (LAMMPS's test) instead of
        r < cutoff. `skin` > 0 makes a Verlet list: candidates found at cutoff + skin are
        reused (and filtered at the cutoff, so every compute is exact) while the two largest
        displacements since they were found add up to at most the skin; `rebuilds` counts the
        searches. `newton` applies to computes with ghosts (see `compute`). `n_threads`: 0 or
        -1 for all cores. `max_pairs`: a compute that would return more pairs raises
        OctocellError before allocating past it (None: no bound; running out of memory
        raises MemoryError).

        One object may be shared between threads: its computes take turns (a lock)."""
        if algorithm not in ALGORITHMS:
            raise OctocellError(f"algorithm must be one of {list(ALGORITHMS)}, got {algorithm!r}")
        if traversal not in TRAVERSALS:
            raise OctocellError(f"traversal must be one of {list(TRAVERSALS)}, got {traversal!r}")
        self.cutoff = _real(cutoff, "cutoff")  # its value is checked by the library
        self.full_list = bool(full_list)
        self.sorted = bool(sorted)
        self.inclusive = bool(inclusive)
        self.algorithm = algorithm
        self.traversal = traversal
        self.n_threads = _threads(n_threads)
        self.skin = _real(skin, "skin")
        self.newton = bool(newton)
        self.max_pairs = None if max_pairs is None else _count(max_pairs, "max_pairs", minimum=1)
        self._lock = threading.Lock()
        self._list = LibraryList()
        self._lent = False  # whether arrays of the last compute view self._list
        self.cell_bytes = 0
        self.search_bytes = 0

    @property
    def rebuilds(self) -> int:
        """Searches run so far: one per compute without a skin, one per rebuild with one."""
        with self._lock:
            return int(_lib.octocell_rebuild_count(ctypes.byref(self._list.c)))

    def compute(
        self,
        points: ArrayLike,
        box: Optional[ArrayLike] = None,
        periodic: Pbc = None,
        quantities: str = "ij",
        copy: bool = True,
        ghosts: int = 0,
    ) -> Tuple[np.ndarray, ...]:
        """Pairs of `points` (N x 3, or ASE Atoms, whose cell and pbc are then used) in `box`
        (3 x 3 rows; ignored on open axes) periodic along `periodic` (a bool or 3 bools).
        `quantities` picks from i, j, P (the pairs as N x 2), S (shifts), d (distances), D
        (vectors r_ij = x_j - x_i + S . box), returned in that order. With copy=False the d
        and D arrays are views of library memory that keep it alive, and the next compute
        starts a new library list (i, j, P and S are converted to intp, as vesin and ASE
        return them). `ghosts` > 0: the last `ghosts` points are ghost atoms of a
        domain-decomposed code (periodic must be all False): no ghost-ghost pair, owned-ghost
        pairs as (owned, ghost), all of them, or with `newton` only those whose ghost lies
        above the owned point in (z, y, x) order. Raises OctocellError with the library's
        message on bad input, MemoryError when the list cannot be allocated."""
        for q in quantities:
            if q not in _QUANTITIES:
                raise OctocellError(f"unknown quantity {q!r}: choose from 'i', 'j', 'P', 'S', 'd', 'D'")
        layout = LAYOUT_SORTED_PAIRS if self.sorted else LAYOUT_PAIRS
        return self._run(points, box, periodic, quantities, copy, ghosts, layout)

    def compute_per_atom(
        self,
        points: ArrayLike,
        box: Optional[ArrayLike] = None,
        periodic: Pbc = None,
        quantities: str = "j",
        copy: bool = True,
        ghosts: int = 0,
    ) -> Tuple[np.ndarray, ...]:
        """The list per atom, LAMMPS's `numneigh` / `firstneigh` shape: returns `offsets`
        (N + 1 values; the neighbours of point i are rows offsets[i]:offsets[i + 1]) followed
        by the `quantities` asked for among j, S, d, D, rows sorted by i, then j, then S.
        Arguments as for `compute`; the i column is not stored (4 bytes per row for j)."""
        for q in quantities:
            if q not in "jSdD":
                raise OctocellError(f"unknown per-atom quantity {q!r}: choose from 'j', 'S', 'd', 'D'")
        return self._run(points, box, periodic, "o" + quantities, copy, ghosts, LAYOUT_PER_ATOM)

    def _run(self, points, box, periodic, quantities, copy, ghosts, layout):
        """The search; `quantities` checked by the caller, "o" being the per-atom offsets."""
        positions, cell, pbc = _system(points, box, periodic)
        options = default_options(self.cutoff)
        options.full = self.full_list
        options.inclusive = self.inclusive
        options.algorithm = ALGORITHMS[self.algorithm]
        options.traversal = TRAVERSALS[self.traversal]
        options.n_threads = self.n_threads
        options.skin = self.skin
        options.ghosts = _count(ghosts, "ghosts", maximum=len(positions))
        options.newton = self.newton
        options.max_pairs = self.max_pairs or 0
        options.layout = layout
        options.return_shifts = "S" in quantities
        options.return_distances = "d" in quantities
        options.return_vectors = "D" in quantities
        pbc_c = (ctypes.c_bool * 3)(*[bool(p) for p in pbc])
        with self._lock:
            if self._lent and not _unreferenced(self._list):
                # Arrays of the last compute still view its list: fill a new one.
                self._list = LibraryList()
            self._lent = False
            owner = self._list
            status = _lib.octocell_neighbors(
                positions.ctypes.data,
                len(positions),
                cell.ctypes.data,
                pbc_c,
                ctypes.byref(options),
                ctypes.byref(owner.c),
            )
            if status != 0:
                raise_status(status)
            lst = owner.c
            n = lst.length
            self.cell_bytes, self.search_bytes = lst.cell_bytes, lst.search_bytes

            def view(pointer, ctype, shape):
                if shape[0] == 0 or not pointer:
                    return np.zeros(shape, dtype=np.dtype(ctype))
                array = owner.view(pointer, ctype, shape)
                # Integer columns are converted to intp below (a copy anyway); d and D stay
                # views only with copy=False.
                return array.copy() if copy and ctype is ctypes.c_double else array

            out = []
            pairs = None
            if layout != LAYOUT_PER_ATOM and any(q in quantities for q in "ijP"):
                pairs = view(lst.pairs, ctypes.c_uint32, (n, 2))
            for q in quantities:
                if q == "o":
                    out.append(view(lst.offsets, ctypes.c_size_t, (len(positions) + 1,)).astype(np.intp))
                elif q == "i":
                    out.append(pairs[:, 0].astype(np.intp))
                elif q == "j":
                    column = pairs[:, 1] if pairs is not None else view(lst.neighbors, ctypes.c_uint32, (n,))
                    out.append(column.astype(np.intp))
                elif q == "P":
                    out.append(pairs.astype(np.intp))
                elif q == "S":
                    out.append(view(lst.shifts, ctypes.c_int32, (n, 3)).astype(np.intp))
                elif q == "d":
                    out.append(view(lst.distances, ctypes.c_double, (n,)))
                elif q == "D":
                    out.append(view(lst.vectors, ctypes.c_double, (n, 3)))
            # Views of this list keep it alive; the next compute reuses it only if they are gone.
            self._lent = not copy and n > 0 and ("d" in quantities or "D" in quantities)
            return tuple(out)


def _unreferenced(owner: LibraryList) -> bool:
    """Whether nothing but the NeighborList holds `owner` (no array views its memory). Where the
    interpreter cannot tell (no reference counts), it is assumed held."""
    count = getattr(sys, "getrefcount", None)
    # The NeighborList's attribute, this function's argument and getrefcount's own.
    return count is not None and count(owner) <= 3


def _self_rows(result: dict, n_points: int, in_order: bool) -> dict:
    """ASE's `self_interaction=True`: adds (i, i, S = 0) with d = 0 and D = 0 for every point,
    at its place in (i, j, S) order when `in_order`, else at the end."""
    own = np.arange(n_points, dtype=np.intp)
    extra = {"i": own, "j": own, "S": np.zeros((n_points, 3), dtype=np.intp), "d": np.zeros(n_points),
             "D": np.zeros((n_points, 3))}
    if not in_order:
        return {q: np.concatenate([v, extra[q]]) for q, v in result.items()}
    i, j, S = result["i"], result["j"], result["S"]
    negative = (S[:, 0] < 0) | ((S[:, 0] == 0) & ((S[:, 1] < 0) | ((S[:, 1] == 0) & (S[:, 2] < 0))))
    before = (j < i) | ((j == i) & negative)
    starts = np.concatenate([[0], np.cumsum(np.bincount(i, minlength=n_points))[:-1]])
    where = starts + np.bincount(i[before], minlength=n_points)
    return {q: np.insert(v, where, extra[q], axis=0) for q, v in result.items()}


def neighbor_list(
    quantities: str,
    a: Any = None,
    cutoff: Optional[float] = None,
    self_interaction: bool = False,
    max_nbins: float = 1e6,
    *,
    positions: Optional[ArrayLike] = None,
    cell: Optional[ArrayLike] = None,
    pbc: Pbc = None,
    full: bool = True,
    inclusive: bool = False,
    algorithm: str = "auto",
    n_threads: int = 0,
    traversal: str = "leaf_pairs",
    sort: bool = True,
    max_pairs: Optional[int] = None,
) -> Union[np.ndarray, Tuple[np.ndarray, ...]]:
    """ASE's `neighbor_list(quantities, a, cutoff, self_interaction=False, max_nbins=1e6)`
    with octocell underneath.

    Takes ASE Atoms `a`, or `positions` / `cell` (rows) / `pbc`. Quantities: i, j, d, D, S as
    in ASE (D = positions[j] - positions[i] + S . cell). A full list sorted by i, then j, then
    S (ASE sorts by i only; within an i its order is its bins'), sorted by the library;
    `full=False` gives each pair once, `sort=False` the search's order. `self_interaction`
    adds each atom as its own neighbour (i, i, S = 0, d = 0), as ASE does. `max_nbins` is
    accepted for ASE's signature and ignored: octocell's memory follows the points, so there
    is no bin count to cap. A single quantity returns one array. One cutoff for all pairs:
    per-atom radii and per-element cutoffs are refused with an OctocellError."""
    if cutoff is None:
        raise OctocellError("cutoff is required")
    if isinstance(cutoff, dict) or np.ndim(cutoff) != 0:
        raise OctocellError(
            "octocell takes one cutoff for all pairs; per-atom radii and per-element cutoffs are not supported yet"
        )
    if _is_atoms(a) and (positions is not None or cell is not None or pbc is not None):
        raise OctocellError("give either Atoms or positions with a cell and pbc, not both")
    if a is not None and not _is_atoms(a):
        if positions is not None:
            raise OctocellError("give the positions once: as `a` or as `positions`")
        positions, a = a, None  # positions given in Atoms' place, with cell and pbc beside
    _real(max_nbins, "max_nbins")
    for q in quantities:
        if q not in "ijdDS":
            raise OctocellError(f"unknown quantity {q!r}: choose from 'i', 'j', 'd', 'D', 'S'")
    positions, cell, pbc = _system(a, None, None) if a is not None else _system(positions, cell, pbc)
    wanted = quantities
    if self_interaction:
        wanted += "".join(q for q in "ijS" if q not in wanted)
    nl = NeighborList(cutoff, full_list=full, sorted=sort, inclusive=inclusive, algorithm=algorithm,
                      n_threads=n_threads, traversal=traversal, max_pairs=max_pairs)
    result = dict(zip(wanted, nl.compute(positions, cell, pbc, wanted)))
    if self_interaction:
        result = _self_rows(result, len(positions), sort)
    out = tuple(result[q] for q in quantities)
    return out[0] if len(out) == 1 else out
