#!/usr/bin/env bash
# The whole test suite: formatting, lints, Rust unit and integration tests
# (real sockets and pseudo-terminals; with the `emulator` feature, so the
# firmware tests run too), then the interop tests against real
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
# The suite's daemons keep their state (config lookup, parameters, logs) in
# a scratch folder, never in the user's own ~/.config or ~/.local/share.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
export XDG_DATA_HOME="$scratch/data" XDG_CONFIG_HOME="$scratch/config"
cargo fmt --all -- --check
# The default build (what `cargo run --release -- run --sitl` compiles, with
# no system package) and the full one, with the AVR emulator (`emulator`).
cargo clippy --all-targets -- -D warnings
cargo clippy --all-targets --features emulator -- -D warnings
cargo test --features emulator
cargo build --features emulator --bin rovpilot
ROVPILOT_BIN="$PWD/target/debug/rovpilot" .venv/bin/python -m pytest tests/interop -v
