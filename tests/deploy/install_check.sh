#!/usr/bin/env bash
# `cmake --install` into a temporary DESTDIR puts every file where the unit
# and the docs say (binaries, unit, configs, every doc the installed docs
# refer to), the installed unit is wanted at boot, consistent with them and
# passes verify, the default config runs the camera and validates, and
# sysusers/tmpfiles entries apply.
#   install_check.sh BUILD_DIR PREFIX CONFDIR BINDIR DOCDIR
# (PREFIX, CONFDIR, BINDIR, DOCDIR: the absolute install paths from the build's cache.)
set -euo pipefail
build=$1
prefix=$2
confdir=$3
bindir=$4
docdir=$5
dest=$(mktemp -d)
trap 'rm -rf "$dest"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

DESTDIR=$dest cmake --install "$build" > "$dest.log" 2>&1 || { cat "$dest.log"; rm -f "$dest.log"; fail "cmake --install"; }
rm -f "$dest.log"
root=$dest
src=$(cd "$(dirname "$0")/../.." && pwd)
unit=$root$prefix/lib/systemd/system/canopyd.service
for f in canopyd canopy-replay canopy-record canopy-view canopy-report canopy-calibrate \
         canopy-soak canopy-sim canopy-roudi; do
    [[ -x $root$bindir/$f ]] || fail "not installed or not executable: $bindir/$f"
done
# The daemon proper, which the canopyd launcher execs (it blocks signals first).
[[ -x $root$prefix/libexec/canopy/canopyd-daemon ]] || fail "not installed: $prefix/libexec/canopy/canopyd-daemon"
[[ $("$root$bindir/canopyd" --help | head -1) == usage:* ]] || fail "installed canopyd does not reach canopyd-daemon"
[[ -x $root$prefix/share/canopy/security/make-security.sh ]] || fail "make-security.sh not installed"
files=("$unit" "$root$prefix/lib/sysusers.d/canopy.conf" "$root$prefix/lib/tmpfiles.d/canopy.conf"
       "$root$prefix/share/canopy/security/canopyd-security.conf")
for f in canopyd.toml cyclonedds-loopback.xml cyclonedds-shm.xml roudi.toml; do
    files+=("$root$confdir/$f")
done
for f in operations.md config.md daemon.md deadline-report.md dds.md security.md drivers/README.md \
         $(cd "$src/docs" && find soak -type f); do
    files+=("$root$docdir/$f")
done
for f in "${files[@]}"; do
    [[ -s $f ]] || fail "not installed or empty: ${f#$root}"
done
echo "installed: 9 binaries, unit, sysusers, tmpfiles, 4 configs, security kit, ${#files[@]} files in all"

# `systemctl enable` has something to do: the unit is wanted at boot.
sed -n '/^\[Install\]$/,/^\[/p' "$unit" | grep -qxF "WantedBy=multi-user.target" \
    || fail "installed unit has no [Install] WantedBy=multi-user.target"
echo "[Install] WantedBy=multi-user.target"

# Every doc an installed doc or the unit's Documentation= refers to is
# installed: docs/X is DOCDIR/X, another repository path P is DOCDIR/P.
# Absolute paths in the docs show the packager layout and are checked above.
# Not in this repository, so not installable (owner of docs/dds.md told):
not_ours=" shared/spec/sequence-format.md "
refs=0
while IFS=: read -r doc ref; do
    [[ ${ref:0:1} == [A-Za-z0-9_] ]] || ref=${ref:1}  # the character before the reference
    ref=${ref%%[.,;]}
    [[ $not_ours == *" $ref "* ]] && continue
    [[ -e $root$docdir/${ref#docs/} ]] || fail "${doc#$root} refers to $ref, not installed in $docdir"
    refs=$((refs + 1))
done < <(find "$root$docdir" -name '*.md' -print0 | xargs -0 grep -oHE \
             '(^|[^/A-Za-z0-9_.-])(docs/[A-Za-z0-9_./-]*|[A-Za-z0-9_][A-Za-z0-9_./-]*\.md)' | sort -u)
(( refs >= 5 )) || fail "found only $refs doc references in the installed docs"
for url in $(sed -n 's/^Documentation=//p' "$unit"); do
    [[ $url == file://* ]] || continue
    [[ -s $root${url#file://} ]] || fail "unit Documentation=$url is not installed"
done
echo "doc references: $refs in the installed docs and the unit's Documentation= all installed"

# The installed config runs the camera; apart from the source and the
# calibration it is the replay example, whose perception the acceptance
# measures (tests/firmware_service/test_config.cpp).
config=$root$confdir/canopyd.toml
grep -qxE 'kind = "dc1394"' "$config" || fail "installed canopyd.toml does not run the camera (dc1394)"
grep -qE "^calibration_file = \"$confdir/calibration.yaml\"" "$config" \
    || fail "installed canopyd.toml does not read $confdir/calibration.yaml"
tables_but_source() {  # TOML key = value lines per table, comments dropped, [source*] and [perception] left out
    awk '/^\[/ { t = $0; next } { sub(/ *#.*/, ""); gsub(/ +/, " ") }
         NF && t !~ /^\[source/ && t != "[perception]" { print t, $0 }' "$1"
}
diff <(tables_but_source "$config") <(tables_but_source "$src/deploy/config/canopyd.toml") \
    || fail "installed canopyd.toml and deploy/config/canopyd.toml differ outside [source*], [perception]"
echo "installed canopyd.toml: the camera, $confdir/calibration.yaml, otherwise the replay example"

# The installed unit names the installed binary and configs.
grep -qxF "ExecStart=$bindir/canopyd --config $confdir/canopyd.toml" "$unit" \
    || fail "ExecStart= does not name $bindir/canopyd and $confdir/canopyd.toml: $(grep ^ExecStart "$unit")"
grep -qxF "Environment=CYCLONEDDS_URI=file://$confdir/cyclonedds-loopback.xml" "$unit" \
    || fail "CYCLONEDDS_URI does not name the installed Cyclone config"
"$(dirname "$0")/unit_verify.sh" "$unit" "$root$bindir/canopyd"
# Apart from those paths the installed unit is the source unit, so the
# exposure measured on deploy/systemd/canopyd.service holds for it.
src_unit=$src/deploy/systemd/canopyd.service
sed -e "s#$bindir/canopyd#/usr/bin/canopyd#g" -e "s#$confdir/#/etc/canopy/#g" \
    -e "s#$docdir/#/usr/share/doc/canopy/#g" "$unit" | cmp -s - "$src_unit" \
    || fail "installed unit differs from $src_unit beyond the install paths"
# Every CPU the default thread table pins to must be in the unit's
# CPUAffinity=, or pthread_setaffinity_np fails and the thread runs unpinned.
affinity=" $(sed -n 's/^CPUAffinity=//p' "$unit") "
for cpu in $(sed -nE 's/^cpu *= *([0-9]+).*/\1/p' "$root$confdir/canopyd.toml"); do
    [[ $affinity == *" $cpu "* ]] || fail "config pins a thread to cpu $cpu, unit CPUAffinity=$affinity"
done
[[ -n $(sed -nE 's/^cpu *= *([0-9]+).*/\1/p' "$root$confdir/canopyd.toml") ]] || fail "no cpu = in canopyd.toml"
echo "CPUAffinity=$affinity covers the config's thread CPUs"

# The installed config runs the camera, whose calibration the operator
# installs: --check-config (every start-up check but opening the camera and
# DDS) names the missing file, and passes once a calibration is in place.
state=$dest/check-state
cal_path=$(sed -nE 's/^calibration_file *= *"([^"]+)".*/\1/p' "$root$confdir/canopyd.toml")
[[ -n $cal_path ]] || fail "installed canopyd.toml names no calibration_file"
if out=$("$root$bindir/canopyd" --check-config "$root$confdir/canopyd.toml" --state-dir "$state" 2>&1); then
    [[ -e $cal_path ]] || fail "installed canopyd.toml accepted without $cal_path"
else
    [[ $out == *"$cal_path"* ]] || fail "installed canopyd.toml rejected for another reason: $out"
fi
cat > "$dest/calibration.yaml" <<'CAL'
%YAML:1.0
---
image_width: 640
image_height: 480
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 800., 0., 320., 0., 800., 240., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
K2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 800., 0., 320., 0., 800., 240., 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.12, 0., 0. ]
CAL
sed "s#^calibration_file *=.*#calibration_file = \"$dest/calibration.yaml\"#" "$root$confdir/canopyd.toml" > "$dest/with-cal.toml"
out=$("$root$bindir/canopyd" --check-config "$dest/with-cal.toml" --state-dir "$state" 2>&1) \
    || fail "installed canopyd.toml with a calibration rejected: $out"
echo "installed config: refused without its calibration, valid with one"
grep -q 'NetworkInterface name="lo"' "$root$confdir/cyclonedds-loopback.xml" || fail "Cyclone config is not loopback-only"

# The journal catalog: installed, compiled by journalctl in the install
# root, and it explains every event id canopyd logs.
catalog=$root$prefix/lib/systemd/catalog/canopy.catalog
[[ -s $catalog ]] || fail "journal catalog not installed: ${catalog#$root}"
# journalctl reads catalogs from <root>/usr/lib/systemd/catalog only: a
# root of its own holds the installed file whatever the prefix.
jroot=$dest/journal-root
mkdir -p "$jroot/usr/lib/systemd/catalog"
cp "$catalog" "$jroot/usr/lib/systemd/catalog/"
journalctl --root="$jroot" --update-catalog || fail "journalctl --update-catalog"
listed=$(journalctl --root="$jroot" --list-catalog)
for id in $("$root$bindir/canopyd" --print-journal-catalog | sed -n 's/^-- //p'); do
    [[ $listed == *"$id canopy:"* ]] || fail "catalog entry $id not listed by journalctl"
done
echo "journal catalog: $(grep -c '^-- ' "$catalog") entries, all listed by journalctl"

# sysusers and tmpfiles entries apply to an empty root.
mkdir -p "$root/etc"
systemd-sysusers --root="$root" "$root$prefix/lib/sysusers.d/canopy.conf" > /dev/null 2>&1 || fail "systemd-sysusers"
grep -q '^canopy:x:[0-9]*:[0-9]*:.*:/usr/sbin/nologin$' "$root/etc/passwd" || fail "no canopy user"
grep -q '^canopy-camera:x:[0-9]*:canopy$' "$root/etc/group" || fail "canopy is not in canopy-camera"
systemd-tmpfiles --root="$root" --create "$root$prefix/lib/tmpfiles.d/canopy.conf" > /dev/null 2>&1 || fail "systemd-tmpfiles"
for d in var/lib/canopy var/log/canopy; do
    [[ $(stat -c %a "$root/$d") == 750 ]] || fail "/$d missing or not mode 0750"
done
echo "sysusers: user canopy in canopy-camera; tmpfiles: /var/lib/canopy, /var/log/canopy 0750"

# The udev rule, when the tree has one, is installed too.
if [[ -f $src/deploy/udev/99-canopy-bumblebee.rules ]]; then
    rule=$root$prefix/lib/udev/rules.d/99-canopy-bumblebee.rules
    [[ -s $rule ]] || fail "udev rule not installed"
    # The group the rule gives the camera nodes must be one canopy is in.
    for group in $(grep -oE 'GROUP *:?= *"[^"]+"' "$rule" | sed -E 's/.*"(.+)"/\1/' | sort -u); do
        grep -qE "^$group:x:[0-9]+:(.*,)?canopy(,.*)?$" "$root/etc/group" ||
            [[ $group == canopy ]] || fail "udev rule sets GROUP=\"$group\"; user canopy is not a member"
    done
    echo "udev rule installed; its groups are canopy's"
fi
