#!/bin/sh
# The room study (docs/plant.md, "How much room there is"): the reflex's and the oracle's RMS
# force reduction on X and Z, and the onset oracle's (which knows each push's course from its
# first instant: a ceiling for any causal controller), as one value at a time moves away from
# the default scenario, over SEEDS (default 1 2 3). Writes OUT/room.csv, OUT/room.md and
# docs/images/room.png (Debian's python3-matplotlib).
# Usage: bench/room_study.sh [SEEDS...]   (OUT defaults to /tmp/robian-room)
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-/tmp/robian-room}
seeds=${*:-1 2 3}
tool="$root/build/bench/room_study"
config="$root/resources/experiments/paper.json"
mkdir -p "$out"
csv="$out/room.csv"
first=1
point() {  # point GROUP VALUE ARGS...
  group=$1 value=$2
  shift 2
  for seed in $seeds; do
    if [ $first = 1 ]; then
      "$tool" --config "$config" --seed "$seed" --label "$group=$value" --header "$@" > "$csv"
      first=0
    else
      "$tool" --config "$config" --seed "$seed" --label "$group=$value" "$@" >> "$csv"
    fi
  done
}
point default - 
for v in 0.3 0.5 0.8 1.4; do point speed_mps "$v" --speed "$v"; done
for v in 40 80 150; do point force_N "$v" --force "$v"; done
for v in 0.06 0.08 0.12 0.16 0.20; do point stroke_m "$v" --stroke "$v"; done
for v in 2 5 10 20; do point bandwidth_hz "$v" --bandwidth "$v"; done
for v in hold interpolate spline; do point command_path "$v" --path "$v"; done
for v in "0.1 0.2" "0.1 0.4" "0.2 0.6"; do point duration_s "$(echo $v | tr ' ' -)" --duration $v; done
for v in "4 12" "6 20" "10 30"; do point amplitude_N "$(echo $v | tr ' ' -)" --amplitude $v; done
for v in rectangular smooth; do point profile "$v" --profile "$v"; done
/usr/bin/python3 "$root/bench/room_plot.py" "$csv" "$out/room.md" "$root/docs/images/room.png"
cat "$out/room.md"
