"""What Python callers really pass: nonsense arguments get errors that name them, views of
library memory keep it alive, one object shared by threads works, huge outputs are errors."""
import gc
import subprocess
import sys
import threading

import numpy as np
import pytest

import octocell


def system(n=200, side=6.0, seed=3):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)) * side, np.eye(3) * side


@pytest.mark.parametrize("pbc", ["False", "FFF", [1, 0], [True, False], [[True] * 3], [2, 0, 0], 1.5])
def test_nonsense_pbc_is_refused(pbc):
    x, cell = system()
    with pytest.raises(ValueError, match="pbc must be a bool or 3 bools"):
        octocell.neighbor_list("ij", positions=x, cell=cell, pbc=pbc, cutoff=1.0)


def test_sensible_pbc_spellings_agree():
    x, cell = system()
    want = octocell.neighbor_list("ijS", positions=x, cell=cell, pbc=[True, False, True], cutoff=1.0)
    for pbc in ([1, 0, 1], np.array([True, False, True]), (np.True_, np.False_, True)):
        got = octocell.neighbor_list("ijS", positions=x, cell=cell, pbc=pbc, cutoff=1.0)
        assert all(np.array_equal(a, b) for a, b in zip(want, got))


@pytest.mark.parametrize("n_threads, ok", [(-1, True), (0, True), (2, True), (-2, False), (2**32, False),
                                           (2**32 + 1, False), (1.5, False), (True, False)])
def test_n_threads_minus_one_is_all_cores_and_nonsense_is_refused(n_threads, ok):
    x, cell = system()
    if ok:
        assert len(octocell.NeighborList(1.0, n_threads=n_threads).compute(x, cell, True)[0]) > 0
    else:
        with pytest.raises(ValueError, match="n_threads"):
            octocell.NeighborList(1.0, n_threads=n_threads)


@pytest.mark.parametrize("ghosts", [-1, 1.0, 201, "3"])
def test_bad_ghost_counts_are_refused(ghosts):
    x, _ = system()
    with pytest.raises(ValueError, match="ghosts"):
        octocell.NeighborList(1.0).compute(x, None, False, ghosts=ghosts)


@pytest.mark.parametrize("cutoff", ["2.5", [1.0]])
def test_a_cutoff_that_is_no_number_is_refused(cutoff):
    with pytest.raises(ValueError, match="cutoff"):
        octocell.NeighborList(cutoff)


def test_no_cutoff_is_refused_unless_every_compute_gives_cutoffs_per_pair():
    x, _ = system()
    nl = octocell.NeighborList(None)
    with pytest.raises(ValueError, match="cutoff is required unless radii"):
        nl.compute(x, None, False)
    assert len(nl.compute(x, None, False, "i", radii=np.full(len(x), 0.5))[0]) > 0


def test_unaligned_and_strided_positions_are_read_right():
    x, cell = system()
    want = octocell.neighbor_list("ijS", positions=x, cell=cell, pbc=True, cutoff=1.0)
    raw = np.zeros(x.size * 8 + 1, dtype=np.uint8)
    unaligned = np.frombuffer(raw[1:].data, dtype=np.float64).reshape(x.shape)
    unaligned[:] = x
    assert not unaligned.flags.aligned
    strided = np.asfortranarray(x)
    for positions in (unaligned, strided, x.astype(np.float32).astype(np.float64)):
        got = octocell.neighbor_list("ijS", positions=positions, cell=cell, pbc=True, cutoff=1.0)
        assert all(np.array_equal(a, b) for a, b in zip(want, got))


def test_views_keep_the_library_memory_alive():
    x, cell = system()
    nl = octocell.NeighborList(1.2, full_list=False)
    d, D = nl.compute(x, cell, True, "dD", copy=False)
    assert not d.flags.owndata
    kept = d.copy(), D.copy()
    # Later computes on other positions, and the object itself going, leave the views valid.
    for seed in range(5):
        nl.compute(system(seed=seed + 10)[0], cell, True, "dD", copy=False)
    del nl
    gc.collect()
    np.testing.assert_array_equal(d, kept[0])
    np.testing.assert_array_equal(D, kept[1])


def test_views_gone_the_next_compute_reuses_the_list():
    # copy=False hands out views of the library list; once they are gone, the next compute
    # fills the same list again (no new allocation per call), while live views get a new one.
    x, cell = system()
    nl = octocell.NeighborList(1.2, full_list=False)
    (d,) = nl.compute(x, cell, True, "d", copy=False)
    first = nl._list
    kept = d.copy()
    (d2,) = nl.compute(system(seed=3)[0], cell, True, "d", copy=False)
    assert nl._list is not first  # d still views the first list
    np.testing.assert_array_equal(d, kept)
    del d, d2
    gc.collect()
    second = id(nl._list)  # not the object: a reference held here would count as a view
    (d3,) = nl.compute(x, cell, True, "d", copy=False)
    assert id(nl._list) == second
    np.testing.assert_array_equal(d3, kept)
    want = octocell.NeighborList(1.2, full_list=False).compute(x, cell, True, "d")[0]
    np.testing.assert_array_equal(d3, want)


def test_one_object_shared_by_threads():
    nl = octocell.NeighborList(1.0, full_list=False)
    systems = [system(300, seed=s) for s in range(4)]
    want = [octocell.NeighborList(1.0, full_list=False).compute(x, c, True, "ijS") for x, c in systems]
    errors = []

    def hammer(k):
        try:
            for r in range(30):
                x, c = systems[(k + r) % 4]
                got = nl.compute(x, c, True, "ijS")
                if not all(np.array_equal(a, b) for a, b in zip(want[(k + r) % 4], got)):
                    errors.append(f"thread {k}, round {r}: a wrong list")
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(repr(e))

    threads = [threading.Thread(target=hammer, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_max_pairs_refuses_and_out_of_memory_is_memory_error():
    same = np.full((30000, 3), 0.5)
    nl = octocell.NeighborList(1.0, max_pairs=100000)
    with pytest.raises(ValueError, match="max_pairs = 100000"):
        nl.compute(same, None, False)
    x, cell = system()
    assert len(nl.compute(x, cell, True)[0]) > 0
    # Out of memory, in a child interpreter under a lowered address-space limit: MemoryError,
    # and the interpreter goes on.
    child = (
        "import resource, numpy as np, octocell\n"
        "resource.setrlimit(resource.RLIMIT_AS, (2_500_000_000, 2_500_000_000))\n"
        "try:\n"
        "    octocell.NeighborList(1.0, n_threads=1).compute(np.full((30000, 3), 0.5), None, False)\n"
        "except MemoryError as e:\n"
        "    print('MemoryError:', e)\n"
        "print(len(octocell.neighbor_list('i', positions=np.zeros((2, 3)), cutoff=1.0)))\n"
    )
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "MemoryError: out of memory" in out.stdout and out.stdout.strip().endswith("2"), out.stdout
