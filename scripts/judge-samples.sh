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
# The judge and the site builder: $ARMBENCH and $ARMBENCH_LEADERBOARD when both are given (the
# test suite runs this job with the binaries it has just built), else release builds.
if [ -n "${ARMBENCH:-}" ] && [ -n "${ARMBENCH_LEADERBOARD:-}" ]; then
    armbench="$ARMBENCH"
    leaderboard="$ARMBENCH_LEADERBOARD"
else
    cargo build --release -p armbench -p armbench-leaderboard
    # Cargo's own target directory (it honours CARGO_TARGET_DIR), as build-sample-controllers.sh finds it.
    target_dir="$(cargo metadata --no-deps --format-version 1 |
        sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
    [ -n "$target_dir" ] || { echo "error: could not find cargo's target directory" >&2; exit 1; }
    armbench="$target_dir/release/armbench"
    leaderboard="$target_dir/release/armbench-leaderboard"
fi

# One entry folder per sample controller: the module next to its manifest.
rm -rf "$entries"
write_manifest() { # id name file team source_url
    cat > "$entries/$1/entry.json" <<JSON
{
  "name": "$2",
  "team": "$4",
  "r1": "$3",
  "r2": "$3",
  "source_url": "$5"
}
JSON
}
make_entry() { # id name file
    mkdir -p "$entries/$1"
    cp "$modules/$3" "$entries/$1/"
    write_manifest "$1" "$2" "$3" "armbench samples" "https://example.invalid/armbench/sample-controllers"
}
make_entry pid-rust "Example PID (Rust, armbench SDK)" sample_pid.wasm
make_entry pid-wat "Example PID (hand-written WAT)" pid.wat
make_entry filtered-pid "Filtered PID (Rust, armbench SDK)" sample_filtered_pid.wasm

# The Python design gallery's committed documents as reference rows, each built to the module
# the judge itself builds from a document (so the row's figures are the gallery README's).
# A search's interrupted checkpoint (*.partial.json) is not a design.
gallery_name() { # document stem
    case "$1" in
        pid_notch) echo "Gallery: loop-shaped PID with notch (Python)" ;;
        lqg) echo "Gallery: LQG (Python)" ;;
        tuned) echo "Gallery: LQG tuned by CMA-ES (Python)" ;;
        best) echo "Gallery: modal CMA-ES, 9.5 Nm clip (Python)" ;;
        windup) echo "Gallery: anti-windup, 8.25 Nm clip (Python)" ;;
        *) echo "Gallery: $1 (Python)" ;;
    esac
}
for doc in "$root"/examples/python/*.json; do
    stem="$(basename "$doc" .json)"
    case "$stem" in *.partial) continue ;; esac
    id="gallery-${stem//_/-}"
    mkdir -p "$entries/$id"
    "$armbench" build-controller "$doc" -o "$entries/$id/$stem.wasm"
    write_manifest "$id" "$(gallery_name "$stem")" "$stem.wasm" "armbench gallery" \
        "https://example.invalid/armbench/examples/python"
done

echo "== the Rust sample PID, judged alone =="
"$armbench" judge "$modules/sample_pid.wasm" || true

echo "== batch of the sample entries =="
"$armbench" batch "$entries" --out "$out"
"$leaderboard" "$out"
echo "leaderboard JSON: $out/leaderboard.json"
