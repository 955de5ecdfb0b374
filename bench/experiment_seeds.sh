#!/bin/sh
# An experiment in lockstep over several seeds: per seed, the RMS force reduction against no
# control on X, Y and Z for each error mode the file runs (the primary and its compare_with)
# with its fraction of the reflex's, the reflex's and the oracle's (with their certificates),
# and the speed.
# Usage: bench/experiment_seeds.sh [SEEDS...]; CONFIG=resources/experiments/paper-small.json
# for the small scenario, CONFIG=resources/experiments/improved.json for the closed-loop mode
# (default: paper.json).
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
reports = {s: json.load(open(f"{out}/seed{s}/report.json")) for s in seeds}
modes = list(next(iter(reports.values()))["modes"])  # the primary mode first
head = " | ".join(f"{m} X | {m} Y | {m} Z | {m} / reflex X | {m} / reflex Z" for m in modes)
print(f"seed | {head} | reflex X | reflex Z | oracle X | oracle Z | certified | x real time")
print("|".join(["---"] * (1 + 5 * len(modes) + 6)))
fmt = lambda v: "-" if v is None else f"{v:.2f}"
for s, r in reports.items():
    cells = []
    for m in modes:
        red, frac = r["modes"][m]["reduction_rms_pct"], r["modes"][m]["fraction_of_reflex_reduction"]
        cells += [f"{red['x']:.1f} %", f"{red['y']:.1f} %", f"{red['z']:.1f} %", fmt(frac["x"]), fmt(frac["z"])]
    f, o = r["reflex_reduction_rms_pct"], r["oracle_reduction_rms_pct"]
    cert = "yes" if r["reflex"]["certified"] and r["oracle"]["certified"] else "NO"
    print(f"{s} | {' | '.join(cells)} | {f['x']:.1f} % | {f['z']:.1f} % | {o['x']:.1f} % | {o['z']:.1f} % | {cert} "
          f"| {r['speed']['times_realtime']:.0f}")
PY
