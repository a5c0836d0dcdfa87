#!/usr/bin/env bash
# Canopy end to end on the built-in replay data, no camera needed:
# install dependencies, build, render the replay sequence with canopy-sim,
# run canopyd (real threads, real Cyclone DDS on loopback) for a bounded
# time with canopy-view subscribed, then score the same pipeline offline.
#   deploy/demo.sh [OUTPUT_DIR]        (default: demo-output/)
# Results: OUTPUT_DIR/README.txt lists what is where.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=$(realpath -m "${1:-$root/demo-output}")
build=$root/build
bin=$build/bin
run_s=${CANOPY_DEMO_SECONDS:-20}
frames=${CANOPY_DEMO_FRAMES:-60}

"$root/deploy/build.sh" "$build"
rm -rf "$out"
mkdir -p "$out"
seq=$out/sequence
echo "demo: rendering the replay sequence ($frames frames, preset moderate, seed 1)"
"$bin/canopy-sim" --preset moderate --seed 1 --frames "$frames" --output "$seq" --threads "$(nproc)"

export CYCLONEDDS_URI=file://$root/deploy/cyclonedds-loopback.xml
cat > "$out/canopyd.toml" <<TOML
# Demo config: deploy/config/canopyd.toml with the demo's paths and a bounded run.
[service]
state_dir = "$out/state"
run_duration_s = $run_s
lock_memory = false
[source.replay]
path = "$seq"
loop = true
pace = "realtime"
[dds]
domain_id = 0
[threads.capture]
policy = "other"
[threads.perception]
policy = "other"
TOML
"$bin/canopyd" --check-config "$out/canopyd.toml"

echo "demo: canopyd for ${run_s} s with canopy-view subscribed"
"$bin/canopy-view" --duration-s $((run_s + 3)) --output "$out/view" > "$out/canopy-view.log" 2>&1 &
view_pid=$!
"$bin/canopyd" --config "$out/canopyd.toml" 2> "$out/canopyd.log"
wait "$view_pid" || { echo "demo: canopy-view failed, see $out/canopy-view.log" >&2; exit 1; }
tail -n 1 "$out/canopy-view.log"

echo "demo: offline replay and scoring of the same sequence"
"$bin/canopy-replay" --input "$seq" --output "$out/replay" --overlays
mkdir -p "$out/eval"
"$bin/canopy-eval" --truth "$seq" --result "$out/replay" --json "$out/eval/eval.json" \
  --plots "$out/eval" > "$out/eval.txt"

echo "demo: deadline report summary and plots"
"$bin/canopy-report" "$out/state/deadline-report-latest.json" --output "$out/report" > /dev/null
cat > "$out/README.txt" <<TXT
Canopy demo output
  sequence/            the rendered replay sequence (terrain-sequence/1, with ground truth)
  canopyd.toml         the config canopyd ran with; canopyd.log its log
  state/               canopyd's deadline-miss reports (JSON, docs/deadline-report.md)
  report/              canopy-report: summary.txt (the report in one screen), hist-<stage>.png
                       latency histograms, timeline-misses.png deadline misses over time
  view/                what canopy-view received over DDS: maps/ (cost map PNGs), received.csv, health.json
  replay/overlay/      label overlays from canopy-replay (green ground, brown trunk, blue water, red obstacle)
  replay/labels/, replay/disparity/, replay/timing.csv   canopy-replay's contract output
  eval.txt, eval/      canopy-eval scores against the ground truth, plots
TXT
cat "$out/report/summary.txt"
echo "demo: results in $out (see README.txt)"
