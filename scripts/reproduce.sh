#!/usr/bin/env bash
# Reproduces the thesis's chapter 6/7 results from the shipped models and scenarios and writes
# docs/REPORT.md with its figures in docs/report/ (see scripts/reproduce.py). `make reproduce`.
#   1. scripts/setup.sh: .venv with torch, Pinocchio, ..., the osmc wheel and the trainer;
#   2. the `osmc` binary in release;
#   3. the report generator: every scenario at full length, the models' evaluations, timings.
# Extra arguments go to scripts/reproduce.py (e.g. --fast). About 30 minutes on a 2-core machine (the null-space benchmark on two arms is 15–20 of them).
set -euo pipefail
cd "$(dirname "$0")/.."
START=$(date +%s)
echo "[reproduce] 1/3 setup (scripts/setup.sh)" >&2
bash scripts/setup.sh
echo "[reproduce] 2/3 building the osmc binary (release)" >&2
cargo build --release --quiet -p osmc-sim --bin osmc
BIN="${CARGO_TARGET_DIR:-target}/release/osmc"
echo "[reproduce] 3/3 running the scenarios and writing the report" >&2
.venv/bin/python scripts/reproduce.py --osmc "$BIN" "$@"
echo "[reproduce] finished in $(( $(date +%s) - START )) s; report: $(pwd)/docs/REPORT.md" >&2
