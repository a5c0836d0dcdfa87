#!/usr/bin/env bash
# canopy-report on hand-written deadline reports (docs/deadline-report.md):
# the summary's numbers, the combined percentiles of two reports, the plots,
# and clear rejection (file and key named, exit 1) of bad input.
#   report_check.sh CANOPY_REPORT_BINARY
set -euo pipefail
tool=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# write_report FILE PUBLISHED E2E_HISTOGRAM E2E_MAX_MS MISS_EVENTS
# Period 50 ms, 10 s; capture stage fixed; end_to_end from the arguments.
write_report() {
    cat > "$1" <<JSON
{
  "schema": "canopy-deadline-report/1",
  "reason": "exit",
  "sensor_id": 3,
  "config_file": "/etc/canopy/canopyd.toml",
  "started_utc": "2026-12-13T08:00:00Z",
  "written_utc": "2026-12-13T08:00:10Z",
  "duration_s": 10.0,
  "frame_period_ms": 50.0,
  "source": {"kind": "replay", "state": "running", "faults": 2, "timeouts": 1, "skipped": 4},
  "frames": {"captured": 100, "processed": 98, "published": $2, "bad_input": 1, "publish_failures": 0},
  "fps": 9.7,
  "drops": {"no_frame_slot": 1, "no_map_slot": 0, "stale": 2},
  "deadline_misses": 3,
  "miss_events_kept": 3,
  "miss_events": [$5],
  "stages": {
    "end_to_end": {"count": 100, "mean_ms": 15.0, "p50_ms": 10.0, "p90_ms": 20.0, "p99_ms": 20.0,
                   "p999_ms": 20.0, "max_ms": $4, "over_period": false, "histogram_bin_ms": 0.01,
                   "histogram": $3},
    "capture": {"count": 100, "mean_ms": 1.0, "p50_ms": 1.0, "p90_ms": 1.0, "p99_ms": 1.5,
                "p999_ms": 1.5, "max_ms": 1.45, "over_period": false, "histogram_bin_ms": 0.01,
                "histogram": [[1.0, 95], [1.5, 5]]}
  },
  "watchdog": {"pings": 20, "withheld": 0},
  "reloads": {"applied": 0, "rejected": 0},
  "allocations_after_warmup": {"measured": false, "capture": null, "perception": null, "publish": null,
                               "publish_per_map": null}
}
JSON
}
misses='{"frame": 10, "t_s": 1.0, "end_to_end_ms": 60.0, "lateness_ms": 10.0, "stage": "disparity", "stage_ms": 40.0},
        {"frame": 50, "t_s": 5.0, "end_to_end_ms": 75.5, "lateness_ms": 25.5, "stage": "ground", "stage_ms": 30.0},
        {"frame": 90, "t_s": 9.0, "end_to_end_ms": 52.0, "lateness_ms": 2.0, "stage": "map", "stage_ms": 20.0}'
a=$work/a.json
b=$work/b.json
write_report "$a" 97 '[[10.0, 50], [20.0, 50]]' 19.5 "$misses"
write_report "$b" 100 '[[30.0, 100]]' 29.7 ""
sed -i 's/"started_utc": "2026-12-13T08:00:00Z"/"started_utc": "2026-12-13T09:00:00Z"/' "$b"  # another run

# One report: its own numbers, plots and summary.txt.
"$tool" "$a" --output "$work/out" > "$work/stdout.txt" || fail "canopy-report exit $? on a valid report"
expect() {
    grep -qF -- "$2" "$1" || { cat "$1"; fail "summary lacks '$2'"; }
}
expect "$work/stdout.txt" "frames captured 100  processed 98  published 97  bad_input 1  publish_failures 0"
expect "$work/stdout.txt" "10.0 s, deadline 50.00 ms, fps 9.70"
expect "$work/stdout.txt" "deadline misses 3 (3.09 % of published)"
expect "$work/stdout.txt" "drops 3: no_frame_slot 1  no_map_slot 0  stale 2"
expect "$work/stdout.txt" "source replay (running): faults 2  timeouts 1  skipped 4"
expect "$work/stdout.txt" "  capture            100      1.00      1.50      1.50      1.45"
expect "$work/stdout.txt" "  end_to_end         100     10.00     20.00     20.00     19.50"
expect "$work/stdout.txt" "frame 50 at 5.00 s: 75.50 ms (+25.50), over its share: ground 30.00 ms"
# Pipeline order: capture before end_to_end although the file lists it second.
[[ $(grep -n '^  capture ' "$work/stdout.txt" | cut -d: -f1) -lt \
   $(grep -n '^  end_to_end ' "$work/stdout.txt" | cut -d: -f1) ]] || fail "stages not in pipeline order"
cmp -s "$work/stdout.txt" "$work/out/summary.txt" || fail "summary.txt differs from stdout"
for png in hist-capture.png hist-end_to_end.png timeline-misses.png; do
    f=$work/out/$png
    [[ -s $f ]] || fail "$png not written"
    [[ $(head -c 8 "$f" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "$png is not a PNG"
done
[[ $(ls "$work/out" | wc -l) == 4 ]] || fail "expected summary.txt + 3 plots, got: $(ls "$work/out")"
echo "one report: summary numbers, stage order, summary.txt and 3 PNG plots"

# deadline_ms (newer daemons) is the deadline of the summary and the plots,
# not frame_period_ms; miss events with parts_ms are read as before.
sed -e 's/"frame_period_ms": 50.0,/"frame_period_ms": 50.0, "deadline_ms": 40.0,/' \
    -e 's/"stage_ms": 40.0}/"stage_ms": 40.0, "parts_ms": {"disparity": 40.0, "end_to_end": 60.0}}/' \
    "$a" > "$work/deadline.json"
"$tool" "$work/deadline.json" --output "$work/out-deadline" > "$work/deadline.txt" ||
    fail "canopy-report exit $? on a report with deadline_ms and parts_ms"
expect "$work/deadline.txt" "10.0 s, deadline 40.00 ms, fps 9.70"
cmp -s "$work/out/timeline-misses.png" "$work/out-deadline/timeline-misses.png" &&
    fail "timeline-misses.png ignores deadline_ms"
echo "deadline_ms: used as the deadline (summary and plots); parts_ms accepted"

# Two reports: a section each plus the combined one from merged histograms:
# 50 x 10 ms + 50 x 20 ms + 100 x 30 ms -> p50 20 ms; p99 and p99.9 in the
# 30 ms bin, capped at the larger maximum 29.7 ms.
"$tool" "$a" "$b" > "$work/two.txt" || fail "canopy-report exit $? on two reports"
expect "$work/two.txt" "all 2 reports"
expect "$work/two.txt" "frames captured 200  processed 196  published 197  bad_input 2"
expect "$work/two.txt" "20.0 s, deadline 50.00 ms, fps 9.85"
expect "$work/two.txt" "  end_to_end         200     20.00     29.70     29.70     29.70"
[[ $(grep -c '^  end_to_end ' "$work/two.txt") == 3 ]] || fail "expected 3 end_to_end lines (a, b, all)"
echo "two reports: combined percentiles from merged histograms"

# A SIGUSR1 snapshot and the exit report of one run overlap (totals since
# start): the later stands for the run, nothing is added up.
sed -e 's/"duration_s": 10.0/"duration_s": 4.0/' -e 's/"reason": "exit"/"reason": "sigusr1"/' "$a" \
    > "$work/snapshot.json"
"$tool" "$work/snapshot.json" "$a" > "$work/snap.txt" || fail "canopy-report exit $? on one run's two reports"
expect "$work/snap.txt" "are snapshots of one run (started 2026-12-13T08:00:00Z); using the later, $a"
grep -q "^all " "$work/snap.txt" && fail "one run's snapshots were combined as two runs"
echo "one run's snapshot + exit report: not double counted"

# Bad input: exit 1 and a message naming the file (and the key).
reject() {  # reject DESCRIPTION EXPECTED_MESSAGE FILE
    local rc=0
    "$tool" "$a" "$3" > /dev/null 2> "$work/err.txt" || rc=$?
    [[ $rc == 1 ]] || fail "$1: exit $rc, expected 1"
    expect "$work/err.txt" "$2"
}
grep -v '"frames"' "$a" > "$work/no-frames.json"
reject "missing table" "$work/no-frames.json: missing key 'frames.captured'" "$work/no-frames.json"
sed 's/"published": 97, //' "$a" > "$work/no-published.json"
reject "missing key" "$work/no-published.json: missing key 'frames.published'" "$work/no-published.json"
sed 's/"fps": 9.7/"fps": "fast"/' "$a" > "$work/fps-text.json"
reject "wrong type" "$work/fps-text.json: key 'fps' is not a number" "$work/fps-text.json"
sed 's/"p99_ms": 1.5,//' "$a" > "$work/no-p99.json"
reject "missing stage key" "$work/no-p99.json: missing key 'stages.capture.p99_ms'" "$work/no-p99.json"
sed 's/"stage": "ground", //' "$a" > "$work/no-stage.json"
reject "missing event key" "$work/no-stage.json: missing key 'miss_events[1].stage'" "$work/no-stage.json"
sed 's#deadline-report/1#deadline-report/9#' "$a" > "$work/schema.json"
reject "other schema" "$work/schema.json: schema 'canopy-deadline-report/9'" "$work/schema.json"
head -c 300 "$a" > "$work/cut.json"
reject "truncated" "$work/cut.json: not valid JSON" "$work/cut.json"
reject "missing file" "$work/absent.json: cannot open" "$work/absent.json"
rc=0; "$tool" > /dev/null 2>&1 || rc=$?
[[ $rc == 2 ]] || fail "no arguments: exit $rc, expected 2"
echo "bad input: 8 kinds rejected with the file and key named"
