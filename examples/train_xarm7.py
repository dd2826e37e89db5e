"""Coordinates for a robot of your own: train the xArm7's self-motion coordinate from its URDF with
the PyTorch trainer, evaluate it, and drive the arm with it.

    python examples/train_xarm7.py [--out DIR] [--steps N]

The default is a short run (a minute on two cores) that shows every step; the shipped config
trains for 15000 steps (about 6 minutes) to the model in models/xarm7_pose_inverse_mass:
`python -m osmc_trainer train trainer/configs/xarm7_pose_inverse_mass.toml --out DIR`.
A new robot needs a config like that one: its URDF, the tip link, the task and a joint box.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import osmc
from osmc_trainer.config import TrainConfig
from osmc_trainer.evaluate import evaluate
from osmc_trainer.train import train

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "trainer" / "configs" / "xarm7_pose_inverse_mass.toml"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("xarm7_model"), help="the model directory to write")
    ap.add_argument("--steps", type=int, default=300, help="training steps (the shipped model: 15000)")
    args = ap.parse_args(argv)

    steps_per_epoch = 50
    cfg = TrainConfig.load(CONFIG, [f"epochs={max(1, args.steps // steps_per_epoch)}",
                                    f"steps_per_epoch={steps_per_epoch}", "samples_per_epoch=500",
                                    "eval_samples=2000"])
    result = train(cfg, args.out, progress=False)
    print(f"trained {cfg.name}: {result.steps_per_s:.0f} steps/s, final validation loss {result.final_val_loss:.3e}")
    ev = evaluate(args.out / "model.safetensors", out=args.out / "evaluation.json", figures=False, update_model=True)
    angle = ev["sets"]["training"]["task_vs_self_motion"]  # fresh samples of the training domain
    shipped = json.loads((ROOT / "models" / "xarm7_pose_inverse_mass" / "evaluation.json").read_text())
    ref = shipped["sets"]["training"]["task_vs_self_motion"]
    print(f"|angle − 90°| between the task and ξ in the M⁻¹ metric: median {angle['median_abs_dev_deg']:.2f}°, "
          f"95 % {angle['p95_abs_dev_deg']:.2f}° (the shipped model: {ref['median_abs_dev_deg']:.2f}° / "
          f"{ref['p95_abs_dev_deg']:.1f}°)")

    # Use it: projected OSMC with the learned ξ holds the hand while ξ moves the elbow.
    arm = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "xarm7.urdf", tip="link_eef")
    xi = osmc.Coordinates.load(args.out)
    ctl = osmc.Controller("projected_osmc", arm, xi, task="pose",
                          stiffness_x=[1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0], stiffness_xi=20.0)
    q = np.array([0.0, 0.3, 0.0, 1.2, 0.0, 0.9, 0.0])
    _, now = ctl.step(q, np.zeros(7), np.zeros(ctl.setpoint_dim))
    tau, _ = ctl.step(q, np.zeros(7), np.concatenate([now["x"], now["xi"] + 0.1]))
    print(f"ξ(q) = {now['xi'][0]:.3f}; τ − g for a step of 0.1 in ξ: {np.round(tau - arm.gravity_torques(q), 2)} N·m")


if __name__ == "__main__":
    main()
