#!/usr/bin/env bash
# Entries per second of one shard of a sharded batch and of the merge, on a generated batch of
# the example PID in WAT with other gains (scripts/shard-test-lib.sh): every shard is run one
# after the other on this machine with all its CPUs (as one node of a cluster would run its
# shard), then the merge; the figures are the judge's own summary lines.
#
#   scripts/bench-shards.sh [ENTRIES=40] [SHARDS=4] [armbench batch options...]
#
# Default options: the competition's (noise on, traces kept). Work folder target/bench-shards.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=scripts/shard-test-lib.sh
source "$root/scripts/shard-test-lib.sh"
count="${1:-40}"
shards="${2:-4}"
shift $(($# < 2 ? $# : 2))
work="$root/target/bench-shards"
shards_build_judge
rm -rf "$work"
shards_make_entries "$work/entries" "$count"
echo "bench-shards: $count entries in $shards shards, $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg), options: ${*:-(competition defaults)}"
dirs=()
for ((k = 0; k < shards; k++)); do
    dirs+=("$work/shards/$k")
    line="$("$armbench" batch "$work/entries" --out "$work/shards/$k" --shard "$k/$shards" "$@" 2>/dev/null)"
    # "batch shard 0/4: 11 of 40 entries, 11 judged, 0 reused, in 2.3 s (4.78 entries/s judged); ..."
    echo "bench-shards: ${line%%; *}"
done
line="$("$armbench" merge "${dirs[@]}" --out "$work/merged" 2>/dev/null)"
echo "bench-shards: ${line%%; *}"
line="$("$armbench" merge "${dirs[@]}" --out "$work/merged" 2>/dev/null)"
echo "bench-shards: again, nothing new to place: ${line%%; *}"
