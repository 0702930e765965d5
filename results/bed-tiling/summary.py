#!/usr/bin/env python3
"""Tiled − whole over the seeds in results/bed-tiling/seed-*/table.json (standard library only): per metric the
difference on each seed, their mean with the seed-spread SE and 95 % interval (Student's t, n − 1 degrees of
freedom), and the spread of the whole beds themselves across seeds (bed-to-bed noise, which the within-run SE
of one difference does not contain). Writes results/bed-tiling/summary.md.
Run from the repository root: python3 results/bed-tiling/summary.py"""
import glob
import json
import math
import statistics

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}
runs = []
for path in sorted(glob.glob("results/bed-tiling/seed-*/table.json")):
    seed = int(path.split("seed-")[1].split("/")[0])
    runs.append((seed, json.load(open(path))))
seeds = [s for s, _ in runs]
lines = [
    "# Tiled − whole over seeds",
    "",
    f"Seeds {', '.join(map(str, seeds))}: screening, 3 m bed, 1 m tiles, modified design at 1 m/s "
    "(`examples/bed_tiling_check.rs`, one `seed-N/` per seed; this file: `python3 results/bed-tiling/summary.py`). "
    "Δ = tiled − whole on each seed (± its within-run SE); the mean over seeds with the SE of the seed spread and a "
    "95 % interval (Student's t); and the SD of the whole beds across seeds, the bed-to-bed noise a tiled bed has "
    "to be compared with.",
    "",
    "| metric | Δ per seed | mean Δ ± SE [95 % interval] | resolved | SD of whole beds across seeds |",
    "|---|---|---|---|---|",
]
keys = [m["key"] for m in runs[0][1]["metrics"]]
for key in keys:
    per = []
    whole = []
    for _, d in runs:
        m = next(m for m in d["metrics"] if m["key"] == key)
        per.append((m["difference"], m["std_error"]))
        whole.append(m["whole"])
    cells = ", ".join(
        f"{x:+.3f}" + (f" ± {e:.3f}" if e is not None else "") for x, e in per
    )
    n = len(per)
    mean = statistics.fmean(x for x, _ in per)
    if n >= 2:
        se = statistics.stdev([x for x, _ in per]) / math.sqrt(n)
        t = T975.get(n - 1, 1.96)
        lo, hi = mean - t * se, mean + t * se
        res = "yes" if lo > 0 or hi < 0 else "no"
        summ = f"{mean:+.3f} ± {se:.3f} [{lo:+.3f}, {hi:+.3f}]"
        sd_whole = f"{statistics.stdev(whole):.3f}"
    else:
        summ, res, sd_whole = f"{mean:+.3f}", "–", "–"
    lines.append(f"| {key} | {cells} | {summ} | {res} | {sd_whole} |")
lines += ["", "| seed | bed | particles | interior packing | joints' slabs | preparation particle-steps (≤) | preparation wall [s] |", "|---|---|---|---|---|---|---|"]
for seed, d in runs:
    for b in d["beds"]:
        p = b["slab_packing_along_travel"]
        joints = [p[k] for k in b["joint_slabs"]]
        js = f"{statistics.fmean(joints):.4f}" if joints else "–"
        wall = b["preparation_wall_s"]
        lines.append(
            f"| {seed} | {'tiled' if b['tiled'] else 'whole'} | {b['particles']} | {b['interior_packing']:.4f} | {js} | "
            f"{b['preparation_particle_steps_bound']:.3e} | {'cached' if wall is None else f'{wall:.0f}'} |"
        )
open("results/bed-tiling/summary.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
