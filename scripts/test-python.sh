#!/usr/bin/env bash
# The Python package's tests: a fresh venv with maturin, numpy and the test extras from PyPI, the
# wheel built by maturin and installed into it, then python/tests against the CLI ($ARMBENCH, or
# target/release/armbench, else target/debug/armbench) and, with ARMBENCH_GALLERY=1, the design
# gallery (examples/python) with its short budgets.
#
# The wheel is built with the dev profile, which is the tests' own (optimised) profile: it reuses
# what `cargo test --workspace` compiled instead of a release build of wasmtime of its own. A user's
# `pip install ./python` builds the same sources with the release profile.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

venv="$root/target/python-venv"
python3 -m venv --clear "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "maturin>=1.9,<2" numpy pytest scipy control pandas matplotlib cma
rm -rf target/wheels
"$venv/bin/maturin" build --quiet --profile dev --manifest-path python/Cargo.toml --out target/wheels \
    --interpreter "$venv/bin/python"
"$venv/bin/pip" install --quiet --force-reinstall --no-deps target/wheels/armbench-*.whl

tests=(python/tests)
if [ -n "${ARMBENCH_GALLERY:-}" ] && [ -d examples/python ]; then
    tests+=(examples/python)
fi
# Run from outside the source tree, so the installed wheel is imported, not python/armbench.
cd "$root/target"
set +e
MPLBACKEND=Agg "$venv/bin/python" -m pytest -q -p no:cacheprovider --rootdir "$root" "${tests[@]/#/$root/}"
status=$?
set -e
# pytest exits 5 when it collected no test: a failure here, never a pass.
if [ "$status" -eq 5 ]; then
    echo "scripts/test-python.sh: pytest collected no test" >&2
    exit 1
fi
exit "$status"
