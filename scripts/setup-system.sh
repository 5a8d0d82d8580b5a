#!/usr/bin/env bash
# Installs the Debian packages the test suite needs, if any is missing:
# python3-venv for the interop clients, the board firmware's toolchain
# (gcc-avr, avr-libc, the Arduino core without the IDE and its Java; the
# IDE 1.8's build engine arduino-builder and its arduino-ctags, which
# tests/arduino_ide.rs builds the sketch with), and
# what the simavr emulator's build needs (simavr-ffi compiles simavr from its
# crate: make, pkg-config, libelf and what it links, zlib and zstd; bindgen:
# libclang), and Chromium with its WebDriver for the page's browser test
# (tests/interop/test_browser.py), and systemd for `systemd-analyze verify`
# and `systemd-sysusers` in tests/install.rs (the package only; without
# systemd-sysv it does not become the init system, so it is safe in a
# container). Safe to run again; does nothing when all are there.
set -euo pipefail
PKGS="python3-venv gcc-avr avr-libc arduino-core-avr arduino-builder arduino-ctags libelf-dev zlib1g-dev libzstd-dev libclang-dev make pkg-config chromium chromium-driver systemd"
missing=""
for p in $PKGS; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=" $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" -eq 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "missing Debian packages:$missing" >&2
  echo "install them with: apt-get install --no-install-recommends$missing" >&2
  exit 1
fi
echo "installing:$missing" >&2
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends $missing
