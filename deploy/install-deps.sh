#!/usr/bin/env bash
# Installs every Debian 12 package that Canopy's build, tests and demo need.
# Idempotent: packages already present are skipped without touching apt.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang-format clang-tidy
  clang libclang-rt-14-dev  # tests/run.sh --fuzz (libFuzzer, ASan/UBSan runtimes)
  libopencv-dev
  opencv-doc
  libeigen3-dev
  libdc1394-dev
  cyclonedds-dev cyclonedds-tools libcycloneddsidl0
  iceoryx
  openssl  # deploy/security/make-security.sh (DDS Security credentials)
  libsystemd-dev systemd strace
  libtomlplusplus-dev
  libgtest-dev libgmock-dev googletest
  libbenchmark-dev
  libosrf-testing-tools-cpp-dev
  nlohmann-json3-dev
  libcli11-dev  # every tool's command line (firmware_service/tools/cli)
  python3
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
