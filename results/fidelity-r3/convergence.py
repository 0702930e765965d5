#!/usr/bin/env python3
"""How far the fidelity study's reference (fine-r4, R = 4 mm) is from finer spheres (fine-r3, R = 3 mm, same
bed): per metric and design, both levels' means with their seed spreads, the difference fine-r4 − fine-r3 in
% of fine-r3 and its two-sample t with the pooled seed spread (each level has its own beds, so unpaired; the
bed-to-bed noise is taken to be the same at both R, which lets one fine-r3 seed be compared at all), resolved when
|t| exceeds Student's t(0.975) at n₃ + n₄ − 2 degrees of freedom. Then the paired Δ = modified − literature of
both levels. Standard library only; from the repository root:
python3 results/fidelity-r3/convergence.py [results/fidelity/fidelity.json] > results/fidelity-r3/convergence.md"""
import json
import math
import sys

path = sys.argv[1] if len(sys.argv) > 1 else "results/fidelity/fidelity.json"
d = json.load(open(path))
levels = {lv["level"]: lv for lv in d["levels"]}
r4, r3 = levels["fine-r4"], levels["fine-r3"]
n3 = len(r3["seeds"])
labels = {
    "draft_total_n": ("total draft", "N", 2),
    "draft_right_n": ("right-bottom draft", "N", 2),
    "draft_centre_n": ("centre-bottom draft", "N", 2),
    "draft_left_n": ("left-bottom draft", "N", 2),
    "inversion_left": ("inversion, left furrow", "-", 3),
    "inversion_centre": ("inversion, centre furrow", "-", 3),
    "inversion_mean": ("inversion, mean", "-", 3),
    "wear_total_mm": ("total wear", "mm", 2),
    "stress_max_mpa": ("peak von Mises", "MPa", 2),
}


T975 = [None, 12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228]


def pooled_t(a, b):
    """Two-sample t of a − b with the pooled sample spread, and its degrees of freedom."""
    dof = a["n"] + b["n"] - 2
    var = ((a["n"] - 1) * a["std"] ** 2 + (b["n"] - 1) * b["std"] ** 2) / dof
    se = math.sqrt(var * (1 / a["n"] + 1 / b["n"]))
    return (a["mean"] - b["mean"]) / se if se > 0 else float("nan"), dof


def mean_sd(x, p):
    """`mean ± spread` (the spread only where there are two or more seeds)."""
    return f"{x['mean']:.{p}f}" + (f" ± {x['std']:.{p}f}" if x["n"] > 1 else "")


print("# fine-r4 (the reference, R = 4 mm) against fine-r3 (R = 3 mm), same 1 × 0.5 × 0.1 m bed, 1.0 m/s\n")
print(
    f"From `{path}` (`python3 results/fidelity-r3/convergence.py`). fine-r4: seeds {r4['seeds']}; "
    f"fine-r3: seeds {r3['seeds']}. Mean ± seed spread (sample SD). t = (fine-r4 − fine-r3) / (s_pooled · "
    "√(1/n₄ + 1/n₃)), the pooled spread taking both levels' bed-to-bed noise as equal; resolved when |t| > "
    f"t(0.975, {len(r4['seeds']) + n3 - 2}) = {T975[len(r4['seeds']) + n3 - 2]}.\n"
)
print(f"Cost: fine-r3 {r3['particles']} spheres, {r3['particle_steps_per_evaluation']:.3e} moving particle-steps "
      f"per evaluation ({1 / r3['particle_steps_ratio_vs_reference']:.2f}× fine-r4's {r4['particle_steps_per_evaluation']:.3e}), "
      f"{r3['wall_s_per_evaluation']:.0f} s of ploughing per evaluation, bed "
      + (f"{r3['bed_prepare_s']:.0f} s" if r3.get("bed_prepare_s") else "cached")
      + " (wall times on the shared machine).\n")
print("| metric | design | fine-r4 | fine-r3 | fine-r4 − fine-r3 [%] | t | resolved |")
print("|---|---|---|---|---|---|---|")
for key, (name, unit, p) in labels.items():
    for design in ["literature", "modified"]:
        a, b = r4["metrics"][key][design], r3["metrics"][key][design]
        if not a or not b:
            continue
        t, dof = pooled_t(a, b)
        rel = 100 * (a["mean"] - b["mean"]) / abs(b["mean"]) if b["mean"] else float("nan")
        res = "yes" if abs(t) > T975[dof] else "no"
        print(f"| {name} [{unit}] | {design} | {mean_sd(a, p)} | {mean_sd(b, p)} | {rel:+.1f} | {t:+.1f} | {res} |")
print("\nΔ = modified − literature, paired by seed (mean, 95 % interval where there are ≥ 2 seeds):\n")
print("| metric | fine-r4 Δ [95 % CI] | fine-r3 Δ | same sign | fine-r3's Δ inside fine-r4's interval |")
print("|---|---|---|---|---|")
for key, (name, unit, p) in labels.items():
    a, b = r4["metrics"][key]["delta"], r3["metrics"][key]["delta"]
    if not a or not b:
        continue
    ci = r4["metrics"][key]["delta_ci95"]
    ci3 = r3["metrics"][key]["delta_ci95"]
    b_s = f"{b['mean']:+.{p}f}" + (f" [{ci3[0]:+.{p}f}, {ci3[1]:+.{p}f}]" if ci3 else "")
    same = "yes" if math.copysign(1, a["mean"]) == math.copysign(1, b["mean"]) else "no"
    inside = "yes" if ci and ci[0] <= b["mean"] <= ci[1] else "no"
    print(f"| {name} [{unit}] | {a['mean']:+.{p}f} [{ci[0]:+.{p}f}, {ci[1]:+.{p}f}] | {b_s} | {same} | {inside} |")
