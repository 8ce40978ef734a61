#!/usr/bin/env bash
# The Slurm job array of scripts/slurm/sweep.sbatch, run for real on a one-node Slurm
# cluster on this machine: installs slurm-wlm and munge from Debian when missing (needs
# root and apt-get), starts munged, slurmctld and slurmd with a generated slurm.conf
# (every path under a temporary folder), submits a 12-run sweep as 3 shards, waits,
# merges them and compares the merged results.csv with the sweep run unsharded (cmp),
# then stops the daemons (also on failure). scripts/test runs it when WEC_SLURM_TEST=1.
set -euo pipefail
cd "$(dirname "$0")/../.."
REPO=$(pwd)

if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "scripts/slurm/test.sh: needs root and apt-get (it installs and starts Slurm)" >&2
  exit 1
fi
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    slurm-wlm munge >/dev/null
fi

cargo build --release -p wec --quiet
WEC="$REPO/target/release/wec"

TMP=$(mktemp -d /tmp/wec-slurm.XXXXXX)
HOST=$(hostname)
export SLURM_CONF="$TMP/slurm.conf"
export WEC_CACHE_DIR="$TMP/cache"

pids=()
stop() {
  local status=$?
  # The daemons run in the foreground as this script's children: stopped and waited
  # for, newest first, before their folder goes.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill "${pids[i]}" 2>/dev/null || true
    wait "${pids[i]}" 2>/dev/null || true
  done
  if [ "$status" != 0 ]; then
    echo "scripts/slurm/test.sh: FAILED; logs:" >&2
    tail -n 20 "$TMP"/*.log "$TMP"/slurm-*.out 2>/dev/null >&2 || true
  fi
  rm -rf "$TMP"
  exit "$status"
}
trap stop EXIT

# munge: a private key, socket, pid and log (no system-wide state).
mkdir -p "$TMP/munge"
dd if=/dev/urandom of="$TMP/munge/munge.key" bs=1024 count=1 status=none
chown -R munge:munge "$TMP/munge" 2>/dev/null || true
chmod 700 "$TMP/munge"
chmod 400 "$TMP/munge/munge.key"
munged --foreground --force --key-file="$TMP/munge/munge.key" \
  --socket="$TMP/munge/munge.socket" --pid-file="$TMP/munge/munged.pid" \
  --log-file="$TMP/munge.log" --seed-file="$TMP/munge/munge.seed" 2>/dev/null &
pids+=($!)
for _ in $(seq 1 100); do
  [ -S "$TMP/munge/munge.socket" ] && break
  sleep 0.1
done
munge --socket="$TMP/munge/munge.socket" -n | unmunge --socket="$TMP/munge/munge.socket" \
  | grep -q "STATUS: *Success"

mkdir -p "$TMP/state" "$TMP/spool"
cat >"$SLURM_CONF" <<CONF
ClusterName=wectest
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${WEC_SLURM_CTLD_PORT:-6817}
SlurmdPort=${WEC_SLURM_D_PORT:-6818}
AuthType=auth/munge
AuthInfo=socket=$TMP/munge/munge.socket
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$HOST CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -f "$SLURM_CONF" 2>>"$TMP/slurmctld.err.log" &
pids+=($!)
slurmd -D -f "$SLURM_CONF" 2>>"$TMP/slurmd.err.log" &
pids+=($!)
for _ in $(seq 1 120); do
  if sinfo -h -o %t 2>/dev/null | grep -q idle; then break; fi
  sleep 0.5
done
sinfo -h -o %t | grep -q idle

# A 12-run sweep in 3 shards.
cat >"$TMP/sweep.toml" <<'SWEEP'
format = 1
scenario = "builtin:scenarios/thesis/ch3-case2.toml"
[set]
"simulation.duration_s" = 20.0
"simulation.window_s" = 8.0
[axes]
"buoy.mass_kg" = [78.0, 178.0]
"wave.period_s" = [2.0, 3.0]
"pto.load_coefficient" = [0.1, 0.2, 0.4]
SWEEP
job=$(sbatch --parsable --array=0-2 --chdir="$TMP" --output="$TMP/slurm-%A_%a.out" \
  --export=ALL,WEC="$WEC" "$REPO/scripts/slurm/sweep.sbatch" "$TMP/sweep.toml" "$TMP/shards" 3)
for _ in $(seq 1 600); do
  if [ -z "$(squeue -h -j "$job" 2>/dev/null)" ]; then break; fi
  sleep 0.5
done
[ -z "$(squeue -h -j "$job")" ]
for k in 1 2 3; do
  grep -q "shard $k/3" "$TMP"/slurm-"${job}"_$((k - 1)).out
done

"$WEC" sweep merge "$TMP"/shards/shard-1 "$TMP"/shards/shard-2 "$TMP"/shards/shard-3 \
  --out "$TMP/merged" >/dev/null
"$WEC" sweep "$TMP/sweep.toml" --out "$TMP/whole" >/dev/null 2>&1
cmp "$TMP/merged/results.csv" "$TMP/whole/results.csv"
echo "scripts/slurm/test.sh: 3 Slurm array tasks merged into results.csv identical to the unsharded sweep"
