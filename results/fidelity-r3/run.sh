#!/usr/bin/env bash
# The fidelity study's R = 3 mm level (issue 20, item 6): studies/fidelity-r3.toml, both designs at 1.0 m/s on
# seeds 1–4, each seed its own 1 × 0.5 × 0.1 m bed of ≈ 220 000 spheres. Hours of work (about 1 h per seed on
# 2 cores, results/fidelity-r3/README.md), so it runs in the background in RUN_DIR (default /work/runs/r3) from a copy of this
# checkout's release binary, checkpointing every 10 min (bed and evaluation, *.ckpt in RUN_DIR): rerun this
# script to continue a stopped run with the same result bits. Every 5 min a sample (UTC time, CPU time,
# resident kB, elapsed, progress line) goes to RUN_DIR/progress.log. Finished evaluations are brought into the
# study's committed cache by `results/fidelity-r3/finish.sh RUN_DIR`.
# It runs at nice 19 in a scheduling group of its own whose group nice is also 19, so other work comes first
# (with autogroup scheduling, nice alone ranks a process only within its group).
set -euo pipefail
run=${1:-/work/runs/r3}
cd "$(dirname "$0")/../.."
cargo build --release
mkdir -p "$run"
[ -x "$run/mbopt" ] || cp target/release/mbopt "$run/mbopt"
setsid sh -c 'echo 19 > /proc/self/autogroup 2>/dev/null; exec nice -n 19 "$0" "$@"' \
  "$run/mbopt" fidelity studies/fidelity-r3.toml --checkpoint-every-s 600 \
  --bed-cache "$run/beds" --eval-cache "$run/cache" --out "$run/out" \
  >>"$run/log.txt" 2>&1 </dev/null &
pid=$!
echo "started $(date -u +%FT%TZ) pid $pid" >>"$run/timeline.log"
setsid sh -c '
  while kill -0 "$0" 2>/dev/null; do
    line=$(tr "\r" "\n" <"$1/log.txt" | grep -v "^$" | tail -1)
    echo "$(date -u +%FT%TZ) $(ps -o time=,rss=,etime= -p "$0" | tr -s " ") | $line" >>"$1/progress.log"
    sleep 300
  done' "$pid" "$run" </dev/null >/dev/null 2>&1 &
echo "fidelity-r3 running as pid $pid in $run (log.txt, progress.log)"
