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
import numbers
import os
import threading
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
        ("max_pairs", ctypes.c_size_t),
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

_OUT_OF_MEMORY = 16
_INTERNAL_ERROR = 12


def _raise_status(status):
    """The library's failure as a Python exception: MemoryError when the list could not be
    allocated, RuntimeError for an internal error, ValueError for bad input."""
    message = _lib.octocell_last_error().decode()
    if status == _OUT_OF_MEMORY:
        raise MemoryError(message)
    if status == _INTERNAL_ERROR:
        raise RuntimeError(message)
    raise ValueError(message)


def _count(value, name, *, minimum=0, maximum=2**64 - 1):
    """An integer argument, checked: no bool, no float, within [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if not minimum <= value <= maximum:
        raise ValueError(f"{name} must be between {minimum} and {maximum}, got {value}")
    return value


def _threads(n_threads):
    """n_threads: 0 or -1 (joblib's idiom) for all cores, else a positive count."""
    n = _count(n_threads, "n_threads", minimum=-1, maximum=2**32 - 1)
    return 0 if n == -1 else n


def _real(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    return float(value)


def _pbc(pbc):
    """pbc: one bool for all axes, or three (bools, numpy bools, or the integers 0 and 1)."""
    if pbc is None:
        return np.zeros(3, dtype=bool)
    flags = [pbc] * 3 if np.ndim(pbc) == 0 else list(np.asarray(pbc, dtype=object).ravel())
    if np.ndim(pbc) > 1 or len(flags) != 3:
        raise ValueError(f"pbc must be a bool or 3 bools, got {pbc!r}")
    for f in flags:
        if not (isinstance(f, (bool, np.bool_)) or (isinstance(f, numbers.Integral) and int(f) in (0, 1))):
            raise ValueError(f"pbc must be a bool or 3 bools, got {pbc!r}")
    return np.array([bool(f) for f in flags])


class _LibraryList:
    """One library list and the state behind it, freed when the last array viewing it goes."""

    def __init__(self):
        self.c = _List()

    def __del__(self):
        lib = globals().get("_lib")
        if lib is not None:
            lib.octocell_neighbor_list_free(ctypes.byref(self.c))

    def view(self, pointer, ctype, shape):
        """A numpy array over library memory that keeps this list alive."""
        count = int(np.prod(shape))
        buffer = (ctype * count).from_address(ctypes.addressof(pointer.contents))
        buffer._owner = self
        return np.frombuffer(buffer, dtype=np.dtype(ctype), count=count).reshape(shape)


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
    # Aligned and C-contiguous float64: the library reads them as rows of three doubles.
    positions = np.require(positions, dtype=np.float64, requirements=["C", "A"])
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be an N x 3 array, got shape {positions.shape}")
    pbc = _pbc(pbc)
    if cell is None:
        if pbc.any():
            raise ValueError("a periodic axis needs a cell")
        cell = np.zeros((3, 3))
    cell = np.require(cell, dtype=np.float64, requirements=["C", "A"])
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
                 skin=0.0, newton=False, max_pairs=None):
        """`skin` > 0 makes a Verlet list: candidates found at cutoff + skin are reused (and
        filtered at the cutoff, so every compute is exact) while the two largest displacements
        since they were found add up to at most the skin; `rebuilds` counts the searches.
        `newton` applies to computes with ghosts (see `compute`). `n_threads`: 0 or -1 for all
        cores. `max_pairs`: a compute that would return more pairs raises ValueError before
        allocating past it (None: no bound; running out of memory raises MemoryError).

        One object may be shared between threads: its computes take turns (a lock)."""
        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {sorted(ALGORITHMS)}, got {algorithm!r}")
        if traversal not in TRAVERSALS:
            raise ValueError(f"traversal must be one of {sorted(TRAVERSALS)}, got {traversal!r}")
        self.cutoff = _real(cutoff, "cutoff")  # its value is checked by the library
        self.full = bool(full)
        self.inclusive = bool(inclusive)
        self.algorithm = algorithm
        self.traversal = traversal
        self.n_threads = _threads(n_threads)
        self.skin = _real(skin, "skin")
        self.newton = bool(newton)
        self.max_pairs = None if max_pairs is None else _count(max_pairs, "max_pairs", minimum=1)
        self._lock = threading.Lock()
        self._list = _LibraryList()
        self.cell_bytes = 0
        self.search_bytes = 0

    @property
    def rebuilds(self):
        """Searches run so far: one per compute without a skin, one per rebuild with one."""
        with self._lock:
            return _lib.octocell_rebuild_count(ctypes.byref(self._list.c))

    def compute(self, points, box, periodic, quantities="ij", copy=True, ghosts=0):
        """Pairs of `points` (N x 3) in `box` (3 x 3 rows; ignored on open axes) periodic along
        `periodic` (bool or 3 bools). `quantities` picks from i, j, S (shifts), d (distances),
        D (vectors r_ij = x_j - x_i + S . box), returned in that order. With copy=False the d and
        D arrays are views of library memory that keep it alive, and the next compute starts a
        new library list (i, j, S are always converted to intp, as ASE returns them). `ghosts`
        > 0: the last `ghosts` points are ghost atoms of a domain-decomposed code (periodic
        must be all False): no ghost-ghost pair, owned-ghost pairs as (owned, ghost), all of
        them, or with `newton` only those whose ghost lies above the owned point in (z, y, x)
        order. Raises ValueError with the library's message on bad input, MemoryError when the
        list cannot be allocated."""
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
        options.ghosts = _count(ghosts, "ghosts", maximum=len(positions))
        options.newton = self.newton
        options.max_pairs = self.max_pairs or 0
        options.return_shifts = "S" in quantities
        options.return_distances = "d" in quantities
        options.return_vectors = "D" in quantities
        pbc_c = (ctypes.c_bool * 3)(*[bool(p) for p in pbc])
        with self._lock:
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
                _raise_status(status)
            lst = owner.c
            n = lst.length
            self.cell_bytes, self.search_bytes = lst.cell_bytes, lst.search_bytes

            def view(pointer, ctype, shape):
                if n == 0:
                    return np.zeros(shape, dtype=np.dtype(ctype))
                array = owner.view(pointer, ctype, shape)
                # i, j and S are converted to intp below (a copy anyway); d and D stay views
                # only with copy=False.
                return array.copy() if copy and ctype is ctypes.c_double else array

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
            if not copy and n > 0 and ("d" in quantities or "D" in quantities):
                # The views own this library list now: the next compute fills a new one.
                self._list = _LibraryList()
            return tuple(out)


def neighbor_list(quantities, atoms=None, cutoff=None, *, positions=None, cell=None, pbc=None, full=True,
                  inclusive=False, algorithm="auto", n_threads=0, traversal="leaf_pairs", sort=True, max_pairs=None):
    """ASE's `neighbor_list(quantities, atoms, cutoff)` with octocell underneath.

    Takes ASE Atoms, or `positions` / `cell` (rows) / `pbc`. Quantities: i, j, d, D, S as in
    ASE (D = positions[j] - positions[i] + S . cell). A full list sorted by i by default, as ASE
    returns it; `full=False` gives each pair once. A single quantity returns one array."""
    if cutoff is None:
        raise ValueError("cutoff is required")
    positions, cell, pbc = _system(atoms, positions, cell, pbc)
    wanted = quantities + ("" if "i" in quantities else "i")
    nl = NeighborList(cutoff, full=full, inclusive=inclusive, algorithm=algorithm, n_threads=n_threads,
                      traversal=traversal, max_pairs=max_pairs)
    result = dict(zip(wanted, nl.compute(positions, cell, pbc, wanted)))
    if sort:
        order = np.argsort(result["i"], kind="stable")
        result = {q: v[order] for q, v in result.items()}
    out = tuple(result[q] for q in quantities)
    return out[0] if len(out) == 1 else out
