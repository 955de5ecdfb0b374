#!/bin/sh
# The paper's experiment in lockstep over several seeds: per seed, the RMS force reduction
# against no control on X and Z for the paper's error mode and the sensitivity mode, the
# reflex's and the oracle's (with their certificates), and the speed.
# Usage: bench/experiment_seeds.sh [SEEDS...]; CONFIG=resources/experiments/paper-small.json
# for the small scenario (default: paper.json).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
config=${CONFIG:-$root/resources/experiments/paper.json}
out=${OUT:-/tmp/robian-seeds}
seeds=${*:-1 2 3 4 5}
for seed in $seeds; do
  "$root/build/app/robian" run --config "$config" --out "$out/seed$seed" --seed "$seed" --quiet > /dev/null
done
python3 - "$out" $seeds <<'PY'
import json, sys
out, seeds = sys.argv[1], sys.argv[2:]
print("seed | paper X | paper Z | sensitivity X | sensitivity Z | reflex X | reflex Z | oracle X | oracle Z | certified | x real time")
print("---|---|---|---|---|---|---|---|---|---|---")
for s in seeds:
    r = json.load(open(f"{out}/seed{s}/report.json"))
    p, q = r["modes"]["paper"]["reduction_rms_pct"], r["modes"]["sensitivity"]["reduction_rms_pct"]
    f, o = r["reflex_reduction_rms_pct"], r["oracle_reduction_rms_pct"]
    cert = "yes" if r["reflex"]["certified"] and r["oracle"]["certified"] else "NO"
    print(f"{s} | {p['x']:.1f} % | {p['z']:.1f} % | {q['x']:.1f} % | {q['z']:.1f} % | {f['x']:.1f} % | {f['z']:.1f} % "
          f"| {o['x']:.1f} % | {o['z']:.1f} % | {cert} | {r['speed']['times_realtime']:.0f}")
PY
