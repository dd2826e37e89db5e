"""f, J, J̇, M, C, g against Pinocchio on random planar chains written as URDF files."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import osmc

import osmc_reference as ref
from conftest import to_osmc

#: Agreement with Pinocchio (two independent implementations, round-off only).
PIN_TOL = 1e-10
SAMPLES = 8
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: Rows (vx, vy, wz) of a 6-D frame Jacobian.
PLANAR_ROWS = [0, 1, 5]


def pinocchio_model(ch: ref.Chain, path):
    path.write_text(ref.urdf(ch))
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array([0.0, -ch.gravity, 0.0])
    return model, model.getFrameId("tip")


def osmc_chain(ch: ref.Chain, path) -> osmc.PlanarChain:
    """The chain read by osmc's URDF loader from the same file Pinocchio read."""
    arm = osmc.PlanarChain.from_urdf(path, tip="tip", gravity=ch.gravity)
    same = to_osmc(ch)
    for name in ["lengths", "masses", "com", "inertia"]:
        np.testing.assert_allclose(getattr(arm, name), getattr(same, name), atol=1e-15, rtol=0)
    assert arm.gravity == ch.gravity
    assert arm.joint_names == [f"joint{i + 1}" for i in range(ch.n)]
    return arm


def test_against_pinocchio(chains, tmp_path):
    ch, _, rng = chains
    path = tmp_path / "chain.urdf"
    model, tip = pinocchio_model(ch, path)
    arm = osmc_chain(ch, path)
    assert model.nq == arm.dof == ch.n
    data = model.createData()
    for _ in range(SAMPLES):
        q, v = rng.uniform(-np.pi, np.pi, ch.n), rng.uniform(-2, 2, ch.n)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        oMf = data.oMf[tip]
        f = arm.forward_kinematics(q)
        np.testing.assert_allclose(f[:2], oMf.translation[:2], atol=PIN_TOL, rtol=0)
        rot = oMf.rotation
        assert abs(np.angle(np.exp(1j * (f[2] - np.arctan2(rot[1, 0], rot[0, 0]))))) < PIN_TOL

        # eigenpy returns 1-D arrays for single-column matrices: reshape.
        J6 = np.reshape(pin.computeFrameJacobian(model, data, q, tip, LWA), (6, ch.n))
        np.testing.assert_allclose(arm.jacobian(q, "xyphi"), J6[PLANAR_ROWS], atol=PIN_TOL, rtol=0)

        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacements(model, data)
        dJ6 = np.reshape(pin.getFrameJacobianTimeVariation(model, data, tip, LWA), (6, ch.n))
        np.testing.assert_allclose(arm.jacobian_dot(q, v, "xyphi"), dJ6[PLANAR_ROWS], atol=PIN_TOL, rtol=0)

        M = np.reshape(pin.crba(model, data, q), (ch.n, ch.n))
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(arm.mass_matrix(q), M, atol=PIN_TOL, rtol=0)

        C = np.reshape(pin.computeCoriolisMatrix(model, data, q, v), (ch.n, ch.n))
        np.testing.assert_allclose(arm.coriolis_matrix(q, v), C, atol=PIN_TOL, rtol=0)

        g = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(arm.gravity_torques(q), g, atol=PIN_TOL, rtol=0)

        a = rng.uniform(-3, 3, ch.n)
        np.testing.assert_allclose(arm.inverse_dynamics(q, v, a), pin.rnea(model, data, q, v, a), atol=PIN_TOL, rtol=0)
        tau = rng.uniform(-5, 5, ch.n)
        np.testing.assert_allclose(arm.forward_dynamics(q, v, tau), pin.aba(model, data, q, v, tau), atol=1e-9, rtol=0)


def test_batched_mass_matrices_against_pinocchio(tmp_path):
    rng = np.random.default_rng(11)
    ch = ref.random_chain(rng, 4)
    path = tmp_path / "chain.urdf"
    model, _ = pinocchio_model(ch, path)
    data = model.createData()
    arm = osmc_chain(ch, path)
    Q = rng.uniform(-np.pi, np.pi, (200, ch.n))
    Ms = arm.mass_matrices(Q)
    Minv = arm.inverse_mass_matrices(Q)
    for q, M, Mi in zip(Q, Ms, Minv):
        P = pin.crba(model, data, q)
        P = np.triu(P) + np.triu(P, 1).T
        np.testing.assert_allclose(M, P, atol=PIN_TOL, rtol=0)
        np.testing.assert_allclose(Mi, np.linalg.inv(P), atol=1e-9, rtol=1e-9)


@pytest.mark.parametrize("n", [2, 3])
def test_urdf_is_what_pinocchio_reads(n, tmp_path):
    """Sanity of the test's URDF writer: Pinocchio sees the masses and CoMs we wrote."""
    ch = ref.random_chain(np.random.default_rng(n), n)
    model, _ = pinocchio_model(ch, tmp_path / "c.urdf")
    for i in range(n):
        inertia = model.inertias[i + 1]
        assert inertia.mass == pytest.approx(ch.masses[i])
        np.testing.assert_allclose(inertia.lever[:2], ch.com[i], atol=1e-15)
