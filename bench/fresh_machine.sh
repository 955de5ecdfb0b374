#!/usr/bin/env bash
# From the Debian package to the workbench on a fresh Debian 12: a minimal root made by mmdebstrap
# from the distribution's archive, nothing of the source tree in it; apt installs the package with
# the dependencies it declares, then a headless `robian run`, the workbench on Xvfb and `man`.
# Run as root; needs the archive (not the internet beyond it). About a minute here.
#   bench/fresh_machine.sh PACKAGE.deb [ROOT_DIR]
set -euo pipefail
deb=$(readlink -f "$1")
root=${2:-$(mktemp -d /tmp/robian-fresh.XXXXXX)}
mirror=${MIRROR:-http://deb.debian.org/debian}
[ "$(id -u)" -eq 0 ] || { echo "fresh_machine.sh: run as root" >&2; exit 1; }
command -v mmdebstrap > /dev/null || apt-get install -y -q --no-install-recommends mmdebstrap
[ -x "$root/usr/bin/apt-get" ] || mmdebstrap --variant=apt bookworm "$root" "$mirror"
cp "$deb" "$root/tmp/"
cp /etc/resolv.conf "$root/etc/"
mount -t proc proc "$root/proc"
trap 'umount "$root/proc"' EXIT
chroot "$root" bash -c "
  set -e
  apt-get update -q > /dev/null
  apt-get install -y -q --no-install-recommends /tmp/$(basename "$deb") xvfb xauth man-db > /tmp/apt.log
  echo \"installed: \$(dpkg -s robian-workbench | grep -E '^(Version|Installed-Size)' | tr '\n' ' ')\"
  cd /tmp
  robian --version
  robian run --config /usr/share/robian/experiments/paper.json --out /tmp/run --quiet | tail -n1
  xvfb-run -a -s '-screen 0 1600x1000x24' robian-workbench --screenshot /tmp/window.png --after 2 2> /dev/null
  echo \"workbench screenshot: \$(stat -c %s /tmp/window.png) bytes\"
  MANWIDTH=80 man robian | head -n4 | tail -n1
  ls /usr/share/applications/robian-workbench.desktop
"
echo "fresh_machine.sh: done in $root (/tmp/window.png inside it)"
