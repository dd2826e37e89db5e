#!/usr/bin/env python3
"""The cost of one call from Python on the Panda: osmc against Pinocchio and against the same
controller step in Rust, in one run.

Rows, one configuration per call (µs; the median over ``--repeats`` rounds of ``--calls``):

- ``mass_matrix`` against ``pin.crba`` and ``inverse_dynamics`` against ``pin.rnea``, the same
  process, both paying the Python call;
- ``osmc.Controller.step`` of the controllers of criterion's ``spatial`` bench, built with the
  same parameters at the same state: ``projected_osmc`` on the swivel angle
  (``spatial/panda_nullspace_step/projected_osmc_swivel``) and ``augmented_impedance`` on the
  shipped ``panda_pose_inverse_mass`` model (``spatial/panda_pose_mlp_7-48-48-48-48-1/augmented_step``, a network of its shape).

With ``--rust`` the script then runs those two criterion benches (``cargo bench``, a release
build of the benches the first time) and prints the Python step minus the Rust step. The load
average is printed at the start and the end: on a shared machine the same-run ratios are the
figures to compare.

Usage: python benches/python/bench_call_cost.py [--calls 20000] [--repeats 7] [--rust] [--cpu-time]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from bench_spatial import pinocchio_model
from release_wheel import require_release_wheel

import osmc

REPO = Path(__file__).resolve().parents[2]
URDF = REPO / "models" / "urdf" / "panda.urdf"
TIP = "panda_hand_tcp"
# The state and gains of benches/benches/spatial.rs.
Q = np.array([0.1, -0.3, 0.1, -2.0, 0.05, 1.8, 0.7])
QD = np.array([0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2])
NULLSPACE_STIFFNESS = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0, 20.0]
# Criterion's names of the same steps.
RUST_BENCHES = {
    "projected_osmc (swivel)": "spatial/panda_nullspace_step/projected_osmc_swivel",
    "augmented_impedance (learned)": "spatial/panda_pose_mlp_7-48-48-48-48-1/augmented_step",
}


# The clock of every Python figure: wall time, or with --cpu-time this thread's CPU time (on a
# loaded machine it leaves out the time the process waits for a core; criterion's is wall time).
CLOCK = [time.perf_counter]


def per_call_us(fn, calls: int, repeats: int) -> float:
    clock = CLOCK[0]
    rounds = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(calls):
            fn()
        rounds.append((clock() - t0) / calls * 1e6)
    return statistics.median(rounds)


def controllers(arm: osmc.SpatialChain) -> dict[str, tuple[osmc.Controller, np.ndarray]]:
    """The two Panda controllers with their set points (the pose at Q, then ξ_d)."""
    pose = arm.task_vector(Q, "pose")
    swivel = osmc.Coordinates.analytic("swivel", arm)
    learned = osmc.Coordinates.load(REPO / "models" / "panda_pose_inverse_mass")
    return {
        "projected_osmc (swivel)": (
            osmc.Controller("projected_osmc", arm, swivel, task="pose", stiffness=NULLSPACE_STIFFNESS, damping_ratio=0.7),
            np.append(pose, 0.1),
        ),
        "augmented_impedance (learned)": (
            osmc.Controller("augmented_impedance", arm, learned, task="pose", stiffness=50.0, damping_ratio=0.7),
            np.append(pose, 0.0),
        ),
    }


def rust_step_us(bench: str) -> float:
    """Criterion's median of one bench (µs), run now."""
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "osmc-benches", "--bench", "spatial", "--", f"^{re.escape(bench)}$",
         "--warm-up-time", "1", "--measurement-time", "4"],
        cwd=REPO, capture_output=True, text=True, check=True,
    ).stdout
    m = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+)", out)
    if m is None:
        raise SystemExit(f"no criterion time for {bench} in:\n{out}")
    scale = {"ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3}[m.group(2)]
    return float(m.group(1)) * scale


def cpu_model() -> str:
    """The CPU model as lscpu names it."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name:")), "unknown")


def main() -> None:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--rust", action="store_true", help="also run the Rust steps (cargo bench)")
    ap.add_argument("--cpu-time", action="store_true", help="time the Python calls by this thread's CPU time")
    a = ap.parse_args()
    if a.cpu_time:
        CLOCK[0] = time.thread_time
    print(f"CPU: {cpu_model()}; load average at the start: {os.getloadavg()}")
    arm = osmc.SpatialChain.from_urdf(URDF, tip=TIP)
    model, _ = pinocchio_model(URDF, TIP)
    data = model.createData()
    acc = np.full(7, 0.1)
    print(f"{'call':34} {'osmc µs':>9} {'pinocchio µs':>13} {'osmc/pin':>9}")
    for call, ours, theirs in [
        ("mass_matrix / crba", lambda: arm.mass_matrix(Q), lambda: pin.crba(model, data, Q)),
        ("inverse_dynamics / rnea", lambda: arm.inverse_dynamics(Q, QD, acc), lambda: pin.rnea(model, data, Q, QD, acc)),
    ]:
        o = per_call_us(ours, a.calls, a.repeats)
        p = per_call_us(theirs, a.calls, a.repeats)
        print(f"{call:34} {o:9.2f} {p:13.2f} {o / p:9.2f}")
    steps = {}
    for label, (ctl, pos) in controllers(arm).items():
        steps[label] = per_call_us(lambda: ctl.step(Q, QD, pos), max(a.calls // 4, 1), a.repeats)
        print(f"{'Controller.step ' + label:34} {steps[label]:9.2f}")
    if a.rust:
        print(f"\n{'step':34} {'Python µs':>9} {'Rust µs':>9} {'Python − Rust':>14}")
        for label, bench in RUST_BENCHES.items():
            r = rust_step_us(bench)
            print(f"{label:34} {steps[label]:9.2f} {r:9.2f} {steps[label] - r:14.2f}")
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
