#!/usr/bin/env python3
"""CPU time of the paper run, piece by piece, from `progress.log` (one sample every 5 min: UTC time, the
process's CPU time, resident memory [kB], its elapsed time, the progress line). A session's end or a restart
starts a new process, whose CPU time counts from zero again; a piece's CPU time is its last sample, so up to
5 min of a killed piece go uncounted, and the work a restart redoes (since the last checkpoint) is counted
twice. Usage: python3 results/reproduce-paper/cost.py"""
import pathlib
import re


def seconds(hms):
    """[[dd-]hh:]mm:ss as seconds."""
    days = 0
    if "-" in hms:
        d, hms = hms.split("-")
        days = int(d)
    parts = [int(p) for p in hms.split(":")]
    while len(parts) < 3:
        parts.insert(0, 0)
    h, m, s = parts
    return days * 86400 + h * 3600 + m * 60 + s


def short(stage):
    """`[reproduce] literature: bed:   6.6 %  elapsed …` as `literature: bed 6.6 %` (of the whole comparison);
    from commit fc61d53 on, `[reproduce] literature: bed 2.0 %:   1.0 %  …` (the stage's own fraction, then
    the whole comparison's) as `literature: bed 2.0 %, run 1.0 %`."""
    m = re.match(r"\[\w+\] (\w+: \w+ [\d.]+ %):\s+([\d.]+) %", stage)
    if m:
        return f"{m.group(1)}, run {m.group(2)} %"
    m = re.match(r"\[\w+\] (.*?):\s+([\d.]+) %", stage)
    return f"{m.group(1)} {m.group(2)} %" if m else stage.strip()


def pieces(lines):
    """One dict per process: first and last sample's time, CPU seconds, peak memory, first and last stage."""
    out, cur, last_cpu = [], None, None
    for line in lines:
        m = re.match(r"(\S+) (\S+) +(\d+) +(\S+) \| (.*)", line)
        if not m:
            cur = None  # "no process": the next sample starts a new piece
            continue
        t, cpu, rss, _elapsed, stage = m.groups()
        cpu = seconds(cpu)
        if cur is None or (last_cpu is not None and cpu < last_cpu):
            cur = {"from": t, "cpu_s": 0, "rss_kb": 0, "first": short(stage)}
            out.append(cur)
        cur.update(to=t, cpu_s=cpu, last=short(stage), rss_kb=max(cur["rss_kb"], int(rss)))
        last_cpu = cpu
    return out


def main():
    here = pathlib.Path(__file__).parent
    ps = pieces((here / "progress.log").read_text().splitlines())
    print("| piece | first sample (UTC) | last sample (UTC) | CPU [h] | peak RSS [GB] | progress of the whole run, first → last sample |")
    print("|---|---|---|---|---|---|")
    for k, p in enumerate(ps, 1):
        print(
            f"| {k} | {p['from']} | {p['to']} | {p['cpu_s'] / 3600:.2f} | {p['rss_kb'] / 1e6:.2f} "
            f"| {p['first']} → {p['last']} |"
        )
    total = sum(p["cpu_s"] for p in ps)
    print(f"\nCPU time of all pieces: {total / 3600:.2f} h (work redone after restarts included)")


if __name__ == "__main__":
    main()
