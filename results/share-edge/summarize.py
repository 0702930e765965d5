#!/usr/bin/env python3
"""Tabulate the share-edge runs: per bottom, draft and vertical force (mean ± SE over seeds) without and with
the share edge, and the paired difference edge − no edge (mean ± SE over seeds, paired by bed seed).

usage: summarize.py OUT_DIR  (the directories written by `mbopt simulate --out OUT_DIR/<design>-<fid>-seed<n>`)
writes OUT_DIR/runs.csv (every run) and prints the markdown table."""
import csv, json, math, re, sys
from pathlib import Path

out = Path(sys.argv[1])
rows = []
for d in sorted(out.glob("*-seed*")):
    m = re.match(r"(literature(?:-share-edge(?:-c10)?)?)-(tiny|coarse-r7|coarse)-seed(\d+)$", d.name)
    f = d / "result.json"
    if not m or not f.exists():
        continue
    r = json.loads(f.read_text())
    r = r.get("result", r)
    sp = r["speeds"][0]
    for b in sp["metrics"]["bottoms"]:
        rows.append(dict(design=m.group(1), fidelity=m.group(2), seed=int(m.group(3)), bottom=b["name"],
                         draft=b["force"]["draft"]["mean"], draft_se=b["force"]["draft"]["std_error"],
                         vertical=b["force"]["vertical"]["mean"],
                         vertical_se=b["force"]["vertical"]["std_error"], wall_s=sp["wall_s"]))
with open(out / "runs.csv", "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)

def ms(v):
    n = len(v)
    mean = sum(v) / n
    se = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1) / n) if n > 1 else float("nan")
    return f"{mean:+.2f} ± {se:.2f}"

key = lambda r: (r["fidelity"], r["bottom"], r["seed"])
by = {(r["design"],) + key(r): r for r in rows}
print("| fidelity | share edge | bottom | seeds | draft, no edge [N] | draft, edge [N] | Δ draft [N] "
      "| vertical, no edge [N] | vertical, edge [N] | Δ vertical [N] |")
print("|---|---|---|---|---|---|---|---|---|---|")
variants = [("literature-share-edge", "t 10 mm, c 3°"), ("literature-share-edge-c10", "t 10 mm, c 10°")]
for fid in sorted({r["fidelity"] for r in rows}):
    for design, label in variants:
        for bottom in ["right", "centre", "left"]:
            seeds = sorted(s for (d, f, b, s) in by if d == "literature" and f == fid and b == bottom
                           and (design, f, b, s) in by)
            if not seeds:
                continue
            a = [by[("literature", fid, bottom, s)] for s in seeds]
            e = [by[(design, fid, bottom, s)] for s in seeds]
            cells = []
            for q in ["draft", "vertical"]:
                cells += [ms([x[q] for x in a]), ms([x[q] for x in e]),
                          ms([y[q] - x[q] for x, y in zip(a, e)])]
            names = {"tiny": "tiny (R 5 mm)", "coarse": "coarse-r7 (R 7 mm)"}
            print(f"| {names.get(fid, fid)} | {label} | {bottom} | {len(seeds)} | " + " | ".join(cells) + " |")
