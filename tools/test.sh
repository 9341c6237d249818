#!/usr/bin/env bash
# Every test of kid3d: formatting, lints, the Rust tests (unit, integration, doctests)
# and, when the Python wheel's virtual environment is prepared (`.venv`, see .ci/run),
# the Python tests. Reference tests read ../shared; with KID3D_REQUIRE_SHARED=1 they fail
# when it is missing instead of skipping.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
(cd python && cargo fmt -- --check)
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
(cd python && cargo clippy --all-targets -- -D warnings)
echo "== the wheel without the command line"
bash tools/wheel_deps.sh
echo "== no import cycle between modules"
python3 tools/check_cycles.py
echo "== cargo test"
cargo test --workspace
echo "== cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
if [ -d python ] && [ -f python/pyproject.toml ]; then
  echo "== python tests"
  py="${KID3D_PYTHON:-.venv/bin/python}"
  if [ ! -x "$py" ]; then
    python3 -m venv .venv
    py=.venv/bin/python
  fi
  "$py" -m pip install --quiet --upgrade pip
  "$py" -m pip install --quiet maturin numpy pytest mypy matplotlib ezc3d pandas pyarrow "dask[distributed]"
  "$py" -m pip install --quiet ./python
  "$py" -m pytest -q python/tests
fi
