#!/usr/bin/env bash
# The docs' pictures of the workbench, made again from the current build (so they cannot go
# stale): each is the real window on Xvfb, grabbed by robian-workbench --screenshot.
#   scripts/screenshots.sh [BUILD_DIR]      (default build; about 3 minutes)
# Writes docs/images/workbench.png, workbench-references.png, workbench-timing.png,
# learning-curve.png, experiment.png, robot.png, robot-biped.png, review.png, learning.png and
# overlay.png.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$here/build}
workbench=$build/app/robian-workbench
[ -x "$workbench" ] || { echo "screenshots.sh: $workbench is missing (build first)" >&2; exit 1; }
command -v xvfb-run > /dev/null || { echo "screenshots.sh: xvfb-run is missing (scripts/setup.sh installs it)" >&2; exit 1; }
images=$here/docs/images
paper=$here/resources/experiments/paper.json
improved=$here/resources/experiments/improved.json

shot() {  # NAME ARGS...: one window, one picture
  local name=$1
  shift
  echo "screenshots.sh: $name"
  xvfb-run -a -s "-screen 0 1600x1000x24" "$workbench" "$@" --screenshot "$images/$name" 2> /dev/null
}

# The live stages of the default experiment (improved.json), 19 s into learning (the stand is 4.5 s).
shot workbench.png --start --after 23.5 --push-at 21
shot workbench-references.png --config "$paper" --start --references --after 12
shot workbench-timing.png --start --tab 2 --after 8
# improved.json's learning curve 56 s into learning, beside the references on the same windows.
shot learning-curve.png --config "$improved" --start --references --tab 4 --after 60.5
# robian run's experiment, seed 11, lockstep: its result table, taken when it ends.
shot experiment.png --config "$improved" --seed 11 --experiment --tab 5 --after 600
# The robot view in the live stages, 0.8 s after a +X push: the X mass has answered it.
shot robot.png --start --tab 6 --after 20.8 --push-at 20
# The biped (biped.json) in its stand, the identification's excitation rocking it on its soles.
shot robot-biped.png --config "$here/resources/experiments/biped.json" --start --tab 6 --after 2.2
# A run reviewed: robian run's short paper experiment, its trace in the scopes, its report.
run=$(mktemp -d /tmp/robian-shots.XXXXXX)
trap 'rm -rf "$run"' EXIT
"$build/app/robian" run --config "$paper" --stand-seconds 0.5 --learn-seconds 30 --steer-seconds 10 --seed 11 \
  --out "$run/paper-seed-11" --quiet > /dev/null
shot review.png --config "$paper" --open-run "$run/paper-seed-11" --after 1
# The learning tab and a reference's overlay on improved.json's run (replay), seed 11, with the
# references' traces.
"$build/app/robian" run --config "$improved" --learn-seconds 60 --steer-seconds 30 --seed 11 --reference-traces \
  --out "$run/improved-seed-11" --quiet > /dev/null
shot learning.png --config "$improved" --open-run "$run/improved-seed-11" --tab 7 --after 1
shot overlay.png --config "$improved" --open-run "$run/improved-seed-11" \
  --overlay "$run/improved-seed-11/reference-reflex.csv" --after 1
echo "screenshots.sh: wrote $images/{workbench,workbench-references,workbench-timing,learning-curve,experiment,robot,review,learning,overlay}.png"
