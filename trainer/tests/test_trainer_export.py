"""Export in the agreed safetensors format; round trip through our loader and through osmc.Coordinates."""

import json

import numpy as np
import pytest
import torch
from safetensors import safe_open

import osmc
from osmc_trainer.export import load_model, read_metadata
from osmc_trainer.train import train

from test_trainer_train import tiny

#: float32 weights evaluated in float64 by both the runtime and torch: only summation order differs.
PARITY_RTOL = 1e-6


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    res = train(tiny(epochs=2), out, progress=False)
    return out / "model.safetensors", res


def test_format_tensors_and_metadata(exported):
    path, res = exported
    with safe_open(str(path), framework="numpy") as f:
        keys = sorted(f.keys())
        meta = json.loads(f.metadata()["osmc"])
        shapes = {k: f.get_tensor(k).shape for k in keys}
        dtypes = {f.get_tensor(k).dtype for k in keys}
    assert keys == sorted(f"layers.{i}.{p}" for i in range(3) for p in ("weight", "bias"))
    assert shapes["layers.0.weight"] == (24, 3) and shapes["layers.1.weight"] == (16, 24) and shapes["layers.2.weight"] == (2, 16)
    assert shapes["layers.2.bias"] == (2,)
    assert dtypes == {np.dtype(np.float32)}
    assert meta["format_version"] == 1 and meta["activation"] == "tanh"
    assert meta["task"] == "x" and meta["metric"] == "inverse_mass"
    robot = meta["robot"]
    assert robot["lengths"] == pytest.approx([1 / 3] * 3) and robot["masses"] == pytest.approx([1.0] * 3)
    assert np.allclose(robot["com"], [[1 / 6, 0.0]] * 3)
    assert robot["inertia"] == pytest.approx([1 / 9 / 12] * 3)
    assert robot["gravity"] == pytest.approx(9.81)
    norm = meta["normalisation"]
    assert norm["offset"] == pytest.approx([0.0] * 3, abs=1e-7) and norm["scale"] == pytest.approx([1 / np.pi] * 3, rel=1e-6)
    t = meta["training"]
    assert t["final_train_loss"] == res.final_train_loss and t["final_val_loss"] == res.final_val_loss
    assert t["config"]["hidden"] == [24, 16] and t["steps_per_s"] > 0 and t["wall_time_s"] > 0


def test_round_trip_own_loader(exported):
    path, res = exported
    model, meta = load_model(path)
    q = torch.randn(20, 3)
    torch.testing.assert_close(model.phi_and_jacobian(q)[1], res.model.phi_and_jacobian(q)[1], rtol=0, atol=0)
    assert meta == read_metadata(path)


def test_parity_with_osmc_coordinates(exported):
    path, res = exported
    coords = osmc.Coordinates.load(str(path))
    ref = res.model.double()
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, size=(50, 3))
    with torch.no_grad():
        phi_t, n_t = (x.numpy() for x in ref.phi_and_jacobian(torch.from_numpy(q)))
    for k in range(q.shape[0]):
        np.testing.assert_allclose(np.asarray(coords.phi(q[k])), phi_t[k], rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(phi_t).max())
        np.testing.assert_allclose(np.asarray(coords.jacobian(q[k])), n_t[k], rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(n_t).max())
    np.testing.assert_allclose(np.asarray(coords.phis(q)), phi_t, rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(phi_t).max())
    np.testing.assert_allclose(np.asarray(coords.jacobians(q)), n_t, rtol=PARITY_RTOL, atol=PARITY_RTOL * np.abs(n_t).max())
