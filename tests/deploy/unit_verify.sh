#!/usr/bin/env bash
# systemd-analyze verify must print nothing for the unit (it exits 0 on
# unknown keys and only warns, so any output is a failure).
#   unit_verify.sh UNIT CANOPYD_BINARY
# ExecStart= is pointed at CANOPYD_BINARY (verify checks that it exists);
# everything else is verified as written. A copy with a bogus key must make
# verify speak, so this test cannot pass by verify being silent for everything.
set -euo pipefail
unit=$1
binary=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
name=$(basename "$unit")
sed -E "s#^ExecStart=[^ ]*/canopyd#ExecStart=$binary#" "$unit" > "$work/$name"
grep -q "^ExecStart=$binary " "$work/$name" || { echo "FAIL: no ExecStart=.../canopyd in $unit"; exit 1; }

out=$(cd "$work" && systemd-analyze verify "$work/$name" 2>&1) || { echo "FAIL: verify exit $?"; echo "$out"; exit 1; }
if [[ -n $out ]]; then
    echo "FAIL: systemd-analyze verify $unit printed:"
    echo "$out"
    exit 1
fi
echo "systemd-analyze verify $unit: no output"

mkdir "$work/control"
sed 's/^\[Service\]$/[Service]\nBogusKeyForTheControl=1/' "$work/$name" > "$work/control/$name"
control=$(cd "$work" && systemd-analyze verify "$work/control/$name" 2>&1 || true)
if [[ $control != *BogusKeyForTheControl* ]]; then
    echo "FAIL: verify did not report an unknown key in the control copy: '$control'"
    exit 1
fi
echo "control: verify reports an unknown key"
