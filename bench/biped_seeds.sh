#!/bin/bash
# The biped against the bolted trunk, seed by seed (docs/plant.md, "What the biped shows"):
# resources/experiments/biped.json and improved.json on each seed, lockstep, two at once, then the
# table of docs/plant.md: each controller's RMS reduction on X and Z, the biped's over the trunk's,
# the oracle's on the biped, falls, and what the guard and the oscillation watch did.
#   bench/biped_seeds.sh [OUT] [SEEDS...]      (default: runs/biped-seeds, seeds 21-26)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/biped-seeds}
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(21 22 23 24 25 26)
robian=build/app/robian
mkdir -p "$out"
for s in "${seeds[@]}"; do
  [ -n "${TABLE_ONLY:-}" ] || "$robian" run --config resources/experiments/biped.json --seed "$s" --out "$out/biped-$s" --quiet > /dev/null &
  [ -n "${TABLE_ONLY:-}" ] || "$robian" run --config resources/experiments/improved.json --seed "$s" --out "$out/torso-$s" --quiet > /dev/null
  wait
done
python3 - "$out" "${seeds[@]}" <<'PY'
import json, statistics, sys
out, seeds = sys.argv[1], sys.argv[2:]
def load(kind, s):
    return json.load(open(f"{out}/{kind}-{s}/report.json"))
print("| seed | learned on the biped, X / Z | on the bolted trunk, X / Z | biped / trunk, X / Z | oracle on the biped, X / Z | falls: none, learned | guard: reverts, holds, trips | watch: probes, trips |")
print("|---|---|---|---|---|---|---|---|")
ratios = {"x": [], "z": []}
for s in seeds:
    b, t = load("biped", s), load("torso", s)
    rb, rt, ob = b["reduction_rms_pct"], t["reduction_rms_pct"], b["oracle_reduction_rms_pct"]
    cells = []
    for a in "xz":
        r = rb[a] / rt[a] if rt[a] > 0.1 else None
        if r is not None:
            ratios[a].append(r)
        cells.append("-" if r is None else f"{r:.2f}")
    g = b["learning"]["guard"]
    falls = (b["baseline"].get("balance", {}).get("falls"), b["steering"].get("balance", {}).get("falls"))
    print(f"| {s} | {rb['x']:.1f} / {rb['z']:.1f} % | {rt['x']:.1f} / {rt['z']:.1f} % | {cells[0]} / {cells[1]} "
          f"| {ob['x']:.1f} / {ob['z']:.1f} % | {falls[0]}, {falls[1]} | {g['reverts']}, {g['holds']}, {g['trips']} "
          f"| {g['oscillation_probes']}, {g['oscillation_trips']} |")
for a in "xz":
    v = ratios[a]
    print(f"\n{a.upper()}: biped / trunk median {statistics.median(v):.2f}, worst {min(v):.2f} (target >= 0.8)")
PY
