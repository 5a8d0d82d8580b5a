#!/usr/bin/env bash
# The whole test suite: formatting, lints, Rust unit and integration tests
# (real sockets and pseudo-terminals), then the interop tests against real
# clients (pymavlink, MAVProxy, MAVSDK) in a local venv. The board firmware
# is built first and runs in an emulated ATmega2560 against the daemon.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-system.sh
scripts/setup-venv.sh
scripts/setup-fonts.sh
# The board firmware (firmware/build/rovboard.elf): tests/firmware.rs runs it
# in the emulator.
scripts/build-firmware.sh
cargo fmt --all -- --check
cargo clippy --all-targets -- -D warnings
cargo test
cargo build --bin rovpilot
ROVPILOT_BIN="$PWD/target/debug/rovpilot" .venv/bin/python -m pytest tests/interop -v
