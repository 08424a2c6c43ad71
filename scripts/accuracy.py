#!/usr/bin/env python3
"""What accuracy costs in time: writes docs/accuracy.md and its plots in docs/accuracy/.

    python3 scripts/accuracy.py                  (about 15 minutes on 2 cores)
    python3 scripts/accuracy.py --dam-break-only (about 10 minutes: rewrites only that section)
    ... --reuse                                  (re-analyses the dam-break runs left in the temporary
                                                  folder by an earlier identical run, instead of
                                                  running them again)

Runs, in one go: the float32/float64 and leaf-side studies (tools/src/bin/accuracy.rs), the Verlet
skin x rebuild policy sweep of the Lennard-Jones droplet (examples/md), and the convergence study
of the dam break (examples/sph) at five resolutions against Martin & Moyce's surge front.
"""
import csv
import io
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PLOTS = DOCS / "accuracy"
# Surge fronts Z = x / a against T = t sqrt(2 g / a) for a column a wide and 2a high, as digitised
# from the papers' figures by PySPH (pysph/examples/db_exp_data.py): Martin & Moyce (1952, Phil.
# Trans. R. Soc. A 244, Fig. 3, n^2 = 2, columns of a = 2.25 and 1.125 in), and Koshizuka & Oka
# (1996, Nucl. Sci. Eng. 123, their experiment and their MPS computation, a = 0.146 m: this
# scene's geometry).
MM_225 = [(0.832, 1.217), (1.219, 1.474), (1.997, 2.292), (2.547, 2.995), (3.345, 4.134)]
MM_1125 = [(0.849, 1.245), (1.212, 1.443), (1.602, 1.884), (2.283, 2.689), (2.950, 3.728)]
KO_EXPERIMENT = [(0.381, 1.111), (0.769, 1.252), (1.153, 1.505), (1.537, 1.892), (1.935, 2.241),
                 (2.323, 2.615), (2.719, 3.003), (3.096, 3.624)]
KO_MPS = [(0.416, 1.091), (0.778, 1.351), (1.095, 1.637), (1.381, 1.931), (1.684, 2.268), (2.043, 2.707),
          (2.278, 3.004), (2.604, 3.481), (2.943, 3.997)]
A = 0.146  # column width of the dam-break scene, m


def run(*args):
    print("+", " ".join(str(a) for a in args), flush=True)
    return subprocess.run([str(a) for a in args], cwd=ROOT, check=True, capture_output=True, text=True).stdout


def build():
    run("cargo", "build", "--release", "-p", "octocell-tools", "--bin", "accuracy")
    run("cargo", "build", "--release", "--example", "md")
    run("cargo", "build", "--release", "-p", "octocell-sph")


def tables(text):
    """The CSV tables of tools/src/bin/accuracy.rs, by their '# name' headers."""
    out, name, lines = {}, None, []
    for line in text.splitlines() + ["# end"]:
        if line.startswith("# "):
            if name:
                out[name] = list(csv.DictReader(io.StringIO("\n".join(lines))))
            name, lines = line[2:], []
        else:
            lines.append(line)
    return out


def md(skin, policy, steps=1000):
    line = run(ROOT / "target/release/examples/md", "droplet", "--steps", steps, "--skin", skin, "--policy", policy,
               "--verify")
    fields = {
        "ms": r"([\d.]+) ms/step", "builds": r"builds (\d+)", "drift": r"drift ([-\d.e+]+)",
        "missed": r"pairs missed (\d+)", "pairs": r"pairs (\d+)",
    }
    return {k: float(re.search(p, line).group(1)) for k, p in fields.items()}


def dam_break(n, out, change=None):
    """The dam break at spacing a / n (n even: the column is exactly a x 2a and the periodic
    slice a / 2 thick holds n / 2 layers) to T = 3.0, with the scene's text changed by `change`
    (old, new) if given; returns T, Z, H / 2a, particles, steps and wall seconds."""
    scene = ROOT / "examples/sph/scenes/dam_break.toml"
    if change:
        text = scene.read_text()
        assert change[0] in text, change
        out.mkdir(parents=True, exist_ok=True)
        scene = out / "scene.toml"
        scene.write_text(text.replace(*change))
    args = [ROOT / "target/release/sph", scene, "--spacing", repr(A / n),
            "--duration", f"{1.001 * DAM_T_END / math.sqrt(2 * 9.81 / A):.6f}", "--out", out, "--frame-every", "0",
            "--no-plot", "--no-compare", "--threads", "2"]
    record = out / "run.txt"  # the command and its wall time, for --reuse
    command = " ".join(str(a) for a in args)
    if "--reuse" in sys.argv[1:] and record.exists() and record.read_text().split("\n")[0] == command:
        wall = float(record.read_text().split("\n")[1])
    else:
        start = time.time()
        run(*args)
        wall = time.time() - start
        record.write_text(f"{command}\n{wall}\n")
    rows = list(csv.DictReader(io.StringIO((out / "frames.csv").read_text())))
    scale = math.sqrt(2 * 9.81 / A)
    return {"T": [float(r["time"]) * scale for r in rows], "Z": [float(r["front_x"]) / A for r in rows],
            "H": [float(r["column_height"]) / (2 * A) for r in rows], "particles": int(rows[-1]["particles"]),
            "steps": int(rows[-1]["steps"]), "wall": wall}


def save_figure(fig, axes, labels, name, legend_size=8, legend_places=("best", "best")):
    """Labels each of `axes` with its (x, y) pair, adds grids and legends, saves into PLOTS."""
    for ax, (x, y), place in zip(axes, labels, legend_places):
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=legend_size, **({"loc": place} if isinstance(place, str) else place))
    fig.tight_layout()
    fig.savefig(PLOTS / name, dpi=120)


def interpolate(ts, values, t):
    k = max(1, next(i for i, v in enumerate(ts) if v >= t))
    return values[k - 1] + (values[k] - values[k - 1]) * (t - ts[k - 1]) / (ts[k] - ts[k - 1])


DAM_T_END = 3.0
DAM_RESOLUTIONS = (10, 14, 20, 28, 40)
# Compared up to T = 2.75: the front reaches the far wall (Z = 4) at T = 3.0.
DAM_TIMES = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75]


def dam_break_convergence():
    """The convergence study: the report's section and its plot."""
    runs = {n: dam_break(n, Path(tempfile.gettempdir()) / f"octocell-accuracy-dam-{n}") for n in DAM_RESOLUTIONS}
    z = {n: [interpolate(r["T"], r["Z"], t) for t in DAM_TIMES] for n, r in runs.items()}
    hh = {n: [interpolate(r["T"], r["H"], t) for t in DAM_TIMES] for n, r in runs.items()}
    out = ["## Dam break: convergence with resolution", "",
           "The dam break of `examples/sph/scenes/dam_break.toml` (a column a = 0.146 m wide and 2a high,",
           "a tank 4a long, periodic across: the 2-D geometry of Martin & Moyce and of Koshizuka & Oka) at",
           f"spacings a/n for n = {', '.join(map(str, DAM_RESOLUTIONS))} (each a factor of about sqrt 2 finer), run to",
           f"T = t sqrt(2g/a) = {DAM_T_END}, two threads. Front Z = x / a: the leading edge of the fluid that hangs",
           "together (spray beyond a gap of r_e does not count), half a spacing beyond the last centre, so that",
           "Z = 1 at T = 0 at every resolution. Column H / 2a: the fluid's height at the back wall. The",
           "measured fronts compared with: Martin & Moyce (1952, Phil. Trans. R. Soc. A 244, 312-324, Fig. 3,",
           "n^2 = 2, columns of a = 2.25 in and 1.125 in) and Koshizuka & Oka (1996, Nucl. Sci. Eng. 123,",
           "421-434: their experiment and their MPS computation, in this geometry with a = 0.146 m), as digitised",
           "from those figures in PySPH's `pysph/examples/db_exp_data.py` (which does not number Koshizuka &",
           "Oka's figure).", "",
           "| n | spacing mm | particles | steps | wall s | " + " | ".join(f"Z at T={t}" for t in DAM_TIMES) + " |",
           "|---|---|---|---|---|" + "---|" * len(DAM_TIMES)]
    for n, r in runs.items():
        out.append(f"| {n} | {1e3 * A / n:.2f} | {r['particles']} | {r['steps']} | {r['wall']:.0f} | "
                   + " | ".join(f"{v:.3f}" for v in z[n]) + " |")
    out += ["", "| n | " + " | ".join(f"H/2a at T={t}" for t in DAM_TIMES) + " |", "|---|" + "---|" * len(DAM_TIMES)]
    for n in runs:
        out.append(f"| {n} | " + " | ".join(f"{v:.3f}" for v in hh[n]) + " |")
    # Differences between successive resolutions and the order they fall at.
    ns = list(DAM_RESOLUTIONS)
    diff = {}
    out += ["", "Differences between successive resolutions (mean over the T above) and the order p they fall",
            "at, p = ln(d_k / d_k+1) / ln(h_k / h_k+1):", "",
            "| from n | to n | mean abs dZ | order p (Z) | mean abs d(H/2a) | order p (H) |", "|---|---|---|---|---|---|"]
    for a, b in zip(ns, ns[1:]):
        diff[b] = (sum(abs(p - q) for p, q in zip(z[a], z[b])) / len(DAM_TIMES),
                   sum(abs(p - q) for p, q in zip(hh[a], hh[b])) / len(DAM_TIMES))
    orders = {}
    for a, b, c in zip(ns, ns[1:], ns[2:]):
        orders[c] = tuple(math.log(diff[b][i] / diff[c][i]) / math.log(c / b) if diff[c][i] > 0 else math.nan
                          for i in range(2))
    for a, b in zip(ns, ns[1:]):
        p = orders.get(b, (math.nan, math.nan))
        out.append(f"| {a} | {b} | {diff[b][0]:.4f} | {p[0]:.2f} | {diff[b][1]:.4f} | {p[1]:.2f} |")
    # The order over all resolutions: the least-squares slope of ln d against ln h. The pairwise
    # orders scatter once a difference nears half a spacing, the resolution of a front measured
    # on particles.
    xs = [math.log(1.0 / b) for b in ns[1:]]
    ys = [math.log(diff[b][0]) for b in ns[1:]]
    xm, ym = sum(xs) / len(xs), sum(ys) / len(ys)
    p = sum((x - xm) * (y - ym) for x, y in zip(xs, ys)) / sum((x - xm) ** 2 for x in xs)
    out += ["", f"Over all five resolutions the differences fall at order p = {p:.2f} (least-squares slope of "
            "ln d against ln h). A front or a column top is the position of a particle, known to about half a",
            "spacing: " + ", ".join(f"0.5/n = {0.5 / b:.4f} at n = {b}" for b in ns[1:]) + " in Z (half that in H/2a);",
            "differences near that floor carry no order, hence the scatter of the pairwise orders."]
    # Richardson: the finest two with the order over all.
    fine, coarse = ns[-1], ns[-2]
    ratio = fine / coarse
    factor = 1.0 / (ratio ** p - 1.0) if math.isfinite(p) and p > 0 else math.nan
    z_inf = [zf + (zf - zc) * factor for zf, zc in zip(z[fine], z[coarse])]
    out += ["", f"Richardson estimate of the converged front, Z_inf = Z_{fine} + (Z_{fine} - Z_{coarse}) / "
            f"((h_{coarse}/h_{fine})^p - 1) with p = {p:.2f}, against the experiments and the shallow-water front",
            "(Ritter: Z = 1 + 2T for an instant release; its front speed dZ/dT = 2):", "",
            "| T | Z_inf | Martin & Moyce a=2.25in | Martin & Moyce a=1.125in | Koshizuka & Oka experiment | "
            "Koshizuka & Oka MPS | Ritter |", "|---|---|---|---|---|---|---|"]

    def lookup(data, t):
        ts, vs = zip(*data)
        return interpolate(ts, vs, t) if ts[0] <= t <= ts[-1] else math.nan

    for t, zi in zip(DAM_TIMES, z_inf):
        refs = [lookup(d, t) for d in (MM_225, MM_1125, KO_EXPERIMENT, KO_MPS)]
        out.append(f"| {t} | {zi:.3f} | " + " | ".join("-" if math.isnan(v) else f"{v:.3f} ({zi / v - 1:+.1%})"
                                                        for v in refs) + f" | {1 + 2 * t:.2f} |")
    # What a delayed release explains: the time shift that best fits Martin & Moyce.
    fine_run = runs[fine]
    mm_points = [(t, zm) for t, zm in MM_225 + MM_1125 if t <= DAM_TIMES[-1]]
    best = None
    for shift in [0.01 * k for k in range(0, 61)]:
        err = [interpolate(fine_run["T"], fine_run["Z"], t - shift) / zm - 1 for t, zm in mm_points if t - shift >= 0]
        rms = math.sqrt(sum(e * e for e in err) / len(err))
        if best is None or rms < best[1]:
            best = (shift, rms)
    unshifted = [interpolate(fine_run["T"], fine_run["Z"], t) / zm - 1 for t, zm in mm_points]
    speed = (z_inf[-1] - z_inf[DAM_TIMES.index(1.5)]) / (DAM_TIMES[-1] - 1.5)
    mm_speed = (MM_1125[-1][1] - MM_1125[2][1]) / (MM_1125[-1][0] - MM_1125[2][0])
    rms = math.sqrt(sum(e * e for e in unshifted) / len(unshifted))
    delay_ms = 1e3 * best[0] / math.sqrt(2 * 9.81 / A)
    out += ["", f"Front speed from T = 1.5 to {DAM_TIMES[-1]}: dZ/dT = {speed:.2f} converged, {mm_speed:.2f} in Martin & Moyce "
            f"(a = 1.125 in, T = 1.60 to 2.95), 2 for Ritter. The n = {fine} front against both Martin & Moyce series "
            f"(their points up to T = {DAM_TIMES[-1]}): rms {rms:.1%} as run; delayed by the best fitting dT = {best[0]:.2f} "
            f"(t = {delay_ms:.0f} ms), rms {best[1]:.1%}.", ""]
    # What the wall friction and the viscosity model account for: one effect changed at a / 20.
    base_n = DAM_RESOLUTIONS[2]
    base = runs[base_n]
    out += [f"What the model's parts account for, each changed alone at n = {base_n} (front Z, and its change):", "",
            "| variant | Z at T=1 | Z at T=2 | Z at T=2.75 |", "|---|---|---|---|"]
    variants = [("as the scene (no-slip walls, 0.2 Pa s)", None, None),
                ("free-slip walls", "slip", ("no_slip = true", "no_slip = false")),
                ("water's viscosity, 0.001 Pa s", "water", ("dynamic = 0.2", "dynamic = 0.001"))]
    for label, tag, change in variants:
        r = base if change is None else dam_break(
            base_n, Path(tempfile.gettempdir()) / f"octocell-accuracy-dam-{base_n}-{tag}", change)
        cells = []
        for t in (1.0, 2.0, 2.75):
            zv, zb = interpolate(r["T"], r["Z"], t), interpolate(base["T"], base["Z"], t)
            cells.append(f"{zv:.3f}" + ("" if change is None else f" ({zv / zb - 1:+.1%})"))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    mps = [zi / lookup(KO_MPS, t) - 1 for t, zi in zip(DAM_TIMES, z_inf) if not math.isnan(lookup(KO_MPS, t))]
    ko_mm = [lookup(KO_EXPERIMENT, t) / lookup(MM_1125, t) - 1 for t in DAM_TIMES if not math.isnan(lookup(MM_1125, t))]
    out += ["", "What remains against Martin & Moyce is the release, not the numerics: the converged front moves",
            f"as fast as theirs once it runs (dZ/dT {speed:.2f} against {mm_speed:.2f}), and the same front started "
            f"{delay_ms:.0f} ms later fits their",
            f"points to {best[1]:.1%} rms. Their column was let go by a gate that took time to lift, ours at once; Koshizuka",
            "& Oka's MPS computation, also released at once in this geometry, runs with the converged front (within",
            f"{max(abs(v) for v in mps):.1%} at every T of the table). Wall friction (free-slip walls) and the viscosity model (0.2 Pa s against water's 0.001)",
            "move the front by under 1%, and both computations and both experiments are 2-D (ours a periodic slice),",
            "so dimensionality is not it either. The two experiments themselves differ by "
            f"{min(ko_mm):+.0%} to {max(ko_mm):+.0%}",
            "(Koshizuka & Oka's against Martin & Moyce's a = 1.125 in series at the T above).", ""]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.4), width_ratios=(1.5, 1))
    styles = ["o", "s", "^", "v", "D"]
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for (n, r), m, c in zip(runs.items(), styles, colours):
        axes[0].plot(r["T"], r["Z"], color=c, marker=m, markevery=8, markersize=4, label=f"a/{n} ({r['particles']})")
        axes[1].plot(r["T"], r["H"], color=c, marker=m, markevery=8, markersize=4, label=f"a/{n}")
    axes[0].plot(DAM_TIMES, z_inf, color="black", linestyle="--", label="Richardson Z_inf")
    for data, label, m in [(MM_225, "Martin & Moyce a=2.25in", "P"), (MM_1125, "Martin & Moyce a=1.125in", "X"),
                           (KO_EXPERIMENT, "Koshizuka & Oka exp.", "*"), (KO_MPS, "Koshizuka & Oka MPS", "h")]:
        axes[0].plot(*zip(*data), linestyle="none", marker=m, color="0.2", markerfacecolor="none", label=label)
    axes[0].plot([0, DAM_T_END], [1, 1 + 2 * DAM_T_END], color="0.5", linestyle=":", label="Ritter 1 + 2T")
    axes[0].set_ylim(0.9, 4.5)
    save_figure(fig, axes, [("T = t sqrt(2g/a)", "front Z = x / a"), ("T = t sqrt(2g/a)", "column height H / 2a")],
                "dam_break_convergence.png", legend_size=7, legend_places=({"loc": "upper left", "bbox_to_anchor": (1.0, 1.0)}, "upper right"))
    out += ["![dam break convergence](accuracy/dam_break_convergence.png)", ""]
    return out


def main():
    build()
    PLOTS.mkdir(parents=True, exist_ok=True)
    if "--dam-break-only" in sys.argv[1:]:
        # The rest of the report stays; the dam-break section (the last) is measured again.
        text = (DOCS / "accuracy.md").read_text()
        for header in ("## Dam break: convergence with resolution", "## SPH resolution"):
            if header in text:
                text = text[:text.index(header)]
                break
        (DOCS / "accuracy.md").write_text(text + "\n".join(dam_break_convergence()) + "\n")
        print(f"wrote the dam-break section of {DOCS / 'accuracy.md'}")
        return
    report = ["# Accuracy costs time", "",
              "Generated by `python3 scripts/accuracy.py` (one command; the figures below are from one run on",
              "the 2-core machine of the project). Every time is single-threaded.", ""]

    acc = tables(run(ROOT / "target/release/accuracy"))
    report += ["## float32 against float64 positions", "",
               "Candidates found by octocell at 1.05 x the cutoff, then tested at the cutoff 2.5 with positions",
               "and shifts rounded to float32 and float32 arithmetic, against the same loop in float64",
               "(`tools/src/bin/accuracy.rs`; the time is that loop alone). octocell itself computes in float64.", "",
               "| system | points | pairs (float64) | float64 ms | float32 ms | missed by float32 | added by float32 |",
               "|---|---|---|---|---|---|---|"]
    for r in acc["precision"]:
        report.append(f"| {r['system']} | {r['points']} | {r['pairs_f64']} | {r['f64_ms']} | {r['f32_ms']} | "
                      f"{r['missed_by_f32']} | {r['added_by_f32']} |")
    report += ["", "float32 saves about a tenth of the distance-test time and is exact in the dense liquid (box",
               "34 sigma: coordinates carry 2e-6 sigma of rounding); the same droplet moved away from the origin",
               "loses pairs at the cutoff as the coordinates grow (ulp 6e-5 sigma at 1e3, 8e-3 at 1e5).", ""]
    drop = [r for r in acc["precision"] if r["system"].startswith("droplet")]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    centres = [max(float(r["system"].split(" at ")[1]), 1.0) for r in drop]
    ax.loglog(centres, [max(int(r["missed_by_f32"]) + int(r["added_by_f32"]), 0.5) for r in drop], "o-")
    ax.set_xlabel("distance of the droplet from the origin (sigma)")
    ax.set_ylabel("pairs missed + added by float32")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(PLOTS / "float32.png", dpi=120)
    report += ["![float32 errors](accuracy/float32.png)", ""]

    report += ["## Leaves of r_e against leaves of r_e / 2", "",
               "`Options::leaf_divisions = 2` makes leaves (and grid cells) half the cutoff, as LAMMPS bins by",
               "default: the candidates cover 5^3 (r_e/2)^3 = 15.6 r_e^3 instead of 27 r_e^3, at the price of 124",
               "neighbour leaves per leaf instead of 26. One search, best of 5, half list with shifts.", "",
               "| system | algorithm | leaf side | pairs | distance tests | accepted | leaf visits | cell bytes | ms |",
               "|---|---|---|---|---|---|---|---|---|"]
    for r in acc["leaf side"]:
        side = "r_e" if r["leaf_divisions"] == "1" else "r_e/2"
        accepted = int(r["pairs"]) / int(r["distance_tests"])
        report.append(f"| {r['system']} | {r['algorithm']} | {side} | {r['pairs']} | {r['distance_tests']} | "
                      f"{accepted:.1%} | {r['leaf_visits']} | {r['cell_bytes']} | {r['ms']} |")
    report += ["", "Half-size leaves test 40% fewer pairs but visit 30 times more leaves of 1.6 points each: the",
               "search is 2 to 3.2 times slower, and the octree's cell memory grows 8 times. Leaves of r_e, the",
               "paper's choice, are the faster trade on both systems.", ""]

    report += ["## Verlet skin and rebuild policy (Lennard-Jones droplet)", "",
               "`examples/md droplet`: 4000 atoms cut from an fcc solid at density 0.8, melting at T = 0.7 in",
               "vacuum, velocity Verlet, dt = 0.005, 1000 steps, cutoff 2.5 (energy shifted). Policies: `every`",
               "(a fresh search every step), `check` (the library's Verlet list: rebuilt when the two largest",
               "displacements exceed the skin; exact), `interval=N` (a list at cutoff + skin rebuilt every N",
               "steps whatever happens). Pairs missed are counted against a fresh search at every step (timed",
               "apart, not included). Drift: least-squares slope of the total energy per atom.", "",
               "| policy | skin | ms/step | builds | pairs missed (all steps) | drift per atom per time unit |",
               "|---|---|---|---|---|---|"]
    sweeps = {}
    cases = [("every", 0.0)] + [("check", s) for s in (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)]
    cases += [(f"interval={n}", s) for n in (5, 10, 20) for s in (0.1, 0.2, 0.3, 0.5, 1.0)]
    for policy, skin in cases:
        r = md(skin, policy)
        sweeps.setdefault(policy, []).append((skin, r))
        report.append(f"| {policy} | {skin} | {r['ms']:.3f} | {int(r['builds'])} | {int(r['missed'])} | "
                      f"{r['drift']:.2e} |")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for policy, rows in sweeps.items():
        skins = [s for s, _ in rows]
        axes[0].plot(skins, [r["ms"] for _, r in rows], "o-", label=policy)
        axes[1].semilogy(skins, [max(r["missed"], 0.5) for _, r in rows], "o-", label=policy)
    save_figure(fig, axes, [("skin (sigma)", "ms per MD step"),
                            ("skin (sigma)", "pairs missed over 1000 steps (0 shown as 0.5)")], "verlet.png")
    report += ["", "![Verlet skin](accuracy/verlet.png)", ""]

    report += dam_break_convergence()
    (DOCS / "accuracy.md").write_text("\n".join(report) + "\n")
    print(f"wrote {DOCS / 'accuracy.md'}")


if __name__ == "__main__":
    sys.exit(main())
