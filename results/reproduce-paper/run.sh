#!/usr/bin/env bash
# The paper's own scene (issue 20, item 5): literature and modified at 1.0 m/s, `paper` fidelity (R = 2 mm,
# 3 × 0.5 × 0.1 m bed), seed 1. Hours of work: the bed and each evaluation write a checkpoint every 15 min
# (the bed's in out/beds, the evaluations' in results/reproduce-paper/cache, both *.ckpt and not committed).
# Rerun this script to continue a stopped run from its last checkpoint; the result bits do not change.
# It runs at nice 19 in a session (scheduling group) of its own, whose group nice is also 19, so that other
# work on the machine comes first: with autogroup scheduling, nice alone only ranks a process within its group.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
exec setsid sh -c 'echo 19 > /proc/self/autogroup 2>/dev/null; exec nice -n 19 "$0" "$@"' \
  target/release/mbopt reproduce --fidelity paper --speed 1.0 --seed 1 \
  --checkpoint-every-s 900 --bed-cache out/beds --eval-cache results/reproduce-paper/cache \
  --out results/reproduce-paper
