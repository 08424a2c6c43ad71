#!/usr/bin/env python3
"""Times lj/cut (LAMMPS's own `neighbor 0.3 bin` list) against lj/cut/octocell, and lj/cut/opt
(LAMMPS's OPT package) beside them, on inputs/in.lj and inputs/in.droplet, on 1 and 2 MPI ranks,
in alternating rounds, and prints the Markdown table of docs/mpi.md (best round of each).

    timing.py LMP PLUGIN [MPIEXEC] [ROUNDS]
"""

import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
lmp, plugin = sys.argv[1], sys.argv[2]
mpiexec = sys.argv[3] if len(sys.argv) > 3 else "mpiexec"
rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 3
CASES = [
    ("in.lj", "bench/in.lj, 32,000 atoms, 100 steps", {}),
    ("in.droplet", "droplet of 14,579 atoms in a box of side 800, 200 steps", {}),
    ("in.droplet", "the same droplet in a box of side 400", {"half": 200}),
]
STYLES = ["lj/cut", "lj/cut/opt", "lj/cut/octocell"]


def run(folder, script, ranks, style, variables):
    command = [mpiexec, "-np", str(ranks)] if ranks > 1 else []
    command += [lmp, "-in", str(HERE / "inputs" / script), "-log", "log.time", "-screen", "none"]
    for name, value in {"style": style, "plugin": plugin, **variables}.items():
        command += ["-var", name, str(value)]
    subprocess.run(command, cwd=folder, check=True)
    log = (folder / "log.time").read_text()
    steps = int(re.search(r"Loop time of \S+ on \d+ procs for (\d+) steps", log).group(1))
    loop = float(re.search(r"Loop time of (\S+)", log).group(1))
    # The timer breakdown: average over ranks.
    pair = float(re.search(r"^Pair\s+\|\s+\S+\s+\|\s+(\S+)", log, re.M).group(1))
    neigh = float(re.search(r"^Neigh\s+\|\s+\S+\s+\|\s+(\S+)", log, re.M).group(1))
    memory = float(re.search(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+)", log).group(1))
    builds = int(re.search(r"Neighbor list builds = (\d+)", log).group(1))
    return {"step": loop / steps * 1e3, "pair": pair / steps * 1e3, "neigh": neigh / steps * 1e3, "memory": memory,
            "builds": builds}


with tempfile.TemporaryDirectory() as tmp:
    best = {}
    for _ in range(rounds):
        for script, _, variables in CASES:
            for ranks in (1, 2):
                for style in STYLES:
                    if style == "lj/cut/opt" and script != "in.lj":
                        continue
                    key = (script, str(variables), ranks, style)
                    r = run(Path(tmp), script, ranks, style, variables)
                    if key not in best or r["step"] < best[key]["step"]:
                        best[key] = r
print(f"best of {rounds} alternating rounds; ms per step, LAMMPS's timer breakdown (Pair includes octocell's search)")
print()
print("| system | ranks | pair style | step | Pair | Neigh | memory per rank (MB) | step / lj/cut |")
print("|---|---|---|---|---|---|---|---|")
for script, title, variables in CASES:
    for ranks in (1, 2):
        reference = best[(script, str(variables), ranks, "lj/cut")]["step"]
        for style in STYLES:
            key = (script, str(variables), ranks, style)
            if key not in best:
                continue
            r = best[key]
            print(f"| {title} | {ranks} | {style} | {r['step']:.2f} | {r['pair']:.2f} | {r['neigh']:.3f} | "
                  f"{r['memory']:.1f} | {r['step'] / reference:.2f} |")
