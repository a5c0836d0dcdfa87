#!/usr/bin/env bash
# The unit's exposure (systemd-analyze security --offline=true) must be at
# most MAX (issue 7: 2.5), and the directives the daemon relies on must be there.
#   unit_security.sh UNIT [MAX]
set -euo pipefail
unit=$1
max=${2:-2.5}
out=$(cd "$(dirname "$unit")" && systemd-analyze security --offline=true "$unit" 2>&1) || true
level=$(sed -nE 's/.*Overall exposure level for [^:]+: ([0-9]+\.[0-9]+).*/\1/p' <<< "$out")
if [[ -z $level ]]; then
    echo "FAIL: no exposure level in the output of systemd-analyze security:"
    echo "$out"
    exit 1
fi
echo "exposure level: $level (max $max)"
if ! awk -v l="$level" -v m="$max" 'BEGIN { exit !(l <= m) }'; then
    echo "FAIL: exposure $level is above $max; the items that cost most:"
    grep '✗' <<< "$out"
    exit 1
fi

# What canopyd needs from systemd (docs/daemon.md, docs/operations.md).
required=(
    "Type=notify" "WatchdogSec=" "Restart=on-failure" "StartLimitIntervalSec=" "StartLimitBurst="
    "LimitRTPRIO=" "LimitMEMLOCK=infinity" "CPUAffinity=0 1" "StateDirectory=canopy"
    "LogsDirectory=canopy" 'ExecReload=/bin/kill -HUP $MAINPID' "User=canopy"
    "DevicePolicy=closed" "DeviceAllow=char-firewire rw"
    "Environment=CYCLONEDDS_URI=file:///etc/canopy/cyclonedds-loopback.xml"
)
for line in "${required[@]}"; do
    grep -qxF -- "$line" "$unit" || grep -q "^${line}" "$unit" || { echo "FAIL: $unit lacks '$line'"; exit 1; }
done
# Start limits belong in [Unit] (systemd ignores them in [Service] since v230).
unit_section=$(sed -n '/^\[Unit\]/,/^\[/p' "$unit")
grep -q '^StartLimitBurst=' <<< "$unit_section" || { echo "FAIL: StartLimitBurst= not in [Unit]"; exit 1; }
# The real-time threads must be able to raise themselves (platform notes).
if grep -qE '^(RestrictRealtime|CPUSchedulingPolicy)=' "$unit"; then
    echo "FAIL: RestrictRealtime=/CPUSchedulingPolicy= set; canopyd raises its own threads"
    exit 1
fi
if [[ $(grep -c '^DeviceAllow=' "$unit") != 1 ]]; then
    echo "FAIL: DeviceAllow= must allow only char-firewire"
    exit 1
fi
echo "directives: all present"
