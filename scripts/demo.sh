#!/usr/bin/env bash
# The main job on shipped defaults. Until the simulator lands: builds osmc and prints
# f, J, M, C of the thesis's 3-link robot read from models/urdf/planar3.urdf.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --rust-only
cargo run --release --quiet -p osmc-core --example inspect_robot -- models/urdf/planar3.urdf "$@"
