#!/usr/bin/env bash
# Runs every test of osmc from a fresh clone: sets up what is needed (scripts/setup.sh),
# then ruff on the Python code, the formatting check, clippy and rustdoc with warnings denied,
# the Rust tests (cargo test) and the Python suites (pytest: bindings against NumPy references
# and Pinocchio, stubs, the trainer, end-to-end).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Lint every Python file (ruff.toml: pyflakes, pycodestyle, sorted imports); seconds.
echo "== ruff ==" >&2
.venv/bin/ruff check .
echo "== cargo fmt --check ==" >&2
cargo fmt --all --check
# Warnings are errors (missing docs included, #![warn(missing_docs)] on the library crates).
echo "== cargo clippy ==" >&2
PYO3_PYTHON="$(pwd)/.venv/bin/python" cargo clippy --workspace --all-targets -- -D warnings
# Doc comments too: broken intra-doc links and malformed docs fail (own crates only, no deps' docs).
echo "== cargo doc ==" >&2
PYO3_PYTHON="$(pwd)/.venv/bin/python" RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
echo "== cargo test ==" >&2
cargo test --workspace --exclude osmc-py
export OSMC_WHEEL=$(cat .venv/.osmc-wheel)
# One pytest run per suite: each suite has its own conftest.py helpers.
for d in crates/osmc-py/tests trainer/tests tests; do
  if compgen -G "$d/test_*.py" >/dev/null; then
    echo "== pytest $d ==" >&2
    .venv/bin/python -m pytest -q "$d"
  fi
done
