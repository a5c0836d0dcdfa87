#!/usr/bin/env bash
# The perception acceptance measurement. canopy-sim renders sequences at
# 640x480, canopy-replay runs the pipeline on each, and canopy-eval scores
# them (--max-range 7: trunk objects within 7 m; the label summaries give
# ground within 10 m and trunk/water pixels within 7 m).
#   tests/eval/run_acceptance.sh [--bin DIR] [--out DIR] [--seeds N] [--frames N]
#                                [--presets "a b ..."] [--jobs N] [--config FILE]
#   tests/eval/run_acceptance.sh --random N [--seeds-list "S1 S2 ..."] [--frames N] ...
# Preset mode: every preset for seeds 1..N, scored per preset (OUT/score/PRESET.txt,
# .json, as before). Random mode (--random N): N seeds of `canopy-sim --preset random`
# drawn now from /dev/urandom and printed (--seeds-list replays a given set instead),
# scored together (OUT/score/random.txt, .json). In both modes every sequence is also
# scored alone (OUT/score/GROUP/NAME.json) and canopy-eval --summary prints, for each
# figure, the pooled value, the median, the 10th-percentile sequence and the worst one
# with its seed (OUT/score/GROUP-summary.txt), the per-sequence table in
# OUT/score/GROUP-sequences.csv.
# Rendered sequences are kept in OUT/sim and reused when their frame count
# matches; results and scores are rewritten.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$root/build/bin
out=$root/build/acceptance
seeds=5
frames=30
presets="simple moderate complex standing-water running-water backlit"
jobs=2
config=()
random=0
seeds_list=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --presets) presets=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --config) config=(--config "$2"); shift 2 ;;
    --random) random=$2; shift 2 ;;
    --seeds-list) seeds_list=$2; shift 2 ;;
    *) echo "run_acceptance.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for tool in canopy-sim canopy-replay canopy-eval; do
  [ -x "$bin/$tool" ] || { echo "run_acceptance.sh: $bin/$tool not built" >&2; exit 2; }
done
mkdir -p "$out/sim" "$out/result" "$out/score"

# Runs: "preset:seed" names. Random mode draws its seeds now (31 bits each).
runs=()
if [ -n "$seeds_list" ] || [ "$random" != 0 ]; then
  if [ -z "$seeds_list" ]; then
    for _ in $(seq 1 "$random"); do
      seeds_list+="$(( $(od -An -N4 -tu4 /dev/urandom) % 2147483647 )) "
    done
  fi
  echo "run_acceptance.sh: random seeds: $seeds_list(replay with --seeds-list \"$seeds_list\")"
  for seed in $seeds_list; do runs+=("random:$seed"); done
  groups="random"
else
  for preset in $presets; do
    for seed in $(seq 1 "$seeds"); do runs+=("$preset:$seed"); done
  done
  groups=$presets
fi

# One job per run: render (unless kept), then replay.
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
for run in "${runs[@]}"; do
  preset=${run%%:*} seed=${run#*:}
  run_one "$preset" "$seed" || { echo "run_acceptance.sh: $preset seed $seed failed (see $out/result/$preset-$seed.log)" >&2; status=1; } &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$jobs" ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
done
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
[ "$status" = 0 ] || exit 1

for group in $groups; do
  truth=() result=() jsons=() labels=()
  mkdir -p "$out/score/$group"
  for run in "${runs[@]}"; do
    preset=${run%%:*} seed=${run#*:}
    [ "$preset" = "$group" ] || continue
    name=$preset-$seed
    truth+=(--truth "$out/sim/$name")
    result+=(--result "$out/result/$name")
    "$bin/canopy-eval" --truth "$out/sim/$name" --result "$out/result/$name" --max-range 7 \
      --json "$out/score/$group/$name.json" > "$out/score/$group/$name.txt"
    jsons+=("$out/score/$group/$name.json")
    labels+=("$name")
  done
  "$bin/canopy-eval" "${truth[@]}" "${result[@]}" --max-range 7 \
    --json "$out/score/$group.json" > "$out/score/$group.txt"
  "$bin/canopy-eval" --summary "${jsons[@]}" --labels "${labels[@]}" \
    --pooled "$out/score/$group.json" --table "$out/score/$group-sequences.csv" \
    > "$out/score/$group-summary.txt"
  echo "$out/score/$group.txt"
  echo "== $group"
  cat "$out/score/$group-summary.txt"
done
