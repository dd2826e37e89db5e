"""Where the end-to-end tests find the repository and the `osmc` binary."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def osmc_binary() -> Path:
    """The osmc binary: $OSMC_BIN, else the newest of the release build (scripts/setup.sh) and
    the debug build (`cargo test` builds it) in $CARGO_TARGET_DIR or target/; built (debug) if
    neither exists."""
    if os.environ.get("OSMC_BIN"):
        return Path(os.environ["OSMC_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    builds = [p for p in (target / "release" / "osmc", target / "debug" / "osmc") if p.is_file()]
    if builds:
        return max(builds, key=lambda p: p.stat().st_mtime)
    subprocess.run(["cargo", "build", "--quiet", "-p", "osmc-sim", "--bin", "osmc"], cwd=ROOT, check=True)
    return target / "debug" / "osmc"


def osmc_franka_binary() -> Path:
    """The osmc-franka binary (crates/osmc-franka): $OSMC_FRANKA_BIN, else the newest release or
    debug build (`cargo test` builds it), built (debug) if neither exists."""
    if os.environ.get("OSMC_FRANKA_BIN"):
        return Path(os.environ["OSMC_FRANKA_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    builds = [p for p in (target / "release" / "osmc-franka", target / "debug" / "osmc-franka") if p.is_file()]
    if builds:
        return max(builds, key=lambda p: p.stat().st_mtime)
    subprocess.run(["cargo", "build", "--quiet", "-p", "osmc-franka", "--bin", "osmc-franka"], cwd=ROOT, check=True)
    return target / "debug" / "osmc-franka"
