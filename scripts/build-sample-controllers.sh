#!/usr/bin/env bash
# Builds the Rust sample controllers (sample-controllers/*) for wasm32-unknown-unknown in
# release mode and copies the modules, plus the hand-written WebAssembly text samples
# (sample-controllers/*/*.wat), into one folder, ready for the judge.
#
# Usage: scripts/build-sample-controllers.sh [OUTPUT_DIR]   (default: target/sample-controllers)
#
# Each .wasm written is checked (with python3, if present) to have no import section and the
# ABI's required exports, since the judge rejects a module that imports anything.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/target/sample-controllers}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cd "$root"

target=wasm32-unknown-unknown
if command -v rustup >/dev/null 2>&1; then
    rustup target list --installed | grep -q "$target" || rustup target add "$target"
else
    echo "note: rustup not found; assuming the $target target is installed" >&2
fi

# The Rust samples: every sample-controllers/*/Cargo.toml whose crate builds a cdylib.
packages=()
for manifest in sample-controllers/*/Cargo.toml; do
    [ -f "$manifest" ] || continue
    grep -q cdylib "$manifest" || continue
    name="$(sed -n 's/^name *= *"\([^"]*\)".*/\1/p' "$manifest" | head -n 1)"
    [ -n "$name" ] && packages+=("$name")
done

target_dir="$(cargo metadata --no-deps --format-version 1 |
    sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
[ -n "$target_dir" ] || { echo "error: could not find cargo's target directory" >&2; exit 1; }

written=()
if [ "${#packages[@]}" -gt 0 ]; then
    args=()
    for p in "${packages[@]}"; do args+=(-p "$p"); done
    cargo build --release --target "$target" "${args[@]}"
    for p in "${packages[@]}"; do
        artifact="$target_dir/$target/release/${p//-/_}.wasm"
        [ -f "$artifact" ] || { echo "error: $p built no $artifact" >&2; exit 1; }
        cp "$artifact" "$out/"
        written+=("$out/$(basename "$artifact")")
    done
fi

for wat in sample-controllers/*/*.wat; do
    [ -f "$wat" ] || continue
    cp "$wat" "$out/"
    written+=("$out/$(basename "$wat")")
done

check_wasm() {
    python3 - "$@" <<'PY'
import sys

def leb(data, i):
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i

def name(data, i):
    n, i = leb(data, i)
    return data[i:i + n].decode("utf-8"), i + n

failed = False
for path in sys.argv[1:]:
    data = open(path, "rb").read()
    if data[:8] != b"\0asm\x01\0\0\0":
        print(f"  {path}: not a WebAssembly 1.0 binary")
        failed = True
        continue
    i, imports, exports = 8, None, {}
    while i < len(data):
        section, size_start = data[i], i + 1
        size, body = leb(data, size_start)
        if section == 2:
            imports, _ = leb(data, body)
        elif section == 7:
            count, j = leb(data, body)
            for _ in range(count):
                export, j = name(data, j)
                kind = data[j]
                _, j = leb(data, j + 1)
                exports[export] = kind
        i = body + size
    problems = []
    if imports:
        problems.append(f"{imports} import(s): the judge rejects it")
    for required in ("armbench_abi_version", "step"):
        if exports.get(required) != 0:
            problems.append(f"no function export {required!r}")
    if problems:
        failed = True
        print(f"  {path}: " + "; ".join(problems))
    else:
        funcs = sorted(e for e, k in exports.items() if k == 0)
        print(f"  {path}: no imports; exports {', '.join(funcs)}")
sys.exit(1 if failed else 0)
PY
}

echo "wrote to $out:"
for f in "${written[@]}"; do
    printf '  %s (%s bytes)\n' "$f" "$(wc -c <"$f" | tr -d ' ')"
done
wasm_files=()
for f in "${written[@]}"; do
    case "$f" in *.wasm) wasm_files+=("$f") ;; esac
done
if [ "${#wasm_files[@]}" -gt 0 ]; then
    if command -v python3 >/dev/null 2>&1; then
        echo "checked:"
        check_wasm "${wasm_files[@]}"
    else
        echo "note: python3 not found; skipped the no-imports check" >&2
    fi
fi
