"""Cutoffs per pair from Python against ASE, element by element: radii per atom
(`natural_cutoffs`), dicts of element pairs, and octocell's dicts of radii per element, on a
molecule, a slab, bulk cells and a polydisperse gas; the vesin-style NeighborList with radii
and types (the Verlet skin included); bad input."""
import numpy as np
import pytest
from ase import Atoms
from ase.build import bulk, fcc111, molecule
from ase.data import atomic_numbers, covalent_radii
from ase.neighborlist import natural_cutoffs
from ase.neighborlist import neighbor_list as ase_neighbor_list

import octocell


def in_ijS_order(i, j, S, *rest):
    order = np.lexsort((S[:, 2], S[:, 1], S[:, 0], j, i))
    return [a[order] for a in (i, j, S) + tuple(rest)]


def systems():
    """A molecule (open), a slab of two elements (periodic in x and y), bulk rock salt and a
    small triclinic cell with self-images, and a gas with two elements of very different
    radii in a tilted box."""
    ethanol = molecule("CH3CH2OH")
    slab = fcc111("Cu", size=(3, 3, 3), vacuum=5.0)
    slab.symbols[::4] = "Au"
    salt = bulk("NaCl", "rocksalt", a=5.64) * (2, 2, 2)
    small = bulk("Si", "diamond", a=5.43)
    rng = np.random.default_rng(9)
    cell = np.array([[12.0, 0, 0], [2.0, 11.0, 0], [-1.0, 1.5, 13.0]])
    gas = Atoms("H150Xe50", positions=rng.random((200, 3)) @ cell, cell=cell, pbc=[True, False, True])
    return [("molecule", ethanol), ("slab", slab), ("salt", salt), ("small", small), ("gas", gas)]


def cutoff_forms(atoms):
    """ASE's three forms, each scaled so that the system has pairs of every kind."""
    elements = sorted(set(atoms.get_chemical_symbols()))
    radii = natural_cutoffs(atoms, mult=1.25)
    if len(set(atoms.numbers)) == 1:
        radii = list(np.array(radii) * 1.6)  # one element: reach the second neighbours too
    pairs = {}
    for k, a in enumerate(elements):
        for b in elements[k:]:
            ra, rb = covalent_radii[atomic_numbers[a]], covalent_radii[atomic_numbers[b]]
            pairs[(a, b)] = 1.6 * (ra + rb)
    if len(elements) > 1:
        pairs.pop((elements[-1], elements[-1]))  # a pair of elements that never interacts
    return [("radii", radii), ("pairs", pairs), ("numbers", {(atomic_numbers[a], atomic_numbers[b]): c
                                                            for (a, b), c in pairs.items()})]


@pytest.mark.parametrize("name, atoms", systems(), ids=lambda v: v if isinstance(v, str) else "")
@pytest.mark.parametrize("self_interaction", [False, True])
def test_every_ase_cutoff_form_gives_ase_element_by_element(name, atoms, self_interaction):
    for form, cutoff in cutoff_forms(atoms):
        want = ase_neighbor_list("ijSdD", atoms, cutoff, self_interaction=self_interaction)
        got = octocell.neighbor_list("ijSdD", atoms, cutoff, self_interaction=self_interaction)
        assert len(got[0]) == len(want[0]) > 0, form
        want = in_ijS_order(*want)
        for g, w in zip(got[:3], want[:3]):
            assert np.array_equal(g, w) and g.dtype == np.intp, form
        assert np.allclose(got[3], want[3], rtol=1e-14, atol=0), form
        assert np.allclose(got[4], want[4], rtol=0, atol=1e-12), form


@pytest.mark.parametrize("name, atoms", systems(), ids=lambda v: v if isinstance(v, str) else "")
def test_radii_per_element_are_the_radii_per_atom(name, atoms):
    per_element = {s: 1.3 * covalent_radii[atomic_numbers[s]] for s in set(atoms.get_chemical_symbols())}
    per_atom = [per_element[s] for s in atoms.get_chemical_symbols()]
    got = octocell.neighbor_list("ijS", atoms, per_element)
    want = ase_neighbor_list("ijS", atoms, per_atom)
    for g, w in zip(got, in_ijS_order(*want)):
        assert np.array_equal(g, w)
    # Plain positions with numbers= instead of Atoms.
    plain = octocell.neighbor_list("ijS", positions=atoms.positions, cell=atoms.cell[:], pbc=atoms.pbc,
                                   numbers=atoms.numbers, cutoff=per_element)
    for g, w in zip(plain, got):
        assert np.array_equal(g, w)


def test_neighbor_list_object_takes_radii_and_types_with_a_skin():
    rng = np.random.default_rng(4)
    n = 2000
    box = np.diag([20.0, 20.0, 20.0])
    x = rng.random((n, 3)) * 20
    radii = np.where(rng.random(n) < 0.05, 2.0, 0.2)  # 1:10 grains
    types = (radii > 1).astype(np.int64)
    matrix = np.array([[0.4, 2.2], [2.2, 4.0]])
    for kwargs in ({"radii": radii}, {"types": types, "type_cutoffs": matrix}):
        verlet = octocell.NeighborList(None, full_list=True, skin=0.3)
        fresh = octocell.NeighborList(None, full_list=True)
        for step in range(4):
            got = verlet.compute(x, box, True, "ijS", **kwargs)
            want = fresh.compute(x, box, True, "ijS", **kwargs)
            assert len(got[0]) == len(want[0]) > 0
            for g, w in zip(in_ijS_order(*got), in_ijS_order(*want)):
                assert np.array_equal(g, w)
            x = x + 0.01 * (rng.random((n, 3)) - 0.5)
        assert verlet.rebuilds == 1 and fresh.rebuilds == 4
        # The oracle: ASE with the same radii (radii: per atom; types: the matrix's rule).
        if "radii" in kwargs:
            want = ase_neighbor_list("ijS", Atoms(positions=x, cell=box, pbc=True), list(radii))
            got = fresh.compute(x, box, True, "ijS", **kwargs)
            for g, w in zip(in_ijS_order(*got), in_ijS_order(*want)):
                assert np.array_equal(g, w)


def test_bad_cutoffs_are_octocell_errors_and_lose_nothing():
    water = molecule("H2O")
    nl = octocell.NeighborList(None)
    i, j = nl.compute(water.positions, quantities="ij", radii=[0.7, 0.4, 0.4])
    assert len(i) == 2
    cases = [
        ({"radii": [0.7, -0.4, 0.4]}, "radius of point 1 must be finite and at least 0"),
        ({"radii": [0.7, np.nan, 0.4]}, "radius of point 1"),
        ({"radii": [0.7, 0.4]}, "radii must be one value per point"),
        ({"types": [0, 1, 2], "type_cutoffs": np.ones((2, 2))}, "type of point 2 is 2"),
        ({"types": [0, -1, 0], "type_cutoffs": np.ones((2, 2))}, "types must be between 0"),
        ({"types": [0.0, 1.0, 0.0], "type_cutoffs": np.ones((2, 2))}, "types must be one integer per point"),
        ({"types": [0, 1, 0], "type_cutoffs": [[1.0, 0.5], [0.6, 1.0]]}, "not symmetric"),
        ({"types": [0, 1, 0], "type_cutoffs": np.ones(4)}, "n_types x n_types"),
        ({"types": [0, 1, 0]}, "types and type_cutoffs go together"),
        ({"radii": [0.7, 0.4, 0.4], "types": [0, 1, 0], "type_cutoffs": np.ones((2, 2))}, "not both"),
    ]
    for kwargs, message in cases:
        with pytest.raises(octocell.OctocellError, match=message):
            nl.compute(water.positions, quantities="ij", **kwargs)
    with pytest.raises(octocell.OctocellError, match="cutoff is required unless radii"):
        nl.compute(water.positions)
    for cutoff, message in [
        ({}, "empty"),
        ({("H", "O"): 1.0, "H": 0.3}, "not both"),
        ({"H": 0.3}, "no radius for the atomic numbers \\[8\\]"),
        ({("H", "Qq"): 1.0}, "unknown element symbol 'Qq'"),
        ({("H", "O", "O"): 1.0}, "two elements"),
    ]:
        with pytest.raises(octocell.OctocellError, match=message):
            octocell.neighbor_list("ij", water, cutoff)
    with pytest.raises(octocell.OctocellError, match="need the atoms' elements"):
        octocell.neighbor_list("ij", positions=water.positions, cutoff={"H": 0.3, "O": 0.7})
    # The list of the last good compute is intact: the same call gives the same pairs.
    again = nl.compute(water.positions, quantities="ij", radii=[0.7, 0.4, 0.4])
    assert np.array_equal(again[0], i) and np.array_equal(again[1], j)
