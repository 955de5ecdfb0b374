#!/bin/sh
# robian sweep's throughput and overhead (issue 13's numbers): the same grid of POINTS paper.json
# runs (one seed each, the experiment's own stages) swept with --jobs 1 and with --jobs 2, on this
# machine. Prints runs per minute for each, their ratio, runs per core-hour, and the overhead per
# point: the sweep's wall time less the sum of its robian runs' (each point's status.json) and
# less the collect step (results.csv, summary.md, figures), per point; and, from GNU parallel's
# job log, what the point runner adds around its robian run.
# Usage: bench/sweep_throughput.sh [POINTS]   (default 8; CONFIG=... for another experiment)
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
robian=$root/build/app/robian
points=${1:-8}
config=${CONFIG:-$root/resources/experiments/paper.json}
out=${OUT:-/tmp/robian-sweep-bench}
rm -rf "$out"
mkdir -p "$out"
cat >"$out/grid.json" <<EOF
{"format": "robian-sweep", "version": 1, "experiment": "$config",
 "axes": {"seed": {"from": 1, "to": $points, "step": 1}}, "run": {"trace": false}}
EOF
now() { date +%s.%N; }
for jobs in 1 2; do
  start=$(now)
  "$robian" sweep --grid "$out/grid.json" --out "$out/jobs$jobs" --jobs "$jobs" --quiet >/dev/null 2>&1
  end=$(now)
  cstart=$(now)
  "$robian" sweep collect "$out/jobs$jobs" >/dev/null 2>&1
  cend=$(now)
  echo "$jobs $start $end $cstart $cend" >>"$out/times"
done
/usr/bin/python3 - "$out" "$points" "$(nproc)" <<'PY'
import csv, json, os, sys
out, points, cores = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rate = {}
for line in open(os.path.join(out, "times")):
    jobs, start, end, cstart, cend = line.split()
    jobs, wall, collect = int(jobs), float(end) - float(start), float(cend) - float(cstart)
    d = os.path.join(out, f"jobs{jobs}")
    runs = [json.load(open(os.path.join(d, "runs", p, "status.json"))) for p in os.listdir(os.path.join(d, "runs"))]
    assert len(runs) == points and all(r["state"] == "ok" for r in runs), "a point failed"
    run_sum = sum(r["wall_s"] for r in runs)
    log = list(csv.DictReader(open(os.path.join(d, "joblog.txt")), delimiter="\t"))
    wrapper = sum(float(j["JobRuntime"]) for j in log) - run_sum
    rate[jobs] = points / wall * 60
    print(f"--jobs {jobs}: {points} runs in {wall:.1f} s ({rate[jobs]:.1f} runs/min); robian run itself "
          f"{run_sum / points:.2f} s per point on average; collect {collect:.2f} s")
    if jobs == 1:
        print(f"  overhead per point (sweep wall - runs - collect) / points: {(wall - run_sum - collect) / points * 1000:.0f} ms")
    print(f"  the point runner around robian run: {wrapper / points * 1000:.1f} ms per point")
print(f"--jobs 2 / --jobs 1: {rate[2] / rate[1]:.2f}x the runs per minute")
print(f"runs per core-hour with --jobs 2 on {cores} cores: {rate[2] * 60 / cores:.0f}")
PY
