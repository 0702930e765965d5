#!/usr/bin/env python3
"""Force-gap table (issue 24 item 5): the right bottom's draft and vertical force at 1.0 m/s under each
candidate cause of the gap to the paper's numbers, read from committed evaluation caches (standard library only).

Run from the repository root: python3 results/force-gap/table.py > results/force-gap/table.md

Sources: results/fidelity/cache-r5 (the fidelity study: particle size, stiffness, the paper's soil table at
screening), results/force-gap/cache (calibrated soil, cohesion ×3: results/force-gap/run.sh),
results/cost-per-metre/cache (bed length; modified design, one seed), results/share-edge/runs.csv (share edge).
Values: mean ± standard error over seeds (n seeds); Δ against the row's reference, paired by seed where both
ran on the same beds (same particle radius, bed and soil), otherwise as two independent means (Welch; with a single
seed on one side, the other side's seed spread stands for both).
"""
import csv
import glob
import json
import math
from collections import defaultdict

PAPER = {  # Table 4 of the paper, 1.0 m/s, right bottom [N] (soil on tool)
    "literature": {"draft": -114.87, "vertical": -18.51},
    "modified": {"draft": -127.25, "vertical": -30.49},
}
# Batch-means standard error within one evaluation, by (fidelity, soil, design, seed): the only error a
# one-seed row has (it leaves out the bed-to-bed spread).
within = {}
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306}


def entries(pattern):
    out = defaultdict(dict)  # (fidelity, soil, design) -> {seed: (draft, vertical)}
    for f in sorted(glob.glob(pattern)):
        d = json.load(open(f))
        if "done" not in d["result"]:
            continue
        r, res = d["request"], d["result"]["done"]
        if r["speeds_m_s"] != [1.0]:
            continue
        right = res["speeds"][0]["metrics"]["bottoms"][0]
        assert right["name"] == "right"
        f_ = right["force"]
        key = (r["fidelity"]["name"], r["soil"]["name"], r["design"]["design"]["name"])
        out[key][r["seed"]] = (f_["draft"]["mean"], f_["vertical"]["mean"])
        within[(key, r["seed"])] = (f_["draft"]["std_error"], f_["vertical"]["std_error"])
    return out


def mean_se(xs):
    n = len(xs)
    m = sum(xs) / n
    if n < 2:
        return m, float("nan"), n
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, math.sqrt(var / n), n


def fmt(m, se, n):
    s = "–" if math.isnan(se) else f"{se:.2f}"
    return f"{m:+.2f} ± {s} (n = {n})"


def delta(a, b, paired):
    """a − b from {seed: value} maps: (mean, SE, dof, resolved)."""
    if paired:
        seeds = sorted(set(a) & set(b))
        d = [a[s] - b[s] for s in seeds]
        m, se, n = mean_se(d)
        dof = n - 1
    else:
        ma, sa, na = mean_se(list(a.values()))
        mb, sb, nb = mean_se(list(b.values()))
        m = ma - mb
        if min(na, nb) == 1 and max(na, nb) > 1:
            # One side has a single seed: take the other side's seed spread for both (equal variances).
            sd = (sb if na == 1 else sa) * math.sqrt(max(na, nb))
            se = sd * math.sqrt(1 / na + 1 / nb)
            dof = max(na, nb) - 1
            return m, se, dof, abs(m) > T975.get(dof, 2.0) * se
        sa = 0.0 if math.isnan(sa) else sa
        sb = 0.0 if math.isnan(sb) else sb
        se = math.sqrt(sa**2 + sb**2)
        num = se**4
        den = (sa**4 / (na - 1) if na > 1 else 0) + (sb**4 / (nb - 1) if nb > 1 else 0)
        dof = int(num / den) if den > 0 else 0
    if dof < 1 or se == 0 or math.isnan(se):
        return m, se, dof, None
    return m, se, dof, abs(m) > T975.get(dof, 2.0) * se


def fmt_delta(m, se, dof, resolved):
    if resolved is None:
        return f"{m:+.2f} (one seed: no SE)"
    return f"{m:+.2f} ± {se:.2f}, {'resolved' if resolved else 'not resolved'}"


def rows():
    fid = entries("results/fidelity/cache-r5/*/*.json")
    gap = entries("results/force-gap/cache/*/*.json")
    cpm = entries("results/cost-per-metre/cache/*/*.json")
    out = []
    for design in ["literature", "modified"]:
        base = fid[("screening", "paper", design)]
        comp = lambda d, i: {s: v[i] for s, v in d.items()}
        out.append((design, "reference: screening (R = 5 mm, 1 m bed, E = 1e8 Pa, table soil)", base, None, None))
        for level, what in [
            ("coarse-r7", "particle size: R = 7 mm (coarse-r7, 1.05 × 0.4 m bed)"),
            ("tiny", "particle size: R = 5 mm on a 0.06 m deep bed (tiny)"),
            ("fine-r4", "particle size: R = 4 mm (fine-r4, same bed size)"),
        ]:
            out.append((design, what, fid[(level, "paper", design)], base, False))
        out.append((design, "stiffness: E = 1e7 Pa (screening-soft, same beds' seeds)",
                    fid[("screening-soft", "paper", design)], base, False))
        for soil, what in [
            ("paper-calibrated-paper-rolling", "soil: repose-calibrated μr = 0.377 (28.5°)"),
            ("paper-cohesion-x3", "soil: soil–soil cohesion Γ ×3 (90 kJ/m³)"),
        ]:
            v = gap.get(("screening", soil, design))
            if v:
                out.append((design, what, v, base, False))
        if design == "modified":
            ref = cpm.get(("screening-1m", "paper", design))
            for L in ["2m", "3m"]:
                k = (f"screening-{L}", "paper", design)
                if k in cpm and ref:
                    v = {1: cpm[k][1] + within[(k, 1)]}
                    r1 = {1: ref[1] + within[(("screening-1m", "paper", design), 1)]}
                    what = f"bed length: {L[0]} m against 1 m (seed 1; ± within-run batch-means SE)"
                    out.append((design, what, v, r1, "one seed"))
    return out


def one_seed_cells(v, ref):
    """Cells of a row with one seed on each side (different beds): ± the within-run standard errors."""
    (d, ve, sd, sv), (rd, rv, rsd, rsv) = v[1], ref[1]
    cell = lambda m, se: f"{m:+.2f} ± {se:.2f} (n = 1)"
    dl = lambda m, se: f"{m:+.2f} ± {se:.2f}, {'resolved' if abs(m) > 1.96 * se else 'not resolved'} (normal)"
    return [cell(d, sd), dl(d - rd, math.hypot(sd, rsd)), cell(ve, sv), dl(ve - rv, math.hypot(sv, rsv))]


def share_edge():
    by = defaultdict(dict)
    with open("results/share-edge/runs.csv") as f:
        for r in csv.DictReader(f):
            if r["bottom"] == "right":
                by[(r["design"], r["fidelity"])][int(r["seed"])] = (float(r["draft"]), float(r["vertical"]))
    return by


def main():
    print("# Force gap: the right bottom's forces under each candidate cause\n")
    print("Made by `python3 results/force-gap/table.py` (module doc: sources and statistics). Right bottom, "
          "1.0 m/s, soil on tool [N] (draft and vertical negative = against travel / pulling the tool down). "
          "Mean ± standard error over seeds; Δ = variant − reference, paired by seed on the same beds, "
          "otherwise Welch; resolved at 95 % (Student's t).\n")
    for design in ["literature", "modified"]:
        p = PAPER[design]
        print(f"## {design} (paper: draft {p['draft']:+.2f} N, vertical {p['vertical']:+.2f} N)\n")
        print("| candidate | draft | Δ draft | vertical | Δ vertical |")
        print("|---|---|---|---|---|")
        for d, what, v, ref, paired in rows():
            if d != design:
                continue
            dr = {s: x[0] for s, x in v.items()}
            ve = {s: x[1] for s, x in v.items()}
            cells = [fmt(*mean_se(list(dr.values()))), "", fmt(*mean_se(list(ve.values()))), ""]
            if paired == "one seed":
                cells = one_seed_cells(v, ref)
            elif ref is not None:
                cells[1] = fmt_delta(*delta(dr, {s: x[0] for s, x in ref.items()}, paired))
                cells[3] = fmt_delta(*delta(ve, {s: x[1] for s, x in ref.items()}, paired))
            print(f"| {what} | " + " | ".join(cells) + " |")
        if design == "literature":
            se = share_edge()
            for fid, label in [("tiny", "R = 5 mm (tiny)"), ("coarse", "R = 7 mm (coarse-r7)")]:
                ref = se.get(("literature", fid))
                for var, c in [("literature-share-edge", "3°"), ("literature-share-edge-c10", "10°")]:
                    v = se.get((var, fid))
                    if not (v and ref):
                        continue
                    dr = {s: x[0] for s, x in v.items()}
                    ve = {s: x[1] for s, x in v.items()}
                    rd = {s: x[0] for s, x in ref.items()}
                    rv = {s: x[1] for s, x in ref.items()}
                    print(f"| share edge: 2.5 mm plate, clearance {c}, against none, {label} | "
                          f"{fmt(*mean_se(list(dr.values())))} | {fmt_delta(*delta(dr, rd, True))} | "
                          f"{fmt(*mean_se(list(ve.values())))} | {fmt_delta(*delta(ve, rv, True))} |")
        print()


if __name__ == "__main__":
    main()
