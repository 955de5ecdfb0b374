#!/usr/bin/env bash
# The Debian package: cpack -G DEB from the build tree, its control fields and contents, its
# dependencies against what the binaries really link, then an install with dpkg into a
# throw-away root (its own admin directory), the tools run from there, and a clean removal.
#   package_test.sh BUILD_DIR WITH_GUI(0|1)
set -euo pipefail
build=$(cd "$1" && pwd) gui=$2
tmp=$(mktemp -d /tmp/robian-package-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { printf 'package_test: %s\n' "$*" >&2; exit 1; }

cpack -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/out" > "$tmp/cpack.log" 2>&1 \
  || fail "cpack failed: $(cat "$tmp/cpack.log")"
debs=("$tmp"/out/*.deb)
[ ${#debs[@]} -eq 1 ] && [ -f "${debs[0]}" ] || fail "expected one .deb in $tmp/out"
deb=${debs[0]}
[ "$(dpkg-deb -f "$deb" Package)" = robian-workbench ] || fail "package name"
[ "$(dpkg-deb -f "$deb" Architecture)" = "$(dpkg --print-architecture)" ] || fail "architecture"
depends=$(dpkg-deb -f "$deb" Depends)
# The package names in Depends, one per line (versions and alternatives' bars dropped).
depend_names=$(sed 's/ *([^)]*)//g; s/ *[,|] */\n/g' <<< "$depends")

# Contents.
dpkg-deb -c "$deb" | awk '{print $6}' | sed 's|^\./|/|' > "$tmp/contents"
expect=(/usr/bin/robian /usr/bin/robian-board /usr/share/robian/experiments/paper.json
        /usr/share/man/man1/robian.1.gz /usr/share/man/man1/robian-board.1.gz
        /usr/share/doc/robian-workbench/README.md)
[ "$gui" = 1 ] && expect+=(/usr/bin/robian-workbench /usr/share/man/man1/robian-workbench.1.gz
                           /usr/share/applications/robian-workbench.desktop
                           /usr/share/icons/hicolor/scalable/apps/robian-workbench.svg)
for f in "${expect[@]}"; do grep -qxF "$f" "$tmp/contents" || fail "the package lacks $f"; done

# Dependencies: every shared library the packaged binaries need comes from the package itself (a
# private Qwt in /usr/lib/robian) or from a Debian package named in Depends.
dpkg-deb -x "$deb" "$tmp/x"
for elf in "$tmp"/x/usr/bin/* "$tmp"/x/usr/lib/robian/*; do
  [ -f "$elf" ] || continue
  while read -r lib; do
    [ -e "$tmp/x/usr/lib/robian/$lib" ] && continue
    path=$(ldconfig -p | awk -v l="$lib" '$1 == l && !found {print $NF; found = 1}')
    [ -n "$path" ] || fail "$(basename "$elf") needs $lib, which is not installed here"
    # The package owning the library (by its real path, or by the link's on usrmerge systems).
    owner=$(dpkg -S "$(readlink -f "$path")" 2>/dev/null || dpkg -S "$path" 2>/dev/null || true)
    owner=${owner%%:*}
    [ -n "$owner" ] || fail "no Debian package owns $path"
    grep -qxF "$owner" <<< "$depend_names" || fail "$(basename "$elf") needs $lib from $owner, not in Depends: $depends"
  done < <(readelf -d "$elf" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
done

# Install into a throw-away root, run from there, remove.
root=$tmp/root admin=$tmp/admin
mkdir -p "$root" "$admin"/{info,updates,triggers}
touch "$admin/status"
dpkg_=(dpkg --admindir="$admin" --instdir="$root" --force-script-chrootless --force-depends --force-not-root)
"${dpkg_[@]}" -i "$deb" > "$tmp/dpkg.log" 2>&1 || fail "dpkg -i failed: $(cat "$tmp/dpkg.log")"
"$root/usr/bin/robian" --version | grep -q '^robian ' || fail "installed robian --version"
(cd "$tmp" && env -u ROBIAN_RESOURCES "$root/usr/bin/robian" run \
   --config "$root/usr/share/robian/experiments/paper-small.json" --out "$tmp/run" --quiet \
   --learn-seconds 10 --steer-seconds 5 > "$tmp/run.log") || fail "installed robian run: $(cat "$tmp/run.log")"
[ -s "$tmp/run/report.json" ] || fail "the installed robian wrote no report"
if [ "$gui" = 1 ]; then
  QT_QPA_PLATFORM=offscreen "$root/usr/bin/robian-workbench" --version 2>/dev/null \
    | grep -q '^robian-workbench ' || fail "installed robian-workbench --version"
fi
"${dpkg_[@]}" -r robian-workbench > "$tmp/dpkg.log" 2>&1 || fail "dpkg -r failed: $(cat "$tmp/dpkg.log")"
left=$(find "$root" -type f -o -type l)
[ -z "$left" ] || fail "dpkg -r left files behind: $left"
echo "package_test: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB; Depends: $depends"
