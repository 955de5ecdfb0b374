#!/usr/bin/env bash
# The sanitizer tree: the whole project built by clang with AddressSanitizer and
# UndefinedBehaviorSanitizer (and libFuzzer's coverage), then its test suite and the fuzz targets
# run, each fuzzer for FUZZ_SECONDS. Any sanitizer report fails the run. The README's test
# command runs this as the `sanitizer_suite` test; run it alone with
#   scripts/sanitizers.sh [TREE]        (default build/sanitize)
# Environment: JOBS (default: number of cores), FUZZ_SECONDS (default 20), QWT_ROOT.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tree=${1:-$here/build/sanitize}
JOBS=${JOBS:-$(nproc)}
FUZZ_SECONDS=${FUZZ_SECONDS:-20}
QWT_ROOT=${QWT_ROOT:-/opt/robian/qwt-6.3.0}
command -v clang++ > /dev/null || { echo "sanitizers.sh: clang++ is missing (scripts/setup.sh installs it)" >&2; exit 1; }

start=$(date +%s)
generator=()
[ -f "$tree/CMakeCache.txt" ] || generator=(-G Ninja)
qwt=()
[ -d "$QWT_ROOT" ] && qwt=(-DQWT_ROOT="$QWT_ROOT")
cmake -S "$here" -B "$tree" "${generator[@]}" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g" -DROBIAN_SANITIZE=ON -DROBIAN_FUZZERS=ON -DFUZZ_SECONDS="$FUZZ_SECONDS" \
  -DROBIAN_TSAN_TESTS=OFF -DROBIAN_BUILD_BENCH=OFF -DROBIAN_SANITIZER_SUITE=OFF "${qwt[@]}" > "$tree.configure.log" \
  || { cat "$tree.configure.log"; exit 1; }
cmake --build "$tree" -j "$JOBS"
built=$(date +%s)

# Leaks too (LeakSanitizer), except what the libraries below us keep on purpose until exit.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$here/tests/sanitizer-suppressions.txt:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
# The suite first, then the fuzzers (each busy on a core), so that they never run beside the
# suite's real-time and link tests.
ctest --test-dir "$tree" -j "$JOBS" -LE fuzz --output-on-failure || status=$?
ctest --test-dir "$tree" -j "$JOBS" -L fuzz --output-on-failure || status=$?
echo "sanitizers.sh: built in $((built - start)) s, tested in $(( $(date +%s) - built )) s"
exit $status
