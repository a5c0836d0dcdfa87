#!/usr/bin/env bash
# `cmake --install` into a temporary DESTDIR puts every file where the unit
# and the docs say, the installed unit is consistent with them and passes
# verify, the default config validates, and sysusers/tmpfiles entries apply.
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
unit=$root$prefix/lib/systemd/system/canopyd.service
for f in "$root$bindir/canopyd" "$root$bindir/canopy-replay" "$root$bindir/canopy-view" \
         "$root$bindir/canopy-report"; do
    [[ -x $f ]] || fail "not installed or not executable: ${f#$root}"
done
for f in "$unit" "$root$prefix/lib/sysusers.d/canopy.conf" "$root$prefix/lib/tmpfiles.d/canopy.conf" \
         "$root$confdir/canopyd.toml" "$root$confdir/cyclonedds-loopback.xml"; do
    [[ -s $f ]] || fail "not installed or empty: ${f#$root}"
done
echo "installed: binaries, unit, sysusers, tmpfiles, config, cyclone config"

# The installed unit names the installed binary and configs.
grep -qxF "ExecStart=$bindir/canopyd --config $confdir/canopyd.toml" "$unit" \
    || fail "ExecStart= does not name $bindir/canopyd and $confdir/canopyd.toml: $(grep ^ExecStart "$unit")"
grep -qxF "Environment=CYCLONEDDS_URI=file://$confdir/cyclonedds-loopback.xml" "$unit" \
    || fail "CYCLONEDDS_URI does not name the installed Cyclone config"
"$(dirname "$0")/unit_verify.sh" "$unit" "$root$bindir/canopyd"
# Apart from those paths the installed unit is the source unit, so the
# exposure measured on deploy/systemd/canopyd.service holds for it.
src_unit=$(cd "$(dirname "$0")/../.." && pwd)/deploy/systemd/canopyd.service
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

# The default config is valid as installed (--check-config validates keys and
# values; the replay sequence path is checked at start-up, not here).
"$root$bindir/canopyd" --check-config "$root$confdir/canopyd.toml" || fail "installed canopyd.toml rejected"
grep -q 'NetworkInterface name="lo"' "$root$confdir/cyclonedds-loopback.xml" || fail "Cyclone config is not loopback-only"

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
src=$(cd "$(dirname "$0")/../.." && pwd)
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
