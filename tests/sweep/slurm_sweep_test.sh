#!/usr/bin/env bash
# robian sweep on a real single-node Slurm: starts munged, slurmctld and slurmd (Debian's munge and
# slurm-wlm, installed by scripts/setup.sh) with a generated slurm.conf in a temporary directory,
# runs the example's 4-point sweep as a job array, collects it, and checks that its results equal
# the local backend's (lockstep runs are deterministic); then stops the daemons it started, by
# their process ids. Needs root (the daemons run as root here); skipped (77) otherwise.
# Usage: slurm_sweep_test.sh ROBIAN SOURCE_DIR
set -euo pipefail
robian=$1
src=$(cd "$2" && pwd)
grid=$src/resources/sweeps/example.json
python=/usr/bin/python3

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: the single-node Slurm of this test runs its daemons as root"
  exit 77
fi
for tool in munged slurmctld slurmd sbatch sinfo; do
  command -v "$tool" >/dev/null || fail "$tool not found: scripts/setup.sh installs munge, slurmctld, slurmd and slurm-client"
done

tmp=$(mktemp -d /tmp/robian-slurm-test.XXXXXX)
chmod 755 "$tmp"  # munged wants its socket's directories reachable by everyone
daemons=()
stop_daemons() {
  for pidfile in "${daemons[@]}"; do
    [ -s "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
  for pidfile in "${daemons[@]}"; do
    for _ in $(seq 100); do
      [ -s "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null || break
      sleep 0.1
    done
  done
}
trap 'stop_daemons; rm -rf "$tmp"' EXIT

echo "== a single-node cluster in $tmp"
mkdir -p "$tmp/munge" "$tmp/key" "$tmp/state" "$tmp/spool" "$tmp/log"
chmod 755 "$tmp/munge"
chmod 700 "$tmp/key"
head -c 1024 /dev/urandom >"$tmp/key/munge.key"
chmod 400 "$tmp/key/munge.key"
daemons+=("$tmp/munge/munged.pid")
munged --key-file="$tmp/key/munge.key" --socket="$tmp/munge/socket" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/log/munged.log" --seed-file="$tmp/key/munged.seed" || fail "munged: $(cat "$tmp/log/munged.log")"
read -r ctld_port slurmd_port < <("$python" -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
cat >"$tmp/slurm.conf" <<CONF
ClusterName=robian-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
daemons+=("$tmp/slurmd.pid" "$tmp/slurmctld.pid")
slurmctld || fail "slurmctld: $(tail -5 "$tmp/log/slurmctld.log")"
slurmd || fail "slurmd: $(tail -5 "$tmp/log/slurmd.log")"
for _ in $(seq 300); do
  [ "$(sinfo -h -o %T 2>/dev/null)" = idle ] && break
  sleep 0.1
done
[ "$(sinfo -h -o %T)" = idle ] || fail "the node never became idle: $(sinfo 2>&1; tail -5 "$tmp/log/slurmctld.log")"

echo "== the example as a job array"
start=$(date +%s.%N)
"$robian" sweep --grid "$grid" --out "$tmp/slurm" --backend slurm --throttle 2 --time 00:10:00 --wait \
  >"$tmp/out" 2>"$tmp/err" || fail "slurm sweep exited $?: $(cat "$tmp/err" "$tmp/out")"
echo "array of 4 done in $(echo "$(date +%s.%N) - $start" | bc) s"
grep -q "submitted 4 array tasks as Slurm job [0-9]" "$tmp/out" || fail "no job id: $(cat "$tmp/out")"
[ "$(ls "$tmp"/slurm/slurm/*_*.log | wc -l)" -eq 4 ] || fail "not one log per array task"
"$robian" sweep collect "$tmp/slurm" >"$tmp/out" 2>"$tmp/err" || fail "collect exited $?: $(cat "$tmp/err")"
grep -q "results: 4 of 4 points ok" "$tmp/out" || fail "collect: $(cat "$tmp/out")"

echo "== the same sweep on the local backend gives the same results"
"$robian" sweep --grid "$grid" --out "$tmp/local" --jobs 2 >"$tmp/out" 2>"$tmp/err" || fail "local sweep exited $?"
"$python" - "$tmp/slurm/results.csv" "$tmp/local/results.csv" <<'PY'
import sys
import pandas
slurm, local = (pandas.read_csv(p) for p in sys.argv[1:])
wall = ["wall_s", "run_wall_s"]  # how long, not what
slurm, local = (t.drop(columns=wall).sort_values("point").reset_index(drop=True) for t in (slurm, local))
assert list(slurm.columns) == list(local.columns)
assert len(slurm) == 4 and (slurm["status"] == "ok").all()
pandas.testing.assert_frame_equal(slurm, local, check_exact=True)
PY

echo "== while an array of the sweep is in the queue, nothing else submits or runs its points"
"$robian" sweep --grid "$grid" --out "$tmp/held" --backend slurm --sbatch-arg=--hold >"$tmp/out" 2>"$tmp/err" ||
  fail "held submission exited $?: $(cat "$tmp/err")"
held=$(tail -1 "$tmp/held/slurm/jobs.txt")
[ -n "$held" ] || fail "no job recorded in slurm/jobs.txt"
"$robian" sweep --grid "$grid" --out "$tmp/held" --backend slurm >"$tmp/out" 2>"$tmp/err" && fail "a second submission ran"
grep -q "Slurm job $held of this sweep is still in the queue" "$tmp/err" || fail "second submission: $(cat "$tmp/err")"
"$robian" sweep --grid "$grid" --out "$tmp/held" >"$tmp/out" 2>"$tmp/err" && fail "a local sweep ran beside the array"
grep -q "its points would run twice" "$tmp/err" || fail "local beside the array: $(cat "$tmp/err")"
scancel "$held"
for _ in $(seq 100); do
  [ -z "$(squeue -h -j "$held" -o %i 2>/dev/null)" ] && break
  sleep 0.1
done
"$robian" sweep --grid "$grid" --out "$tmp/held" --backend slurm --dry-run >"$tmp/out" 2>"$tmp/err" ||
  fail "dry run after scancel exited $?"
[ -f "$tmp/held/slurm/tasks-2.txt" ] || fail "a new submission does not get a tasks file of its own"

echo "== a rerun submits nothing"
"$robian" sweep --grid "$grid" --out "$tmp/slurm" --backend slurm >"$tmp/out" 2>"$tmp/err" || fail "rerun exited $?"
grep -q "all 4 points are complete; nothing to submit" "$tmp/err" || fail "rerun: $(cat "$tmp/err")"
echo "PASS"
