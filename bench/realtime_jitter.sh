#!/bin/sh
# Jitter of the propagation task's start in real time, next to cyclictest on the same machine.
# Propagation at 1 kHz with a learning iteration after every propagation step
# (resources/experiments/realtime-1khz.json), then cyclictest at the same period and priority.
# The references do not run (--no-references): their thread would load the machine during the
# real-time run and not during cyclictest's.
# Run as root for SCHED_FIFO and memory locking; figures land in docs/benchmarks.md by hand.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-/tmp/robian-jitter}
seconds=${SECONDS_OF_RUN:-30}
"$root/build/app/robian" run --config "$root/resources/experiments/realtime-1khz.json" --out "$out" \
  --realtime --learn-seconds "$seconds" --quiet --no-references
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
late = r["propagation_start_lateness_us"]
t = r["timing"]
print("robian P start lateness (us): p50 %.1f  p99 %.1f  max %.1f" % (late["p50"], late["p99"], late["max"]))
print("P %d runs, mean %.2f us; learning iterations %d; deadline misses %d; overruns %d; warnings %s" % (
    t["propagation"]["count"], t["propagation"]["mean_us"], t["gradient"]["count"], r["deadline_misses"],
    r["overruns"], r["warnings"]))
PY
if command -v cyclictest >/dev/null; then
  loops=$((seconds * 1000))
  cyclictest --mlockall --priority=80 --interval=1000 --loops="$loops" --threads=1 --quiet --histogram=2000 \
    > "$out/cyclictest.txt" 2>&1 || true
  python3 - "$out/cyclictest.txt" <<'PY'
import sys
counts, worst = {}, None
for line in open(sys.argv[1]):
    if line[:1].isdigit():
        us, n = line.split()[:2]
        counts[int(us)] = int(n)
    elif line.startswith("# Max Latencies:"):
        worst = int(line.split(":")[1].split()[0])
total = sum(counts.values())
def pct(p):
    seen = 0
    for us in sorted(counts):
        seen += counts[us]
        if seen >= p * total:
            return us
    return max(counts) if counts else 0
if total:
    print("cyclictest latency (us): p50 %d  p99 %d  max %s  (%d samples)" % (pct(0.5), pct(0.99), worst, total))
PY
else
  echo "cyclictest not installed (Debian package rt-tests; scripts/setup.sh installs it)"
fi
