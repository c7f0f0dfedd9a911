#!/usr/bin/env bash
# The interop suite: the node set against stock ROS 2 peers (Eclipse Cyclone
# DDS and rosbags from PyPI, pinned in requirements.txt). Builds its own venv
# under target/ (reused while requirements.txt is unchanged), then runs
# pytest inside a private network namespace (scripts/in-netns), so every DDS
# participant, ours and the peers', stays on a loopback-only network.
# Uses the node executables in target/debug (WL_BIN_DIR overrides), which
# `cargo test --no-run` / `cargo build` make. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/interop-venv
req=tests/interop/requirements.txt
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$venv/.requirements.sha256" 2>/dev/null)" != "$want" ]; then
  echo "interop: building $venv from $req"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check --no-input -r "$req"
  echo "$want" > "$venv/.requirements.sha256"
fi
exec scripts/in-netns "$venv/bin/python" -m pytest -q -p no:cacheprovider tests/interop "$@"
