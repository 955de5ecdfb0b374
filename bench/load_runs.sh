#!/usr/bin/env bash
# The suite under load (issue 12, item 6): RUNS times the README's test command on a quiet
# machine, then RUNS times beside `stress-ng --cpu 2` (two CPU hogs on this machine's two cores);
# the long checks are left out, as the test command leaves them. Prints each run's result and
# time, and every test that failed, with the count of runs it failed in.
#   bench/load_runs.sh [RUNS] [BUILD_DIR] [MODE]   (defaults 20, build, both; MODE quiet, loaded
#                                                   or both)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-20}
build=${2:-$root/build}
mode=${3:-both}
case $mode in quiet | loaded | both) ;; *) echo "load_runs.sh: mode: $mode: must be quiet, loaded or both" >&2; exit 2 ;; esac
logs=$(mktemp -d /tmp/robian-load.XXXXXX)
command -v stress-ng > /dev/null || { echo "load_runs.sh: stress-ng is missing (apt-get install stress-ng)" >&2; exit 1; }

one() {  # one() LABEL INDEX
  local log=$logs/$1-$2.log start end status
  start=$(date +%s)
  ctest --test-dir "$build" -j2 --output-on-failure -LE long > "$log" 2>&1
  status=$?
  end=$(date +%s)
  printf '%-6s run %2d: %s in %d s\n' "$1" "$2" "$([ $status -eq 0 ] && echo passed || echo FAILED)" $((end - start))
  grep -E '^\s+[0-9]+ - ' "$log" | sed 's/^ *[0-9]* - //' >> "$logs/$1-failures.txt"
  [ $status -eq 0 ]
}

summary() {  # summary() LABEL PASSED
  echo "$1: $2 of $runs passed"
  [ -s "$logs/$1-failures.txt" ] && sort "$logs/$1-failures.txt" | uniq -c | sort -rn
}

quiet=0
if [ "$mode" != loaded ]; then
  for i in $(seq "$runs"); do one quiet "$i" && quiet=$((quiet + 1)); done
fi
loaded=0
if [ "$mode" != quiet ]; then
  stress-ng --cpu 2 --timeout 0 --quiet &
  hog=$!
  trap 'kill $hog 2>/dev/null' EXIT
  for i in $(seq "$runs"); do one loaded "$i" && loaded=$((loaded + 1)); done
  kill $hog
fi
[ "$mode" != loaded ] && summary quiet $quiet
[ "$mode" != quiet ] && summary loaded $loaded
echo "logs: $logs"
