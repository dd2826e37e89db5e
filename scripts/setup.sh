#!/usr/bin/env bash
# Sets up everything osmc needs on a fresh machine, idempotently:
#   - the Rust crates (cargo fetch; the builds happen where they are used),
#   - a Python venv in .venv with the test/training dependencies (torch, Pinocchio, ...),
#   - the osmc wheel (maturin) installed into it, and the trainer (editable).
# Usage: scripts/setup.sh [--rust-only | --venv-only | --python-deps | --wheel]
#   (no option)     everything, in that order
#   --rust-only     the Rust crates only
#   --venv-only     the empty venv only (what `cargo clippy` needs to build the bindings' checks)
#   --python-deps   the venv and scripts/requirements.txt (reinstalled only when that file changed)
#   --wheel         the wheel and the trainer into an existing venv
# The wheel is built with cargo's `release` profile (thin LTO: what users and the benches run) or,
# with OSMC_WHEEL_PROFILE=dev, with the `dev` profile, whose dependencies `cargo test` has already
# compiled (those osmc-py resolves with the same features): scripts/test.sh does that. A dev wheel
# says so (`osmc.DEBUG_ASSERTIONS`) and the bench scripts refuse it.
# A wheel identical to the installed one is not reinstalled.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
STAGE=${1:-all}
case "$STAGE" in
  all | --rust-only | --venv-only | --python-deps | --wheel) ;;
  *) echo "usage: scripts/setup.sh [--rust-only | --venv-only | --python-deps | --wheel]" >&2; exit 2 ;;
esac
PROFILE=${OSMC_WHEEL_PROFILE:-release}
case "$PROFILE" in
  release | dev) ;;
  *) echo "OSMC_WHEEL_PROFILE must be release or dev, not '$PROFILE'" >&2; exit 2 ;;
esac

log() { printf '\033[1m[setup]\033[0m %s\n' "$*" >&2; }

if ! command -v cargo >/dev/null; then
  echo "cargo not found: install Rust (https://rustup.rs) first" >&2
  exit 1
fi
if [ "$STAGE" = all ] || [ "$STAGE" = --rust-only ]; then
  log "fetching the Rust crates"
  cargo fetch --quiet
fi
[ "$STAGE" = --rust-only ] && exit 0

PY=${PYTHON:-python3}
VENV="$ROOT/.venv"
VPY="$VENV/bin/python"
if [ "$STAGE" != --wheel ] && [ ! -x "$VPY" ]; then
  log "creating the Python venv in .venv"
  "$PY" -m venv "$VENV"
fi
[ "$STAGE" = --venv-only ] && exit 0

if [ "$STAGE" != --wheel ]; then
  # Install the Python dependencies only when requirements changed (torch is large).
  REQ="$ROOT/scripts/requirements.txt"
  STAMP="$VENV/.osmc-requirements.sha"
  if [ ! -f "$STAMP" ] || ! sha256sum -c --status "$STAMP" 2>/dev/null; then
    log "installing Python dependencies (torch is several GB the first time)"
    "$VPY" -m pip install --quiet --upgrade pip
    "$VPY" -m pip install --quiet -r "$REQ"
    sha256sum "$REQ" > "$STAMP"
  fi
fi
[ "$STAGE" = --python-deps ] && exit 0

if [ ! -x "$VENV/bin/maturin" ]; then
  echo "no maturin in .venv: run scripts/setup.sh (or --python-deps) first" >&2
  exit 1
fi
log "building the osmc wheel (maturin, $PROFILE profile)"
WHEELS="$ROOT/target/wheels-$PROFILE"
rm -rf "$WHEELS"
"$VENV/bin/maturin" build --profile "$PROFILE" --quiet -i "$VPY" -m "$ROOT/crates/osmc-py/Cargo.toml" -o "$WHEELS" >&2
WHEEL=$(ls "$WHEELS"/osmc-*.whl | head -n 1)
# The wheel's digest (its contents; maturin writes reproducible archives) names what is installed.
INSTALLED="$VENV/.osmc-wheel.sha"
if [ -f "$INSTALLED" ] && [ "$(sha256sum < "$WHEEL")" = "$(cat "$INSTALLED")" ] \
   && "$VPY" -c "import importlib.metadata as m; m.version('osmc')" 2>/dev/null; then
  log "the installed wheel is this one: kept"
else
  "$VPY" -m pip install --quiet --force-reinstall --no-deps "$WHEEL"
  sha256sum < "$WHEEL" > "$INSTALLED"
fi
if [ -f "$ROOT/trainer/pyproject.toml" ] && ! "$VPY" -c "import osmc_trainer" 2>/dev/null; then
  "$VPY" -m pip install --quiet --no-deps -e "$ROOT/trainer"
fi
echo "$WHEEL" > "$VENV/.osmc-wheel"
log "ready: $WHEEL ($PROFILE profile) installed in .venv"
