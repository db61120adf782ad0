#!/usr/bin/env bash
# Submit a neuroquad sweep as a Slurm array of TASKS shards plus the merge job that waits for
# all of them: `examples/slurm/submit.sh TASKS OUT [SWEEP ARGS...]`. Prints the two job ids.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tasks=${1:?number of array tasks}
out=${2:?output folder reachable from every node}
shift 2
export NQ_OUT=$out
if [ $# -gt 0 ]; then export NQ_SWEEP_ARGS="$*"; fi
mkdir -p "$out"
array=$(sbatch --parsable --array=0-$((tasks - 1)) --output="$out/task-%a.log" \
  --export=ALL "$here/sweep.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --dependency=afterok:"$array" --output="$out/merge.log" \
  --export=ALL "$here/merge.sbatch")
echo "$array $merge"
