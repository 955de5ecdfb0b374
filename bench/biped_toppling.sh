#!/bin/bash
# The biped's falls on steering pushes calibrated to its toppling limit (issue 29's target; docs/plant.md,
# "Pushes calibrated to the toppling limit"): on each seed, biped.json learns (or its network is taken
# from OUT/biped-S, as bench/biped_seeds.sh leaves it), then steers frozen with --steer-pushes
# resources/pushes/biped-toppling.json beside none, the reflex and the oracle on the same schedule.
# The table: per seed, the pushes, each controller's falls (a fall is told by the push that began
# last before it), the learned controller's falls where none stood, its RMS reduction, and the
# trips that held it (the oscillation watch's, the fall trip's). The steering runs with
# --yardsticks, so the onset oracle (the causal ceiling: each push's course known from its first
# instant) has its column too. A seed whose learning ended held at neutral steers as none ("held").
#   bench/biped_toppling.sh [OUT] [SEEDS...]      (default: runs/biped-seeds, seeds 21-26)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/biped-seeds}
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(21 22 23 24 25 26)
robian=build/app/robian
pushes=resources/pushes/biped-toppling.json
mkdir -p "$out"
for s in "${seeds[@]}"; do
  if [ -z "${TABLE_ONLY:-}" ]; then
    [ -f "$out/biped-$s/network.json" ] ||
      "$robian" run --config resources/experiments/biped.json --seed "$s" --out "$out/biped-$s" --quiet --no-trace > /dev/null
    "$robian" run --config resources/experiments/biped.json --seed "$s" --steer-only \
      --network "$out/biped-$s/network.json" --steer-pushes "$pushes" --yardsticks --out "$out/toppling-$s" --quiet > /dev/null &
    [ $((s % 2)) -eq 0 ] && wait
  fi
done
wait
python3 - "$out" "$pushes" "${seeds[@]}" <<'PY'
import csv, json, sys
out, pushes_file, seeds = sys.argv[1], sys.argv[2], sys.argv[3:]
def pushes_in(trace):
    # The schedule's phases repeat until its length: count the pushes steering met, by their onsets.
    count, on = 0, False
    with open(trace) as f:
        for row in csv.DictReader(f):
            now = any(float(row[k]) != 0.0 for k in ("ext_x", "ext_y", "ext_z"))
            count += now and not on
            on = now
    return count
print("| seed | pushes | falls: none | learned | learned where none stood | reflex | onset oracle | oracle | learned's RMS reduction, X / Z | trips: watch, fall |")
print("|---|---|---|---|---|---|---|---|---|---|")
total = {"none": 0, "learned": 0, "worse": 0, "reflex": 0, "onset": 0, "oracle": 0, "pushes": 0}
for s in seeds:
    r = json.load(open(f"{out}/toppling-{s}/report.json"))
    pushes = pushes_in(f"{out}/toppling-{s}/trace.csv")
    # (A report from before the script asked for --yardsticks has no onset oracle: its column is 0.)
    fell = {k: set(r[key]["balance"]["fall_pushes"]) if key in r else set() for k, key in
            (("none", "baseline"), ("learned", "steering"), ("reflex", "reflex"), ("onset", "onset_oracle"),
             ("oracle", "oracle"))}
    # A learning stage that ended with the guard holding steers with the masses held at neutral,
    # as none does; --steer-only cannot know it, and would steer with the untrusted network.json.
    held = json.load(open(f"{out}/biped-{s}/report.json"))["learning"]["guard"]["held_at_end"]
    if held:
        fell["learned"] = fell["none"]
    worse = fell["learned"] - fell["none"]
    red = r["reduction_rms_pct"] if not held else {"x": 0.0, "z": 0.0}
    g = r["learning"]["guard"]
    trips = f"{g['steering_oscillation_trips']}, {g.get('steering_fall_trips', 0)}" if not held else "held"
    for k in ("none", "learned", "reflex", "onset", "oracle"):
        total[k] += len(fell[k])
    total["worse"] += len(worse)
    total["pushes"] += pushes
    print(f"| {s} | {pushes} | {len(fell['none'])} | {len(fell['learned'])} | {len(worse)} | {len(fell['reflex'])} "
          f"| {len(fell['onset'])} | {len(fell['oracle'])} | {red['x']:.1f} / {red['z']:.1f} % | {trips} |")
print(f"| all | {total['pushes']} | {total['none']} | {total['learned']} | {total['worse']} | {total['reflex']} "
      f"| {total['onset']} | {total['oracle']} | | |")
PY
