#!/usr/bin/env python3
"""Spatial dynamics from Python on the shipped 7-DoF arms: osmc.SpatialChain against
Pinocchio, the same calls in the same process (both include the Python call overhead, so
the ratio compares the libraries as a Python user meets them). The Rust-side figures
without Python are in ``cargo bench -p osmc-benches --bench spatial``.

Each figure is the median over ``--repeats`` rounds of ``--calls`` calls (µs per call).

Usage: python benches/python/bench_spatial.py [--calls 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from release_wheel import require_release_wheel

import osmc

ROOT = Path(__file__).resolve().parents[2] / "models" / "urdf"
ARMS = [("panda", "panda.urdf", "panda_hand_tcp"), ("xarm7", "xarm7.urdf", "link_eef")]


def per_call_us(fn, calls: int, repeats: int) -> float:
    rounds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        rounds.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(rounds)


def pinocchio_model(path: Path, tip: str):
    model = pin.buildModelFromUrdf(str(path))
    fid = model.getFrameId(tip)
    on_path, j = set(), model.frames[fid].parentJoint
    while j > 0:
        on_path.add(j)
        j = model.parents[j]
    lock = [j for j in range(1, model.njoints) if j not in on_path]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
        fid = model.getFrameId(tip)
    return model, fid


def main() -> None:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    q = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5])
    v = np.array([0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2])
    acc = np.full(7, 0.1)
    print(f"{'arm':6} {'call':18} {'osmc µs':>9} {'pinocchio µs':>13} {'osmc/pin':>9}")
    for name, file, tip in ARMS:
        arm = osmc.SpatialChain.from_urdf(ROOT / file, tip=tip)
        model, fid = pinocchio_model(ROOT / file, tip)
        data = model.createData()
        rows = [
            ("mass_matrix", lambda: arm.mass_matrix(q), lambda: pin.crba(model, data, q)),
            ("coriolis_matrix", lambda: arm.coriolis_matrix(q, v),
             lambda: pin.computeCoriolisMatrix(model, data, q, v)),
            ("gravity_torques", lambda: arm.gravity_torques(q),
             lambda: pin.computeGeneralizedGravity(model, data, q)),
            ("inverse_dynamics", lambda: arm.inverse_dynamics(q, v, acc), lambda: pin.rnea(model, data, q, v, acc)),
            ("forward_dynamics", lambda: arm.forward_dynamics(q, v, acc), lambda: pin.aba(model, data, q, v, acc)),
            ("jacobian (pose)", lambda: arm.jacobian(q, "pose"),
             lambda: pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)),
        ]
        for call, ours, theirs in rows:
            o = per_call_us(ours, a.calls, a.repeats)
            p = per_call_us(theirs, a.calls, a.repeats)
            print(f"{name:6} {call:18} {o:9.2f} {p:13.2f} {o / p:9.2f}")


if __name__ == "__main__":
    main()
