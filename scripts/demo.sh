#!/usr/bin/env bash
# The main job on shipped defaults: builds the `osmc` CLI (release) and runs `osmc demo` —
# the thesis's long 3-DoF experiment (Fig. 6.17) with feed-forward + prefilter and the
# shipped inverse-mass model 5; writes demo.mcap (open it in Foxglove) and prints the
# decoupling metrics. Extra arguments go to `osmc demo` (e.g. --out F, --json, --duration S).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --rust-only
cargo build --release --quiet -p osmc-sim --bin osmc
exec ./target/release/osmc demo "$@"
