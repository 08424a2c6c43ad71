"""octocell from Python: ctypes over liboctocell, ASE-style neighbour lists.

    >>> import numpy as np, octocell
    >>> i, j, d = octocell.neighbor_list("ijd", positions=np.zeros((1, 3)), cell=np.eye(3) * 0.9,
    ...                                  pbc=True, cutoff=1.0)
    >>> len(i)  # the point's own images at 0.9 along the six faces (full list)
    6

The library is found, in order, at $OCTOCELL_LIBRARY, inside this package (a pip install copies
it there), or in the cargo target folder of the source tree this package sits in.
"""

import ctypes
import os
from pathlib import Path

import numpy as np

__all__ = ["neighbor_list", "NeighborList", "library_version", "ALGORITHMS"]

ALGORITHMS = {"auto": 0, "octree": 1, "grid": 2, "brute_force": 3}
TRAVERSALS = {"leaf_pairs": 0, "per_particle": 1}


class _Options(ctypes.Structure):
    _fields_ = [
        ("cutoff", ctypes.c_double),
        ("full", ctypes.c_bool),
        ("inclusive", ctypes.c_bool),
        ("algorithm", ctypes.c_int),
        ("return_shifts", ctypes.c_bool),
        ("return_distances", ctypes.c_bool),
        ("return_vectors", ctypes.c_bool),
        ("n_threads", ctypes.c_uint32),
        ("traversal", ctypes.c_int),
        ("skin", ctypes.c_double),
        ("leaf_divisions", ctypes.c_uint32),
        ("ghosts", ctypes.c_size_t),
        ("newton", ctypes.c_bool),
    ]


class _List(ctypes.Structure):
    _fields_ = [
        ("length", ctypes.c_size_t),
        ("pairs", ctypes.POINTER(ctypes.c_uint32)),
        ("shifts", ctypes.POINTER(ctypes.c_int32)),
        ("distances", ctypes.POINTER(ctypes.c_double)),
        ("vectors", ctypes.POINTER(ctypes.c_double)),
        ("cell_bytes", ctypes.c_size_t),
        ("search_bytes", ctypes.c_size_t),
        ("opaque", ctypes.c_void_p),
    ]


def _find_library():
    name = "liboctocell.so"
    candidates = []
    if os.environ.get("OCTOCELL_LIBRARY"):
        candidates.append(Path(os.environ["OCTOCELL_LIBRARY"]))
    here = Path(__file__).resolve().parent
    candidates.append(here / name)
    for parent in here.parents:
        candidates.append(parent / "target" / "release" / name)
    for path in candidates:
        if path.is_file():
            return ctypes.CDLL(str(path))
    raise ImportError(
        "liboctocell.so not found; build it with `cargo build --release -p octocell-c` or set "
        "OCTOCELL_LIBRARY. Looked at: " + ", ".join(str(c) for c in candidates[:3])
    )


_lib = _find_library()
_lib.octocell_options_default.argtypes = [ctypes.c_double]
_lib.octocell_options_default.restype = _Options
_lib.octocell_neighbors.argtypes = [
    ctypes.c_void_p,
    ctypes.c_size_t,
    ctypes.c_void_p,
    ctypes.c_void_p,
    ctypes.POINTER(_Options),
    ctypes.POINTER(_List),
]
_lib.octocell_neighbors.restype = ctypes.c_int
_lib.octocell_neighbor_list_free.argtypes = [ctypes.POINTER(_List)]
_lib.octocell_neighbor_list_free.restype = None
_lib.octocell_rebuild_count.argtypes = [ctypes.POINTER(_List)]
_lib.octocell_rebuild_count.restype = ctypes.c_uint64
_lib.octocell_last_error.restype = ctypes.c_char_p
_lib.octocell_version.restype = ctypes.c_char_p


def library_version():
    """The version of the loaded liboctocell."""
    return _lib.octocell_version().decode()


def _system(atoms, positions, cell, pbc):
    """Positions, cell rows and pbc from ASE Atoms or plain arrays, as contiguous float64."""
    if atoms is not None:
        if positions is not None or cell is not None or pbc is not None:
            raise ValueError("give either atoms or positions/cell/pbc, not both")
        positions, cell, pbc = atoms.get_positions(), np.asarray(atoms.get_cell()), atoms.get_pbc()
    if positions is None:
        raise ValueError("positions (or atoms) are required")
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be an N x 3 array, got shape {positions.shape}")
    pbc = np.broadcast_to(np.asarray(False if pbc is None else pbc, dtype=bool), (3,)).copy()
    if cell is None:
        if pbc.any():
            raise ValueError("a periodic axis needs a cell")
        cell = np.zeros((3, 3))
    cell = np.ascontiguousarray(cell, dtype=np.float64)
    if cell.shape != (3, 3):
        raise ValueError(f"cell must be 3 x 3 (rows are cell vectors), got shape {cell.shape}")
    return positions, cell, pbc


class NeighborList:
    """A neighbour search that keeps its library state between calls (like vesin's).

    >>> import numpy as np, octocell
    >>> nl = octocell.NeighborList(cutoff=1.5, full=False)
    >>> i, j, S = nl.compute(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.eye(3) * 10, True, "ijS")
    >>> (int(i[0]) + int(j[0]), S.tolist())
    (1, [[0, 0, 0]])
    """

    def __init__(self, cutoff, full=True, inclusive=False, algorithm="auto", n_threads=0, traversal="leaf_pairs",
                 skin=0.0, newton=False):
        """`skin` > 0 makes a Verlet list: candidates found at cutoff + skin are reused (and
        filtered at the cutoff, so every compute is exact) while the two largest displacements
        since they were found add up to at most the skin; `rebuilds` counts the searches.
        `newton` applies to computes with ghosts (see `compute`)."""
        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {sorted(ALGORITHMS)}, got {algorithm!r}")
        if traversal not in TRAVERSALS:
            raise ValueError(f"traversal must be one of {sorted(TRAVERSALS)}, got {traversal!r}")
        self.cutoff = float(cutoff)
        self.full = bool(full)
        self.inclusive = bool(inclusive)
        self.algorithm = algorithm
        self.traversal = traversal
        self.n_threads = int(n_threads)
        self.skin = float(skin)
        self.newton = bool(newton)
        self._list = _List()
        self.cell_bytes = 0
        self.search_bytes = 0

    @property
    def rebuilds(self):
        """Searches run so far: one per compute without a skin, one per rebuild with one."""
        return _lib.octocell_rebuild_count(ctypes.byref(self._list))

    def __del__(self):
        lib = globals().get("_lib")
        if lib is not None and getattr(self, "_list", None) is not None:
            lib.octocell_neighbor_list_free(ctypes.byref(self._list))

    def compute(self, points, box, periodic, quantities="ij", copy=True, ghosts=0):
        """Pairs of `points` (N x 3) in `box` (3 x 3 rows; ignored on open axes) periodic along
        `periodic` (bool or 3 bools). `quantities` picks from i, j, S (shifts), d (distances),
        D (vectors r_ij = x_j - x_i + S . box), returned in that order. With copy=False the d and
        D arrays are views of library memory, valid until the next compute (i, j, S are always
        converted to intp, as ASE returns them). `ghosts` > 0: the last `ghosts` points are
        ghost atoms of a domain-decomposed code (periodic must be all False): no ghost-ghost
        pair, owned-ghost pairs as (owned, ghost), all of them, or with `newton` only those
        whose ghost lies above the owned point in (z, y, x) order. Raises ValueError with the
        library's message on bad input."""
        for q in quantities:
            if q not in "ijSdD":
                raise ValueError(f"unknown quantity {q!r}: choose from 'i', 'j', 'S', 'd', 'D'")
        positions, cell, pbc = _system(None, points, box, periodic)
        options = _lib.octocell_options_default(self.cutoff)
        options.full = self.full
        options.inclusive = self.inclusive
        options.algorithm = ALGORITHMS[self.algorithm]
        options.traversal = TRAVERSALS[self.traversal]
        options.n_threads = self.n_threads
        options.skin = self.skin
        options.ghosts = int(ghosts)
        options.newton = self.newton
        options.return_shifts = "S" in quantities
        options.return_distances = "d" in quantities
        options.return_vectors = "D" in quantities
        pbc_c = (ctypes.c_bool * 3)(*[bool(p) for p in pbc])
        status = _lib.octocell_neighbors(
            positions.ctypes.data,
            len(positions),
            cell.ctypes.data,
            pbc_c,
            ctypes.byref(options),
            ctypes.byref(self._list),
        )
        if status != 0:
            raise ValueError(_lib.octocell_last_error().decode())
        lst = self._list
        n = lst.length
        self.cell_bytes, self.search_bytes = lst.cell_bytes, lst.search_bytes

        def view(pointer, ctype, shape):
            if n == 0:
                return np.zeros(shape, dtype=np.dtype(ctype))
            array = np.ctypeslib.as_array(pointer, shape=shape)
            return array.copy() if copy else array

        out = []
        pairs = view(lst.pairs, ctypes.c_uint32, (n, 2)) if ("i" in quantities or "j" in quantities) else None
        for q in quantities:
            if q == "i":
                out.append(pairs[:, 0].astype(np.intp))
            elif q == "j":
                out.append(pairs[:, 1].astype(np.intp))
            elif q == "S":
                out.append(view(lst.shifts, ctypes.c_int32, (n, 3)).astype(np.intp))
            elif q == "d":
                out.append(view(lst.distances, ctypes.c_double, (n,)))
            elif q == "D":
                out.append(view(lst.vectors, ctypes.c_double, (n, 3)))
        return tuple(out)


def neighbor_list(quantities, atoms=None, cutoff=None, *, positions=None, cell=None, pbc=None, full=True,
                  inclusive=False, algorithm="auto", n_threads=0, traversal="leaf_pairs", sort=True):
    """ASE's `neighbor_list(quantities, atoms, cutoff)` with octocell underneath.

    Takes ASE Atoms, or `positions` / `cell` (rows) / `pbc`. Quantities: i, j, d, D, S as in
    ASE (D = positions[j] - positions[i] + S . cell). A full list sorted by i by default, as ASE
    returns it; `full=False` gives each pair once. A single quantity returns one array."""
    if cutoff is None:
        raise ValueError("cutoff is required")
    positions, cell, pbc = _system(atoms, positions, cell, pbc)
    wanted = quantities + ("" if "i" in quantities else "i")
    nl = NeighborList(cutoff, full=full, inclusive=inclusive, algorithm=algorithm, n_threads=n_threads,
                      traversal=traversal)
    result = dict(zip(wanted, nl.compute(positions, cell, pbc, wanted)))
    if sort:
        order = np.argsort(result["i"], kind="stable")
        result = {q: v[order] for q, v in result.items()}
    out = tuple(result[q] for q in quantities)
    return out[0] if len(out) == 1 else out
