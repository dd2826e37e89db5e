#!/usr/bin/env python3
"""Python-side throughput of osmc's batched calls, printed as one table.

1. Per-sample time of ``PlanarChain.mass_matrices`` over 10⁴ samples against Pinocchio's
   ``crba`` called once per sample from Python (the way a Python user would loop); the
   ratio is what a user sees.
2. Time to produce 10⁴ training samples with J and M⁻¹: ``sample_configurations`` +
   ``jacobians`` + ``inverse_mass_matrices`` (goal: < 50 ms).

Each figure is the median of ``--repeats`` runs (the machine is shared; medians are robust).

Usage: python benches/python/bench_batch.py [--samples 10000] [--dof 3] [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
from release_wheel import require_release_wheel

import osmc


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def planar_urdf(lengths, masses) -> str:
    parts = ['<robot name="bench">', '<link name="base"/>']
    for i, (l, m) in enumerate(zip(lengths, masses)):
        x = 0.0 if i == 0 else lengths[i - 1]
        parent = "base" if i == 0 else f"link{i}"
        inertia = m * l * l / 12
        parts += [
            f'<joint name="joint{i + 1}" type="revolute"><parent link="{parent}"/><child link="link{i + 1}"/>'
            f'<origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>',
            f'<link name="link{i + 1}"><inertial><origin xyz="{l / 2} 0 0"/><mass value="{m}"/>'
            f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial></link>',
        ]
    parts.append("</robot>")
    return "\n".join(parts)


def main() -> None:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--dof", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    k, n = args.samples, args.dof

    lengths = [1.0 / n] * n
    masses = [1.0 / n] * n
    arm = osmc.PlanarChain(lengths, masses)
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, (k, n))

    rows = []
    t_osmc = median_time(lambda: arm.mass_matrices(Q), args.repeats)
    rows.append(("osmc mass_matrices (batched)", t_osmc, t_osmc / k))
    try:
        import pinocchio as pin

        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
            f.write(planar_urdf(lengths, masses))
        model = pin.buildModelFromUrdf(f.name)
        os.unlink(f.name)
        data = model.createData()

        def pin_loop():
            for q in Q:
                pin.crba(model, data, q)

        t_pin = median_time(pin_loop, args.repeats)
        rows.append(("pinocchio crba (Python loop)", t_pin, t_pin / k))
    except ImportError:
        t_pin = None

    def training_set():
        S = arm.sample_configurations(k, "xy", threshold=0.2, seed=1)
        return arm.jacobians(S, "xy"), arm.inverse_mass_matrices(S)

    t_sample = median_time(lambda: arm.sample_configurations(k, "xy", threshold=0.2, seed=1), args.repeats)
    S = arm.sample_configurations(k, "xy", threshold=0.2, seed=1)
    t_jac = median_time(lambda: arm.jacobians(S, "xy"), args.repeats)
    t_minv = median_time(lambda: arm.inverse_mass_matrices(S), args.repeats)
    t_train = median_time(training_set, args.repeats)
    rows += [
        ("sample_configurations (xy, 0.2)", t_sample, t_sample / k),
        ("jacobians (xy)", t_jac, t_jac / k),
        ("inverse_mass_matrices", t_minv, t_minv / k),
        ("training set: sample + J + M^-1", t_train, t_train / k),
    ]

    print(f"osmc {osmc.__version__}: {k} samples, n = {n}, median of {args.repeats}, {os.cpu_count()} CPUs")
    print(f"{'what':<36} {'total (ms)':>11} {'per sample (us)':>16}")
    for name, total, per in rows:
        print(f"{name:<36} {total * 1e3:>11.3f} {per * 1e6:>16.4f}")
    if t_pin is not None:
        print(f"{'ratio pinocchio loop / osmc batched':<36} {t_pin / t_osmc:>11.1f}x")
    goal = "met" if t_train < 0.050 else "MISSED"
    print(f"{'goal: training set < 50 ms':<36} {goal:>11}")


if __name__ == "__main__":
    main()
