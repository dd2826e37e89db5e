#!/usr/bin/env bash
# Runs every test of osmc from a fresh clone: sets up what is needed (scripts/setup.sh), then ruff
# on the Python code, the formatting check, clippy and rustdoc with warnings denied, the Rust tests
# (cargo test) and the Python suites (pytest: bindings against NumPy references and Pinocchio,
# stubs, the trainer, end-to-end).
#
# Two things keep a fresh clone's run short on a small machine: the Python dependencies (torch is
# several GB) download while the Rust code compiles, and the wheel the Python suites test is built
# with cargo's `dev` profile (Cargo.toml: optimised, debug assertions on), which `cargo test`
# builds with too, so it reuses what `cargo test` compiled instead of compiling the dependency tree
# a second time with LTO (scripts/setup.sh, OSMC_WHEEL_PROFILE). Run again with nothing
# changed, every step finds its outputs up to date.
set -euo pipefail
cd "$(dirname "$0")/.."
step() { printf '\033[1m== %s ==\033[0m (%ss)\n' "$1" "$SECONDS" >&2; }

bash scripts/setup.sh --rust-only
bash scripts/setup.sh --venv-only
DEPS_LOG=$(mktemp)
bash scripts/setup.sh --python-deps >"$DEPS_LOG" 2>&1 &
DEPS=$!
trap 'kill $DEPS 2>/dev/null || true; rm -f "$DEPS_LOG"' EXIT

step "cargo fmt --check"
cargo fmt --all --check
# Warnings are errors (missing docs included, #![warn(missing_docs)] on the library crates).
step "cargo clippy"
PYO3_PYTHON="$(pwd)/.venv/bin/python" cargo clippy --workspace --all-targets -- -D warnings
# Doc comments too: broken intra-doc links and malformed docs fail (own crates only, no deps' docs).
step "cargo doc"
PYO3_PYTHON="$(pwd)/.venv/bin/python" RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
step "cargo test (build)"
cargo test --workspace --exclude osmc-py --no-run
# The tests time signals, subprocesses and file syncs: they run after the installation (gigabytes
# written to disk) has finished.
step "Python dependencies"
if ! wait $DEPS; then
  cat "$DEPS_LOG" >&2
  echo "installing the Python dependencies failed (above)" >&2
  exit 1
fi
cat "$DEPS_LOG" >&2
step "cargo test"
cargo test --workspace --exclude osmc-py
OSMC_WHEEL_PROFILE=dev bash scripts/setup.sh --wheel
# Lint every Python file (ruff.toml: pyflakes, pycodestyle, sorted imports); seconds.
step "ruff"
.venv/bin/ruff check .
export OSMC_WHEEL=$(cat .venv/.osmc-wheel)
# One pytest run per suite: each suite has its own conftest.py helpers.
for d in crates/osmc-py/tests trainer/tests tests; do
  if compgen -G "$d/test_*.py" >/dev/null; then
    step "pytest $d"
    .venv/bin/python -m pytest -q --durations=10 "$d"
  fi
done
step "all passed"
