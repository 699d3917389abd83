#!/usr/bin/env bash
# A single-node Slurm cluster on loopback (Debian's slurm-wlm and munge), the contrib/slurm array
# and merge jobs for a small sweep, and the merged table checked cell for cell against the
# unsharded sweep. The daemons are stopped by their process ids whatever happens.
#
#   .ci/slurm-test.sh FLEXLINK_BINARY
set -euo pipefail
bin=$(realpath "$1")
root=$(cd "$(dirname "$0")/.." && pwd)
limit_secs=${SLURM_TEST_LIMIT_SECS:-600}
started=$(date +%s)
sudo=""
[[ $(id -u) == 0 ]] || sudo=sudo
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q slurm-wlm munge
fi

d=$(mktemp -d /tmp/flexlink-slurm.XXXXXX)
chmod 755 "$d"
pids=()
stop() {
  for p in "${pids[@]}"; do
    $sudo kill "$p" 2>/dev/null || true
  done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do
      $sudo kill -0 "$p" 2>/dev/null || break
      sleep 0.1
    done
    $sudo kill -9 "$p" 2>/dev/null || true
  done
  # The job steps slurmd started end with their jobs; give the last one a moment.
  for _ in $(seq 100); do
    pgrep -f "slurmstepd.*" >/dev/null || break
    sleep 0.1
  done
  $sudo rm -rf "$d"
}
trap stop EXIT

# munge: its own key, socket and files, so a system munged (if any) is not touched.
mkdir -p "$d/munge"
$sudo chown root:root "$d/munge"
chmod 700 "$d/munge"
dd if=/dev/urandom of="$d/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$d/munge/munge.key"
$sudo munged --foreground --force --key-file="$d/munge/munge.key" --socket="$d/munge/munge.socket" \
  --pid-file="$d/munge/munged.pid" --log-file="$d/munge/munged.log" --seed-file="$d/munge/munged.seed" >"$d/munged.out" 2>&1 &
pids+=($!)

user=$(id -un)
cat > "$d/slurm.conf" <<CONF
ClusterName=flexlink-ci
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=$user
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName=ci-node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=ci Nodes=ci-node Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$d/state" "$d/spool"
export SLURM_CONF=$d/slurm.conf
for _ in $(seq 100); do [[ -S $d/munge/munge.socket ]] && break; sleep 0.1; done
$sudo env SLURM_CONF="$SLURM_CONF" slurmctld -D -i >"$d/slurmctld.out" 2>&1 &
pids+=($!)
$sudo env SLURM_CONF="$SLURM_CONF" slurmd -D -N ci-node >"$d/slurmd.out" 2>&1 &
pids+=($!)

wait_until() { # SECS WHAT COMMAND...
  local secs=$1 what=$2
  shift 2
  local t0=$SECONDS
  until "$@" >/dev/null 2>&1; do
    if ((SECONDS - t0 > secs)); then
      echo "slurm test: timed out after ${secs} s waiting for $what" >&2
      tail -n 30 "$d"/*.log "$d"/*.out >&2 || true
      exit 1
    fi
    sleep 0.5
  done
}
node_idle() { sinfo -h -N -o %t | grep -qx idle; }
wait_until 60 "the node to be idle" node_idle

# The sweep: 2 element counts x 3 damping gains on the lumped backend, 4 shards.
work=$d/work
mkdir -p "$work"
cat > "$work/base.toml" <<TOML
duration_secs = 1.0
seed = 5
[model]
beam = {}
elements = 2
damping_ratio = 0.01
[physics]
backend = "lumped"
[controller]
kind = "pid"
TOML
args=(--elements 1,4 --set controller.kd=0.2,0.4,0.6 --jobs 1)
cd "$work"
read -r array merge < <(FLEXLINK=$bin "$root/contrib/slurm/submit-sweep.sh" 4 "$work/out" "$work/base.toml" "${args[@]}")
echo "slurm test: array job $array, merge job $merge"
jobs_done() { [[ -z $(squeue -h -j "$array,$merge" 2>/dev/null) ]]; }
wait_until "$limit_secs" "jobs $array and $merge" jobs_done
if [[ ! -f $work/out/sweep.csv ]]; then
  echo "slurm test: no merged table; job logs:" >&2
  tail -n 20 "$work"/out/slurm-*.out >&2 || true
  exit 1
fi
for i in 0 1 2 3; do
  [[ -f $work/out/sweep.shard-$i-of-4.csv && -f $work/out/sweep.shard-$i-of-4.json ]] || {
    echo "slurm test: shard $i wrote no table" >&2
    exit 1
  }
done

# The same sweep unsharded, on this machine, and the two tables cell for cell.
"$bin" sweep "$work/base.toml" "${args[@]}" --out-dir "$work/full" >/dev/null 2>"$d/full.err" || {
  cat "$d/full.err" >&2
  exit 1
}
python3 - "$work/full/sweep.csv" "$work/out/sweep.csv" <<'PY'
import csv, sys
full, merged = (list(csv.reader(open(p))) for p in sys.argv[1:3])
if len(full) != len(merged):
    sys.exit(f"slurm test: {len(merged)} rows merged, {len(full)} unsharded")
for r, (a, b) in enumerate(zip(full, merged)):
    if len(a) != len(b):
        sys.exit(f"slurm test: row {r} has {len(b)} cells, unsharded {len(a)}")
    for c, (x, y) in enumerate(zip(a, b)):
        if x != y:
            sys.exit(f"slurm test: row {r} column {full[0][c]}: merged {y!r}, unsharded {x!r}")
print(f"slurm test: merged table equals the unsharded sweep, {len(full) - 1} rows x {len(full[0])} cells")
PY
# A shard with a failed point fails its array task, and afterok holds the merge back: no merged
# table, the merge job gone without running.
cat > "$work/failing.toml" <<TOML
duration_secs = 0.5
[model]
beam = {}
elements = 1
[physics]
backend = "lumped"
[actuator]
saturation_u = 1e7
dac_bits = 0
[controller]
kind = "pid"
TOML
read -r array2 merge2 < <(FLEXLINK=$bin "$root/contrib/slurm/submit-sweep.sh" 2 "$work/failing-out" "$work/failing.toml" \
  --set controller.kp=6,1e7 --jobs 1)
echo "slurm test: failing array job $array2, merge job $merge2"
jobs2_done() { [[ -z $(squeue -h -j "$array2,$merge2" 2>/dev/null) ]]; }
wait_until "$limit_secs" "jobs $array2 and $merge2" jobs2_done
[[ -f $work/failing-out/sweep.shard-1-of-2.csv ]] || {
  echo "slurm test: the failing shard wrote no table" >&2
  tail -n 20 "$work"/failing-out/slurm-*.out >&2 || true
  exit 1
}
if [[ -f $work/failing-out/sweep.csv ]]; then
  echo "slurm test: the merge ran although shard 1 failed" >&2
  exit 1
fi
if ls "$work"/failing-out/slurm-*-merge.out >/dev/null 2>&1; then
  echo "slurm test: the merge job started although shard 1 failed" >&2
  exit 1
fi
echo "slurm test: a failed shard held its merge back"
echo "slurm test: $(($(date +%s) - started)) s"
