#!/usr/bin/env bash
# cmake --install into a temporary prefix, move the prefix, and use the tools from there: they
# must find their resources relative to themselves (or through ROBIAN_RESOURCES), never through
# the source or build tree.
#   install_test.sh BUILD_DIR SOURCE_DIR WITH_GUI(0|1)
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) gui=$3
tmp=$(mktemp -d /tmp/robian-install-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { printf 'install_test: %s\n' "$*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/first" > "$tmp/install.log"
mv "$tmp/first" "$tmp/moved"
P=$tmp/moved
tools=(robian robian-board)
[ "$gui" = 1 ] && tools+=(robian-workbench)

for tool in "${tools[@]}"; do
  [ -x "$P/bin/$tool" ] || fail "$tool not installed in bin/"
  # No compiled-in path of the source or build tree.
  ! grep -qF "$src/" "$P/bin/$tool" || fail "$tool holds the source path $src"
  ! grep -qF "$build/" "$P/bin/$tool" || fail "$tool holds the build path $build"
  [ -f "$P/share/man/man1/$tool.1.gz" ] || fail "no man page for $tool"
  gzip -t "$P/share/man/man1/$tool.1.gz" || fail "$tool.1.gz is not gzip"
done
for f in experiments/paper.json plant/robian-torso.json pushes/paper-learning.json networks/table3-seed1.json; do
  [ -f "$P/share/robian/$f" ] || fail "resource $f not installed"
done
for f in README.md cli.md experiment.md network-format.md link-protocol.md; do
  [ -f "$P/share/doc/robian-workbench/$f" ] || fail "document $f not installed"
done

# --version: the project version and the commit.
version_re='^robian(-board)? [0-9]+\.[0-9]+\.[0-9]+ \(commit [0-9A-Za-z.+-]+\)$'
"$P/bin/robian" --version | grep -Eq "$version_re" || fail "robian --version: $("$P/bin/robian" --version)"
"$P/bin/robian-board" --version | grep -Eq "$version_re" || fail "robian-board --version"

# A headless run of the installed paper.json, from a directory with nothing else in it.
mkdir "$tmp/work"
cd "$tmp/work"
env -u ROBIAN_RESOURCES "$P/bin/robian" run --config "$P/share/robian/experiments/paper.json" \
  --out runs/paper --quiet > run.log || fail "robian run on the installed paper.json failed: $(cat run.log)"
for f in report.json network.json trace.csv; do [ -s "runs/paper/$f" ] || fail "run wrote no $f"; done
grep -q '"steering"' runs/paper/report.json || fail "report.json has no steering block"

# The board's default torso comes from the resources beside it.
# Port 0: the kernel chooses a free one, which the board names.
env -u ROBIAN_RESOURCES "$P/bin/robian-board" --port 0 > board.log 2>&1 &
board=$!
for _ in $(seq 50); do grep -q serving board.log && break; sleep 0.1; done
kill -INT "$board"
wait "$board" || fail "robian-board did not stop cleanly: $(cat board.log)"
grep -Eq "serving on 127\.0\.0\.1:[1-9][0-9]*," board.log || fail "robian-board did not serve: $(cat board.log)"
port=9000  # the next runs stop at their files, before they bind

# ROBIAN_RESOURCES overrides the rule, and a wrong one is named.
if ROBIAN_RESOURCES="$tmp/none" "$P/bin/robian-board" --port "$port" 2> err.log; then
  fail "robian-board ran with ROBIAN_RESOURCES pointing nowhere"
fi
grep -qF "ROBIAN_RESOURCES=$tmp/none: not a directory" err.log || fail "unclear error: $(cat err.log)"
mkdir -p "$tmp/other"
if ROBIAN_RESOURCES="$tmp/other" "$P/bin/robian-board" --port "$port" 2> err.log; then
  fail "robian-board ran without a torso file"
fi
grep -qF "$tmp/other/plant/robian-torso.json" err.log || fail "the override was not used: $(cat err.log)"

if [ "$gui" = 1 ]; then
  QT_QPA_PLATFORM=offscreen "$P/bin/robian-workbench" --version 2>/dev/null \
    | grep -Eq '^robian-workbench [0-9.]+ \(commit ' || fail "robian-workbench --version"
  desktop-file-validate "$P/share/applications/robian-workbench.desktop" || fail "desktop entry refused"
  [ -f "$P/share/icons/hicolor/scalable/apps/robian-workbench.svg" ] || fail "no icon"
  # The window, on a real X display, from the moved prefix: it opens the installed paper.json.
  display=(env QT_QPA_PLATFORM=offscreen)
  command -v xvfb-run > /dev/null && display=(xvfb-run -a -s "-screen 0 1600x1000x24")
  env -u ROBIAN_RESOURCES "${display[@]}" "$P/bin/robian-workbench" --screenshot "$tmp/window.png" \
    --after 1 2> workbench.log || fail "robian-workbench --screenshot failed: $(cat workbench.log)"
  [ "$(head -c 8 "$tmp/window.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] \
    || fail "the screenshot is not a PNG"
fi
echo "install_test: the moved prefix works ($(du -sh "$P" | cut -f1))"
