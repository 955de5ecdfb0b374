#!/usr/bin/env bash
# robian sweep end to end on the local backend (GNU parallel), with the worked example's 4-point
# grid (resources/sweeps/example.json): the results, a rerun that skips every point, a point
# killed mid-run and one stopped by SIGINT rerun, a failed point recorded, the Slurm script
# written by --dry-run, the progress bar on a terminal only, and bad command lines and grids.
# Usage: local_sweep_test.sh ROBIAN SOURCE_DIR
set -euo pipefail
robian=$1
src=$(cd "$2" && pwd)
grid=$src/resources/sweeps/example.json
python=/usr/bin/python3
tmp=$(mktemp -d /tmp/robian-sweep-test.XXXXXX)
trap '[ -n "${group:-}" ] && kill -9 -- -"$group" 2>/dev/null; rm -rf "$tmp"' EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# Waits until a point of DIR is running (its status.json says so), for at most 60 s.
wait_running() {
  for _ in $(seq 600); do
    grep -qs '"state": "running"' "$1"/runs/*/status.json && return 0
    sleep 0.1
  done
  fail "no point of $1 started running"
}
count_state() { { grep -ls "\"state\": \"$2\"" "$1"/runs/*/status.json 2>/dev/null || true; } | wc -l; }

echo "== a 4-point sweep end to end"
"$robian" sweep --grid "$grid" --out "$tmp/s" --jobs 2 >"$tmp/out" 2>"$tmp/err" || fail "sweep exited $?: $(cat "$tmp/err")"
grep -q "results: 4 of 4 points ok, 0 failed" "$tmp/out" || fail "no results line: $(cat "$tmp/out")"
grep -q $'\r' "$tmp/err" && fail "a progress bar in batch (stderr is not a terminal)"
"$python" - "$tmp/s" <<'PY'
import json, os, sys
import pandas
d = sys.argv[1]
t = pandas.read_csv(os.path.join(d, "results.csv"))
assert len(t) == 4, t
assert (t["status"] == "ok").all(), t["status"]
assert sorted(set(t["seed"])) == [1, 2], t["seed"]
assert sorted(set(t["eta"])) == [0.001, 0.003], t["eta"]
for column in ["learned_reduction_x", "learned_reduction_z", "reflex_reduction_x", "oracle_reduction_x",
               "none_rms_x", "learned_fraction_of_reflex_x", "rejected_steps", "wall_s", "window", "learn_seconds"]:
    assert t[column].notna().all(), column
assert (t["learn_seconds"] == 30).all() and (t["window"] == 10).all()
# the seeds of one setting differ (the seed really reached the runs)
assert t["learned_rms_x"].nunique() == 4, t["learned_rms_x"]
record = json.load(open(os.path.join(d, "sweep.json")))
assert record["format"] == "robian-sweep-record" and len(record["points"]) == 4
assert record["created_by"].startswith("robian ")
for p in record["points"]:
    assert p["command"][1:3] == ["run", "--config"] and "--no-trace" in p["command"], p["command"]
    run = os.path.join(d, "runs", p["id"])
    assert os.path.exists(os.path.join(run, "report.json")) and os.path.exists(os.path.join(run, "network.json"))
    assert not os.path.exists(os.path.join(run, "trace.csv")), "the grid asks for no trace"
    assert json.load(open(os.path.join(run, "status.json")))["state"] == "ok"
for f in ["heatmap_paper.png", "heatmap_sensitivity.png", "learning_curves.png"]:
    assert open(os.path.join(d, "figures", f), "rb").read(8) == b"\x89PNG\r\n\x1a\n", f
PY
grep -q "| 0.001 | 2/2 |" "$tmp/s/summary.md" || fail "summary.md: $(cat "$tmp/s/summary.md")"
grep -q "Every point: learn_seconds = 30, steer_seconds = 20" "$tmp/s/summary.md" || fail "summary.md fixed axes"

echo "== the same sweep again skips all four"
stamps() { stat -c '%n %Y.%y' "$tmp"/s/runs/*/report.json; }
before=$(stamps)
"$robian" sweep --grid "$grid" --out "$tmp/s" >"$tmp/out" 2>"$tmp/err" || fail "rerun exited $?"
grep -q "all 4 points are complete; nothing to run" "$tmp/err" || fail "rerun: $(cat "$tmp/err")"
[ "$before" = "$(stamps)" ] || fail "a complete point was run again"

echo "== batches: --batch 2 runs the four points as two GNU parallel jobs"
"$robian" sweep --grid "$grid" --out "$tmp/b" --jobs 2 --batch 2 >"$tmp/out" 2>"$tmp/err" || fail "batched sweep exited $?"
grep -q "results: 4 of 4 points ok" "$tmp/out" || fail "batched: $(cat "$tmp/out")"
[ "$(tail -n +2 "$tmp/b/joblog.txt" | wc -l)" -eq 2 ] || fail "not two jobs: $(cat "$tmp/b/joblog.txt")"
cut -d, -f1 --complement "$tmp/b/results.csv" | sed 's/,[^,]*,ok,0,$//' >"$tmp/b.csv"
cut -d, -f1 --complement "$tmp/s/results.csv" | sed 's/,[^,]*,ok,0,$//' >"$tmp/s.csv"
diff <(cut -d, -f1-40 "$tmp/b.csv") <(cut -d, -f1-40 "$tmp/s.csv") >/dev/null || fail "batched results differ"

echo "== --sshloginfile goes to GNU parallel (':' is this machine; a point per job over hosts)"
echo ":" >"$tmp/hosts"
"$robian" sweep --grid "$grid" --out "$tmp/h" --sshloginfile "$tmp/hosts" --jobs 2 >"$tmp/out" 2>"$tmp/err" ||
  fail "sweep over the ssh login file exited $?: $(cat "$tmp/err")"
grep -q "results: 4 of 4 points ok" "$tmp/out" || fail "sshloginfile: $(cat "$tmp/out")"
[ "$(tail -n +2 "$tmp/h/joblog.txt" | cut -f2 | sort -u)" = ":" ] || fail "joblog hosts: $(cat "$tmp/h/joblog.txt")"
[ "$(tail -n +2 "$tmp/h/joblog.txt" | wc -l)" -eq 4 ] || fail "not a point per job over hosts"

echo "== a point killed mid-run is rerun"
setsid "$robian" sweep --grid "$grid" --out "$tmp/k" --jobs 1 >/dev/null 2>&1 &
group=$!
wait_running "$tmp/k"
# Everything, as a crash would: the sweep and GNU parallel first, so that no new point starts,
# then the points (each in a group of its own); then wait until none is left, since a point
# still exiting holds the sweep's lock (seen once under ctest -j2: the resume found it held).
kill -9 -- -"$group"
wait "$group" 2>/dev/null || true
group=
for _ in $(seq 100); do
  pkill -9 -f "sweep point $tmp/k" || true
  pkill -9 -f "run --config $tmp/k/" || true
  pgrep -f "$tmp/k" > /dev/null || break
  sleep 0.1
done
pgrep -f "$tmp/k" > /dev/null && fail "processes of the killed sweep are still running: $(pgrep -af "$tmp/k")"
ok_before=$(count_state "$tmp/k" ok)
[ "$(count_state "$tmp/k" running)" -ge 1 ] || fail "no point was left running by the kill"
"$robian" sweep --grid "$grid" --out "$tmp/k" >"$tmp/out" 2>"$tmp/err" || fail "resume exited $?: $(cat "$tmp/err")"
grep -q "robian sweep: $((4 - ok_before)) of 4 points to run" "$tmp/err" || fail "resume after kill: $(cat "$tmp/err")"
grep -q "results: 4 of 4 points ok" "$tmp/out" || fail "resume after kill: $(cat "$tmp/out")"

echo "== SIGINT stops the sweep cleanly and the next run resumes"
"$robian" sweep --grid "$grid" --out "$tmp/i" --jobs 1 >"$tmp/out" 2>"$tmp/err" &
sweep=$!
wait_running "$tmp/i"
kill -INT "$sweep"
status=0
wait "$sweep" || status=$?
[ "$status" -eq 130 ] || fail "interrupted sweep exited $status, not 130: $(cat "$tmp/err")"
grep -q "stopped; run the same command again to resume" "$tmp/err" || fail "no resume hint: $(cat "$tmp/err")"
[ "$(count_state "$tmp/i" running)" -eq 0 ] || fail "a point still says running after a clean stop"
[ "$(count_state "$tmp/i" interrupted)" -eq 1 ] || fail "the running point was not marked interrupted"
# robian run says so, or, when the signal came before it had set its handlers, died of it: the
# SIGINT itself, or the SIGTERM GNU parallel sends its running jobs (seen once each under load).
grep -qsE "robian run: interrupted|killed by signal (2|15)" "$tmp"/i/runs/*/status.json ||
  fail "the interrupted point's message: $(grep -h message "$tmp"/i/runs/*/status.json)"
"$robian" sweep --grid "$grid" --out "$tmp/i" >"$tmp/out" 2>"$tmp/err" || fail "resume exited $?"
grep -q "results: 4 of 4 points ok" "$tmp/out" || fail "resume after SIGINT: $(cat "$tmp/out")"

echo "== a failed point is recorded with its exit status and message, and rerun"
id=$(ls "$tmp/s/runs" | head -1)
cp "$tmp/s/runs/$id/point.json" "$tmp/point.json"
sed -i "s|$tmp/s/runs/$id/experiment.json|$tmp/s/runs/$id/missing.json|" "$tmp/s/runs/$id/point.json"
status=0
"$robian" sweep point "$tmp/s" "$id" || status=$?
[ "$status" -eq 1 ] || fail "the failing point exited $status"
"$robian" sweep collect "$tmp/s" >"$tmp/out" 2>"$tmp/err" && fail "collect with a failed point exited 0"
grep -q "results: 3 of 4 points ok, 1 failed" "$tmp/out" || fail "collect: $(cat "$tmp/out")"
"$python" - "$tmp/s" "$id" <<'PY'
import os, sys
import pandas
t = pandas.read_csv(os.path.join(sys.argv[1], "results.csv"))
row = t[t["point"] == sys.argv[2]].iloc[0]
assert row["status"] == "failed" and row["exit_status"] == 1, row
assert "missing.json" in row["message"], row["message"]
assert len(t) == 4
PY
grep -q "## Failed points" "$tmp/s/summary.md" || fail "summary.md does not list the failed point"
"$robian" sweep --grid "$grid" --out "$tmp/s" >"$tmp/out" 2>"$tmp/err" || fail "rerun after a failure: $?"
grep -q "1 of 4 points to run" "$tmp/err" || fail "the failed point was not rerun: $(cat "$tmp/err")"
cmp -s "$tmp/point.json" "$tmp/s/runs/$id/point.json" || fail "the rerun did not restore the point's command"

echo "== --dry-run: the local commands, and the Slurm array script"
"$robian" sweep --grid "$grid" --out "$tmp/d" --dry-run >"$tmp/out" 2>"$tmp/err" || fail "dry run exited $?"
[ "$(grep -c " sweep point $tmp/d " "$tmp/out")" -eq 4 ] || fail "dry run: $(cat "$tmp/out")"
[ "$(count_state "$tmp/d" running)$(count_state "$tmp/d" ok)" = 00 ] || fail "a dry run ran something"
PATH=/nonexistent "$robian" sweep --grid "$grid" --out "$tmp/d" --backend slurm --dry-run --throttle 2 \
  --partition short --time 00:05:00 --mem 1G --sbatch-arg=--account=lab >"$tmp/out" 2>"$tmp/err" ||
  fail "slurm dry run exited $?: $(cat "$tmp/err")"
script=$tmp/d/sweep.sbatch
for line in "#SBATCH --array=0-3%2" "#SBATCH --partition=short" "#SBATCH --time=00:05:00" "#SBATCH --mem=1G" \
  "#SBATCH --account=lab" "#SBATCH --cpus-per-task=1" "#SBATCH --output=$tmp/d/slurm/%A_%a.log" \
  "sweep point '$tmp/d' --tasks '$tmp/d/slurm/tasks-1.txt' --task \"\$SLURM_ARRAY_TASK_ID\""; do
  grep -qF -- "$line" "$script" || fail "sweep.sbatch lacks: $line"
done
[ "$(wc -l <"$tmp/d/slurm/tasks-1.txt")" -eq 4 ] || fail "tasks-1.txt"
[ -x "$script" ] || fail "sweep.sbatch is not executable"
# A task runs the point on its line of tasks.txt, as Slurm would start it.
"$robian" sweep point "$tmp/d" --task 3 || fail "task 3 exited $?"
[ "$(count_state "$tmp/d" ok)" -eq 1 ] || fail "task 3 did not run its point"
"$robian" sweep point "$tmp/d" --task 4 2>"$tmp/err" && fail "task 4 (no such line) exited 0"
grep -q "tasks-1.txt: task 4: there is no such line" "$tmp/err" || fail "task 4: $(cat "$tmp/err")"
# A damaged point file fails its point, naming the file, and the batch goes on.
good=$(sed -n 2p "$tmp/d/slurm/tasks-1.txt")
bad=$(sed -n 1p "$tmp/d/slurm/tasks-1.txt")
echo '{"format": "robian-sweep-point", "version": 1, "point": {"command": "robian run"}}' >"$tmp/d/runs/$bad/point.json"
status=0
"$robian" sweep point "$tmp/d" "$bad" "$good" || status=$?
[ "$status" -eq 1 ] || fail "a batch with a damaged point exited $status"
grep -q "point.json: not a valid point file" "$tmp/d/runs/$bad/status.json" || fail "the damaged point's message"
grep -q '"state": "ok"' "$tmp/d/runs/$good/status.json" || fail "the batch stopped at the damaged point"
# Paths GNU parallel or Slurm would misread are refused.
mkdir -p "$tmp/a{}b" "$tmp/a b"
"$robian" sweep --grid "$grid" --out "$tmp/a{}b/s" 2>"$tmp/err" && fail "a DIR with {} ran"
grep -q "GNU parallel would take for a replacement string" "$tmp/err" || fail "DIR with {}: $(cat "$tmp/err")"
"$robian" sweep --grid "$grid" --out "$tmp/a b/s" --backend slurm --dry-run 2>"$tmp/err" && fail "a slurm DIR with a blank ran"
grep -q "Slurm's #SBATCH lines cannot hold this path" "$tmp/err" || fail "slurm DIR with a blank: $(cat "$tmp/err")"

echo "== the progress bar, on a terminal"
if command -v script >/dev/null; then
  script -qec "$robian sweep --grid $grid --out $tmp/p" "$tmp/tty.log" >/dev/null || fail "sweep on a terminal failed"
  grep -q "done, 0 failed, .* running, ETA" "$tmp/tty.log" || fail "no progress bar on a terminal: $(cat "$tmp/tty.log")"
  script -qec "$robian sweep --grid $grid --out $tmp/p2 --quiet" "$tmp/tty2.log" >/dev/null || fail "--quiet failed"
  grep -q "ETA" "$tmp/tty2.log" && fail "a progress bar despite --quiet"
fi

echo "== one sweep at a time in a directory"
setsid "$robian" sweep --grid "$grid" --out "$tmp/l" --jobs 1 >/dev/null 2>&1 &
group=$!
wait_running "$tmp/l"
"$robian" sweep --grid "$grid" --out "$tmp/l" >"$tmp/out" 2>"$tmp/err" && fail "a second sweep in the same directory ran"
grep -q "another robian sweep is running there" "$tmp/err" || fail "lock: $(cat "$tmp/err")"
pkill -9 -f "sweep point $tmp/l" || true
pkill -9 -f "run --config $tmp/l/" || true
kill -9 -- -"$group"
wait "$group" 2>/dev/null || true
group=

echo "== bad command lines and grids are refused before anything runs"
expect() {  # expect STATUS TEXT ARGS...
  local want=$1 text=$2 got=0
  shift 2
  "$robian" "$@" >"$tmp/out" 2>"$tmp/err" || got=$?
  [ "$got" -eq "$want" ] || fail "robian $* exited $got, not $want: $(cat "$tmp/err")"
  grep -qF -- "$text" "$tmp/err" || fail "robian $*: no \"$text\" in: $(cat "$tmp/err")"
}
expect 2 "--grid GRID.json and --out DIR are required" sweep --out "$tmp/x"
expect 1 "--backend pbs: expected local or slurm" sweep --grid "$grid" --out "$tmp/x" --backend pbs
expect 1 "--jobs" sweep --grid "$grid" --out "$tmp/x" --jobs 0
expect 1 "--throttle, --cpus-per-task" sweep --grid "$grid" --out "$tmp/x" --throttle 3
expect 1 "--jobs, --batch, --joblog and --sshloginfile go with --backend local" sweep --grid "$grid" --out "$tmp/x" --backend slurm --jobs 2
expect 1 "--sshloginfile $tmp/none: not a file" sweep --grid "$grid" --out "$tmp/x" --sshloginfile "$tmp/none"
expect 1 "--sbatch-arg account=lab: expected one sbatch option" sweep --grid "$grid" --out "$tmp/x" --backend slurm --sbatch-arg account=lab
expect 2 "give either ID or --task N" sweep point "$tmp/s"
expect 1 "point zz: not a point id" sweep point "$tmp/s" zz
expect 1 "sweep.json" sweep collect "$tmp/nowhere"
printf '{"format": "robian-sweep", "version": 1, "experiment": "%s", "axes": {"eta": []}}' \
  "$src/resources/experiments/paper-small.json" >"$tmp/empty.json"
expect 1 "empty.json: axes.eta: an empty list" sweep --grid "$tmp/empty.json" --out "$tmp/x"
printf '{"format": "robian-sweep", "version": 1, "experiment": "%s", "axes": {"window": [10, 500]}}' \
  "$src/resources/experiments/paper-small.json" >"$tmp/refused.json"
expect 1 "refused.json: axes: the point {window = 500} is refused by the experiment" sweep --grid "$tmp/refused.json" --out "$tmp/x"
printf '{"format": "robian-sweep", "version": 1, "experiment": "x.json", "axes": {}, "colour": 1}' >"$tmp/unknown.json"
expect 1 "colour" sweep --grid "$tmp/unknown.json" --out "$tmp/x"
[ ! -e "$tmp/x" ] || fail "a refused sweep wrote $tmp/x"
echo "PASS"
