#!/usr/bin/env bash
# One shard of a `wec sweep` per task of a Slurm job array: task i runs shard i+1 of N
# into OUT/shard-(i+1). Submit N tasks, then join them with `wec sweep merge`:
#
#   sbatch --array=0-$((N-1)) scripts/slurm/sweep.sbatch SWEEP.toml OUT N
#   wec sweep merge OUT/shard-* --out OUT/merged          # results.csv, as unsharded
#   wec sweep SWEEP.toml --out OUT/merged                 # optima.csv (every row is there)
#
# The environment may name the binary (WEC, default `wec` on the PATH) and the fit cache
# (WEC_CACHE_DIR, shared by the tasks if it is on a shared file system). Each task uses
# the CPUs Slurm gives it (--cpus-per-task) as its --jobs.
#SBATCH --job-name=wec-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=wec-sweep-%A_%a.out
set -euo pipefail

SWEEP=${1:?usage: sbatch --array=0-\$((N-1)) sweep.sbatch SWEEP.toml OUT N}
OUT=${2:?usage: sbatch --array=0-\$((N-1)) sweep.sbatch SWEEP.toml OUT N}
N=${3:-${SLURM_ARRAY_TASK_COUNT:?give N, the number of shards}}
WEC=${WEC:-wec}
: "${SLURM_ARRAY_TASK_ID:?run this as a Slurm job array (sbatch --array=0-$((N - 1)))}"

K=$((SLURM_ARRAY_TASK_ID + 1))
exec "$WEC" sweep "$SWEEP" --shard "$K/$N" --out "$OUT/shard-$K" --jobs "${SLURM_CPUS_PER_TASK:-1}"
