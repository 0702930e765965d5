#!/usr/bin/env bash
# Brings a finished paper run (run.sh, or a copy of it in a directory of its own) into this folder:
# copies its evaluation cache entries (*.json; the *.ckpt checkpoints stay behind), then re-reports them with
# this checkout's release binary into reproduce.json and reproduce.md. The evaluations are served from the
# cache, so the report costs seconds; if this checkout's engine version differs from the run's, the cache
# refuses the entries and the evaluations would be recomputed, so that case stops here instead.
#   results/reproduce-paper/finish.sh RUN_DIR    (RUN_DIR holds the run's cache/ and out/beds/)
set -euo pipefail
run=$(cd "${1:?usage: finish.sh RUN_DIR}" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."
cargo build --release
shopt -s nullglob
entries=("$run"/cache/*/*.json)
if [ "${#entries[@]}" -lt 2 ]; then
  echo "finish.sh: $run/cache holds ${#entries[@]} finished evaluations, expected 2 (literature, modified)" >&2
  exit 1
fi
# This checkout's engine (Cargo.toml's version, BED_ALGORITHM in src/scene/bed.rs, RESULTS_VERSION in
# src/pipeline/engine.rs) must be the entries' own.
for e in "${entries[@]}"; do
  python3 - "$e" <<'PY'
import json, re, sys
entry = json.load(open(sys.argv[1]))["engine"]
src = open("src/pipeline/engine.rs").read() + open("src/scene/bed.rs").read()
const = lambda name: int(re.search(rf"const {name}: u32 = (\d+);", src).group(1))
crate = re.search(r'^version = "([^"]+)"', open("Cargo.toml").read(), re.M).group(1)
ours = {"crate_version": crate, "bed_algorithm": const("BED_ALGORITHM"), "results_version": const("RESULTS_VERSION")}
if entry != ours:
    sys.exit(f"finish.sh: {sys.argv[1]} was made by engine {entry}, this checkout is {ours}")
PY
  dir="$here/cache/$(basename "$(dirname "$e")")"
  mkdir -p "$dir"
  cp "$e" "$dir/"
done
# The bed is needed only if an evaluation were missing; the report reads both from the cache.
target/release/mbopt reproduce --fidelity paper --speed 1.0 --seed 1 \
  --bed-cache "$run/out/beds" --eval-cache "$here/cache" --out "$here"
ls -l "$here/reproduce.json" "$here/reproduce.md"
