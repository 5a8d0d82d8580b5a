#!/usr/bin/env bash
# The plots' text is set in a TrueType font (rovpilot looks for DejaVu Sans,
# Liberation Sans or any .ttf under the system font folders, or
# $ROVPILOT_FONT). Installs Debian's fonts-dejavu-core when none is there and
# this user may; otherwise says what to do. Safe to run again.
set -euo pipefail
if [ -n "${ROVPILOT_FONT:-}" ] || find /usr/share/fonts /usr/local/share/fonts -iname '*.ttf' -print -quit 2>/dev/null | grep -q .; then
  exit 0
fi
if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
  apt-get update -qq && apt-get install -y -qq fonts-dejavu-core
else
  echo "no TrueType font found: install one (Debian: fonts-dejavu-core) or set ROVPILOT_FONT" >&2
  exit 1
fi
