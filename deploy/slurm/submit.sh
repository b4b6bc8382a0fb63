#!/usr/bin/env bash
# Submits a sharded armbench batch to Slurm: a job array of N shards, then the merge, which
# starts only when every shard has succeeded (--dependency=afterok).
#
#   deploy/slurm/submit.sh [--shards N] [--sbatch "OPTIONS"] ENTRIES OUT [-- armbench batch options...]
#
#   --shards N      shards, one array task each (default 4)
#   --sbatch "..."  extra sbatch options for both jobs (partition, account, time), word-split
#
# Prints the two job ids. Run it again with the same arguments after a failure: the shards
# reuse every result they had written, so only what is missing is judged, and the merge runs
# once all shards have finished. (When a shard fails, the pending merge is cancelled: it was
# submitted with --kill-on-invalid-dep=yes.)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
shards=4
sbatch_extra=""
while [ "$#" -gt 0 ]; do
    case "$1" in
        --shards) shards="$2"; shift 2 ;;
        --sbatch) sbatch_extra="$2"; shift 2 ;;
        --) break ;;
        -*) echo "submit.sh: unknown option $1" >&2; exit 2 ;;
        *) break ;;
    esac
done
if [ "$#" -lt 2 ]; then
    echo "usage: submit.sh [--shards N] [--sbatch \"OPTIONS\"] ENTRIES OUT [-- armbench batch options...]" >&2
    exit 2
fi
entries="$1" out="$2"
shift 2
[ "${1:-}" = "--" ] && shift
case "$shards" in
    '' | *[!0-9]* | 0) echo "submit.sh: --shards must be a positive number, not '$shards'" >&2; exit 2 ;;
esac
# Absolute paths: the jobs run in another working directory on other nodes.
entries="$(cd "$entries" && pwd)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
# shellcheck disable=SC2086 # $sbatch_extra is a list of options
array=$(sbatch --parsable $sbatch_extra --array="0-$((shards - 1))" --output="$out/armbench-judge-%A_%a.log" \
    "$here/judge-array.sbatch" "$entries" "$out" "$shards" "$@")
array="${array%%;*}"
# The merge reads the entries folder again, and checks the shards' signatures with their key.
merge_options=()
batch_options=("$@")
for ((i = 0; i < ${#batch_options[@]}; i++)); do
    case "${batch_options[i]}" in
        --shard-key) merge_options+=(--shard-key "${batch_options[i + 1]:-}") ;;
        --shard-key=*) merge_options+=("${batch_options[i]}") ;;
    esac
done
# shellcheck disable=SC2086
merge=$(sbatch --parsable $sbatch_extra --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --output="$out/armbench-merge-%j.log" "$here/merge.sbatch" "$out" "$shards" "$entries" \
    ${merge_options[@]+"${merge_options[@]}"})
merge="${merge%%;*}"
echo "submitted: judge array $array ($shards shards), merge $merge; logs in $out"
echo "$array $merge" > "$out/slurm-jobs.txt"
