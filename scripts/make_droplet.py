#!/usr/bin/env python3
"""Writes cli/data/droplet.xyz: the demo system of the command-line tool (built into it).

A Lennard-Jones liquid droplet (density 0.8442, 20,000 particles: fcc sites inside a sphere,
jittered) at the centre of a periodic cube of side 1000, as extended XYZ. Deterministic."""
import math
import random
import sys

N, DENSITY, BOX, JITTER = 20000, 0.8442, 1000.0, 0.05
random.seed(2013)
a = (4.0 / DENSITY) ** (1.0 / 3.0)  # fcc lattice constant
radius = (3.0 * N / (4.0 * math.pi * DENSITY)) ** (1.0 / 3.0)
basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
m = int(radius / a) + 2
sites = []
for i in range(-m, m + 1):
    for j in range(-m, m + 1):
        for k in range(-m, m + 1):
            for b in basis:
                p = ((i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a)
                sites.append((sum(c * c for c in p), p))
sites.sort()
out = sys.argv[1] if len(sys.argv) > 1 else "cli/data/droplet.xyz"
with open(out, "w") as f:
    f.write(f"{N}\n")
    f.write(f'Lattice="{BOX} 0 0 0 {BOX} 0 0 0 {BOX}" Properties=species:S:1:pos:R:3 pbc="T T T"\n')
    for _, p in sites[:N]:
        x = [BOX / 2 + c + random.uniform(-JITTER, JITTER) for c in p]
        f.write(f"Ar {x[0]:.6f} {x[1]:.6f} {x[2]:.6f}\n")
