#!/usr/bin/env bash
# Canopy end to end on the built-in replay data, no camera needed:
# install dependencies, build, render the replay sequence with canopy-sim,
# run canopyd (real threads, real Cyclone DDS on loopback) for a bounded
# time with canopy-view subscribed, then score the same pipeline offline,
# then run canopyd again on the simulated Bumblebee2 (source = sim, the same
# rendered scene as raw camera frames) with injected camera faults and a
# live gain change (SIGHUP), and show its health and report summary.
#   deploy/demo.sh [OUTPUT_DIR]        (default: demo-output/)
# Results: OUTPUT_DIR/README.txt lists what is where.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=$(realpath -m "${1:-$root/demo-output}")
build=$root/build
bin=$build/bin
run_s=${CANOPY_DEMO_SECONDS:-20}
frames=${CANOPY_DEMO_FRAMES:-60}
sim_s=${CANOPY_DEMO_SIM_SECONDS:-8}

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
echo "demo: canopyd on the simulated Bumblebee2 (source = sim) for ${sim_s} s:" \
  "bus reset at 2 s, unplug 3.5-4 s, gain 0 -> 6 dB by SIGHUP at 5 s"
# The first frames of the same scene (preset, seed), as raw interleaved RAW16
# camera frames with FRAME_INFO, which the simulated camera serves.
"$bin/canopy-sim" --preset moderate --seed 1 --frames 10 --raw --frame-info \
  --output "$out/sim-camera" --threads "$(nproc)" > /dev/null
sim_config() {  # $1 = gain in dB
  cat <<TOML
# Demo config: canopyd on the simulated Bumblebee2 (drivers/README.md).
[service]
state_dir = "$out/state-sim"
run_duration_s = $sim_s
lock_memory = false
[source]
kind = "sim"
[source.camera]
sim_path = "$out/sim-camera"
sim_max_frames = 10
fps = 15.0
gain_db = $1
lost_after_ms = 300
sim_faults = "bus-reset@2,unplug@3.5,replug@4"
[dds]
domain_id = 0
[threads.capture]
policy = "other"
[threads.perception]
policy = "other"
TOML
}
sim_config 0.0 > "$out/canopyd-sim.toml"
"$bin/canopyd" --check-config "$out/canopyd-sim.toml"
"$bin/canopy-view" --duration-s $((sim_s + 3)) --output "$out/view-sim" > "$out/canopy-view-sim.log" 2>&1 &
view_pid=$!
"$bin/canopyd" --config "$out/canopyd-sim.toml" 2> "$out/canopyd-sim.log" &
daemon_pid=$!
sleep 5
sim_config 6.0 > "$out/canopyd-sim.toml"
kill -HUP "$daemon_pid"
wait "$daemon_pid" || { echo "demo: canopyd (sim) failed, see $out/canopyd-sim.log" >&2; exit 1; }
wait "$view_pid" || { echo "demo: canopy-view failed, see $out/canopy-view-sim.log" >&2; exit 1; }
grep -E "ready:|reload|camera|recover" "$out/canopyd-sim.log" | sed 's/^/  canopyd: /' || true
if [[ -f "$out/view-sim/health.json" ]]; then
  echo "  last health sample over DDS:" \
    "$(grep -E '"(fps|source_faults|source_state|camera_gain_db|camera_shutter_ms)"' \
       "$out/view-sim/health.json" | tr -d ' \n')"
fi
"$bin/canopy-report" "$out/state-sim/deadline-report-latest.json" --output "$out/report-sim" > /dev/null
grep -iE "source|frames|fps|reload" "$out/report-sim/summary.txt" | sed 's/^/  report: /' || true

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
  sim-camera/          the same scene's first frames as raw Bumblebee2 frames (raw/, canopy-sim --raw)
  canopyd-sim.toml, canopyd-sim.log   canopyd on the simulated camera (faults, live gain change)
  view-sim/, state-sim/, report-sim/  its DDS output (health.json), deadline report and summary
TXT
cat "$out/report/summary.txt"
echo "demo: results in $out (see README.txt)"
