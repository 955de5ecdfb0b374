#!/usr/bin/env bash
# Every C++ file of the repository as the repository's .clang-format lays it out (issue 14: the
# habit checked by the test command, not left to memory).
#   format_test.sh SOURCE_DIR
set -euo pipefail
cd "$1"
command -v clang-format > /dev/null || { echo "format_test: clang-format is missing (scripts/setup.sh installs it)" >&2; exit 1; }
# Layouts differ between clang-format versions: the files are laid out by Debian 12's, 14.
version=$(clang-format --version | sed -n 's/.*version \([0-9]*\)\..*/\1/p')
if [ "$version" != 14 ]; then
  echo "format_test: skipped: clang-format $version here, the repository is laid out by clang-format 14"
  exit 77
fi
if git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.h' '*.cc')
else  # a source tree without git: the same folders
  mapfile -t files < <(find app bench engine plant tests widgets -name '*.h' -o -name '*.cc' | sort)
fi
[ ${#files[@]} -gt 0 ] || { echo "format_test: no C++ files under $1" >&2; exit 1; }
bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue  # deleted in the working tree, not yet in the index
  clang-format --dry-run --Werror "$f" > /dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'format_test: %d of %d files differ from .clang-format; run clang-format -i on:\n' ${#bad[@]} ${#files[@]}
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "format_test: all ${#files[@]} C++ files match .clang-format"
