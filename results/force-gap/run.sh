#!/bin/sh
# Force-gap study (issue 24 item 5): the paper's comparison at screening fidelity, 1.0 m/s, seeds 1 and 2,
# with the paper's soil table (read from the fidelity study's cache), the repose-calibrated soil
# (μr = 0.377, results/calibration/paper-rolling) and the soil-soil cohesion ×3 (90 kJ/m³; the soil file allows up to 100 kJ/m³).
# Run from the repository root: sh results/force-gap/run.sh [path to mbopt]; a rerun resumes from the caches.
set -e
MBOPT=${1:-target/release/mbopt}
for seed in 1 2; do
  "$MBOPT" reproduce --fidelity screening --speed 1.0 --seed $seed --threads 1 \
    --eval-cache results/fidelity/cache-r5 --out results/force-gap/table-s$seed
  for soil in calibrated cohesion-x3; do
    "$MBOPT" reproduce --fidelity screening --speed 1.0 --seed $seed --threads 1 \
      --soil results/force-gap/soils/soil-$soil.toml \
      --eval-cache results/force-gap/cache --out results/force-gap/$soil-s$seed
  done
done
