#!/usr/bin/env bash
# Wall and CPU time of `armbench judge` as a process, start to exit: the medians of N runs of each case
# (the native example PID noise-free and with noise, with the audit, with 20 noise seeds, and
# the example PID as WebAssembly). Figures, never a pass/fail: the machine may be shared, so
# the load average is printed with them and only ratios within one run compare.
#
# Usage: scripts/bench-process.sh [N] [ARMBENCH] [WASM]
#   N         runs per case (default 7)
#   ARMBENCH  the binary (default target/release/armbench; build it with
#             `cargo build --release -p armbench`)
#   WASM      the example PID as a module (default target/sample-controllers/sample_pid.wasm,
#             from scripts/build-sample-controllers.sh; the wasm cases are skipped without it)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
n="${1:-7}"
bin="${2:-$root/target/release/armbench}"
wasm="${3:-$root/target/sample-controllers/sample_pid.wasm}"
[ -x "$bin" ] || { echo "no $bin: cargo build --release -p armbench" >&2; exit 2; }

# One run of the command: "wall_us cpu_us" (wall from bash's clock, CPU = user + system from
# /usr/bin/time, or from bash's `times` where /usr/bin/time is missing).
one_run() {
    local start end cpu
    if [ -x /usr/bin/time ]; then
        start=$(date +%s%N)
        /usr/bin/time -f "%U %S" -o "$tmp" "$@" >/dev/null
        end=$(date +%s%N)
        cpu=$(awk '{ printf "%d", ($1 + $2) * 1e6 }' "$tmp")
    else
        start=$(date +%s%N)
        "$@" >/dev/null
        end=$(date +%s%N)
        cpu=0
    fi
    echo "$(( (end - start) / 1000 )) $cpu"
}

median_ms() {
    sort -n | awk '{ v[NR] = $1 } END { m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.0f", m / 1000 }'
}

case_figure() {
    local label="$1"
    shift
    "$@" >/dev/null # once unmeasured: the binary and the module in the page cache
    local walls=() cpus=() w c
    for _ in $(seq "$n"); do
        read -r w c < <(one_run "$@")
        walls+=("$w")
        cpus+=("$c")
    done
    local min max
    min=$(printf '%s\n' "${walls[@]}" | sort -n | head -n 1)
    max=$(printf '%s\n' "${walls[@]}" | sort -n | tail -n 1)
    printf '%-40s wall %6s ms (min %s, max %s), CPU %6s ms\n' "$label" \
        "$(printf '%s\n' "${walls[@]}" | median_ms)" "$((min / 1000))" "$((max / 1000))" \
        "$(printf '%s\n' "${cpus[@]}" | median_ms)"
}

tmp="$(mktemp)"
trap 'rm -f "$tmp"' EXIT
echo "armbench judge as a process, wall and CPU time (user + system), medians of $n; $(nproc) cores; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
case_figure "--builtin pid --no-noise" "$bin" judge --builtin pid --no-noise
case_figure "--builtin pid" "$bin" judge --builtin pid
case_figure "--builtin pid --audit" "$bin" judge --builtin pid --audit
case_figure "--builtin pid --seeds 20" "$bin" judge --builtin pid --seeds 20
if [ -f "$wasm" ]; then
    case_figure "$(basename "$wasm") --no-noise" "$bin" judge "$wasm" --no-noise
    case_figure "$(basename "$wasm")" "$bin" judge "$wasm"
    case_figure "$(basename "$wasm") --audit" "$bin" judge "$wasm" --audit
    case_figure "$(basename "$wasm") --seeds 20" "$bin" judge "$wasm" --seeds 20
else
    echo "(no $wasm: the wasm cases are skipped; scripts/build-sample-controllers.sh builds it)"
fi
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
