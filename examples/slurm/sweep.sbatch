#!/usr/bin/env bash
# One task of a neuroquad sweep as a Slurm job array: `--shard auto` reads this task's shard
# from SLURM_ARRAY_TASK_ID / _MIN / _COUNT (the array need not start at 0). Submit with
#   sbatch --array=0-3 --export=ALL,NQ_OUT=/shared/sweep examples/slurm/sweep.sbatch
# then the merge with --dependency=afterok:<array job id> (see submit.sh).
# A task that failed (a node lost) is resubmitted on its own, `sbatch --array=1 ... sweep.sbatch`:
# it stays the shard its folder records (the journal of an interrupted task, the shard.json of
# a finished one); if it never wrote anything, add NEUROQUAD_SHARD_COUNT=<tasks of the array>
# to --export (task ids are then the shard indices, as submit.sh numbers them).
#SBATCH --job-name=nq-sweep
#SBATCH --cpus-per-task=1
#SBATCH --requeue
set -euo pipefail
: "${NQ_OUT:?set NQ_OUT to a folder every node can reach}"
bin=${NQ_BIN:-neuroquad}
# The sweep: the same arguments for every task (word-split on purpose).
args=${NQ_SWEEP_ARGS:-"circle_wind --runs 200 --vary plant.cd=0.01..0.1 --vary wind.mean_speed_m_s=0..5"}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# --resume: a requeued task (node failure, preemption) continues from its journal.
# shellcheck disable=SC2086
exec "$bin" sweep $args --shard auto --resume --no-figures \
  --out "$NQ_OUT/shard-${SLURM_ARRAY_TASK_ID}"
