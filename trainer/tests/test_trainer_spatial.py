"""The trainer on a spatial chain (osmc.SpatialChain): the Panda with the pose task (r = 1) and the
position task (r = 4) trains, exports a spatial robot record, loads in osmc.Coordinates, and φ/N
agree with torch; the evaluation reports the metric angle in M⁻¹ as for planar models."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import osmc
from osmc_trainer.config import ConfigError, TrainConfig, task_letters
from osmc_trainer.data import load_chain
from osmc_trainer.evaluate import evaluate
from osmc_trainer.export import read_metadata
from osmc_trainer.train import train

#: float32 weights evaluated in float64 by both the runtime and torch: only summation order differs.
PARITY_RTOL = 1e-6
PANDA = "models/urdf/panda.urdf"
TIP = "panda_hand_tcp"


def panda(**changes) -> TrainConfig:
    base = dict(
        name="tiny_panda",
        robot="spatial",
        urdf=PANDA,
        tip=TIP,
        task="pose",
        metric="inverse_mass",
        hidden=[32, 16],
        normalise=True,
        q_min=[],
        q_max=[],
        threshold=0.05,
        epochs=6,
        steps_per_epoch=8,
        samples_per_epoch=128,
        val_samples=128,
        lr=1e-2,
        seed=4,
        threads=1,
        device="cpu",
        eval_samples=300,
    )
    base.update(changes)
    return TrainConfig.from_dict(base)


def test_spatial_task_axes_and_refusals():
    assert task_letters("pose", "spatial") == ["x", "y", "z", "rx", "ry", "rz"]
    assert task_letters("xyz", "spatial") == ["x", "y", "z"]
    assert task_letters("xrz", "spatial") == ["x", "rz"]
    with pytest.raises(ConfigError, match="task"):
        panda(task="xyphi")
    with pytest.raises(ConfigError, match="task"):
        TrainConfig.from_dict({"task": "xyz"})  # z on a planar robot
    with pytest.raises(ConfigError, match="robot"):
        panda(robot="humanoid")
    with pytest.raises(ConfigError, match="q_min"):
        TrainConfig.from_dict({"q_min": [], "q_max": []})  # empty box: spatial only
    with pytest.raises(ConfigError, match="q_max"):
        panda(q_max=[1.0])


@pytest.fixture(scope="module", params=["pose", "xyz"])
def trained(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"panda_{request.param}")
    res = train(panda(task=request.param), out, progress=False)
    evaluate(out / "model.safetensors", out=out / "evaluation.json", figures=False, update_model=True)  # what `train` does next
    return request.param, out, res


def test_trains_within_the_urdf_limits(trained):
    task, out, res = trained
    first, last = res.rows[0], res.rows[-1]
    assert last["val_loss"] < first["val_loss"], (first, last)
    chain = load_chain(panda())
    limits = np.asarray(chain.limits)
    meta = read_metadata(out / "model.safetensors")
    d = meta["domain"]
    assert np.allclose(d["q_min"], limits[:, 0]) and np.allclose(d["q_max"], limits[:, 1])
    assert d["min_sigma"] == 0.05 and d["task_min"] is None


def test_spatial_robot_record(trained):
    task, out, _ = trained
    meta = read_metadata(out / "model.safetensors")
    robot = meta["robot"]
    chain = load_chain(panda())
    assert robot["kind"] == "spatial" and robot["tip"] == TIP
    # Recorded relative to the model's directory, so that the model directory can move with the URDF.
    assert not Path(robot["urdf"]).is_absolute()
    assert (out / robot["urdf"]).resolve() == Path(PANDA).resolve()
    assert robot["gravity"] == 9.81 and robot["joint_names"] == list(chain.joint_names)
    ref = robot["reference"]
    q = np.asarray(ref["q"])
    assert np.allclose(ref["tip_position"], np.asarray(chain.frame_pose(q))[:3, 3], rtol=0, atol=1e-12)
    assert np.allclose(ref["mass_diagonal"], np.diag(np.asarray(chain.mass_matrix(q))), rtol=1e-12)
    assert meta["task"] == task


def test_loads_in_osmc_and_matches_torch(trained):
    task, out, res = trained
    coords = osmc.Coordinates.load(str(out / "model.safetensors"))
    r = 7 - len(task_letters(task, "spatial"))
    assert coords.dof == 7 and coords.dim == r and coords.task == task and coords.metric == "inverse_mass"
    # The chain of the URDF the model records (relative to the model's directory).
    arm = coords.chain()
    assert isinstance(arm, osmc.SpatialChain) and arm.joint_names == load_chain(panda()).joint_names
    q = load_chain(panda()).sample_configurations(40, task, threshold=0.05, seed=9)
    with torch.no_grad():
        phi_t, n_t = (x.numpy() for x in res.model.double().phi_and_jacobian(torch.from_numpy(np.asarray(q))))
    np.testing.assert_allclose(np.asarray(coords.phis(q)), phi_t, rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(phi_t).max())
    np.testing.assert_allclose(np.asarray(coords.jacobians(q)), n_t, rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(n_t).max())
    np.testing.assert_allclose(np.asarray(coords.jacobian(q[0])), n_t[0], rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(n_t).max())


def test_evaluation_in_the_inverse_mass_metric(trained):
    task, out, _ = trained
    ev = json.loads((out / "evaluation.json").read_text())
    assert ev["n_source"] == "osmc.Coordinates"
    m = len(task_letters(task, "spatial"))
    stats = ev["sets"]["training"]["task_vs_self_motion"]
    assert stats["pairs"] == 300 * m * (7 - m)
    assert 0.0 <= stats["median_abs_dev_deg"] <= stats["p95_abs_dev_deg"] <= 90.0
    # The headline is recomputed here from osmc's J, M⁻¹ and N: cos = vᵀAn / √(vᵀAv · nᵀAn).
    chain = load_chain(panda())
    coords = osmc.Coordinates.load(str(out / "model.safetensors"))
    q = chain.sample_configurations(50, task, threshold=0.05, seed=21)
    j = np.asarray(chain.jacobians(q, task))
    a = np.asarray(chain.inverse_mass_matrices(q))
    n = np.asarray(coords.jacobians(q))
    an = np.einsum("kab,krb->kra", a, n)
    cos = np.einsum("kma,kra->kmr", j, an) / np.sqrt(
        np.einsum("kma,kab,kmb->km", j, a, j)[:, :, None] * np.einsum("kra,kra->kr", n, an)[:, None, :]
    )
    dev = np.abs(np.degrees(np.arccos(np.clip(cos, -1, 1))) - 90.0)
    from osmc_trainer.evaluate import Evaluator

    mine = Evaluator(out / "model.safetensors").angles(np.asarray(q))["task"]
    np.testing.assert_allclose(np.abs(mine - 90.0), dev, atol=1e-6)
    meta = read_metadata(out / "model.safetensors")
    assert meta["training"]["evaluation"]["training"]["task_vs_self_motion"]["median_abs_dev_deg"] == stats["median_abs_dev_deg"]


def test_evaluate_reloads_a_spatial_model(trained, tmp_path):
    _, out, _ = trained
    res = evaluate(out / "model.safetensors", out=tmp_path / "evaluation.json", samples=200, figures=False)
    assert res["sets"]["all"]["task_vs_self_motion"]["pairs"] > 0
