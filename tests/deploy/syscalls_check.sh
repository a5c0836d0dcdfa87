#!/usr/bin/env bash
# The unit's SystemCallFilter= and RestrictAddressFamilies= allow everything
# canopyd really does: canopyd runs on a replay sequence under strace (FIFO
# threads, mlockall, real Cyclone DDS on loopback) and every system call and
# socket family it used must be allowed by the unit. (With
# SystemCallErrorNumber=EPERM a missing one would not kill canopyd, it would
# silently fail a call.) Exit 77 (skip) without strace.
#   syscalls_check.sh UNIT CANOPYD SEQUENCE CYCLONEDDS_URI DOMAIN
set -euo pipefail
unit=$1
canopyd=$2
seq=$3
export CYCLONEDDS_URI=$4
domain=$5
command -v strace > /dev/null || { echo "SKIP: strace not installed"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# --- what the unit allows ---------------------------------------------------
expand() {  # a syscall or @group -> syscall names
    if [[ $1 != @* ]]; then echo "$1"; return; fi
    systemd-analyze syscall-filter --no-pager "$1" | tail -n +2 | sed 's/^ *//; /^#/d; /^$/d' |
        while read -r x; do expand "$x"; done
}
declare -A allowed=()
first=1
while read -r line; do
    deny=0
    [[ $line == ~* ]] && { deny=1; line=${line#\~}; }
    (( first && deny )) && fail "test assumes an allow-list SystemCallFilter= (first line not ~)"
    first=0
    for item in $line; do
        for call in $(expand "$item"); do
            if (( deny )); then unset "allowed[$call]"; else allowed[$call]=1; fi
        done
    done
done < <(sed -n 's/^SystemCallFilter=//p' "$unit")
(( ${#allowed[@]} > 100 )) || fail "parsed only ${#allowed[@]} allowed system calls from $unit"
[[ -z ${allowed[mount]:-} && -z ${allowed[reboot]:-} ]] || fail "control: mount/reboot allowed by $unit"
families=" $(sed -n 's/^RestrictAddressFamilies=//p' "$unit") "

# --- what canopyd does ------------------------------------------------------
cat > "$work/canopyd.toml" <<TOML
[service]
state_dir = "$work/state"
run_duration_s = 2
lock_memory = true
[camera]
image_width = 320
image_height = 240
[source.replay]
path = "$seq"
[dds]
domain_id = $domain
[threads.capture]
policy = "fifo"
[threads.perception]
policy = "fifo"
TOML
strace -f -qq -o "$work/trace" timeout 60 "$canopyd" --config "$work/canopyd.toml" 2> "$work/log" ||
    { cat "$work/log"; fail "canopyd under strace failed"; }
[[ -s $work/state/deadline-report-latest.json ]] || fail "canopyd wrote no report"
used=$(sed -nE 's/^[0-9]+ +([a-z_0-9]+)\(.*/\1/p' "$work/trace" | sort -u)
missing=()
for call in $used; do
    [[ -n ${allowed[$call]:-} ]] || missing+=("$call")
done
(( ${#missing[@]} == 0 )) || fail "canopyd uses system calls the unit denies: ${missing[*]}"
echo "system calls: all $(wc -w <<< "$used") used by canopyd are allowed (${#allowed[@]} allowed)"
for family in $(sed -nE 's/.* socket\((AF_[A-Z0-9]+),.*/\1/p' "$work/trace" | sort -u); do
    [[ $families == *" $family "* ]] || fail "canopyd opens $family sockets, unit allows$families"
done
echo "socket families used: $(sed -nE 's/.* socket\((AF_[A-Z0-9]+),.*/\1/p' "$work/trace" | sort -u | tr '\n' ' ')- all allowed"
