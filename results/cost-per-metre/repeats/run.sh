#!/usr/bin/env bash
# Run-to-run noise of the per-metre wall times (README, "Cost per metre of furrow"): the 1 m, 2 m and 3 m screening
# ploughs of `table.md` run three times in one sitting, alternating which comes first, each time into a fresh
# evaluation cache (beds come from out/beds, so only the first run settles them). Writes SITTING/run-K.json (the
# example's table.json) here; `python3 results/cost-per-metre/repeats/summary.py DIR` makes its summary.md. Usage: run.sh SITTING.
set -euo pipefail
cd "$(dirname "$0")/../../.."
cargo build --release --example cost_per_metre
here=results/cost-per-metre/repeats/${1:?sitting directory, e.g. sitting-3}; mkdir -p "$here"
for k in 1 2 3; do
  if [ "$k" = 2 ]; then cases="3 2 1"; else cases="1 2 3"; fi  # sitting-1 ran "1 3" and "3 1"
  out=$(mktemp -d)
  target/release/examples/cost_per_metre "$out" $cases
  mv "$out/table.json" "$here/run-$k.json"
  rm -rf "$out"
done
