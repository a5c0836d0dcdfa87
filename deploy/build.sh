#!/usr/bin/env bash
# Installs dependencies and builds Canopy. Used by deploy/demo.sh and tests/run.sh.
#   deploy/build.sh [BUILD_DIR] [extra cmake args...]
# CANOPY_BUILD_TARGETS="a b" limits the build to those targets.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
shift || true
"$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@"
targets=()
for t in ${CANOPY_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build" -j"$(nproc)" "${targets[@]}"
