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
    PairCutoffs,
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
        cutoff: Optional[float] = None,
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

        `cutoff` may be None when every compute gives `radii` or `types` with
        `type_cutoffs` (cutoffs per pair; see `compute`).

        One object may be shared between threads: its computes take turns (a lock)."""
        if algorithm not in ALGORITHMS:
            raise OctocellError(f"algorithm must be one of {list(ALGORITHMS)}, got {algorithm!r}")
        if traversal not in TRAVERSALS:
            raise OctocellError(f"traversal must be one of {list(TRAVERSALS)}, got {traversal!r}")
        self.cutoff = None if cutoff is None else _real(cutoff, "cutoff")  # its value is checked by the library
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
        # Shifts as vesin returns them; octocell.neighbor_list asks for ASE's intp.
        self._shift_dtype = np.int32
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
        *,
        radii: Optional[ArrayLike] = None,
        types: Optional[ArrayLike] = None,
        type_cutoffs: Optional[ArrayLike] = None,
    ) -> Tuple[np.ndarray, ...]:
        """Pairs of `points` (N x 3, or ASE Atoms, whose cell and pbc are then used) in `box`
        (3 x 3 rows; ignored on open axes) periodic along `periodic` (a bool or 3 bools).
        `quantities` picks from i, j, P (the pairs as N x 2), S (shifts), d (distances), D
        (vectors r_ij = x_j - x_i + S . box), returned in that order. With copy=False the arrays
        are views of library memory that keep it alive (i and j as strided views of P, as
        vesin's), and the next compute starts a new library list; with copy=True (default) they
        are copies, i and j contiguous. i, j and P are intp, written so by the library; S is
        int32, as vesin returns it (octocell.neighbor_list returns it as intp, as ASE does). `ghosts` > 0: the last `ghosts` points are ghost atoms of a
        domain-decomposed code (periodic must be all False): no ghost-ghost pair, owned-ghost
        pairs as (owned, ghost), all of them, or with `newton` only those whose ghost lies
        above the owned point in (z, y, x) order. Raises OctocellError with the library's
        message on bad input, MemoryError when the list cannot be allocated.

        Cutoffs per pair, instead of the constructor's cutoff: `radii`, one per point (a pair
        counts when d < r_i + r_j, d <= r_i + r_j with `inclusive`), or `types`, one integer
        per point from 0, with `type_cutoffs`, a symmetric n_types x n_types matrix (a pair
        counts when d < type_cutoffs[types[i], types[j]]). A pair cutoff of 0 keeps no pair.
        With a skin the candidates hold the pairs within c_ij + skin."""
        for q in quantities:
            if q not in _QUANTITIES:
                raise OctocellError(f"unknown quantity {q!r}: choose from 'i', 'j', 'P', 'S', 'd', 'D'")
        layout = LAYOUT_SORTED_PAIRS if self.sorted else LAYOUT_PAIRS
        cutoffs = (radii, types, type_cutoffs)
        return self._run(points, box, periodic, quantities, copy, ghosts, layout, cutoffs)

    def compute_per_atom(
        self,
        points: ArrayLike,
        box: Optional[ArrayLike] = None,
        periodic: Pbc = None,
        quantities: str = "j",
        copy: bool = True,
        ghosts: int = 0,
        *,
        radii: Optional[ArrayLike] = None,
        types: Optional[ArrayLike] = None,
        type_cutoffs: Optional[ArrayLike] = None,
    ) -> Tuple[np.ndarray, ...]:
        """The list per atom, LAMMPS's `numneigh` / `firstneigh` shape: returns `offsets`
        (N + 1 values; the neighbours of point i are rows offsets[i]:offsets[i + 1]) followed
        by the `quantities` asked for among j, S, d, D, rows sorted by i, then j, then S.
        Arguments as for `compute`; the i column is not stored (8 bytes per row for j, an intp)."""
        for q in quantities:
            if q not in "jSdD":
                raise OctocellError(f"unknown per-atom quantity {q!r}: choose from 'j', 'S', 'd', 'D'")
        cutoffs = (radii, types, type_cutoffs)
        return self._run(points, box, periodic, "o" + quantities, copy, ghosts, LAYOUT_PER_ATOM, cutoffs)

    def _run(self, points, box, periodic, quantities, copy, ghosts, layout, cutoffs):
        """The search; `quantities` checked by the caller, "o" being the per-atom offsets."""
        positions, cell, pbc = _system(points, box, periodic)
        per_pair = _pair_cutoffs(*cutoffs, len(positions))
        if per_pair is None and self.cutoff is None:
            raise OctocellError("cutoff is required unless radii or types with type_cutoffs are given")
        options = default_options(float("nan") if self.cutoff is None else self.cutoff)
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
        # Indices come as intp (64-bit), written so by the library as it finds the rows.
        options.wide_indices = any(q in quantities for q in "ijP")
        pbc_c = (ctypes.c_bool * 3)(*[bool(p) for p in pbc])
        with self._lock:
            if self._lent and not _unreferenced(self._list):
                # Arrays of the last compute still view its list: fill a new one.
                self._list = LibraryList()
            self._lent = False
            owner = self._list
            system = (positions.ctypes.data, len(positions), cell.ctypes.data, pbc_c, ctypes.byref(options))
            if per_pair is None:
                status = _lib.octocell_neighbors(*system, ctypes.byref(owner.c))
            else:
                status = _lib.octocell_neighbors_with_cutoffs(*system, ctypes.byref(per_pair[0]), ctypes.byref(owner.c))
            if status != 0:
                raise_status(status)
            lst = owner.c
            n = lst.length
            self.cell_bytes, self.search_bytes = lst.cell_bytes, lst.search_bytes

            def view(pointer, ctype, shape):
                if shape[0] == 0 or not pointer:
                    return np.zeros(shape, dtype=np.dtype(ctype))
                return owner.view(pointer, ctype, shape)

            def kept(array):
                # Columns returned as the library holds them (indices, d, D, int32 shifts)
                # are views only with copy=False; the others are converted, a copy anyway.
                return array.copy() if copy else array

            def indices(shape):
                # The library's 64-bit indices (below 2**32: as int64 they are the same).
                return view(_lib.octocell_wide_indices(ctypes.byref(lst)), ctypes.c_int64, shape).astype(np.intp, copy=False)

            out = []
            pairs = columns = None
            if layout != LAYOUT_PER_ATOM and options.wide_indices:
                pairs = indices((n, 2))
                if copy and "i" in quantities and "j" in quantities:
                    # Both columns in one pass, each contiguous (two strided passes took 1.5x as long).
                    columns = pairs.T.copy()
            for q in quantities:
                if q == "o":
                    out.append(kept(view(lst.offsets, ctypes.c_size_t, (len(positions) + 1,)).view(np.intp)))
                elif q in "ij" and columns is not None:
                    out.append(columns["ij".index(q)])
                elif q in "ij":
                    # copy=False: strided views of the pairs, as vesin returns them.
                    column = pairs[:, "ij".index(q)] if pairs is not None else indices((n,))
                    out.append(np.ascontiguousarray(column) if copy else column)
                elif q == "P":
                    out.append(kept(pairs))
                elif q == "S":
                    shifts = view(lst.shifts, ctypes.c_int32, (n, 3))
                    out.append(kept(shifts) if self._shift_dtype is np.int32 else shifts.astype(self._shift_dtype))
                elif q == "d":
                    out.append(kept(view(lst.distances, ctypes.c_double, (n,))))
                elif q == "D":
                    out.append(kept(view(lst.vectors, ctypes.c_double, (n, 3))))
            # Views of this list keep it alive; the next compute reuses it only if they are gone.
            views = "ijPodD" + ("S" if self._shift_dtype is np.int32 else "")
            self._lent = not copy and n > 0 and any(q in quantities for q in views)
            return tuple(out)


def _pair_cutoffs(radii, types, type_cutoffs, n_points):
    """The C struct of cutoffs per pair and the arrays it points into (kept alive with it), or
    None for the single cutoff. The library checks the values (signs, NaN, types in range,
    symmetry) and the lengths of the per-point arrays."""
    if radii is None and types is None and type_cutoffs is None:
        return None
    if radii is not None:
        if types is not None or type_cutoffs is not None:
            raise OctocellError("give radii, or types with type_cutoffs, not both")
        r = np.require(radii, dtype=np.float64, requirements=["C", "A"])
        if r.shape != (n_points,):
            raise OctocellError(f"radii must be one value per point ({n_points}), got shape {r.shape}")
        return PairCutoffs(r.ctypes.data, None, None, 0), r
    if types is None or type_cutoffs is None:
        raise OctocellError("types and type_cutoffs go together")
    t = np.asarray(types)
    if t.shape != (n_points,) or not (np.issubdtype(t.dtype, np.integer) or t.size == 0):
        raise OctocellError(f"types must be one integer per point ({n_points}), got {t.dtype} of shape {t.shape}")
    if t.size and (t.min() < 0 or t.max() >= 2**32):
        raise OctocellError(f"types must be between 0 and the number of types - 1, got {int(t.min())} to {int(t.max())}")
    t = np.require(t, dtype=np.uint32, requirements=["C", "A"])
    m = np.require(type_cutoffs, dtype=np.float64, requirements=["C", "A"])
    if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] == 0:
        raise OctocellError(f"type_cutoffs must be an n_types x n_types matrix, got shape {m.shape}")
    return PairCutoffs(None, t.ctypes.data, m.ctypes.data, m.shape[0]), t, m


def _unreferenced(owner: LibraryList) -> bool:
    """Whether nothing but the NeighborList holds `owner` (no array views its memory). Where the
    interpreter cannot tell (no reference counts), it is assumed held."""
    count = getattr(sys, "getrefcount", None)
    # The NeighborList's attribute, this function's argument and getrefcount's own.
    return count is not None and count(owner) <= 3


def _self_rows(result: dict, n_points: int, in_order: bool, own: np.ndarray) -> dict:
    """ASE's `self_interaction=True`: adds (i, i, S = 0) with d = 0 and D = 0 for each point of
    `own` (those whose own pair cutoff is above 0, as ASE keeps them), at its place in
    (i, j, S) order when `in_order`, else at the end."""
    m = len(own)
    extra = {"i": own, "j": own, "S": np.zeros((m, 3), dtype=np.intp), "d": np.zeros(m), "D": np.zeros((m, 3))}
    if not in_order:
        return {q: np.concatenate([v, extra[q]]) for q, v in result.items()}
    i, j, S = result["i"], result["j"], result["S"]
    negative = (S[:, 0] < 0) | ((S[:, 0] == 0) & ((S[:, 1] < 0) | ((S[:, 1] == 0) & (S[:, 2] < 0))))
    before = (j < i) | ((j == i) & negative)
    starts = np.concatenate([[0], np.cumsum(np.bincount(i, minlength=n_points))[:-1]])
    where = (starts + np.bincount(i[before], minlength=n_points))[own]
    return {q: np.insert(v, where, extra[q], axis=0) for q, v in result.items()}


def _own_cutoff_positive(cutoffs: dict, n_points: int) -> np.ndarray:
    """The points whose pair with themselves has a cutoff above 0: those ASE's
    `self_interaction` lists."""
    if "radii" in cutoffs:
        keep = np.asarray(cutoffs["radii"], dtype=np.float64) > 0
    elif "types" in cutoffs:
        keep = np.diagonal(cutoffs["type_cutoffs"])[cutoffs["types"]] > 0
    else:
        keep = np.ones(n_points, dtype=bool)
    return np.flatnonzero(keep).astype(np.intp)


def _element_number(key: Any) -> int:
    """An element given as an atomic number or a symbol (symbols need ASE's table)."""
    if isinstance(key, numbers.Integral) and not isinstance(key, bool):
        return int(key)
    if isinstance(key, str):
        try:
            from ase.data import atomic_numbers
        except ImportError:  # pragma: no cover - ASE users have ASE
            raise OctocellError(f"element symbol {key!r} needs ASE installed; give atomic numbers instead") from None
        if key not in atomic_numbers:
            raise OctocellError(f"unknown element symbol {key!r}")
        return atomic_numbers[key]
    raise OctocellError(f"an element is an atomic number or a symbol, got {key!r}")


def _cutoff_arguments(cutoff: Any, atom_numbers: Optional[np.ndarray], n_points: int) -> dict:
    """ASE's cutoff forms as `NeighborList` arguments: a float (one cutoff), a list or array
    of radii per atom, a dict of element pairs (types and a matrix), or a dict of radii per
    element (beyond ASE)."""
    if not isinstance(cutoff, dict):
        if np.ndim(cutoff) == 0:
            return {"cutoff": _real(cutoff, "cutoff")}
        return {"radii": np.asarray(cutoff, dtype=np.float64)}
    if atom_numbers is None:
        raise OctocellError("cutoffs per element need the atoms' elements: give Atoms, or numbers=")
    if not cutoff:
        raise OctocellError("the cutoff dict is empty")
    pairs = [isinstance(k, tuple) for k in cutoff]
    if all(pairs):
        # ASE's rule: a pair of elements not in the dict never interacts; a later key wins.
        present = {int(z): t for t, z in enumerate(np.unique(atom_numbers))}
        matrix = np.zeros((max(len(present), 1),) * 2)
        for key, value in cutoff.items():
            if len(key) != 2:
                raise OctocellError(f"a key of element pairs has two elements, got {key!r}")
            a, b = (present.get(_element_number(e)) for e in key)
            if a is not None and b is not None:
                matrix[a, b] = matrix[b, a] = _real(value, f"cutoff of {key!r}")
        types = np.array([present[int(z)] for z in atom_numbers], dtype=np.intp)
        return {"types": types, "type_cutoffs": matrix}
    if any(pairs):
        raise OctocellError("a cutoff dict has element pairs or elements as keys, not both")
    radius = {_element_number(k): _real(v, f"radius of {k!r}") for k, v in cutoff.items()}
    missing = sorted({int(z) for z in atom_numbers} - set(radius))
    if missing:
        raise OctocellError(f"no radius for the atomic numbers {missing} in the cutoff dict")
    return {"radii": np.array([radius[int(z)] for z in atom_numbers], dtype=np.float64)}


def neighbor_list(
    quantities: str,
    a: Any = None,
    cutoff: Any = None,
    self_interaction: bool = False,
    max_nbins: float = 1e6,
    *,
    positions: Optional[ArrayLike] = None,
    cell: Optional[ArrayLike] = None,
    pbc: Pbc = None,
    numbers: Optional[ArrayLike] = None,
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

    Takes ASE Atoms `a`, or `positions` / `cell` (rows) / `pbc` (and `numbers`, the atomic
    numbers, for cutoffs per element). Quantities: i, j, d, D, S as in ASE (D = positions[j] -
    positions[i] + S . cell). `cutoff` takes every form ASE's does:
    - a float, for every pair;
    - a list or array of radii, one per atom (ASE's `natural_cutoffs`): a pair counts when
      d < r_i + r_j;
    - a dict of element pairs, `{("H", "O"): 1.1, (6, 6): 1.85}`: a pair of elements not in
      it never counts;
    and, beyond ASE, a dict of radii per element, `{"H": 0.31, "O": 0.66}`.

    A full list sorted by i, then j, then S (ASE sorts by i only; within an i its order is its
    bins'), sorted by the library; `full=False` gives each pair once, `sort=False` the
    search's order. `self_interaction` adds each atom as its own neighbour (i, i, S = 0,
    d = 0), as ASE does. `max_nbins` is accepted for ASE's signature and ignored: octocell's
    memory follows the points, so there is no bin count to cap. A single quantity returns one
    array."""
    if cutoff is None:
        raise OctocellError("cutoff is required")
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
    if _is_atoms(a):
        if numbers is not None:
            raise OctocellError("give either Atoms or numbers, not both")
        numbers = a.get_atomic_numbers()
    positions, cell, pbc = _system(a, None, None) if a is not None else _system(positions, cell, pbc)
    if numbers is not None:
        numbers = np.asarray(numbers)
        if numbers.shape != (len(positions),):
            raise OctocellError(f"numbers must be one atomic number per atom ({len(positions)}), got shape {numbers.shape}")
    cutoffs = _cutoff_arguments(cutoff, numbers, len(positions))
    wanted = quantities
    if self_interaction:
        wanted += "".join(q for q in "ijS" if q not in wanted)
    nl = NeighborList(cutoffs.pop("cutoff", None), full_list=full, sorted=sort, inclusive=inclusive,
                      algorithm=algorithm, n_threads=n_threads, traversal=traversal, max_pairs=max_pairs)
    nl._shift_dtype = np.intp
    result = dict(zip(wanted, nl.compute(positions, cell, pbc, wanted, **cutoffs)))
    if self_interaction:
        result = _self_rows(result, len(positions), sort, _own_cutoff_positive(cutoffs, len(positions)))
    out = tuple(result[q] for q in quantities)
    return out[0] if len(out) == 1 else out
