#!/usr/bin/env bash
# The sanitizer trees, beside the Release tree:
#   TREE         the whole project built by clang with AddressSanitizer, UndefinedBehaviorSanitizer
#                (LeakSanitizer on) and libFuzzer's coverage; its suite runs, then each fuzz target
#                for FUZZ_SECONDS. Left out: the experiment's claims (label `results`) and the
#                sweeps end to end (`sweep`), minutes of the code paths the shorter tests take at
#                three times the cost;
#   TREE-thread  the real-time engine built by GCC with ThreadSanitizer (runtime_tsan_tests).
# Any sanitizer report fails the run. ctest runs this as the `sanitizer_suite` test (label
# `long`, so `ctest --test-dir build -L long`); run it alone with
#   scripts/sanitizers.sh [TREE]        (default build/sanitize)
# Environment: JOBS (default: number of cores), FUZZ_SECONDS (default 20), QWT_ROOT.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tree=${1:-$here/build/sanitize}
thread_tree=$tree-thread
JOBS=${JOBS:-$(nproc)}
FUZZ_SECONDS=${FUZZ_SECONDS:-20}
QWT_ROOT=${QWT_ROOT:-/opt/robian/qwt-6.3.0}
command -v clang++ > /dev/null || { echo "sanitizers.sh: clang++ is missing (scripts/setup.sh installs it)" >&2; exit 1; }

# configure TREE LOG ARGS...: a tree's first configure picks Ninja; its log is printed on failure.
configure() {
  local dir=$1 log=$2
  shift 2
  local generator=()
  [ -f "$dir/CMakeCache.txt" ] || generator=(-G Ninja)
  cmake -S "$here" -B "$dir" "${generator[@]}" "$@" > "$log" || { cat "$log"; exit 1; }
}
mark() { date +%s; }

start=$(mark)
qwt=()
[ -d "$QWT_ROOT" ] && qwt=(-DQWT_ROOT="$QWT_ROOT")
# Line tables are what a report's stack needs; full debug information only slows the build.
configure "$tree" "$tree.configure.log" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -gline-tables-only" -DROBIAN_SANITIZE=ON -DROBIAN_FUZZERS=ON \
  -DFUZZ_SECONDS="$FUZZ_SECONDS" -DROBIAN_TSAN_TESTS=OFF -DROBIAN_BUILD_BENCH=OFF -DROBIAN_SANITIZER_SUITE=OFF "${qwt[@]}"
cmake --build "$tree" -j "$JOBS"
built=$(mark)

# Leaks too (LeakSanitizer), except what the libraries below us keep on purpose until exit.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$here/tests/sanitizer-suppressions.txt:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
# The suite first, then the fuzzers (each busy on a core), so that they never run beside the
# suite's real-time and link tests.
ctest --test-dir "$tree" --no-tests=error -j "$JOBS" -LE 'fuzz|results|sweep' --output-on-failure || status=$?
tested=$(mark)
ctest --test-dir "$tree" --no-tests=error -j "$JOBS" -L fuzz --output-on-failure || status=$?
fuzzed=$(mark)

# The ThreadSanitizer tree builds only its one target: the GUI and the benchmarks are off, and
# the other tests' executables are never built, so ctest is told which test to run.
configure "$thread_tree" "$thread_tree.configure.log" -DROBIAN_TSAN_TESTS=ON -DROBIAN_BUILD_GUI=OFF \
  -DROBIAN_BUILD_BENCH=OFF -DROBIAN_SANITIZER_SUITE=OFF
cmake --build "$thread_tree" -j "$JOBS" --target runtime_tsan_tests
thread_built=$(mark)
ctest --test-dir "$thread_tree" --no-tests=error -R '^runtime_tsan_tests$' --output-on-failure || status=$?
end=$(mark)

echo "sanitizers.sh: address tree built in $((built - start)) s, its suite $((tested - built)) s," \
  "fuzzers $((fuzzed - tested)) s; thread tree built in $((thread_built - fuzzed)) s, run in $((end - thread_built)) s"
exit $status
