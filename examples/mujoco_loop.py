"""Your own MuJoCo loop with an osmc controller: the Panda in MuJoCo (built from its URDF by
`osmc.mujoco_plant.mujoco_model`), `osmc.Controller` computing the torque at 1 kHz.

    python examples/mujoco_loop.py [--duration S]

The controller is projected OSMC on the elbow's swivel angle: the hand holds its pose while the
elbow swings by 0.3 rad. MuJoCo integrates (semi-implicit Euler, 1 ms); osmc only reads the
joint state and returns τ, gravity compensation included.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np

import osmc
from osmc.mujoco_plant import mujoco_model

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "models" / "urdf" / "panda.urdf"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds")
    args = ap.parse_args(argv)

    panda = osmc.SpatialChain.from_urdf(URDF, tip="panda_hand_tcp")
    swivel = osmc.Coordinates.analytic("swivel", panda)
    ctl = osmc.Controller("projected_osmc", panda, swivel, task="pose",
                          stiffness_x=[1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0], stiffness_xi=20.0)

    m = mujoco_model(URDF)           # rigid-body dynamics of the URDF, joints in osmc's order
    m.opt.timestep = 0.001
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
    mujoco.mj_forward(m, d)

    _, start = ctl.step(d.qpos, d.qvel, np.zeros(ctl.setpoint_dim))
    x0, xi0 = start["x"], start["xi"]
    goal = np.concatenate([x0, xi0 + 0.3])      # the same hand pose, the elbow swung by 0.3 rad
    worst = 0.0
    for _ in range(round(args.duration / m.opt.timestep)):
        tau, out = ctl.step(d.qpos, d.qvel, goal)
        d.qfrc_applied[:] = tau
        mujoco.mj_step(m, d)
        worst = max(worst, float(np.linalg.norm(out["x"][:3] - x0[:3])))
    _, end = ctl.step(d.qpos, d.qvel, goal)
    print(f"after {args.duration} s in MuJoCo: swivel {end['xi'][0] - xi0[0]:+.3f} rad of +0.300, "
          f"the hand moved at most {worst:.1e} m")


if __name__ == "__main__":
    main()
