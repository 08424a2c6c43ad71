#!/usr/bin/env python3
"""What one effect costs an SPH scene, and that an effect left out costs nothing: the per-step time
of the dam break (a/20, 0.05 s, one thread) as shipped, with surface tension added, and without
density diffusion; best of 3 interleaved rounds. Prints a Markdown table (docs/simulations.md).

    cargo build --release -p octocell-sph && python3 scripts/sph_effect_cost.py
"""
import re
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
scene = (ROOT / 'examples/sph/scenes/dam_break.toml').read_text()
variants = {
    'as shipped': scene,
    '+ surface_tension': scene + '\n[effects.surface_tension]\ncohesion = 0.0728\n',
    '- density_diffusion': scene.replace('[effects.density_diffusion]\ndelta = 0.1\n', ''),
}
tmp = Path(tempfile.mkdtemp())
best = {}
for round_ in range(3):
    for name, text in variants.items():
        p = tmp / 'scene.toml'
        p.write_text(text)
        out = subprocess.run([str(ROOT / 'target/release/sph'), str(p), '--duration', '0.05', '--threads', '1',
                              '--no-compare', '--no-plot', '--frame-every', '0', '--out', str(tmp / 'out')],
                             capture_output=True, text=True, check=True).stdout
        m = re.search(r'done: (\d+) steps.*wall ([\d.]+) s \(neighbour search ([\d.]+) s\), effects evaluated (\[.*\])', out)
        steps, wall, search = int(m.group(1)), float(m.group(2)), float(m.group(3))
        ms = 1e3 * wall / steps
        if name not in best or ms < best[name][0]:
            best[name] = (ms, 1e3 * (wall - search) / steps, 1e3 * search / steps, steps, m.group(4))
print("| scene | steps | ms per step | physics ms per step | search ms per step | effects evaluated |")
print("|---|---|---|---|---|---|")
for name, (ms, phys, search, steps, effects) in best.items():
    print(f'| {name} | {steps} | {ms:.2f} | {phys:.2f} | {search:.2f} | {effects} |')
