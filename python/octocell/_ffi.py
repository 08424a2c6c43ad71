"""The C ABI through ctypes: the library, its structs (checked against include/octocell.h by
tests/python/test_packaging.py) and its status codes as exceptions."""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path


class OctocellError(ValueError):
    """Bad input: a cutoff, a box, positions or an option the library refuses. The message is
    the library's (or the front end's), naming the argument and its value."""


class OctocellInternalError(RuntimeError):
    """A failure inside the library that no input should cause (please report it)."""


class Options(ctypes.Structure):
    """`octocell_options`."""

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
        ("layout", ctypes.c_int),
        ("struct_size", ctypes.c_size_t),
        ("wide_indices", ctypes.c_bool),
    ]


class List(ctypes.Structure):
    """`octocell_neighbor_list`."""

    _fields_ = [
        ("length", ctypes.c_size_t),
        ("pairs", ctypes.POINTER(ctypes.c_uint32)),
        ("shifts", ctypes.POINTER(ctypes.c_int32)),
        ("distances", ctypes.POINTER(ctypes.c_double)),
        ("vectors", ctypes.POINTER(ctypes.c_double)),
        ("offsets", ctypes.POINTER(ctypes.c_size_t)),
        ("neighbors", ctypes.POINTER(ctypes.c_uint32)),
        ("cell_bytes", ctypes.c_size_t),
        ("search_bytes", ctypes.c_size_t),
        ("opaque", ctypes.c_void_p),
    ]


class PairCutoffs(ctypes.Structure):
    """`octocell_pair_cutoffs`."""

    _fields_ = [
        ("radii", ctypes.c_void_p),
        ("types", ctypes.c_void_p),
        ("matrix", ctypes.c_void_p),
        ("n_types", ctypes.c_size_t),
    ]


# The C enumerations, by the names the Python API uses.
ALGORITHMS = {"auto": 0, "octree": 1, "grid": 2, "brute_force": 3}
TRAVERSALS = {"leaf_pairs": 0, "per_particle": 1}
LAYOUT_PAIRS, LAYOUT_SORTED_PAIRS, LAYOUT_PER_ATOM = 0, 1, 2
_INTERNAL_ERROR = 12
_OUT_OF_MEMORY = 16

LIBRARY_NAME = {"win32": "octocell.dll", "darwin": "liboctocell.dylib"}.get(sys.platform, "liboctocell.so")


def _find_library() -> ctypes.CDLL:
    """$OCTOCELL_LIBRARY, else the copy inside this package (a wheel has it), else the cargo
    target folder of the source tree this package sits in ($CARGO_TARGET_DIR first)."""
    candidates = []
    if os.environ.get("OCTOCELL_LIBRARY"):
        candidates.append(Path(os.environ["OCTOCELL_LIBRARY"]))
    here = Path(__file__).resolve().parent
    candidates.append(here / LIBRARY_NAME)
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / LIBRARY_NAME)
    for parent in here.parents:
        candidates.append(parent / "target" / "release" / LIBRARY_NAME)
    for path in candidates:
        if path.is_file():
            return ctypes.CDLL(str(path))
    raise ImportError(
        f"{LIBRARY_NAME} not found: install the octocell wheel, build the library with "
        "`cargo build --release -p octocell-c`, or set OCTOCELL_LIBRARY. Looked at: "
        + ", ".join(str(c) for c in candidates[:3])
    )


lib = _find_library()
lib.octocell_options_init.argtypes = [ctypes.POINTER(Options), ctypes.c_size_t, ctypes.c_double]
lib.octocell_options_init.restype = ctypes.c_int
lib.octocell_neighbors.argtypes = [
    ctypes.c_void_p,
    ctypes.c_size_t,
    ctypes.c_void_p,
    ctypes.c_void_p,
    ctypes.POINTER(Options),
    ctypes.POINTER(List),
]
lib.octocell_neighbors.restype = ctypes.c_int
lib.octocell_neighbors_with_cutoffs.argtypes = [
    ctypes.c_void_p,
    ctypes.c_size_t,
    ctypes.c_void_p,
    ctypes.c_void_p,
    ctypes.POINTER(Options),
    ctypes.POINTER(PairCutoffs),
    ctypes.POINTER(List),
]
lib.octocell_neighbors_with_cutoffs.restype = ctypes.c_int
lib.octocell_neighbor_list_free.argtypes = [ctypes.POINTER(List)]
lib.octocell_neighbor_list_free.restype = None
lib.octocell_rebuild_count.argtypes = [ctypes.POINTER(List)]
lib.octocell_rebuild_count.restype = ctypes.c_uint64
lib.octocell_wide_indices.argtypes = [ctypes.POINTER(List)]
lib.octocell_wide_indices.restype = ctypes.POINTER(ctypes.c_int64)
lib.octocell_last_error.restype = ctypes.c_char_p
lib.octocell_version.restype = ctypes.c_char_p


def raise_status(status: int) -> None:
    """The library's failure as an exception: MemoryError when the list could not be
    allocated, OctocellInternalError for an internal error, OctocellError for bad input."""
    message = lib.octocell_last_error().decode()
    if status == _OUT_OF_MEMORY:
        raise MemoryError(message)
    if status == _INTERNAL_ERROR:
        raise OctocellInternalError(message)
    raise OctocellError(message)


def default_options(cutoff: float) -> Options:
    options = Options()
    status = lib.octocell_options_init(ctypes.byref(options), ctypes.sizeof(Options), cutoff)
    if status != 0:
        raise_status(status)
    return options


class LibraryList:
    """One library list and the state behind it, freed when the last array viewing it goes."""

    def __init__(self) -> None:
        self.c = List()

    def __del__(self) -> None:
        if lib is not None:
            lib.octocell_neighbor_list_free(ctypes.byref(self.c))

    def view(self, pointer, ctype, shape):
        """A numpy array over library memory that keeps this list alive."""
        import numpy as np

        count = int(np.prod(shape))
        buffer = (ctype * count).from_address(ctypes.addressof(pointer.contents))
        buffer._owner = self
        return np.frombuffer(buffer, dtype=np.dtype(ctype), count=count).reshape(shape)
