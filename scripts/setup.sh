#!/usr/bin/env bash
# Sets up everything osmc needs on a fresh machine, idempotently:
#   - the Rust crates (cargo fetch; the builds happen where they are used),
#   - a Python venv in .venv with the test/training dependencies (torch, Pinocchio, ...),
#   - the osmc wheel (maturin, release) installed into it, and the trainer (editable).
# Usage: scripts/setup.sh [--rust-only]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

log() { printf '\033[1m[setup]\033[0m %s\n' "$*" >&2; }

if ! command -v cargo >/dev/null; then
  echo "cargo not found: install Rust (https://rustup.rs) first" >&2
  exit 1
fi
log "fetching the Rust crates"
cargo fetch --quiet

[ "${1:-}" = "--rust-only" ] && exit 0

PY=${PYTHON:-python3}
VENV="$ROOT/.venv"
if [ ! -x "$VENV/bin/python" ]; then
  log "creating the Python venv in .venv"
  "$PY" -m venv "$VENV"
fi
VPY="$VENV/bin/python"

# Install the Python dependencies only when requirements changed (torch is large).
REQ="$ROOT/scripts/requirements.txt"
STAMP="$VENV/.osmc-requirements.sha"
if [ ! -f "$STAMP" ] || ! sha256sum -c --status "$STAMP" 2>/dev/null; then
  log "installing Python dependencies (torch is several GB the first time)"
  "$VPY" -m pip install --quiet --upgrade pip
  "$VPY" -m pip install --quiet -r "$REQ"
  sha256sum "$REQ" > "$STAMP"
fi

log "building the osmc wheel (maturin, release)"
rm -rf "$ROOT/target/wheels"
"$VENV/bin/maturin" build --release --quiet -m "$ROOT/crates/osmc-py/Cargo.toml" -o "$ROOT/target/wheels" >&2
WHEEL=$(ls "$ROOT"/target/wheels/osmc-*.whl | head -n 1)
"$VPY" -m pip install --quiet --force-reinstall --no-deps "$WHEEL"
if [ -f "$ROOT/trainer/pyproject.toml" ]; then
  "$VPY" -m pip install --quiet --no-deps -e "$ROOT/trainer"
fi
echo "$WHEEL" > "$VENV/.osmc-wheel"
log "ready: $WHEEL installed in .venv"
