#!/usr/bin/env bash
# The main job end to end: build the sample controllers to WebAssembly, judge them as a batch
# of entries, write leaderboard.json and the static leaderboard site.
#
# Usage: scripts/judge-samples.sh [OUT_DIR]   (default: target/leaderboard)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-$root/target/leaderboard}"
modules="$root/target/sample-controllers"
entries="$root/target/sample-entries"

scripts/build-sample-controllers.sh "$modules"
cargo build --release -p armbench -p armbench-leaderboard
armbench="$root/target/release/armbench"

# One entry folder per sample controller: the module next to its manifest.
rm -rf "$entries"
make_entry() { # id name file
    mkdir -p "$entries/$1"
    cp "$modules/$3" "$entries/$1/"
    cat > "$entries/$1/entry.json" <<JSON
{
  "name": "$2",
  "team": "armbench samples",
  "r1": "$3",
  "r2": "$3",
  "source_url": "https://example.invalid/armbench/sample-controllers"
}
JSON
}
make_entry pid-rust "Example PID (Rust, armbench SDK)" sample_pid.wasm
make_entry pid-wat "Example PID (hand-written WAT)" pid.wat
make_entry filtered-pid "Filtered PID (Rust, armbench SDK)" sample_filtered_pid.wasm

echo "== the Rust sample PID, judged alone =="
"$armbench" judge "$modules/sample_pid.wasm" || true

echo "== batch of the sample entries =="
"$armbench" batch "$entries" --out "$out"
"$root/target/release/armbench-leaderboard" "$out"
echo "leaderboard JSON: $out/leaderboard.json"
