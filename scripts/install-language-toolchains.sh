#!/usr/bin/env bash
# Installs the compilers that build the controller examples of controller-abi/README.md §9
# (C, Zig, AssemblyScript) for tests/tests/it/language_examples.rs, into target/toolchains/:
#   - PyPI's `ziglang` (the Zig toolchain in a wheel; `python3 -m ziglang cc` is its clang)
#     in a venv, target/toolchains/venv;
#   - npm's `assemblyscript` (the `asc` compiler) in target/toolchains/node_modules.
# Pinned versions, so CI builds with what the README was checked against. Idempotent: when
# both are there at those versions it only prints them (well under a second). Exits non-zero
# with a one-line reason when python3/npm are missing or a registry refuses.
#
# Usage: scripts/install-language-toolchains.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="$root/target/toolchains"
zig_version=0.17.1
asc_version=0.28.20

fail() { echo "error: install-language-toolchains: $*" >&2; exit 1; }
# npm's first telling error line ("404 Not Found - GET ...", "FetchError: ..."), or its last.
npm_reason() {
    grep -E '^npm (error|ERR!) ' "$1" | sed -E 's/^npm (error|ERR!) //' |
        grep -v -E '^(code|syscall|errno|A complete log|  )' | head -n1 | grep . || tail -n1 "$1"
}
mkdir -p "$dir"
start=$SECONDS

# Zig (and its clang) from PyPI.
venv="$dir/venv"
installed_zig="$("$venv/bin/python3" -m ziglang version 2>/dev/null || true)"
if [ "$installed_zig" = "$zig_version" ]; then
    echo "ziglang $zig_version: already in $venv"
else
    command -v python3 >/dev/null 2>&1 || fail "python3 is missing, so ziglang cannot be installed"
    if [ ! -x "$venv/bin/python3" ]; then
        python3 -m venv "$venv" >/dev/null 2>&1 ||
            fail "python3 -m venv $venv failed (is the venv module installed?)"
    fi
    echo "installing ziglang $zig_version with pip into $venv..."
    log="$dir/pip.log"
    "$venv/bin/python3" -m pip install --disable-pip-version-check -q "ziglang==$zig_version" \
        >"$log" 2>&1 ||
        fail "pip could not install ziglang==$zig_version: $(grep -m1 -E 'ERROR|error' "$log" || tail -n1 "$log")"
    echo "ziglang $("$venv/bin/python3" -m ziglang version): installed"
fi

# AssemblyScript from npm.
asc_pkg="$dir/node_modules/assemblyscript/package.json"
installed_asc="$(node -p "require('$asc_pkg').version" 2>/dev/null || true)"
if [ "$installed_asc" = "$asc_version" ]; then
    echo "assemblyscript $asc_version: already in $dir/node_modules"
else
    command -v npm >/dev/null 2>&1 || fail "npm is missing, so assemblyscript cannot be installed"
    echo "installing assemblyscript $asc_version with npm into $dir/node_modules..."
    log="$dir/npm.log"
    # A package.json of its own, so npm installs here and not into an enclosing project.
    [ -f "$dir/package.json" ] ||
        echo '{"name":"armbench-toolchains","private":true}' >"$dir/package.json"
    (cd "$dir" && npm install --no-audit --no-fund --save-exact "assemblyscript@$asc_version") \
        >"$log" 2>&1 ||
        fail "npm could not install assemblyscript@$asc_version: $(npm_reason "$log")"
    echo "assemblyscript $(node -p "require('$asc_pkg').version"): installed"
fi
echo "install-language-toolchains: done in $((SECONDS - start)) s"
