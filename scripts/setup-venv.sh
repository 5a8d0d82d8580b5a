#!/usr/bin/env bash
# Creates .venv with the interop clients (pymavlink, MAVProxy, MAVSDK) and
# pytest, from scripts/requirements-interop.txt. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.requirements-installed
if [ ! -f "$stamp" ] || ! cmp -s scripts/requirements-interop.txt "$stamp"; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r scripts/requirements-interop.txt
  cp scripts/requirements-interop.txt "$stamp"
fi
