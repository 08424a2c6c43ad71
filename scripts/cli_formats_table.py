#!/usr/bin/env python3
"""Prints, for each file kind the command-line tool claims, the pair count octocell's tool
finds beside ASE's on the same file (full lists), as the Markdown table of docs/cli.md.

The files are those of tests/python/test_cli_files.py (written by ASE, two dumps by LAMMPS when
`lmp` is installed). Run from the repository root after `cargo build --release -p octocell-cli`.
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import ase.io
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import test_cli_files as t  # noqa: E402

cli = str(Path(__file__).resolve().parents[1] / "target" / "release" / "octocell")
tmp = Path(tempfile.mkdtemp())
rows = []


def row(kind, path, ase_format):
    a = ase.io.read(path, format=ase_format)
    rows.append((kind, "".join("T" if p else "F" for p in a.pbc), len(t.octocell_list(cli, path)[2]), len(t.ase_list(a))))


for pbc in ["TTT", "TTF"]:
    ase.io.write(tmp / f"{pbc}.extxyz", t.atoms(t.TRICLINIC, [c == "T" for c in pbc]), format="extxyz")
    row(f'extended XYZ, triclinic, pbc="{" ".join(pbc)}"', tmp / f"{pbc}.extxyz", "extxyz")
for name, fmt, kind in [
    ("s.data", "lammps-data", "LAMMPS data, triclinic"),
    ("s.gro", "gromacs", "GROMACS .gro, triclinic"),
    ("s.pdb", "proteindatabank", "PDB, CRYST1 triclinic"),
    ("s.cif", "cif", "CIF, triclinic"),
]:
    ase.io.write(tmp / name, t.atoms(t.TRICLINIC, True), format=fmt)
    row(kind, tmp / name, fmt)
for coordinates, names in [("x", "x y z"), ("xs", "xs ys zs")]:
    path = tmp / f"{coordinates}.lammpstrj"
    path.write_text(t.dump_text(t.atoms(t.TRICLINIC, True), names.split(), "pp pp ff", np.arange(300)[::-1]))
    row(f"LAMMPS dump, triclinic, pp pp ff, {names}", path, "lammps-dump-text")
if shutil.which("lmp"):
    (tmp / "in.dump").write_text(
        "units lj\natom_style atomic\nboundary p p p\nregion box prism 0 10 0 9 0 8 2.0 1.0 -1.5\n"
        "create_box 1 box\ncreate_atoms 1 random 400 4321 box\nmass 1 1.0\nwrite_data lammps.data\n"
        "write_dump all custom lammps.lammpstrj id type x y z\n"
    )
    subprocess.run(["lmp", "-in", "in.dump", "-log", "none", "-screen", "none"], cwd=tmp, check=True)
    row("LAMMPS dump written by LAMMPS, triclinic", tmp / "lammps.lammpstrj", "lammps-dump-text")
    row("its LAMMPS data file", tmp / "lammps.data", "lammps-data")

print("| file | pbc | octocell pairs | ASE pairs |")
print("|---|---|---|---|")
for kind, pbc, ours, theirs in rows:
    print(f"| {kind} | {pbc} | {ours:,} | {theirs:,} |")
shutil.rmtree(tmp)
