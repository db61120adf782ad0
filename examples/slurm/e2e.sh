#!/usr/bin/env bash
# End to end on a real single-node Slurm: install Debian's slurm-wlm and munge if missing,
# start munged (if it is not running), slurmctld and slurmd on this machine, submit a 4-task
# array sweep of a circle flown for two laps (so the merge checks the per-lap columns) and its
# merge (--dependency=afterok), check the merged sweep.csv and sweep.json equal the one-machine
# sweep byte for byte, then resubmit task 1 on its own (`sbatch --array=1`, as after a node
# failure) and check it stays shard 1/4 and the merge gives the same bytes again. Idempotent; the daemons it started are
# stopped and its scratch removed on exit. Needs root (it installs packages and runs the
# daemons as root). Usage: examples/slurm/e2e.sh [PATH/TO/neuroquad]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
t0=$(date +%s)
say() { echo "[slurm-e2e $(($(date +%s) - t0))s] $*"; }

bin=${1:-}
if [ -z "$bin" ]; then
  (cd "$root" && cargo build -q -p neuroquad)
  bin=$root/target/debug/neuroquad
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

if ! command -v sbatch >/dev/null || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/nq-slurm.XXXXXX)
started_munge=0
cleanup() {
  local rc=$?
  if [ -n "${SLURM_CONF:-}" ]; then scancel --quiet -u root 2>/dev/null || true; fi
  for p in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    if [ -s "$p" ]; then kill "$(cat "$p")" 2>/dev/null || true; fi
  done
  if [ "$started_munge" = 1 ] && [ -s /run/munge/munged.pid ]; then
    kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
  fi
  sleep 1
  if [ $rc -ne 0 ]; then
    echo "--- slurmctld.log"; tail -20 "$work/slurmctld.log" 2>/dev/null || true
    echo "--- slurmd.log"; tail -20 "$work/slurmd.log" 2>/dev/null || true
    for f in "$work"/out/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done
  fi
  rm -rf "$work"
  exit $rc
}
trap cleanup EXIT

if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  say "starting munged"
  [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
  mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
  munged --force
  started_munge=1
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi

host=$(hostname -s)
mkdir -p "$work/state" "$work/spool" "$work/out"
# No cgroup.conf: Slurm 22.05 has no way to disable the cgroup plugin in it, and its presence
# breaks slurmd in a container; linuxproc tracking and task/none need none.
cat > "$work/slurm.conf" <<CONF
ClusterName=nq
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=6917
SlurmdPort=6918
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
say "starting slurmctld and slurmd"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 120); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^idle' && break
  sleep 0.5
done
sinfo -h -o "%P %T %D" | sed 's/^/  sinfo: /'

sweep_args="circle_wind --set duration_s=12 --set settle_s=5 --set trajectory.path.period_s=3 --set trajectory.path.radius_m=0.5 --runs 16 --vary plant.cd=0.01..0.1 --vary wind.mean_speed_m_s=0..4 --controller neural-smc --controller se3"
export NQ_BIN=$bin NQ_SWEEP_ARGS=$sweep_args NQ_MERGE_ARGS=--no-figures
read -r array merge < <("$here/submit.sh" 4 "$work/out" $sweep_args)
say "submitted array job $array (4 tasks) and merge job $merge (afterok)"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] || { say "jobs did not finish"; exit 1; }
[ -f "$work/out/merged/sweep.csv" ] || { say "the merge job wrote nothing"; exit 1; }
say "array and merge finished; flying the same sweep on one machine"
# shellcheck disable=SC2086
"$bin" sweep $sweep_args --no-figures --out "$work/one" >/dev/null 2>&1
ok=1
for f in sweep.csv sweep.json; do
  if cmp -s "$work/one/$f" "$work/out/merged/$f"; then
    say "$f: byte-identical ($(wc -c < "$work/one/$f") bytes, sha256 $(sha256sum < "$work/one/$f" | cut -c1-16))"
  else
    say "$f: DIFFERS"; ok=0
  fi
done
[ $ok = 1 ] || exit 1
head -1 "$work/out/merged/sweep.csv" | grep -q 'lap_rmse_m\[1\]' || { say "the merged sweep has no lap columns"; exit 1; }

say "resubmitting task 1 on its own (sbatch --array=1)"
export NQ_OUT=$work/out
again=$(sbatch --parsable --array=1 --output="$work/out/task-1-again.log" --export=ALL "$here/sweep.sbatch")
again=${again%%;*}
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$again" 2>/dev/null)" ] && break
  sleep 0.5
done
grep -q '"shard": 1,' "$work/out/shard-1/shard.json" && grep -q '"shards": 4,' "$work/out/shard-1/shard.json" \
  || { say "the resubmitted task is not shard 1/4"; cat "$work/out/task-1-again.log"; exit 1; }
"$bin" merge "$work/out"/shard-* --out "$work/out/merged" --no-figures >/dev/null 2>&1
for f in sweep.csv sweep.json; do
  cmp -s "$work/one/$f" "$work/out/merged/$f" || { say "$f: DIFFERS after the resubmission"; exit 1; }
done
say "task 1 resubmitted alone stayed shard 1/4; the merge again equals the one-machine sweep"
say "OK: 4-task Slurm array + merge equals the one-machine sweep, in $(($(date +%s) - t0)) s"
