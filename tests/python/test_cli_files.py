"""The command-line tool reads every format it claims as ASE reads the same file.

Files are written by ASE (and two LAMMPS dumps by LAMMPS itself when `lmp` is installed, as
the test command does); octocell's tool and ASE each read them; the cell, the periodicity and the
full pair set (i, j, S) with its distances must agree.
"""

import ast
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ase = pytest.importorskip("ase")
import ase.io  # noqa: E402
from ase.neighborlist import neighbor_list  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CUTOFF = 2.0
TRICLINIC = np.array([[10.0, 0.0, 0.0], [2.0, 9.0, 0.0], [1.0, -1.5, 8.0]])
ORTHORHOMBIC = np.diag([10.0, 9.0, 8.0])


@pytest.fixture(scope="module")
def cli():
    """The release binary, built if needed."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "octocell-cli"], cwd=ROOT, check=True)
    return str(target / "release" / "octocell")


def atoms(cell, pbc, n=300, seed=1):
    rng = np.random.default_rng(seed)
    return ase.Atoms(f"Ar{n}", scaled_positions=rng.random((n, 3)), cell=cell, pbc=pbc)


def run(cli, path, *extra):
    out = subprocess.run(
        [cli, str(path), "--cutoff", str(CUTOFF), "--full", "--columns", "i,j,shift,distance", *extra],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    return out


def octocell_list(cli, path, *extra):
    """Cell, pbc and {(i, j, S): d} as the tool reads and searches the file."""
    npz = Path(path).with_suffix(".pairs.npz")
    out = run(cli, path, "--output", str(npz), *extra)
    report = re.search(r"box rows (\[\[.*?\]\]), periodic (\[.*?\])", out.stdout)
    assert report, out.stdout
    rows = np.array(ast.literal_eval(report.group(1)))
    pbc = ast.literal_eval(report.group(2).replace("true", "True").replace("false", "False"))
    return rows, pbc, pairs_of(np.load(npz)), out


def pairs_of(arrays):
    return {
        (int(i), int(j), tuple(int(v) for v in s)): float(d)
        for i, j, s, d in zip(arrays["i"], arrays["j"], arrays["shift"], arrays["distance"])
    }


def ase_list(a):
    i, j, S, d = neighbor_list("ijSd", a, CUTOFF)
    return {(int(i_), int(j_), tuple(int(v) for v in s)): float(x) for i_, j_, s, x in zip(i, j, S, d)}


def same_lists(got, want):
    assert set(got) == set(want), f"{len(set(got) - set(want))} extra, {len(set(want) - set(got))} missing"
    assert max(abs(got[k] - want[k]) for k in want) < 1e-9


def check(cli, path, ase_format, cell_tol=1e-12, *extra):
    a = ase.io.read(path, format=ase_format)
    rows, pbc, got, out = octocell_list(cli, path, *extra)
    assert list(pbc) == [bool(p) for p in a.pbc], (path, pbc, a.pbc)
    periodic = np.array(a.pbc)
    np.testing.assert_allclose(rows[periodic], a.cell[:][periodic], atol=cell_tol, rtol=0)
    want = ase_list(a)
    assert len(want) > 500
    same_lists(got, want)
    return out


@pytest.mark.parametrize("pbc", ["TTT", "TTF", "FTF", "FFF"])
def test_extended_xyz_keeps_the_periodicity_of_each_axis(cli, tmp_path, pbc):
    path = tmp_path / "system.extxyz"
    ase.io.write(path, atoms(TRICLINIC, [c == "T" for c in pbc]), format="extxyz")
    check(cli, path, "extxyz")


def test_extended_xyz_with_a_lattice_and_no_pbc_is_periodic_and_says_so(cli, tmp_path):
    path = tmp_path / "nopbc.xyz"
    ase.io.write(path, atoms(TRICLINIC, True), format="extxyz")
    lines = path.read_text().splitlines(keepends=True)
    lines[1] = re.sub(r' pbc="[TF ]+"', "", lines[1])
    path.write_text("".join(lines))
    out = check(cli, path, "extxyz")
    assert "Lattice and no pbc: periodic on every axis" in out.stderr


def test_plain_xyz_is_open_and_says_so(cli, tmp_path):
    path = tmp_path / "plain.xyz"
    a = atoms(TRICLINIC, False)
    ase.io.write(path, ase.Atoms(a.symbols, a.positions), format="xyz")
    out = check(cli, path, "xyz")
    assert "no Lattice: open on every axis" in out.stderr


@pytest.mark.parametrize("cell", [TRICLINIC, ORTHORHOMBIC], ids=["triclinic", "orthorhombic"])
def test_lammps_data(cli, tmp_path, cell):
    path = tmp_path / "system.data"
    ase.io.write(path, atoms(cell, True), format="lammps-data")
    out = check(cli, path, "lammps-data")
    assert "carry no periodicity flags" in out.stderr


def test_lammps_data_with_atoms_out_of_id_order(cli, tmp_path):
    path = tmp_path / "shuffled.data"
    ase.io.write(path, atoms(TRICLINIC, True), format="lammps-data")
    lines = path.read_text().splitlines(keepends=True)
    start = next(k for k, l in enumerate(lines) if l.startswith("Atoms")) + 2
    body = lines[start : start + 300]
    path.write_text("".join(lines[:start] + body[::-1] + lines[start + 300 :]))
    check(cli, path, "lammps-data")


def test_gromacs_gro(cli, tmp_path):
    path = tmp_path / "system.gro"
    ase.io.write(path, atoms(TRICLINIC, True), format="gromacs")
    # Both read nm with three decimals and convert to Angstrom.
    check(cli, path, "gromacs", 1e-12)


def test_pdb(cli, tmp_path):
    path = tmp_path / "system.pdb"
    ase.io.write(path, atoms(TRICLINIC, True), format="proteindatabank")
    # The cell comes from CRYST1's lengths and angles, computed by each reader in its own way.
    check(cli, path, "proteindatabank", 1e-9)


def test_pdb_without_cryst1_is_open(cli, tmp_path):
    path = tmp_path / "nocell.pdb"
    a = atoms(TRICLINIC, False)
    ase.io.write(path, ase.Atoms(a.symbols, a.positions), format="proteindatabank")
    check(cli, path, "proteindatabank")


def test_cif(cli, tmp_path):
    path = tmp_path / "system.cif"
    ase.io.write(path, atoms(TRICLINIC, True), format="cif")
    check(cli, path, "cif", 1e-9)


def dump_text(a, columns, flags, ids, general=False, step=0):
    """A LAMMPS text dump of `a` (lower-triangular cell) as LAMMPS writes one."""
    cell = a.cell[:]
    r = lambda v: repr(float(v))  # noqa: E731
    lx, ly, lz = cell[0, 0], cell[1, 1], cell[2, 2]
    xy, xz, yz = cell[1, 0], cell[2, 0], cell[2, 1]
    lo = np.array([-1.0, 0.5, 2.0])
    positions = a.positions + lo
    tilted = any(abs(t) > 0 for t in (xy, xz, yz))
    out = [f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(a)}\n"]
    if general:
        out.append(f"ITEM: BOX BOUNDS abc origin {flags}\n")
        for k in range(3):
            out.append(" ".join(r(v) for v in cell[k]) + f" {r(lo[k])}\n")
    elif tilted:
        xlo_b = lo[0] + min(0.0, xy, xz, xy + xz)
        xhi_b = lo[0] + lx + max(0.0, xy, xz, xy + xz)
        ylo_b = lo[1] + min(0.0, yz)
        yhi_b = lo[1] + ly + max(0.0, yz)
        out.append(f"ITEM: BOX BOUNDS xy xz yz {flags}\n")
        out.append(f"{r(xlo_b)} {r(xhi_b)} {r(xy)}\n{r(ylo_b)} {r(yhi_b)} {r(xz)}\n{r(lo[2])} {r(lo[2] + lz)} {r(yz)}\n")
    else:
        out.append(f"ITEM: BOX BOUNDS {flags}\n")
        out.append("".join(f"{r(lo[k])} {r(lo[k] + cell[k, k])}\n" for k in range(3)))
    out.append(f"ITEM: ATOMS id type {' '.join(columns)}\n")
    scaled = a.get_scaled_positions(wrap=False)
    rng = np.random.default_rng(5)
    images = rng.integers(-2, 3, size=(len(a), 3))
    images[:, [f != "pp" for f in (flags.split() or ["ff"] * 3)]] = 0  # LAMMPS unwraps periodic axes only
    for n in ids:
        if columns[0] == "x":
            v = positions[n]
        elif columns[0] == "xu":
            v = positions[n] + images[n] @ cell
        elif columns[0] == "xs":
            v = scaled[n]
        else:
            v = scaled[n] + images[n]
        out.append(f"{n + 1} 1 {r(v[0])} {r(v[1])} {r(v[2])}\n")
    return "".join(out)


@pytest.mark.parametrize("coordinates", ["x", "xs", "xu", "xsu"])
@pytest.mark.parametrize(
    "cell,flags",
    [(TRICLINIC, "pp pp pp"), (ORTHORHOMBIC, "pp pp ff"), (ORTHORHOMBIC, "pp fs fm"), (TRICLINIC, "pp pp ff")],
    ids=["triclinic", "slab", "wire", "triclinic-slab"],
)
def test_lammps_dumps(cli, tmp_path, coordinates, cell, flags):
    a = atoms(cell, True)
    names = {"x": "x y z", "xs": "xs ys zs", "xu": "xu yu zu", "xsu": "xsu ysu zsu"}[coordinates].split()
    ids = np.random.default_rng(3).permutation(len(a))  # LAMMPS on several ranks writes any order
    path = tmp_path / "system.lammpstrj"
    path.write_text(dump_text(a, names, flags, ids))
    check(cli, path, "lammps-dump-text", 1e-12)


def test_lammps_dump_of_a_general_triclinic_box(cli, tmp_path):
    path = tmp_path / "general.dump"
    path.write_text(dump_text(atoms(TRICLINIC, True), ["x", "y", "z"], "pp pp pp", range(300), general=True))
    check(cli, path, "lammps-dump-text")


def test_lammps_dump_without_boundary_flags_is_periodic_and_says_so(cli, tmp_path):
    # Dumps before LAMMPS 7Jul09 have no flags; ASE cannot read them. LAMMPS's default
    # boundary is periodic: the same pairs as the file with "pp pp pp".
    a = atoms(ORTHORHOMBIC, True)
    (tmp_path / "old.dump").write_text(dump_text(a, ["x", "y", "z"], "", range(300)))
    (tmp_path / "new.dump").write_text(dump_text(a, ["x", "y", "z"], "pp pp pp", range(300)))
    _, pbc, old, out = octocell_list(cli, tmp_path / "old.dump")
    assert pbc == [True, True, True]
    assert "no boundary flags: periodic on every axis" in out.stderr
    same_lists(old, octocell_list(cli, tmp_path / "new.dump")[2])
    same_lists(old, ase_list(a))


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) is not installed")
def test_dumps_written_by_lammps_match_its_data_file(cli, tmp_path):
    """The issue's case: a triclinic dump from LAMMPS gives the pairs of its data file."""
    script = """
units lj
atom_style atomic
boundary p p p
region box prism 0 10 0 9 0 8 2.0 1.0 -1.5
create_box 1 box
create_atoms 1 random 400 4321 box
mass 1 1.0
write_data system.data
write_dump all custom wrapped.lammpstrj id type x y z
write_dump all custom scaled.lammpstrj id type xs ys zs
"""
    (tmp_path / "in.dump").write_text(script)
    subprocess.run(["lmp", "-in", "in.dump", "-log", "none", "-screen", "none"], cwd=tmp_path, check=True)
    _, _, from_data, _ = octocell_list(cli, tmp_path / "system.data")
    for name in ["wrapped.lammpstrj", "scaled.lammpstrj"]:
        check(cli, tmp_path / name, "lammps-dump-text", 1e-12)
        _, _, from_dump, _ = octocell_list(cli, tmp_path / name)
        assert set(from_dump) == set(from_data), name


def test_every_frame_of_a_trajectory(cli, tmp_path):
    frames = [atoms(TRICLINIC, pbc, seed=s) for s, pbc in [(1, True), (2, [True, True, False]), (3, True)]]
    ase.io.write(tmp_path / "traj.extxyz", frames, format="extxyz")
    dump = "".join(dump_text(a, ["x", "y", "z"], "pp pp pp", range(300), step=10 * k) for k, a in enumerate(frames))
    (tmp_path / "traj.lammpstrj").write_text(dump)
    for name, fmt in [("traj.extxyz", "extxyz"), ("traj.lammpstrj", "lammps-dump-text")]:
        pattern = str(tmp_path / (name + ".{frame}.npz"))
        out = run(cli, tmp_path / name, "--frames", "all", "--skin", "0.3", "--output", pattern)
        for k, a in enumerate(ase.io.read(tmp_path / name, index=":", format=fmt)):
            if fmt == "lammps-dump-text":
                a.pbc = True
            same_lists(pairs_of(np.load(pattern.replace("{frame}", str(k)))), ase_list(a))
        assert len(re.findall(r"^\s+\d+\s+300\s+\d+", out.stdout, re.M)) == 3, out.stdout
