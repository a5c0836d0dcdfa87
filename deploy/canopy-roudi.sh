#!/usr/bin/env bash
# Starts iceoryx's RouDi daemon with Canopy's memory pools (deploy/roudi.toml)
# for canopyd's opt-in shared-memory transport (dds.shared_memory = true,
# docs/dds.md). Runs in the foreground (use it as a systemd service's
# ExecStart or with &); SIGTERM/SIGINT stop it. Exits 0 without starting a
# second one if a RouDi is already running.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# Source tree: next to this script; installed: the config directory.
default_config="$here/roudi.toml"
[[ -f $default_config ]] || default_config=/etc/canopy/roudi.toml
config="${CANOPY_ROUDI_CONFIG:-$default_config}"
[[ -f $config ]] || { echo "canopy-roudi: $config: no such file (set CANOPY_ROUDI_CONFIG)" >&2; exit 1; }

if ! command -v iox-roudi > /dev/null; then
  echo "canopy-roudi: iox-roudi not found (Debian package 'iceoryx', deploy/install-deps.sh)" >&2
  exit 1
fi
# RouDi's IPC socket accepts connections only while a RouDi runs.
if python3 -c 'import socket,sys; s=socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM); s.connect("/tmp/roudi")' 2> /dev/null; then
  echo "canopy-roudi: a RouDi is already running; not starting another"
  exit 0
fi
echo "canopy-roudi: starting iox-roudi with $config"
exec iox-roudi --config-file "$config" --log-level warning
