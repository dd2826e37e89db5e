#!/usr/bin/env bash
# Runs every test of osmc from a fresh clone: sets up what is needed (scripts/setup.sh), then ruff
# on the Python code, the formatting check, clippy and rustdoc with warnings denied, the Rust tests
# (cargo test) and the Python suites (pytest: bindings against NumPy references and Pinocchio,
# stubs, the trainer, end-to-end).
#
# Two things keep a fresh clone's run short on a small machine: the Python dependencies (torch is
# several GB) download while the Rust code compiles, and the wheel the Python suites test is built
# with cargo's `dev` profile (Cargo.toml: optimised, debug assertions on), which `cargo test`
# builds with too, so it reuses the crates `cargo test` compiled with the same features instead of
# compiling the dependency tree a second time with LTO (scripts/setup.sh, OSMC_WHEEL_PROFILE). Run again with nothing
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

# clippy and rustdoc see the bindings' pyo3 with the environment maturin builds it in (below), so
# neither rebuilds pyo3 after the other: its build scripts rerun when any of these changes. The
# configuration file is maturin's, there once a wheel was built.
PYV=$(.venv/bin/python -c 'import sys; print("%d.%d" % sys.version_info[:2])')
export PYO3_PYTHON="$(pwd)/.venv/bin/python" PYO3_ENVIRONMENT_SIGNATURE="cpython-$PYV-64bit" \
  PYO3_BUILD_EXTENSION_MODULE=1
PYO3_CFG=(target/maturin/pyo3-config-*.txt)
if [ ${#PYO3_CFG[@]} -eq 1 ] && [ -f "${PYO3_CFG[0]}" ]; then
  export PYO3_CONFIG_FILE="$(pwd)/${PYO3_CFG[0]}"
fi

step "cargo fmt --check"
cargo fmt --all --check
# Warnings are errors (missing docs included, #![warn(missing_docs)] on the library crates).
step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
# Doc comments too: broken intra-doc links and malformed docs fail (own crates only, no deps' docs).
step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
step "cargo test (build)"
cargo test --workspace --exclude osmc-py --no-run
step "Python dependencies"
if ! wait $DEPS; then
  cat "$DEPS_LOG" >&2
  echo "installing the Python dependencies failed (above)" >&2
  exit 1
fi
cat "$DEPS_LOG" >&2
step "the wheel"
OSMC_WHEEL_PROFILE=dev bash scripts/setup.sh --wheel
# Lint every Python file (ruff.toml: pyflakes, pycodestyle, sorted imports); seconds.
step "ruff"
.venv/bin/ruff check .
export OSMC_WHEEL=$(cat .venv/.osmc-wheel)

# The tests in two lanes, one per core: much of each suite waits on subprocesses, signals and
# single-threaded Python, so two lanes finish in about half the time of one. Each lane's output
# is printed whole when it ends; one pytest run per suite (each has its own conftest.py helpers).
LANES=$(mktemp -d)
trap 'kill $DEPS 2>/dev/null || true; rm -f "$DEPS_LOG"; rm -rf "$LANES"' EXIT
pytest_suite() {
  if compgen -G "$1/test_*.py" >/dev/null; then
    echo "== pytest $1 =="
    .venv/bin/python -m pytest -q --durations=10 "$1"
  fi
}
# The end-to-end file that runs every code block of the docs goes to the Python lane, which
# is shorter without it.
E2E_IN_PYTHON_LANE=(tests/test_docs_run.py)
# The end-to-end suite includes tests/test_franka_sim.py: osmc-franka's torque loop against
# franka-sim, whose venv (tests/franka_sim_server.py) is kept under target/franka-sim/.
lane_rust_e2e() {
  echo "== cargo test =="
  cargo test --workspace --exclude osmc-py || return
  echo "== pytest tests (but ${E2E_IN_PYTHON_LANE[*]}) =="
  .venv/bin/python -m pytest -q --durations=10 tests "${E2E_IN_PYTHON_LANE[@]/#/--ignore=}"
}
lane_python() {
  pytest_suite crates/osmc-py/tests && pytest_suite trainer/tests || return
  echo "== pytest ${E2E_IN_PYTHON_LANE[*]} =="
  .venv/bin/python -m pytest -q --durations=10 "${E2E_IN_PYTHON_LANE[@]}"
}
step "tests (two lanes)"
failed=0
declare -A PIDS
for lane in lane_rust_e2e lane_python; do
  ( start=$SECONDS; if "$lane"; then rc=0; else rc=$?; fi; echo "-- $lane: exit $rc after $((SECONDS - start)) s"; exit $rc ) \
    >"$LANES/$lane.log" 2>&1 &
  PIDS[$lane]=$!
done
for lane in lane_rust_e2e lane_python; do
  if ! wait "${PIDS[$lane]}"; then failed=1; fi
  step "$lane finished"
  cat "$LANES/$lane.log" >&2
done
if [ $failed -ne 0 ]; then
  echo "a test lane failed (its output is above)" >&2
  exit 1
fi
step "all passed"
