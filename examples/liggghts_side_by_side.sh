#!/usr/bin/env bash
# mbopt against LIGGGHTS 3.8 on the same scene, in the same sitting (issue 3's benchmark).
#
#   examples/liggghts_side_by_side.sh [rounds=2] [steps=2000]
#
# Builds mbopt (release), prepares the LIGGGHTS bed of ../shared/liggghts-bench once (in
# out/liggghts-bench/, ~5 min on 2 cores), then runs interleaved rounds: mbopt on 1 and 2 threads,
# LIGGGHTS on 1 and 2 MPI ranks. Prints each round and, per engine and core count, the best
# particle-steps per second and the ratio mbopt / LIGGGHTS. The machine's speed drifts between
# minutes, so only numbers from one sitting are compared; best-of-rounds drops the slow outliers.
# Needs `liggghts` and `mpirun` (Debian: apt-get install -y liggghts).
set -euo pipefail
rounds=${1:-2}
steps=${2:-2000}
root=$(cd "$(dirname "$0")/.." && pwd)
scene=${LIGGGHTS_BENCH:-$root/../shared/liggghts-bench}
work=$root/out/liggghts-bench
mpi=(mpirun --allow-run-as-root)
command -v liggghts >/dev/null || { echo "liggghts not found (apt-get install -y liggghts)" >&2; exit 1; }
[ -f "$scene/a_bench.in" ] || { echo "no LIGGGHTS scene at $scene (set LIGGGHTS_BENCH)" >&2; exit 1; }

cd "$root"
cargo build --release -q
mbopt=$root/target/release/mbopt

mkdir -p "$work"
cp "$scene"/*.in "$scene"/*.inc "$work"/
cd "$work"
if [ ! -f bed_R5.restart ]; then
  echo "preparing the LIGGGHTS bed (settle, then 3583 more steps) ..."
  "${mpi[@]}" -np 2 liggghts -in a_settle.in -var dt 2.7908e-5 -var tsettle 0.35 \
    -var out bed_R5_a.restart -log log.settle >/dev/null
  "${mpi[@]}" -np 2 liggghts -in a_bench.in -var in bed_R5_a.restart -var nwarm 0 \
    -var nrun 3583 -var wr 1 -var out bed_R5.restart -log log.prepare >/dev/null
fi

date -u
results=()
for round in $(seq "$rounds"); do
  cd "$root"
  for t in 1 2; do
    r=$("$mbopt" bench --steps "$steps" --threads "$t" | awk '/^threads/ {print $7}')
    echo "round $round  mbopt     $t: $r particle-steps/s"
    results+=("mbopt $t $r")
  done
  cd "$work"
  for np in 1 2; do
    "${mpi[@]}" -np "$np" liggghts -in a_bench.in -var in bed_R5.restart -var nrun "$steps" \
      -log "log.r$round.$np" >/dev/null
    # "Loop time of S on P procs for N steps with A atoms[, finish time ...]"
    n=$(awk '/Loop time/ {for (i = 2; i <= NF; i++) if ($i ~ /^atoms/) n = $(i - 1)} END {print n}' "log.r$round.$np")
    s=$(awk '/Loop time/ {s=$4} END {print s}' "log.r$round.$np")
    r=$(awk -v n="$n" -v st="$steps" -v s="$s" 'BEGIN {printf "%.4e", n * st / s}')
    echo "round $round  LIGGGHTS  $np: $r particle-steps/s (loop $s s, $n atoms)"
    results+=("liggghts $np $r")
  done
done
date -u
printf '%s\n' "${results[@]}" | awk '
  { if ($3 + 0 > best[$1 " " $2]) best[$1 " " $2] = $3 + 0 }
  END {
    for (c = 1; c <= 2; c++) {
      m = best["mbopt " c]; l = best["liggghts " c]
      printf "cores %d: mbopt %.3e  LIGGGHTS %.3e  ratio %.2fx\n", c, m, l, (l > 0 ? m / l : 0)
    }
  }'
