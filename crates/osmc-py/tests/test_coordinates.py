"""osmc.Coordinates against a NumPy MLP reference, on weight files written by hand."""

from __future__ import annotations

import numpy as np
import pytest

import osmc

import osmc_reference as ref

#: Same network, two implementations (faer matmuls vs NumPy): round-off only.
EXACT = 1e-12
#: Ṅq̇ against central differences of N.
FD = 1e-7


@pytest.fixture(params=[("F64", False), ("F32", True)], ids=["f64", "f32-normalised"])
def model(request, tmp_path):
    dtype, normalised = request.param
    rng = np.random.default_rng(21)
    chain = ref.random_chain(rng, 4)
    layers = ref.random_mlp(rng, [4, 12, 10, 2])
    if dtype == "F32":  # the file stores f32: the reference must use the stored values
        layers = [(W.astype(np.float32).astype(float), b.astype(np.float32).astype(float)) for W, b in layers]
    norm = {"offset": [0.1, -0.2, 0.0, 0.3], "scale": [1 / np.pi, 0.5, 1.0, 2.0]} if normalised else None
    path = tmp_path / "coords.safetensors"
    ref.write_weights(path, layers, chain, "xy", normalisation=norm, dtype=dtype, training={"epochs": 3})
    kw = {"offset": norm["offset"], "scale": norm["scale"]} if norm else {}
    return osmc.Coordinates.load(path), layers, kw, chain, rng


def test_values_and_derivatives(model):
    xi, layers, kw, _, rng = model
    assert (xi.dof, xi.dim, xi.task, xi.metric) == (4, 2, "xy", "inverse_mass")
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, 4), rng.uniform(-2, 2, 4)
        phi, N = ref.mlp_value_and_jacobian(layers, q, **kw)
        np.testing.assert_allclose(xi.phi(q), phi, atol=EXACT, rtol=0)
        np.testing.assert_allclose(xi.jacobian(q), N, atol=EXACT, rtol=0)
        np.testing.assert_allclose(xi.jacobian_dot_times(q, qd), ref.mlp_jacobian_dot_times(layers, q, qd, **kw), atol=FD, rtol=0)


def test_batched_equals_looped(model):
    xi, _, _, _, rng = model
    Q = rng.uniform(-np.pi, np.pi, (700, 4))
    P, Ns = xi.phis(Q), xi.jacobians(Q)
    assert P.shape == (700, 2) and Ns.shape == (700, 2, 4)
    for q, p, N in zip(Q[::29], P[::29], Ns[::29]):
        np.testing.assert_allclose(p, xi.phi(q), atol=1e-14, rtol=0)
        np.testing.assert_allclose(N, xi.jacobian(q), atol=1e-14, rtol=0)


def test_metadata_and_chain(model):
    xi, _, _, chain, _ = model
    meta = xi.metadata
    assert meta["format_version"] == 1 and meta["task"] == "xy" and meta["training"] == {"epochs": 3}
    arm = xi.chain()
    np.testing.assert_allclose(arm.lengths, chain.lengths, atol=1e-15)
    np.testing.assert_allclose(arm.com, chain.com, atol=1e-15)
    assert "Coordinates(" in repr(xi) and "dim=2" in repr(xi)


def test_bad_files_and_inputs(model, tmp_path):
    xi = model[0]
    with pytest.raises(osmc.OsmcFileError, match="nope.safetensors"):
        osmc.Coordinates.load(tmp_path / "nope.safetensors")
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json")
    with pytest.raises(osmc.OsmcFileError, match="junk.safetensors"):
        osmc.Coordinates.load(junk)
    rng = np.random.default_rng(0)
    wrong = tmp_path / "wrong.safetensors"  # r = 3 but n - m = 2
    ref.write_weights(wrong, ref.random_mlp(rng, [4, 5, 3]), ref.random_chain(rng, 4), "xy")
    with pytest.raises(osmc.OsmcFileError, match="wrong.safetensors") as info:
        osmc.Coordinates.load(wrong)
    assert isinstance(info.value, OSError)
    with pytest.raises(osmc.OsmcValueError, match=r"q: expected shape \(4,\), got \(3,\)"):
        xi.phi([0, 0, 0])
    with pytest.raises(osmc.OsmcValueError, match=r"qd\[0\] is not finite"):
        xi.jacobian_dot_times([0, 0, 0, 0], [np.nan, 0, 0, 0])
    with pytest.raises(osmc.OsmcValueError, match=r"Q: expected shape \(K, 4\)"):
        xi.jacobians(np.zeros((3, 3)))


def test_f32_precision_evaluates_the_stored_weights_in_single_precision(tmp_path):
    """precision="f32": the same network in f32 — within f32 round-off of the f64 evaluation
    (relative to the output scale), not equal to it; a bad precision is refused."""
    rng = np.random.default_rng(4)
    chain = ref.random_chain(rng, 3)
    layers = [(W.astype(np.float32).astype(float), b.astype(np.float32).astype(float))
              for W, b in ref.random_mlp(rng, [3, 64, 32, 2])]
    path = tmp_path / "coords.safetensors"
    ref.write_weights(path, layers, chain, "x", dtype="F32")
    x64, x32 = osmc.Coordinates.load(path), osmc.Coordinates.load(path, precision="f32")
    assert (x64.precision, x32.precision) == ("f64", "f32")
    Q = rng.uniform(-np.pi, np.pi, (50, 3))
    for q in Q:
        for f in ("phi", "jacobian"):
            a, b = getattr(x32, f)(q), getattr(x64, f)(q)
            assert np.abs(a - b).max() <= 1e-5 * max(np.abs(b).max(), 1e-3)
    assert not np.array_equal(x32.phi(Q[0]), x64.phi(Q[0]))
    # "mixed": φ as the f64 evaluation gives it (the same f64 sums of the f32 weights), the
    # Jacobian still f32.
    xm = osmc.Coordinates.load(path, precision="mixed")
    assert xm.precision == "mixed" and "mixed" in repr(xm)
    for q in Q:
        assert np.abs(xm.phi(q) - x64.phi(q)).max() <= 1e-12 * max(np.abs(x64.phi(q)).max(), 1.0)
        assert np.abs(xm.jacobian(q) - x64.jacobian(q)).max() <= 1e-5 * max(np.abs(x64.jacobian(q)).max(), 1e-3)
    assert not np.array_equal(xm.jacobian(Q[0]), x64.jacobian(Q[0]))  # computed in f32
    with pytest.raises(ValueError, match="precision"):
        osmc.Coordinates.load(path, precision="f16")


def test_a_spatial_model_gives_the_chain_of_the_urdf_it_records(tmp_path):
    """chain() of the Panda model is the SpatialChain of the URDF it records, found relative to
    the model file; a copy of the model without that URDF beside it is a file error naming it,
    and the same bytes without a path record no chain (a value error)."""
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    model = root / "models" / "panda_pose_inverse_mass" / "model.safetensors"
    arm = osmc.Coordinates.load(model).chain()
    assert isinstance(arm, osmc.SpatialChain) and arm.dof == 7 and arm.tip == "panda_hand_tcp"
    panda = osmc.SpatialChain.from_urdf(root / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(arm.mass_matrix(q), panda.mass_matrix(q))
    (tmp_path / "m").mkdir()
    shutil.copy(model, tmp_path / "m" / "model.safetensors")
    with pytest.raises(osmc.OsmcFileError, match="urdf/panda.urdf"):
        osmc.Coordinates.load(tmp_path / "m").chain()
    with pytest.raises(osmc.OsmcValueError, match="without a path"):
        osmc.Coordinates.from_bytes(model.read_bytes()).chain()
