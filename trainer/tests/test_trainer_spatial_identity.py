"""The trainer on a spatial chain with the kinematic metric A = I (both metrics, I and M⁻¹, are
trained for spatial arms): the Panda's pose task trains, the model records metric "identity", and the evaluation's
headline angle is the one in the metric I, recomputed here from osmc's J and N."""

import json

import numpy as np

import osmc
from osmc_trainer.data import load_chain
from osmc_trainer.evaluate import evaluate
from osmc_trainer.train import train

from test_trainer_spatial import panda

#: The evaluation's angles against this file's NumPy recomputation (degrees).
ANGLE_TOL = 1e-6


def test_pose_task_in_the_identity_metric(tmp_path):
    cfg = panda(metric="identity")
    res = train(cfg, tmp_path, progress=False)
    evaluate(tmp_path / "model.safetensors", out=tmp_path / "evaluation.json", figures=False)
    assert res.rows[-1]["val_loss"] < res.rows[0]["val_loss"]
    coords = osmc.Coordinates.load(str(tmp_path / "model.safetensors"))
    assert coords.metric == "identity" and coords.dim == 1
    ev = json.loads((tmp_path / "evaluation.json").read_text())
    stats = ev["sets"]["training"]["task_vs_self_motion"]
    assert stats["pairs"] == 300 * 6
    chain = load_chain(cfg)
    q = np.asarray(chain.sample_configurations(40, "pose", threshold=0.05, seed=21))
    j = np.asarray(chain.jacobians(q, "pose"))
    n = np.asarray(coords.jacobians(q))
    cos = np.einsum("kma,kra->kmr", j, n) / (np.linalg.norm(j, axis=2)[:, :, None] * np.linalg.norm(n, axis=2)[:, None, :])
    dev = np.abs(np.degrees(np.arccos(np.clip(cos, -1, 1))) - 90.0)
    from osmc_trainer.evaluate import Evaluator

    mine = Evaluator(tmp_path / "model.safetensors").angles(q)["task"]
    np.testing.assert_allclose(np.abs(mine - 90.0), dev, atol=ANGLE_TOL)
