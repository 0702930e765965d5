#!/usr/bin/env python3
"""The README's fidelity table from results/fidelity/fidelity.json (standard library only):
per level, the cost and modified − literature Δ of the main metrics with its 95 % confidence interval and
whether it is resolved, plus whether the level ranks the designs as the reference does.
Run from the repository root: python3 results/fidelity/readme_table.py [results/fidelity/fidelity.json]"""
import json
import sys

path = sys.argv[1] if len(sys.argv) > 1 else "results/fidelity/fidelity.json"
d = json.load(open(path))
ref = d["reference_level"]
metrics = [
    ("draft_total_n", "Δ total draft [N]", 2),
    ("draft_right_n", "Δ right draft [N]", 2),
    ("inversion_mean", "Δ inversion, mean of left and centre [-]", 3),
    ("wear_total_mm", "Δ total wear [mm]", 3),
    ("stress_max_mpa", "Δ peak von Mises [MPa]", 2),
]
head = ["level", "R [mm]", "seeds", "moving particle-steps (× fewer than the reference)"]
head += [m[1] for m in metrics]
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
for lv in d["levels"]:
    name = lv["level"] + (" (reference)" if lv["level"] == ref else "")
    cells = [
        name,
        f"{lv['fidelity']['particle_radius_mm']:g}",
        str(len(lv["seeds"])),
        f"{lv['particle_steps_per_evaluation']:.3e} ({lv['particle_steps_ratio_vs_reference']:.1f}×)",
    ]
    for key, _, p in metrics:
        m = lv["metrics"].get(key)
        if not m or not m.get("delta"):
            cells.append("–")
            continue
        dm = m["delta"]["mean"]
        ci = m.get("delta_ci95")
        ci_s = f" [{ci[0]:+.{p}f}, {ci[1]:+.{p}f}]" if ci else ""
        res = "resolved" if m.get("delta_resolved") else "not resolved"
        rank = "" if lv["level"] == ref else ("; ranks as ref." if m.get("ranks_as_reference") else "; ranks opposite")
        cells.append(f"{dm:+.{p}f}{ci_s}, {res}{rank}")
    print("| " + " | ".join(cells) + " |")
