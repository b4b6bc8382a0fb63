#!/bin/bash
# One shard of an armbench batch per task of a Slurm job array.
#
#   sbatch --array=0-$((N-1)) judge-array.sbatch ENTRIES OUT N [armbench batch options...]
#
# Task K judges shard K/N of the entries folder ENTRIES into OUT/shards/K (results, traces and
# shard.json; no leaderboard). Every task must get the same ENTRIES, OUT, N and options; the
# merge job (merge.sbatch) joins the shards. A failed or killed task is resumed by submitting
# it again (`sbatch --array=K judge-array.sbatch ...` with the same arguments): what it had
# judged is reused. submit.sh submits the array and the merge together.
#
# The judge: $ARMBENCH if set, else `armbench` on PATH. ENTRIES and OUT must be on a file
# system every node sees under the same path.
#SBATCH --job-name=armbench-judge
#SBATCH --cpus-per-task=2
#SBATCH --output=armbench-judge-%A_%a.log
set -euo pipefail

if [ "$#" -lt 3 ]; then
    echo "usage: sbatch --array=0-(N-1) judge-array.sbatch ENTRIES OUT N [armbench batch options...]" >&2
    exit 2
fi
entries="$1" out="$2" shards="$3"
shift 3
: "${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=0-$((shards - 1))}"
k="$SLURM_ARRAY_TASK_ID"
armbench="${ARMBENCH:-armbench}"
# The allocation's CPUs, not the node's: entries judged at once and the runs' thread pool.
cpus="${SLURM_CPUS_PER_TASK:-1}"
export RAYON_NUM_THREADS="$cpus"

echo "armbench shard $k/$shards: job ${SLURM_ARRAY_JOB_ID:-?} task $k on $(hostname), $cpus CPUs, $(date -u +%FT%TZ)"
mkdir -p "$out/shards"
exec "$armbench" batch "$entries" --out "$out/shards/$k" --shard "$k/$shards" --jobs "$cpus" "$@"
