#!/usr/bin/env bash
# Installs rovpilot as a system service (docs/install.md): the binary, the
# systemd unit, the udev rule naming the board /dev/rovboard, the service
# user (a sysusers.d file) and the config, which is never overwritten.
#
#   scripts/install.sh [--root DIR] [--prefix /usr] [--bin PATH] [--no-build]
#   scripts/install.sh --uninstall [--root DIR] [--prefix /usr]
#
# Where things land ($ROOT is --root, / by default):
#   $ROOT$PREFIX/bin/rovpilot                    the binary, 0755
#   $ROOT/lib/systemd/system/rovpilot.service    the unit, 0644 (ExecStart is
#                                                $PREFIX/bin/rovpilot)
#   $ROOT/lib/udev/rules.d/99-rovboard.rules     the udev rule, 0644 (a copy
#                                                of the same name in
#                                                /etc/udev/rules.d/ overrides it)
#   $ROOT/usr/lib/sysusers.d/rovpilot.conf       user rovpilot, in dialout, 0644
#   $ROOT/etc/rovpilot/rovpilot.toml             the config, 0644, only if
#                                                there is none yet
#   $ROOT$PREFIX/share/doc/rovpilot/install.md   this page, 0644
#
# Without --bin the binary is built with `cargo build --release --locked`
# (into $CARGO_TARGET_DIR or target/); --no-build takes the one built before.
# Into the real root (--root /, the default) as root, it then runs
# systemd-sysusers, `udevadm control --reload` and `systemctl daemon-reload`
# where they exist, and prints what to run next. Into another root it runs
# none of them and writes no user database: a scratch root or a package's
# staging folder. Running it again installs the same files again.
#
# --uninstall removes the binary, the unit, the udev rule, the sysusers.d
# file and the doc page (stopping and disabling the service first on a real
# install); it keeps the config, /var/lib/rovpilot (the gains and the logs)
# and the user, and says how to remove them.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
root=/
prefix=/usr
prefix_given=0
bin=""
build=1
action=install

usage() {
  sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//'
}

die() {
  echo "install.sh: $*" >&2
  exit 1
}

say() {
  echo "install.sh: $*"
}

need_value() {
  if [ "$#" -lt 2 ] || [ -z "$2" ]; then
    die "$1 needs a value (--help for usage)"
  fi
}

while [ "$#" -gt 0 ]; do
  case "$1" in
    --root) need_value "$@"; root=$2; shift 2 ;;
    --root=*) root=${1#*=}; shift ;;
    --prefix) need_value "$@"; prefix=$2; prefix_given=1; shift 2 ;;
    --prefix=*) prefix=${1#*=}; prefix_given=1; shift ;;
    --bin) need_value "$@"; bin=$2; shift 2 ;;
    --bin=*) bin=${1#*=}; shift ;;
    --no-build) build=0; shift ;;
    --uninstall) action=uninstall; shift ;;
    -h | --help) usage; exit 0 ;;
    *) die "unknown argument '$1' (--help for usage)" ;;
  esac
done

case "$prefix" in
  /*) ;;
  *) die "--prefix must be an absolute path, not '$prefix'" ;;
esac
case "$prefix$root" in
  *'|'* | *[[:space:]]*) die "--prefix and --root may not hold '|' or white space" ;;
esac
prefix=${prefix%/}
[ -n "$prefix" ] || die "--prefix / would put the binary in /bin; use /usr"

# The root without its trailing slash: "" for the real one.
case "$root" in
  /*) ;;
  *) root=$PWD/$root ;;
esac
R=${root%/}
while [ "${R%/}" != "$R" ]; do R=${R%/}; done
real=0
[ -z "$R" ] && real=1
if [ "$real" -eq 1 ] && [ "$(id -u)" -ne 0 ]; then
  die "installing into / needs root: build as yourself with
  cargo build --release --locked
then run: sudo scripts/install.sh --no-build   (or give --root DIR for a scratch root)"
fi

unit_dst=$R/lib/systemd/system/rovpilot.service
udev_dst=$R/lib/udev/rules.d/99-rovboard.rules
sysusers_dst=$R/usr/lib/sysusers.d/rovpilot.conf
conf_dst=$R/etc/rovpilot/rovpilot.toml

# The binary's place: $PREFIX/bin; on uninstall without --prefix, where the
# installed unit's ExecStart says it is.
if [ "$action" = uninstall ] && [ "$prefix_given" -eq 0 ] && [ -f "$unit_dst" ]; then
  exec_path=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit_dst" | head -n 1)
  case "$exec_path" in
    /*/bin/rovpilot) prefix=${exec_path%/bin/rovpilot} ;;
  esac
fi
bin_dst=$R$prefix/bin/rovpilot
doc_dir=$R$prefix/share/doc/rovpilot
doc_dst=$doc_dir/install.md

have() {
  command -v "$1" >/dev/null 2>&1
}

# systemd is PID 1 here (not a container or a chroot).
systemd_running() {
  [ -d /run/systemd/system ] && have systemctl
}

reload_udev() {
  if have udevadm; then
    udevadm control --reload || say "warning: udevadm control --reload failed"
    # A board already plugged in gets its name now, not at the next plug.
    udevadm trigger --subsystem-match=tty --action=add || say "warning: udevadm trigger failed"
  else
    say "no udevadm here: the rule applies after the next boot"
  fi
}

reload_systemd() {
  if systemd_running; then
    systemctl daemon-reload || say "warning: systemctl daemon-reload failed"
  else
    say "systemd is not running here: no daemon-reload"
  fi
}

if [ "$action" = uninstall ]; then
  if [ "$real" -eq 1 ] && systemd_running; then
    systemctl disable --now rovpilot.service 2>/dev/null || true
  fi
  for f in "$bin_dst" "$unit_dst" "$udev_dst" "$sysusers_dst" "$doc_dst"; do
    if [ -e "$f" ] || [ -L "$f" ]; then
      rm -f -- "$f"
      say "removed $f"
    fi
  done
  rmdir -- "$doc_dir" 2>/dev/null || true
  if [ "$real" -eq 1 ]; then
    reload_systemd
    reload_udev
  fi
  say "kept $conf_dst, $R/var/lib/rovpilot (parameters, signing key, logs) and the user rovpilot"
  say "to remove them too: rm -r $R/etc/rovpilot $R/var/lib/rovpilot; userdel rovpilot"
  exit 0
fi

# The binary to install.
if [ -z "$bin" ]; then
  target=${CARGO_TARGET_DIR:-$here/target}
  case "$target" in
    /*) ;;
    *) target=$here/$target ;;
  esac
  if [ "$build" -eq 1 ]; then
    have cargo || die "no cargo to build with: install Rust (rustup.rs), or give --bin PATH"
    say "building: cargo build --release --locked"
    (cd "$here" && cargo build --release --locked)
  fi
  bin=$target/release/rovpilot
  [ -e "$bin" ] || die "no binary at $bin: build it (cargo build --release --locked) or give --bin PATH"
fi
if [ ! -f "$bin" ] || [ ! -x "$bin" ]; then
  die "--bin $bin is not an executable file"
fi

for f in rovpilot.service 99-rovboard.rules rovpilot.sysusers rovpilot.toml; do
  [ -f "$here/dist/$f" ] || die "missing $here/dist/$f"
done
case "$prefix" in
  /home/* | /root/* | /run/user/*)
    say "warning: the unit's ProtectHome=yes hides $prefix from the service; use a prefix such as /usr/local"
    ;;
esac

tmp=$(mktemp)
trap 'rm -f -- "$tmp"' EXIT

if [ "$bin" -ef "$bin_dst" ]; then
  say "kept $bin_dst (it is the --bin given)"
else
  install -D -m 0755 -- "$bin" "$bin_dst"
  say "installed $bin_dst"
fi

sed -e "s|^ExecStart=/usr/bin/rovpilot |ExecStart=$prefix/bin/rovpilot |" \
  -e "s|^Documentation=file:///usr/share/doc/rovpilot/|Documentation=file://$prefix/share/doc/rovpilot/|" \
  "$here/dist/rovpilot.service" >"$tmp"
grep -q "^ExecStart=$prefix/bin/rovpilot " "$tmp" || die "could not set ExecStart in the unit"
install -D -m 0644 -- "$tmp" "$unit_dst"
say "installed $unit_dst (ExecStart=$prefix/bin/rovpilot)"

install -D -m 0644 -- "$here/dist/99-rovboard.rules" "$udev_dst"
say "installed $udev_dst"

install -D -m 0644 -- "$here/dist/rovpilot.sysusers" "$sysusers_dst"
say "installed $sysusers_dst"

if [ -e "$here/docs/install.md" ]; then
  install -D -m 0644 -- "$here/docs/install.md" "$doc_dst"
  say "installed $doc_dst"
fi

# The config is the user's once it is there: never overwritten.
if [ -e "$conf_dst" ] || [ -L "$conf_dst" ]; then
  say "kept $conf_dst as it is (yours; the shipped one is $here/dist/rovpilot.toml)"
else
  install -D -m 0644 -- "$here/dist/rovpilot.toml" "$conf_dst"
  say "installed $conf_dst"
fi

if [ "$real" -eq 0 ]; then
  say "installed into $R: no user created, udev and systemd not reloaded (not the real root)"
  exit 0
fi

# The real root, as root: the user, udev, systemd.
if have systemd-sysusers; then
  systemd-sysusers "$sysusers_dst" || die "systemd-sysusers failed"
elif ! id rovpilot >/dev/null 2>&1; then
  have useradd || die "no systemd-sysusers nor useradd: create a system user rovpilot in group dialout"
  useradd --system --user-group --groups dialout --home-dir /var/lib/rovpilot \
    --no-create-home --shell /usr/sbin/nologin rovpilot
fi
say "user: $(id rovpilot)"
reload_udev
reload_systemd
cat <<EOF

Next:
  sudoedit /etc/rovpilot/rovpilot.toml     # the board, the ground stations
  systemctl enable --now rovpilot          # start it now and on every boot
  systemctl status rovpilot
  journalctl -u rovpilot -f                # its log
  ls -l /dev/rovboard                      # the board, once plugged in
EOF
