#!/usr/bin/env bash
# The perception acceptance measurement: canopy-sim renders every generator
# preset for SEEDS seeds x FRAMES frames at 640x480, canopy-replay runs the
# pipeline on each sequence, and canopy-eval scores each preset over its
# seeds (--max-range 7: trunk objects within 7 m; the label summaries give
# ground within 10 m and trunk/water pixels within 7 m).
#   tests/eval/run_acceptance.sh [--bin DIR] [--out DIR] [--seeds N] [--frames N]
#                                [--presets "a b ..."] [--jobs N] [--config FILE]
# Rendered sequences are kept in OUT/sim and reused when their frame count
# matches; results and scores are rewritten. Prints one score file per preset.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$root/build/bin
out=$root/build/acceptance
seeds=5
frames=30
presets="simple moderate complex standing-water running-water backlit"
jobs=2
config=()
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --presets) presets=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --config) config=(--config "$2"); shift 2 ;;
    *) echo "run_acceptance.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for tool in canopy-sim canopy-replay canopy-eval; do
  [ -x "$bin/$tool" ] || { echo "run_acceptance.sh: $bin/$tool not built" >&2; exit 2; }
done
mkdir -p "$out/sim" "$out/result" "$out/score"

# One job per preset/seed: render (unless kept), then replay.
run_one() {
  local preset=$1 seed=$2 seq=$out/sim/$1-$2 res=$out/result/$1-$2
  if [ "$(ls "$seq/labels" 2>/dev/null | wc -l)" != "$frames" ]; then
    rm -rf "$seq"
    "$bin/canopy-sim" --preset "$preset" --seed "$seed" --frames "$frames" --output "$seq" \
      > "$out/sim/$preset-$seed.log" 2>&1
  fi
  rm -rf "$res"
  "$bin/canopy-replay" --input "$seq" --output "$res" "${config[@]}" > "$res.log" 2>&1
}
pids=()
status=0
for preset in $presets; do
  for seed in $(seq 1 "$seeds"); do
    run_one "$preset" "$seed" || { echo "run_acceptance.sh: $preset seed $seed failed (see $out/result/$preset-$seed.log)" >&2; status=1; } &
    pids+=($!)
    if [ "${#pids[@]}" -ge "$jobs" ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
  done
done
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
[ "$status" = 0 ] || exit 1

for preset in $presets; do
  truth=() result=()
  for seed in $(seq 1 "$seeds"); do
    truth+=(--truth "$out/sim/$preset-$seed")
    result+=(--result "$out/result/$preset-$seed")
  done
  "$bin/canopy-eval" "${truth[@]}" "${result[@]}" --max-range 7 \
    --json "$out/score/$preset.json" > "$out/score/$preset.txt"
  echo "$out/score/$preset.txt"
done
