#!/usr/bin/env bash
# The whole test suite, as CI runs it (.ci/run calls exactly this). Installs what the tests
# need on a fresh machine first: the wasm32 target (the end-to-end tests build the sample
# controllers with it themselves, into target/e2e-wasm) and Debian's Chromium (for the
# leaderboard's browser test, which this script makes required: without Chromium it fails
# instead of skipping as it does under a plain `cargo test` on a developer's machine).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

target=wasm32-unknown-unknown
if command -v rustup >/dev/null 2>&1; then
    rustup target list --installed | grep -qx "$target" || rustup target add "$target"
else
    echo "note: rustup not found; assuming the $target target is installed" >&2
fi
scripts/install-chromium.sh

# The browser test fails, rather than skips, without Chromium (CI=true, which CI sets, does too).
export ARMBENCH_REQUIRE_BROWSER=1
# The compilers of the C, Zig and AssemblyScript controller examples (controller-abi/README.md
# §9), from PyPI and npm into target/toolchains/; their test (tests/tests/it/language_examples.rs)
# builds and judges each example, and fails rather than skips without them.
scripts/install-language-toolchains.sh
export ARMBENCH_REQUIRE_TOOLCHAINS=1
# The sandbox's CPU-quota test (host/sandbox/tests/it/fuel_bounds.rs: the same verdict at the same
# sample at a quarter of a CPU) makes a cgroup, which needs root; CI has it, so the test must
# run rather than skip.
export ARMBENCH_REQUIRE_CPU_QUOTA=1

start=$SECONDS
cargo test --workspace --all-targets
# Doctests (the crate docs' runnable examples) are not part of --all-targets.
cargo test --workspace --doc
# The Python package: its wheel built beside this build, installed in a fresh venv, its tests
# against the CLI and the design gallery with short budgets.
ARMBENCH="$root/target/debug/armbench" ARMBENCH_GALLERY=1 scripts/test-python.sh
# Sharded batches (deploy/): on a real single-node Slurm (installs slurm-wlm and munge), and the
# Kubernetes manifests validated and their Indexed Job's commands run here; both compare the
# merged leaderboard with the unsharded one byte for byte (they build the release judge once).
# They use the judge and site builder the cargo tests just built (test profile, optimised) rather
# than compiling a release build of their own, which took five of CI's minutes.
export ARMBENCH="$root/target/debug/armbench" ARMBENCH_LEADERBOARD="$root/target/debug/armbench-leaderboard"
# The main job (the README's first command), end to end with the same binaries, into a folder
# of its own: every sample and gallery entry must come out valid.
main_job="$root/target/ci-main-job"
scripts/judge-samples.sh "$main_job" >/dev/null
python3 - "$main_job/leaderboard.json" <<'PY'
import json, sys
board = json.load(open(sys.argv[1]))
rows = board["entries"]
invalid = [r["id"] for r in rows if not r["valid"]]
assert len(rows) >= 8 and not invalid, f"main job: {len(rows)} entries, not valid: {invalid}"
print(f"main job: {len(rows)} entries, all valid")
PY
scripts/test-slurm.sh
scripts/test-kubernetes.sh
echo "scripts/test.sh: the whole suite passed in $((SECONDS - start)) s"
