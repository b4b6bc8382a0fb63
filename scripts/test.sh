#!/usr/bin/env bash
# The whole test suite, as CI runs it (.ci/run calls exactly this). Installs what the tests
# need on a fresh machine first: the wasm32 target (for the sample controllers) and Debian's
# Chromium (for the leaderboard's browser test).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

scripts/build-sample-controllers.sh "$root/target/sample-controllers"
scripts/install-chromium.sh
cargo test --workspace --all-targets
# Doctests (the crate docs' runnable examples) are not part of --all-targets.
cargo test --workspace --doc
