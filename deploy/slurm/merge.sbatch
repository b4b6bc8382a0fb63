#!/bin/bash
# The merge of a sharded armbench batch: OUT/shards/0 .. OUT/shards/N-1 into OUT (results/,
# traces/, leaderboard.json) and, when armbench-leaderboard is there, the site OUT/site.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch OUT N [ENTRIES [armbench merge options...]]
#
# With ENTRIES the merge reads the entries folder again (`--entries`) and refuses an entry
# added or changed since the shards read it; options such as `--shard-key FILE` follow it.
# armbench merge refuses (exit code 4, one line naming the shard or entry) when a shard is
# missing or unfinished, an entry is missing or judged twice, a file is not the one its shard
# recorded, or the shards differ in scoring revision, options, scenario or entries; nothing is
# written then.
#
# The judge: $ARMBENCH if set, else `armbench` on PATH; the site builder: $ARMBENCH_LEADERBOARD,
# else armbench-leaderboard beside the judge or on PATH (skipped when there is none).
#SBATCH --job-name=armbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=armbench-merge-%j.log
set -euo pipefail

if [ "$#" -lt 2 ]; then
    echo "usage: sbatch merge.sbatch OUT N [ENTRIES [armbench merge options...]]" >&2
    exit 2
fi
out="$1" shards="$2"
shift 2
options=()
if [ "$#" -gt 0 ]; then
    options=(--entries "$1")
    shift
    options+=("$@")
fi
armbench="${ARMBENCH:-armbench}"

dirs=()
for ((k = 0; k < shards; k++)); do
    dirs+=("$out/shards/$k")
done
echo "armbench merge: $shards shards into $out, job ${SLURM_JOB_ID:-?} on $(hostname), $(date -u +%FT%TZ)"
"$armbench" merge "${dirs[@]}" --out "$out" ${options[@]+"${options[@]}"}

site="${ARMBENCH_LEADERBOARD:-}"
if [ -z "$site" ]; then
    beside="$(dirname "$(command -v "$armbench" || echo "$armbench")")/armbench-leaderboard"
    if [ -x "$beside" ]; then
        site="$beside"
    elif command -v armbench-leaderboard >/dev/null 2>&1; then
        site=armbench-leaderboard
    fi
fi
if [ -n "$site" ]; then
    "$site" "$out"
else
    echo "armbench merge: no armbench-leaderboard found; build the site with \`armbench-leaderboard $out\`"
fi
