"""The Python front end: ASE's conventions, state kept between calls, errors as ValueError."""
import numpy as np
import pytest
from ase import Atoms
from ase.neighborlist import neighbor_list as ase_neighbor_list

import octocell


def system(n=300, side=8.0, seed=1):
    rng = np.random.default_rng(seed)
    cell = np.array([[side, 0, 0], [1.0, side, 0], [-0.5, 0.7, side]])
    return rng.random((n, 3)) @ cell, cell


def test_matches_ase_on_atoms_and_on_plain_arrays():
    x, cell = system()
    atoms = Atoms("Ar%d" % len(x), positions=x, cell=cell, pbc=[True, False, True])
    ai, aj, ad, aD, aS = ase_neighbor_list("ijdDS", atoms, 2.0)
    for result in (octocell.neighbor_list("ijdDS", atoms, 2.0),
                   octocell.neighbor_list("ijdDS", positions=x, cell=cell, pbc=[True, False, True], cutoff=2.0)):
        i, j, d, D, S = result
        assert np.all(np.diff(i) >= 0)  # sorted by i, as ASE returns it
        ours = {(a, b, tuple(s)): (dd, tuple(DD)) for a, b, dd, DD, s in zip(i, j, d, D, S)}
        theirs = {(a, b, tuple(s)): (dd, tuple(DD)) for a, b, dd, DD, s in zip(ai, aj, ad, aD, aS)}
        assert ours.keys() == theirs.keys()
        for k, (dd, DD) in ours.items():
            assert abs(dd - theirs[k][0]) <= 1e-12 * dd
            assert np.allclose(DD, theirs[k][1], rtol=0, atol=1e-12 * dd)
        assert i.dtype == np.intp and S.dtype == np.intp


def test_one_quantity_returns_one_array_and_half_lists_halve():
    x, cell = system()
    d_full = octocell.neighbor_list("d", positions=x, cell=cell, pbc=True, cutoff=1.5)
    d_half = octocell.neighbor_list("d", positions=x, cell=cell, pbc=True, cutoff=1.5, full=False)
    assert isinstance(d_full, np.ndarray) and len(d_full) == 2 * len(d_half) > 0
    assert np.allclose(np.sort(d_full[::1]), np.sort(np.repeat(d_half, 2)))


def test_neighbor_list_object_reuses_state_and_survives_errors():
    x, cell = system()
    nl = octocell.NeighborList(cutoff=1.5, full_list=False, algorithm="octree")
    i1, j1, S1 = nl.compute(x, cell, True, "ijS")
    assert nl.cell_bytes > 0 and nl.search_bytes >= nl.cell_bytes
    bad = x.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="point 7 has a non-finite coordinate y = NaN"):
        nl.compute(bad, cell, True, "ijS")
    # Earlier results are untouched and the object still works.
    i2, j2, S2 = nl.compute(x, cell, True, "ijS")
    assert np.array_equal(i1, i2) and np.array_equal(j1, j2) and np.array_equal(S1, S2)
    (d,) = nl.compute(x, cell, True, "d", copy=False)
    assert not d.flags.owndata


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(cutoff=-1.0), "cutoff must be finite and positive, got -1"),
        (dict(cutoff=float("nan")), "got NaN"),
        (dict(cell=np.array([[1.0, 0, 0], [2.0, 0, 0], [0, 0, 1.0]])), "singular"),
        (dict(cell=np.eye(2)), "cell must be 3 x 3"),
        (dict(positions=np.zeros((4, 2))), "positions must be an N x 3 array"),
        (dict(algorithm="hash"), "algorithm must be one of"),
        (dict(cell=None), "a periodic axis needs a cell"),
    ],
)
def test_bad_input_raises_value_error_with_the_message(kwargs, message):
    x, cell = system(20)
    args = dict(positions=x, cell=cell, pbc=True, cutoff=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        octocell.neighbor_list("ij", **args)


def test_unknown_quantity_is_refused():
    x, cell = system(20)
    with pytest.raises(ValueError, match="unknown quantity 'q'"):
        octocell.NeighborList(1.0).compute(x, cell, True, "ijq")


def test_empty_and_single_point():
    i, j = octocell.neighbor_list("ij", positions=np.zeros((0, 3)), cutoff=1.0)
    assert len(i) == len(j) == 0
    i, S = octocell.neighbor_list("iS", positions=np.zeros((1, 3)), cell=np.eye(3) * 0.9, pbc=True, cutoff=1.0)
    assert len(i) == 6 and sorted(map(tuple, S)) == sorted([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                                          (0, 0, 1), (0, 0, -1)])


def test_verlet_skin_matches_ase_along_a_trajectory_with_fewer_searches():
    x, cell = system(n=250, side=7.0, seed=4)
    rng = np.random.default_rng(5)
    velocity = (rng.random(x.shape) - 0.5) * 0.03
    nl = octocell.NeighborList(cutoff=1.8, full_list=True, skin=0.5)
    steps = 25
    for _ in range(steps):
        atoms = Atoms("Ar%d" % len(x), positions=x, cell=cell, pbc=[True, True, False])
        want = set(zip(*[a if a.ndim == 1 else map(tuple, a) for a in ase_neighbor_list("ijS", atoms, 1.8)]))
        i, j, S = nl.compute(x, cell, [True, True, False], "ijS")
        assert set(zip(i, j, map(tuple, S))) == want and len(i) == len(want)
        x = x + velocity
    assert 2 <= nl.rebuilds < steps
    with pytest.raises(ValueError, match="skin"):
        octocell.NeighborList(cutoff=1.0, skin=-1.0).compute(x, cell, True)


def test_ghost_images_give_the_periodic_pairs_of_ase():
    # The 26 periodic images of every point as ghosts in an open box: the owned-ghost pairs are
    # ASE's periodic pairs (S != 0); with newton on, one of each (i, j, S), (j, i, -S).
    x, cell = system(n=200, side=7.0, seed=8)
    atoms = Atoms("Ar%d" % len(x), positions=x, cell=cell, pbc=True)
    i, j, S = ase_neighbor_list("ijS", atoms, 1.8)
    want_images = {(a, b, tuple(s)) for a, b, s in zip(i, j, S) if any(s)}
    want_owned = {(min(a, b), max(a, b)) for a, b, s in zip(i, j, S) if not any(s)}
    shifts = [np.array(s) for s in np.ndindex(3, 3, 3) if s != (1, 1, 1)]
    ghosts = np.concatenate([x + (s - 1) @ cell for s in shifts])
    ghost_of = [(g % len(x), tuple(shifts[g // len(x)] - 1)) for g in range(len(ghosts))]
    points = np.concatenate([x, ghosts])
    for newton in (False, True):
        nl = octocell.NeighborList(cutoff=1.8, full_list=False, newton=newton)
        a, b = nl.compute(points, np.zeros((3, 3)), False, "ij", ghosts=len(ghosts))
        assert (a < len(x)).all(), "a ghost never comes first"
        owned = {(min(p, q), max(p, q)) for p, q in zip(a, b) if q < len(x)}
        images = [(p,) + ghost_of[q - len(x)] for p, q in zip(a, b) if q >= len(x)]
        assert owned == want_owned
        if newton:
            assert len(images) == len(want_images) // 2 and set(images) <= want_images
            assert {(q, p, tuple(-np.array(s))) for p, q, s in images} | set(images) == want_images
        else:
            assert len(images) == len(want_images) and set(images) == want_images
    with pytest.raises(ValueError, match="open box"):
        octocell.NeighborList(cutoff=1.0).compute(points, cell, True, ghosts=10)
