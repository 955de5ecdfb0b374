#!/usr/bin/env bash
# ROBIAN Workbench setup: Debian packages, Qwt for Qt 6, then a Release build in build/.
# Run as root on Debian 12 (or newer). Idempotent: finished steps are skipped, and the
# build step only rebuilds what changed.
#
# Environment:
#   QWT_PREFIX   where Qwt for Qt 6 is installed when the distribution has none
#                (default /opt/robian/qwt-6.3.0)
#   BUILD_DIR    build tree (default build/ beside this script's parent)
#   BUILD_TYPE   CMake build type (default Release)
#   JOBS         parallel build jobs (default: number of cores)
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
QWT_PREFIX=${QWT_PREFIX:-/opt/robian/qwt-6.3.0}
BUILD_DIR=${BUILD_DIR:-$here/build}
BUILD_TYPE=${BUILD_TYPE:-Release}
JOBS=${JOBS:-$(nproc)}
QWT_VERSION=6.3.0
QWT_SHA256=dcb085896c28aaec5518cbc08c0ee2b4e60ada7ac929d82639f6189851a6129a

step() { printf '\n== %s\n' "$*"; }
die() { printf 'setup.sh: %s\n' "$*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || die "run as root (it installs Debian packages)"
export DEBIAN_FRONTEND=noninteractive

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates bzip2
  qt6-base-dev qt6-base-dev-tools qt6-svg-dev qmake6 libgl-dev libglx-dev
  libeigen3-dev libode-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev
  xvfb xauth
  libtsan2 rt-tests libsodium-dev clang libclang-rt-14-dev clang-format
  coinor-libipopt-dev libopenblas0-serial python3-matplotlib
  desktop-file-utils dpkg-dev file man-db stress-ng
  parallel slurmctld slurmd slurm-client munge python3-pandas
)

# -- 1. Debian packages ------------------------------------------------------------
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  step "installing Debian packages: ${missing[*]}"
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  step "Debian packages: all present"
fi

# -- 2. Qwt >= 6.2 built for Qt 6 ----------------------------------------------------
# Prefer the distribution's package (Debian 14, recent Ubuntu). Debian 12 packages Qwt for
# Qt 5 only, so there we fetch the upstream tarball that Debian unstable's source package
# ships, check it, and build it outside the repository into $QWT_PREFIX.
qwt_cmake_arg=()
if dpkg-query -W -f='${Status}' libqwt-qt6-dev 2>/dev/null | grep -q 'install ok installed'; then
  step "Qwt: distribution package libqwt-qt6-dev present"
elif apt-cache show libqwt-qt6-dev >/dev/null 2>&1; then
  step "Qwt: installing the distribution's libqwt-qt6-dev"
  apt-get install -y -q --no-install-recommends libqwt-qt6-dev
elif [ -f "$QWT_PREFIX/.robian-qwt-ok" ]; then
  step "Qwt: $QWT_PREFIX already built"
  qwt_cmake_arg=(-DQWT_ROOT="$QWT_PREFIX")
else
  step "Qwt: building $QWT_VERSION for Qt 6 into $QWT_PREFIX"
  work=$(mktemp -d /tmp/robian-qwt.XXXXXX)
  trap 'rm -rf "$work"' EXIT
  # A private apt configuration with one deb-src line for unstable, on the mirror this
  # machine already uses; the system's own sources are never touched.
  mirror=$(grep -hoE '^URIs:\s*\S+' /etc/apt/sources.list.d/*.sources 2>/dev/null \
             | awk '{print $2}' | grep -v security | head -n1 || true)
  [ -n "$mirror" ] || mirror=$(grep -hoE '^deb\s+\S+' /etc/apt/sources.list 2>/dev/null \
                                 | awk '{print $2}' | grep -v security | head -n1 || true)
  [ -n "$mirror" ] || die "cannot find the Debian mirror in /etc/apt to fetch Qwt's source"
  mkdir -p "$work/lists/partial" "$work/src"
  echo "deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $mirror unstable main" \
    > "$work/sources.list"
  apt_private=(-o Dir::Etc::SourceList="$work/sources.list" -o Dir::Etc::SourceParts=/dev/null
               -o Dir::State::Lists="$work/lists")
  apt-get "${apt_private[@]}" update -q
  # The .dsc may answer 404 while the orig tarball downloads: accept that, check the tarball.
  (cd "$work/src" && apt-get "${apt_private[@]}" source --download-only qwt) || true
  tarball="$work/src/qwt_${QWT_VERSION}.orig.tar.bz2"
  [ -f "$tarball" ] || die "could not download qwt_${QWT_VERSION}.orig.tar.bz2 from Debian unstable"
  echo "$QWT_SHA256  $tarball" | sha256sum -c - || die "checksum mismatch for $tarball"
  tar -xjf "$tarball" -C "$work"
  qwtdir=$(find "$work" -maxdepth 1 -type d -name 'qwt-*' | head -n1)
  [ -n "$qwtdir" ] || die "unexpected layout in $tarball"
  # Library only: no designer plugin, examples, playground, tests, SVG or OpenGL canvas
  # (Debian 12 packages the Qt 6 OpenGL module separately and we paint with the raster engine).
  sed -i \
    -e "s|^\(\s*QWT_INSTALL_PREFIX\s*=\).*|\1 $QWT_PREFIX|" \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtDesigner\)|#\1|' \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtExamples\)|#\1|' \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtPlayground\)|#\1|' \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtTests\)|#\1|' \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtSvg\)|#\1|' \
    -e 's|^\(QWT_CONFIG\s*+=\s*QwtOpenGL\)|#\1|' \
    "$qwtdir/qwtconfig.pri"
  (cd "$qwtdir" && qmake6 qwt.pro && make -j"$JOBS" && make install)
  [ -f "$QWT_PREFIX/include/qwt_plot.h" ] || die "Qwt install did not produce $QWT_PREFIX/include/qwt_plot.h"
  touch "$QWT_PREFIX/.robian-qwt-ok"
  qwt_cmake_arg=(-DQWT_ROOT="$QWT_PREFIX")
fi

# -- 3. Configure and build ------------------------------------------------------------
step "building ($BUILD_TYPE) in $BUILD_DIR"
generator=()
[ -f "$BUILD_DIR/CMakeCache.txt" ] || generator=(-G Ninja)
cmake -S "$here" -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" "${qwt_cmake_arg[@]}"
cmake --build "$BUILD_DIR" -j "$JOBS"
step "done: run the tests with  ctest --test-dir build --output-on-failure"
