"""The Franka Panda from Python: its model, one controller step, a simulation and its figures.

    python examples/panda.py [--out DIR] [--duration S]

The arm is read from its URDF; the self-motion coordinate is the elbow's swivel angle (analytic,
no training) under projected OSMC, the library's null-space controller for 7-DoF arms
(docs/nullspace.md). The simulation is the shipped scenario g_panda_swivel_elbow: the hand holds
its pose while the elbow swings twice, then the pose jumps.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import osmc
from osmc import plot

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("."), help="where the log and figures go")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    # The model: kinematics and dynamics at one configuration.
    panda = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    T = panda.frame_pose(q)
    print(f"the hand at {np.round(T[:3, 3], 3)} m; M(q) is {panda.mass_matrix(q).shape}, "
          f"J(q) for the pose {panda.jacobian(q, 'pose').shape}")

    # One controller step: hold the pose, ask the elbow for 0.1 rad more swivel.
    swivel = osmc.Coordinates.analytic("swivel", panda)
    ctl = osmc.Controller("projected_osmc", panda, swivel, task="pose",
                          stiffness_x=[1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0], stiffness_xi=20.0)
    _, now = ctl.step(q, np.zeros(7), np.zeros(ctl.setpoint_dim))  # reads x(q) and ξ(q)
    x, xi = now["x"], now["xi"]
    tau, _ = ctl.step(q, np.zeros(7), np.concatenate([x, xi + 0.1]))
    gravity = panda.gravity_torques(q)
    print(f"swivel ξ = {xi[0]:.3f} rad; τ − g for +0.1 rad of swivel: {np.round(tau - gravity, 2)} N·m")

    # The simulation, its log (open it in Foxglove) and two figures.
    log_path = args.out / "panda_swivel.mcap"
    run = osmc.simulate(ROOT / "scenarios" / "g_panda_swivel_elbow.toml", out=log_path, duration=args.duration)
    assert run["failure"] is None, run["failure"]
    log = plot.read_log(log_path)
    plot.plot_panels(log, args.out / "panda_swivel.png")
    plot.draw_arm_3d(log, args.out / "panda_swivel_poses.png", poses=4)
    a = run["arrays"]
    swings = a["t"][:, 0] < 3.0  # the elbow swings; the pose jumps at 3 s
    held = np.linalg.norm(a["x"][swings, :3] - a["x_set"][swings, :3], axis=1).max()
    print(f"{run['name']}: the hand held to {held:.1e} m while the elbow swung by "
          f"{np.ptp(a['xi'][swings, 0]):.2f} rad; wrote {log_path}, panda_swivel.png, panda_swivel_poses.png")


if __name__ == "__main__":
    main()
