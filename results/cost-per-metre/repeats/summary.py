#!/usr/bin/env python3
"""Wall time per metre of travel of the 1 m and 3 m screening ploughs over repeated runs in one sitting
(run-K.json from run.sh): mean ± standard error over the runs, and the 3 m / 1 m ratio with its standard error
(the ratio of each run, then their mean; paired by run, so drift through the sitting cancels to first order).
The moving particle-steps are deterministic: the script checks they are equal in every run.
Usage: python3 results/cost-per-metre/repeats/summary.py > results/cost-per-metre/repeats/summary.md"""
import json
import math
import pathlib
import statistics

here = pathlib.Path(__file__).parent
runs = sorted(here.glob("run-*.json"))
rows = []
for p in runs:
    d = json.loads(p.read_text())
    by = {c["case"]: c["cost"] for c in d["cases"]}
    rows.append((p.stem, by, d["cases"][0]["case"], d["provenance"]))


def mean_se(xs):
    m = statistics.fmean(xs)
    se = statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")
    return m, se


steps = {case: {r[1][case]["moving_particle_steps"] for r in rows} for case in ("1 m", "3 m")}
assert all(len(s) == 1 for s in steps.values()), f"moving particle-steps differ between runs: {steps}"

print("# Run-to-run noise of the per-metre wall time\n")
prov = rows[0][3]
e = prov["engine"]
print(
    f"{len(rows)} runs in one sitting of `results/cost-per-metre/repeats/run.sh` (mbopt {prov['mbopt_version']}, "
    f"engine {e['crate_version']}+bed{e['bed_algorithm']}+results{e['results_version']}, commit {prov['git_commit']}): the modified design at 1 m/s, seed 1, "
    "screening, 1 m and 3 m beds, freezing on. Moving particle-steps are the same in every run "
    f"(1 m: {steps['1 m'].pop():.4e}, 3 m: {steps['3 m'].pop():.4e}).\n"
)
print("| run | first | 1 m wall [s] | 3 m wall [s] | 1 m wall / m travel [s] | 3 m wall / m travel [s] | ratio 3 m / 1 m per m travel |")
print("|---|---|---|---|---|---|---|")
per1, per3, ratio = [], [], []
for name, by, first, _ in rows:
    a, b = by["1 m"], by["3 m"]
    x, y = a["wall_s"] / a["travel_m"], b["wall_s"] / b["travel_m"]
    per1.append(x)
    per3.append(y)
    ratio.append(y / x)
    print(f"| {name} | {first} | {a['wall_s']:.1f} | {b['wall_s']:.1f} | {x:.1f} | {y:.1f} | {y / x:.3f} |")
m1, s1 = mean_se(per1)
m3, s3 = mean_se(per3)
mr, sr = mean_se(ratio)
t = {2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}.get(len(rows) - 1, 1.96)
print(
    f"\nMean ± SE over the runs: 1 m {m1:.1f} ± {s1:.1f} s per metre of travel "
    f"(run-to-run SD {statistics.stdev(per1) / m1 * 100:.1f} %), 3 m {m3:.1f} ± {s3:.1f} s "
    f"(SD {statistics.stdev(per3) / m3 * 100:.1f} %)."
)
lo, hi = mr - t * sr, mr + t * sr
print(
    f"Ratio 3 m / 1 m per metre of travel: {mr:.3f} ± {sr:.3f}, 95 % interval [{lo:.3f}, {hi:.3f}] "
    f"(Student's t, {len(rows) - 1} dof): {'within' if hi <= 1.15 else ('above' if lo > 1.15 else 'not resolved against')} "
    "the issue's 1.15 target."
)
