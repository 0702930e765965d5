#!/usr/bin/env python3
"""Wall time per metre of travel of the 1, 2 and 3 m screening ploughs over repeated runs in one sitting
(run-K.json from run.sh): per bed, mean ± standard error over the runs; per added metre (1 → 2 m, 2 → 3 m) the
wall time of the extra travel; and the 3 m / 1 m ratios per metre of travel and of furrow (each run's ratio,
then their mean, so the runs are paired and a drift through the sitting cancels to first order), with 95 %
intervals (Student's t over the runs). The moving particle-steps are deterministic: the script checks that
every run has the same. Usage: python3 results/cost-per-metre/repeats/summary.py SITTING_DIR > SITTING_DIR/summary.md"""
import json
import math
import pathlib
import statistics
import sys

here = pathlib.Path(sys.argv[1])
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447}

runs = []
for p in sorted(here.glob("run-*.json")):
    d = json.loads(p.read_text())
    by = {c["case"]: c for c in d["cases"]}
    runs.append({"name": p.stem, "by": by, "order": " → ".join(c["case"] for c in d["cases"]), "prov": d["provenance"]})


def stats(xs):
    """Mean, standard error and half-width of the 95 % interval (Student's t)."""
    m = statistics.fmean(xs)
    se = statistics.stdev(xs) / math.sqrt(len(xs))
    return m, se, T975[len(xs) - 1] * se


CASES = [c for c in ("1 m", "2 m", "3 m") if all(c in r["by"] for r in runs)]
for c in CASES:
    s = {r["by"][c]["cost"]["moving_particle_steps"] for r in runs}
    assert len(s) == 1, f"{c}: moving particle-steps differ between runs: {s}"

prov = runs[0]["prov"]
e = prov["engine"]
print("# Run-to-run noise of the per-metre wall time\n")
print(
    f"{len(runs)} runs in one sitting of `results/cost-per-metre/repeats/run.sh` (mbopt {prov['mbopt_version']}, engine "
    f"{e['crate_version']}+bed{e['bed_algorithm']}+results{e['results_version']}, commit {prov['git_commit']}): the "
    f"modified design at 1 m/s, seed 1, screening, beds of {', '.join(CASES)}, freezing on, each run into an empty "
    "evaluation cache with the beds cached. Moving particle-steps are equal in every run. Wall times are of the "
    "ploughing only. Means ± SE over the runs, 95 % intervals from Student's t.\n"
)
print("| run | order | " + " | ".join(f"{c} wall [s]" for c in CASES) + " |")
print("|---|---|" + "---|" * len(CASES))
for r in runs:
    print(f"| {r['name']} | {r['order']} | " + " | ".join(f"{r['by'][c]['cost']['wall_s']:.1f}" for c in CASES) + " |")

print(
    "\n| bed | travel [m] | furrow [m] | moving particle-steps / m travel | present particle-steps / m travel "
    "| wall / m travel [s] | SD over runs | wall / moving particle-step [s] | wall / present particle-step [s] |"
)
print("|---|---|---|---|---|---|---|---|---|")
for c in CASES:
    cost = runs[0]["by"][c]["cost"]
    per = [r["by"][c]["cost"]["wall_s"] / cost["travel_m"] for r in runs]
    m, se, _ = stats(per)
    sd = statistics.stdev(per) / m * 100
    wall = statistics.fmean(r["by"][c]["cost"]["wall_s"] for r in runs)
    print(
        f"| {c} | {cost['travel_m']:.2f} | {runs[0]['by'][c]['furrow_m']:.2f} | "
        f"{cost['moving_particle_steps'] / cost['travel_m']:.3e} | {cost['present_particle_steps'] / cost['travel_m']:.3e} "
        f"| {m:.1f} ± {se:.1f} | {sd:.1f} % | {wall / cost['moving_particle_steps']:.3e} "
        f"| {wall / cost['present_particle_steps']:.3e} |"
    )

print("\nPer added metre of travel (the wall time of the extra travel, run by run):\n")
print("| from → to | Δ moving particle-steps / Δ travel m | Δ wall / Δ travel m [s] | 95 % interval |")
print("|---|---|---|---|")
for a, b in zip(CASES, CASES[1:]):
    ca, cb = runs[0]["by"][a]["cost"], runs[0]["by"][b]["cost"]
    dt = cb["travel_m"] - ca["travel_m"]
    dsteps = (cb["moving_particle_steps"] - ca["moving_particle_steps"]) / dt
    dw = [(r["by"][b]["cost"]["wall_s"] - r["by"][a]["cost"]["wall_s"]) / dt for r in runs]
    m, se, h = stats(dw)
    print(f"| {a} → {b} | {dsteps:.3e} | {m:.1f} ± {se:.1f} | [{m - h:.1f}, {m + h:.1f}] |")


def verdict(lo, hi, target=1.15):
    return "within" if hi <= target else ("above" if lo > target else "not resolved against")


print("\n3 m against 1 m (the issue's target: within 15 %):\n")
print("| per metre of | moving particle-steps ratio | wall ratio | 95 % interval | against 1.15 |")
print("|---|---|---|---|---|")
c1, c3 = runs[0]["by"]["1 m"], runs[0]["by"]["3 m"]
for label, l1, l3 in (
    ("travel", c1["cost"]["travel_m"], c3["cost"]["travel_m"]),
    ("furrow", c1["furrow_m"], c3["furrow_m"]),
):
    sr = (c3["cost"]["moving_particle_steps"] / l3) / (c1["cost"]["moving_particle_steps"] / l1)
    ratios = [(r["by"]["3 m"]["cost"]["wall_s"] / l3) / (r["by"]["1 m"]["cost"]["wall_s"] / l1) for r in runs]
    m, se, h = stats(ratios)
    print(f"| {label} | {sr:.3f} | {m:.3f} ± {se:.3f} | [{m - h:.3f}, {m + h:.3f}] | {verdict(m - h, m + h)} |")

if len(CASES) == 3:
    # Whether cost grows with the bed, without the 1 m bed's start-up (its rear bottoms plough less and its soil
    # window never fills): the third metre's cost against the second's, run by run.
    c1, c2, c3 = (runs[0]["by"][c]["cost"] for c in CASES)
    d12, d23 = c2["travel_m"] - c1["travel_m"], c3["travel_m"] - c2["travel_m"]
    sr = ((c3["moving_particle_steps"] - c2["moving_particle_steps"]) / d23) / (
        (c2["moving_particle_steps"] - c1["moving_particle_steps"]) / d12
    )
    ratios = []
    for r in runs:
        w1, w2, w3 = (r["by"][c]["cost"]["wall_s"] for c in CASES)
        ratios.append(((w3 - w2) / d23) / ((w2 - w1) / d12))
    m, se, h = stats(ratios)
    print("\nAdded metre against added metre (2 → 3 m over 1 → 2 m; does the cost of a metre grow with the bed?):\n")
    print("| moving particle-steps ratio | wall ratio | 95 % interval | against 1.15 |")
    print("|---|---|---|---|")
    print(f"| {sr:.3f} | {m:.3f} ± {se:.3f} | [{m - h:.3f}, {m + h:.3f}] | {verdict(m - h, m + h)} |")
