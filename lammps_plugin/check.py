#!/usr/bin/env python3
"""pair_style lj/cut/octocell against lj/cut, run by the same LAMMPS on the same input.

For 1 and 2 MPI ranks, newton on and off, an orthogonal and a triclinic box, and shifted
energies or tail corrections, it runs inputs/in.check (2,048 atoms of two types, 100 steps)
with both pair styles and requires at every step the energy and the pressure within 1e-10
relative, and every force within 1e-10 of the step's rms force.

    check.py LMP PLUGIN [MPIEXEC]
"""

import itertools
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
lmp, plugin = sys.argv[1], sys.argv[2]
mpiexec = sys.argv[3] if len(sys.argv) > 3 else "mpiexec"
TOLERANCE = 1e-10


def run(folder, ranks, style, tag, **variables):
    command = [mpiexec, "-np", str(ranks)] if ranks > 1 else []
    command += [lmp, "-in", str(HERE / "inputs" / "in.check"), "-log", f"log.{tag}", "-screen", "none"]
    for name, value in {"style": style, "plugin": plugin, "tag": tag, **variables}.items():
        command += ["-var", name, str(value)]
    subprocess.run(command, cwd=folder, check=True)
    log = (folder / f"log.{tag}").read_text().splitlines()
    start = next(k for k, l in enumerate(log) if l.split()[:2] == ["Step", "PotEng"]) + 1
    thermo = np.array([[float(v) for v in l.split()] for l in log[start : start + 101]])
    forces = {}
    text = (folder / f"forces.{tag}").read_text().split("ITEM: TIMESTEP\n")[1:]
    for frame in text:
        lines = frame.splitlines()
        step = int(lines[0])
        atoms = np.array([[float(v) for v in l.split()] for l in lines[8:]])
        forces[step] = atoms[np.argsort(atoms[:, 0]), 1:]
    if "lj/cut/octocell" == style:
        assert not any("Neighbor list builds = 0" in l for l in log)  # LAMMPS still reneighbours
    return thermo, forces


failures = 0
with tempfile.TemporaryDirectory() as tmp:
    folder = Path(tmp)
    print(f"{'ranks':>5} {'newton':>6} {'box':>10} {'energies':>8} {'energy rel':>10} {'press rel':>10} {'force/rms':>10}")
    for ranks, newton, box, energies in itertools.product([1, 2], ["on", "off"], ["orthogonal", "triclinic"], ["shift", "tail"]):
        extra = {"newton": newton, "box": box, "shift": "yes" if energies == "shift" else "no",
                 "tail": "yes" if energies == "tail" else "no"}
        ref_thermo, ref_forces = run(folder, ranks, "lj/cut", "reference", **extra)
        thermo, forces = run(folder, ranks, "lj/cut/octocell", "octocell", **extra)
        assert thermo.shape == (101, 4) and (thermo[:, 0] == ref_thermo[:, 0]).all()
        energy = np.max(np.abs(thermo[:, 1] - ref_thermo[:, 1]) / np.abs(ref_thermo[:, 1]))
        press = np.max(np.abs(thermo[:, 2] - ref_thermo[:, 2]) / np.abs(ref_thermo[:, 2]))
        assert sorted(forces) == sorted(ref_forces) == list(range(101))
        force = max(
            np.max(np.abs(forces[s] - ref_forces[s])) / np.sqrt(np.mean(ref_forces[s] ** 2)) for s in ref_forces
        )
        bad = max(energy, press, force) > TOLERANCE
        failures += bad
        print(f"{ranks:>5} {newton:>6} {box:>10} {energies:>8} {energy:>10.1e} {press:>10.1e} {force:>10.1e}"
              + ("  FAILED" if bad else ""))
print(f"lj/cut/octocell against lj/cut: {16 - failures} passed, {failures} failed (tolerance {TOLERANCE:g})")
sys.exit(1 if failures else 0)
