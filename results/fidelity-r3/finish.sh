#!/usr/bin/env bash
# Brings the finished evaluations of a fidelity-r3 run (run.sh) into the fidelity study's committed cache,
# results/fidelity/cache-r5 (the *.json entries only; checkpoints stay behind), and copies its progress.log
# and timeline.log here. Entries of another engine version are refused by the cache when read, so
# `mbopt fidelity studies/fidelity.toml --eval-cache results/fidelity/cache-r5` then reports them in seconds.
#   results/fidelity-r3/finish.sh [RUN_DIR]    (default /work/runs/r3)
set -euo pipefail
run=${1:-/work/runs/r3}
here=$(cd "$(dirname "$0")" && pwd)
shopt -s nullglob
n=0
for e in "$run"/cache/*/*.json; do
  d="$here/../fidelity/cache-r5/$(basename "$(dirname "$e")")"
  mkdir -p "$d"
  cp "$e" "$d/"
  n=$((n + 1))
done
cp "$run/progress.log" "$here/progress.log" 2>/dev/null || true
cp "$run/timeline.log" "$here/timeline.log" 2>/dev/null || true
echo "finish.sh: $n finished evaluations copied into results/fidelity/cache-r5"
