"""octocell as a drop-in for ASE's neighbor_list and vesin's NeighborList: the same arrays,
element by element, in their order when sorted; the per-atom layout against the pairs; the
error classes."""
import numpy as np
import pytest
from ase import Atoms
from ase.build import bulk, fcc111, molecule
from ase.neighborlist import neighbor_list as ase_neighbor_list

import octocell

vesin = pytest.importorskip("vesin")


def systems():
    """A molecule (open), a slab (periodic in x and y), a small triclinic bulk cell with
    self-images, and a random gas in a tilted box."""
    water = molecule("CH3CH2OH")
    slab = fcc111("Cu", size=(3, 3, 4), vacuum=6.0)
    small = bulk("Si", "diamond", a=5.43) * (1, 1, 2)
    rng = np.random.default_rng(3)
    cell = np.array([[9.0, 0, 0], [1.5, 8.0, 0], [-0.7, 0.9, 10.0]])
    gas = Atoms("Ar200", positions=rng.random((200, 3)) @ cell, cell=cell, pbc=[True, False, True])
    return [("molecule", water, 1.6), ("slab", slab, 3.0), ("bulk", small, 4.0), ("gas", gas, 2.5)]


def canonical(i, j, S, d, D):
    """Each row as (i, j, S) with i < j, or i = j and S > 0 lexicographically."""
    S = np.asarray(S, dtype=np.intp)
    positive = (S[:, 0] > 0) | ((S[:, 0] == 0) & ((S[:, 1] > 0) | ((S[:, 1] == 0) & (S[:, 2] > 0))))
    flip = (i > j) | ((i == j) & ~positive)
    i, j = np.where(flip, j, i), np.where(flip, i, j)
    return i.astype(np.intp), j.astype(np.intp), np.where(flip[:, None], -S, S), d, np.where(flip[:, None], -D, D)


def in_ijS_order(i, j, S, *rest):
    order = np.lexsort((S[:, 2], S[:, 1], S[:, 0], j, i))
    return [a[order] for a in (i, j, S) + rest]


@pytest.mark.parametrize("name, atoms, cutoff", systems(), ids=lambda v: v if isinstance(v, str) else "")
@pytest.mark.parametrize("self_interaction", [False, True])
def test_neighbor_list_is_ase_element_by_element(name, atoms, cutoff, self_interaction):
    want = ase_neighbor_list("ijSdD", atoms, cutoff, self_interaction=self_interaction)
    got = octocell.neighbor_list("ijSdD", a=atoms, cutoff=cutoff, self_interaction=self_interaction, max_nbins=10)
    assert len(got[0]) == len(want[0]) > 0
    # ASE sorts by i only (its order within an i is its bins'): both in (i, j, S) order.
    want = in_ijS_order(*want)
    for g, w in zip(got[:3], want[:3]):
        assert np.array_equal(g, w) and g.dtype == np.intp
    assert np.allclose(got[3], want[3], rtol=1e-14, atol=0)
    assert np.allclose(got[4], want[4], rtol=0, atol=1e-12 * cutoff)
    # Already in (i, j, S) order as returned: the library sorted it.
    for g, w in zip(in_ijS_order(*got[:3]), got[:3]):
        assert np.array_equal(g, w)


@pytest.mark.parametrize("name, atoms, cutoff", systems(), ids=lambda v: v if isinstance(v, str) else "")
@pytest.mark.parametrize("full_list", [False, True])
def test_sorted_neighbor_list_is_vesin_in_its_order(name, atoms, cutoff, full_list):
    box, periodic = np.asarray(atoms.cell), atoms.pbc
    try:
        want = vesin.NeighborList(cutoff=cutoff, full_list=full_list, sorted=True).compute(
            atoms.positions, box, periodic, "ijSdD")
    except (TypeError, ValueError) as e:  # older vesin: one periodic flag for all axes
        pytest.skip(f"vesin refuses this periodicity: {e}")
    nl = octocell.NeighborList(cutoff, full_list, sorted=True)
    got = nl.compute(atoms.positions, box, periodic, "ijSdD")
    want = [np.asarray(w) for w in want]
    assert len(got[0]) == len(want[0]) > 0
    if full_list:
        # vesin 0.6's sorted=True orders by i only (within an i, its cells' order): the i
        # columns are equal as returned, the rest once both are in (i, j, S) order.
        assert np.array_equal(got[0], want[0])
    else:
        # Each keeps one of (i, j, S), (j, i, -S), not always the same one: both put in the
        # orientation with i < j (or i = j and S > 0), then in (i, j, S) order.
        got, want = canonical(*got), canonical(*want)
    got, want = in_ijS_order(*got), in_ijS_order(*want)
    for g, w in zip(got[:3], want[:3]):
        assert np.array_equal(g, w), name
    assert np.allclose(got[3], want[3], rtol=1e-14, atol=0)
    assert np.allclose(got[4], want[4], rtol=0, atol=1e-12 * cutoff)
    got = nl.compute(atoms.positions, box, periodic, "ij")
    # compute also takes the Atoms themselves, and P is the pairs as N x 2.
    (P,) = nl.compute(atoms, quantities="P")
    assert np.array_equal(P, np.stack([got[0], got[1]], axis=1))


def test_shifts_come_as_vesin_gives_them_and_views_outlive_the_next_compute():
    """S is int32 as vesin returns it (octocell.neighbor_list keeps ASE's intp); with
    copy=False it is a view of the library's list, which the next compute must not overwrite."""
    _, atoms, cutoff = systems()[3]
    box, periodic = np.asarray(atoms.cell), atoms.pbc
    (want,) = vesin.NeighborList(cutoff=cutoff, full_list=False).compute(atoms.positions, box, periodic, "S")
    nl = octocell.NeighborList(cutoff, False)
    (S,) = nl.compute(atoms.positions, box, periodic, "S")
    assert S.dtype == np.asarray(want).dtype == np.int32
    assert octocell.neighbor_list("S", atoms, cutoff).dtype == np.intp
    i, S = nl.compute(atoms.positions, box, periodic, "iS", copy=False)
    kept = S.copy()
    moved = atoms.positions + 0.5  # other pairs, other shifts
    nl.compute(moved, box, periodic, "iS", copy=False)
    assert np.array_equal(S, kept), "the next compute wrote into the view's list"


@pytest.mark.parametrize("full_list", [False, True])
def test_per_atom_layout_is_the_sorted_pairs(full_list):
    _, atoms, cutoff = systems()[3]
    nl = octocell.NeighborList(cutoff, full_list, sorted=True)
    i, j, S, d = nl.compute(atoms, quantities="ijSd")
    offsets, j2, S2, d2 = nl.compute_per_atom(atoms, quantities="jSd")
    assert len(offsets) == len(atoms) + 1 and offsets[0] == 0 and offsets[-1] == len(i)
    assert np.array_equal(np.repeat(np.arange(len(atoms)), np.diff(offsets)), i)
    assert np.array_equal(j2, j) and np.array_equal(S2, S) and np.array_equal(d2, d)


def test_errors_are_octocell_errors():
    x = np.zeros((3, 3))
    with pytest.raises(octocell.OctocellError, match="cutoff must be finite and positive"):
        octocell.NeighborList(-1.0).compute(x)
    with pytest.raises(octocell.OctocellError, match="unknown quantity"):
        octocell.NeighborList(1.0).compute(x, quantities="ijx")
    with pytest.raises(octocell.OctocellError, match="radius of point 1 must be finite"):
        octocell.neighbor_list("ij", molecule("H2O"), [1.0, -0.5, 0.5])
    assert issubclass(octocell.OctocellError, ValueError)
    assert issubclass(octocell.OctocellInternalError, RuntimeError)
    assert not issubclass(octocell.OctocellInternalError, ValueError)


def test_positions_in_atoms_place_keep_their_cell():
    _, atoms, cutoff = systems()[3]
    want = octocell.neighbor_list("ijS", atoms, cutoff)
    got = octocell.neighbor_list("ijS", atoms.positions, cutoff, cell=atoms.cell[:], pbc=atoms.pbc)
    assert all(np.array_equal(g, w) for g, w in zip(got, want))
    with pytest.raises(octocell.OctocellError, match="positions once"):
        octocell.neighbor_list("ij", atoms.positions, cutoff, positions=atoms.positions)
    with pytest.raises(octocell.OctocellError, match="unknown quantity 'o'"):
        octocell.NeighborList(cutoff).compute(atoms, quantities="io")


def test_half_list_is_the_default_as_in_rust_and_c():
    atoms = molecule("CH4")
    assert len(octocell.NeighborList(1.2).compute(atoms)[0]) == 4
    assert len(octocell.NeighborList(1.2, full_list=True).compute(atoms)[0]) == 8


@pytest.mark.parametrize("sorted_", [False, True])
@pytest.mark.parametrize("n_threads", [1, 2])
def test_indices_are_intp_views_of_the_library_list_as_vesin_gives_them(sorted_, n_threads):
    """i, j and P come as intp, written so by the library: with copy=False, views of its list
    (i and j strided views of P, as vesin's copy=False gives them) that outlive the next
    compute; with copy=True, contiguous copies. The pairs are vesin's, and the per-atom j is the
    sorted j. 17,000 points: two threads split the search into chunks, widened as they are
    copied into the list."""
    rng = np.random.default_rng(12)
    box = np.diag([21.0, 20.0, 22.0])
    x = rng.random((17000, 3)) @ box
    nl = octocell.NeighborList(1.6, False, sorted=sorted_, n_threads=n_threads)
    i, j, P, S = nl.compute(x, box, True, "ijPS", copy=False)
    assert i.dtype == j.dtype == P.dtype == np.intp and P.shape == (len(i), 2) and len(i) > 100000
    assert np.shares_memory(i, P) and np.shares_memory(j, P) and not P.flags.owndata
    assert np.array_equal(i, P[:, 0]) and np.array_equal(j, P[:, 1])
    ci, cj, cP, cS = nl.compute(x, box, True, "ijPS")
    assert ci.flags.c_contiguous and cj.flags.c_contiguous and cP.flags.owndata
    for got, want in zip((ci, cj, cP, cS), (i, j, P, S)):
        assert np.array_equal(got, want)
    kept = P.copy()
    nl.compute(x + 0.5, box, True, "ijPS", copy=False)
    assert np.array_equal(P, kept), "the next compute wrote into the view's list"
    vi, vj, vS = vesin.NeighborList(cutoff=1.6, full_list=False).compute(x, box, True, "ijS")

    def keys(i, j, S):
        ci, cj, cS, _, _ = canonical(i, j, S, np.zeros(len(i)), np.zeros((len(i), 3)))
        return set(zip(ci.tolist(), cj.tolist(), map(tuple, cS.tolist())))

    assert keys(i, j, S) == keys(vi, vj, vS) and len(keys(i, j, S)) == len(i)
    if sorted_:
        offsets, j2 = nl.compute_per_atom(x, box, True, "j", copy=False)
        assert offsets.dtype == j2.dtype == np.intp and np.array_equal(j2, j)
        assert np.array_equal(np.repeat(np.arange(len(x)), np.diff(offsets)), i)
