#!/usr/bin/env bash
# Join the shards of a neuroquad sweep array into the files one machine would have written.
# Submitted with --dependency=afterok:<array job id>, so it starts only when every task
# succeeded (see submit.sh). `neuroquad merge` refuses (exit 2) a missing, repeated, foreign
# or edited shard.
#SBATCH --job-name=nq-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${NQ_OUT:?set NQ_OUT to the folder the array wrote to}"
bin=${NQ_BIN:-neuroquad}
exec "$bin" merge "$NQ_OUT"/shard-* --out "$NQ_OUT/merged" ${NQ_MERGE_ARGS:-}
