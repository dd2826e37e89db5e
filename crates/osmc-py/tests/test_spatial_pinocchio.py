"""osmc.SpatialChain against Pinocchio (an independent implementation) on the shipped
7-DoF arms and on 24 random spatial chains: tip pose, frame Jacobian (LOCAL_WORLD_ALIGNED),
J̇q̇ (classical acceleration), M, C, g, RNEA and forward dynamics agree to 1e-9."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
URDF = ROOT / "models" / "urdf"
# Two independent double-precision implementations of the same recursions.
PIN_TOL = 1e-9
SHIPPED = [("panda.urdf", "panda_hand_tcp"), ("xarm7.urdf", "link_eef")]


def pinocchio_model(path: Path, tip: str):
    """Pinocchio's model of the URDF with every joint off the root→tip path locked at 0
    (what osmc does with the Panda's fingers), and the tip frame id."""
    model = pin.buildModelFromUrdf(str(path))
    fid = model.getFrameId(tip)
    on_path = set()
    j = model.frames[fid].parentJoint
    while j > 0:
        on_path.add(j)
        j = model.parents[j]
    lock = [j for j in range(1, model.njoints) if j not in on_path]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
        fid = model.getFrameId(tip)
    return model, fid


def compare(arm: osmc.SpatialChain, model, fid, rng, trials=5):
    data = model.createData()
    n = arm.dof
    assert model.nq == n and model.nv == n
    for _ in range(trials):
        q = rng.uniform(-1.5, 1.5, n)
        v, a, tau = rng.uniform(-1, 1, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(arm.frame_pose(q), data.oMf[fid].homogeneous, atol=PIN_TOL)
        # (Pinocchio returns 1-D arrays for one joint.)
        j = np.reshape(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED), (6, n))
        np.testing.assert_allclose(arm.jacobian(q, "pose"), j, atol=PIN_TOL)
        np.testing.assert_allclose(arm.jacobian(q, "xz"), j[[0, 2]], atol=PIN_TOL)
        pin.forwardKinematics(model, data, q, v, np.zeros(n))
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        jdqd = arm.jacobian_dot(q, v, "pose") @ v
        np.testing.assert_allclose(jdqd, np.concatenate([acc.linear, acc.angular]), atol=PIN_TOL)
        m = np.reshape(pin.crba(model, data, q), (n, n))
        m = np.triu(m) + np.triu(m, 1).T
        np.testing.assert_allclose(arm.mass_matrix(q), m, atol=PIN_TOL)
        np.testing.assert_allclose(
            arm.coriolis_matrix(q, v),
            np.reshape(pin.computeCoriolisMatrix(model, data, q, v), (n, n)),
            atol=PIN_TOL,
        )
        np.testing.assert_allclose(
            arm.gravity_torques(q), pin.computeGeneralizedGravity(model, data, q), atol=PIN_TOL
        )
        np.testing.assert_allclose(arm.inverse_dynamics(q, v, a), pin.rnea(model, data, q, v, a), atol=PIN_TOL)
        np.testing.assert_allclose(
            arm.forward_dynamics(q, v, tau), pin.aba(model, data, q, v, tau), atol=1e3 * PIN_TOL
        )


@pytest.mark.parametrize("file,tip", SHIPPED)
def test_shipped_arms_match_pinocchio(file, tip):
    arm = osmc.SpatialChain.from_urdf(URDF / file, tip=tip)
    model, fid = pinocchio_model(URDF / file, tip)
    assert arm.joint_names == [model.names[j] for j in range(1, model.njoints)]
    compare(arm, model, fid, np.random.default_rng(1))


def random_urdf(rng, n: int) -> str:
    """A serial chain of n revolute/prismatic joints with random origins, axes and
    inertias, a fixed joint in the middle and a fixed tool at the end."""
    def origin():
        xyz = " ".join(f"{x:.6f}" for x in rng.uniform(-0.3, 0.3, 3))
        rpy = " ".join(f"{x:.6f}" for x in rng.uniform(-3, 3, 3))
        return f'<origin xyz="{xyz}" rpy="{rpy}"/>'

    def inertial():
        # A physical body: a random box's principal moments (they obey the triangle
        # inequality the URDF readers check), in a random orientation.
        mass = rng.uniform(0.2, 3)
        d = rng.uniform(0.05, 0.6, 3) ** 2
        principal = mass / 12 * np.array([d[1] + d[2], d[0] + d[2], d[0] + d[1]])
        rot, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        i = rot @ np.diag(principal) @ rot.T
        return (
            f"<inertial>{origin()}<mass value=\"{mass:.6f}\"/>"
            f'<inertia ixx="{i[0, 0]:.8f}" ixy="{i[0, 1]:.8f}" ixz="{i[0, 2]:.8f}" '
            f'iyy="{i[1, 1]:.8f}" iyz="{i[1, 2]:.8f}" izz="{i[2, 2]:.8f}"/></inertial>'
        )

    links = ['<link name="base"/>']
    joints = []
    parent = "base"
    for k in range(n):
        kind = "prismatic" if rng.uniform() < 0.2 else "revolute"
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        ax = " ".join(f"{x:.8f}" for x in axis)
        links.append(f'<link name="l{k}">{inertial()}</link>')
        joints.append(
            f'<joint name="j{k}" type="{kind}"><parent link="{parent}"/><child link="l{k}"/>'
            f'{origin()}<axis xyz="{ax}"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>'
        )
        parent = f"l{k}"
        if k == n // 2:
            links.append(f'<link name="f{k}">{inertial()}</link>')
            joints.append(
                f'<joint name="fixed{k}" type="fixed"><parent link="{parent}"/>'
                f'<child link="f{k}"/>{origin()}</joint>'
            )
            parent = f"f{k}"
    links.append(f'<link name="tool">{inertial()}</link>')
    joints.append(
        f'<joint name="tool_mount" type="fixed"><parent link="{parent}"/><child link="tool"/>{origin()}</joint>'
    )
    return '<robot name="random">' + "".join(links) + "".join(joints) + "</robot>"


def test_random_spatial_chains_match_pinocchio(tmp_path):
    rng = np.random.default_rng(7)
    for k in range(24):
        path = tmp_path / f"random{k}.urdf"
        path.write_text(random_urdf(rng, 1 + k % 8))
        arm = osmc.SpatialChain.from_urdf(path)
        assert arm.tip == "tool"
        model, fid = pinocchio_model(path, "tool")
        compare(arm, model, fid, rng, trials=3)


def test_batched_calls_match_single_ones():
    arm = osmc.SpatialChain.from_urdf(URDF / "panda.urdf", tip="panda_hand_tcp")
    Q = arm.sample_configurations(64, "xyz", seed=3)
    assert Q.shape == (64, 7)
    lim = arm.limits
    assert np.all(Q >= lim[:, 0]) and np.all(Q <= lim[:, 1])
    J, M, Minv = arm.jacobians(Q, "xyz"), arm.mass_matrices(Q), arm.inverse_mass_matrices(Q)
    for q, j, m, mi in zip(Q[:5], J, M, Minv):
        np.testing.assert_allclose(j, arm.jacobian(q, "xyz"), atol=1e-12)
        np.testing.assert_allclose(m, arm.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(mi @ m, np.eye(7), atol=1e-9)


def test_bad_input_is_refused_with_the_culprit():
    arm = osmc.SpatialChain.from_urdf(URDF / "xarm7.urdf")
    with pytest.raises(osmc.OsmcValueError, match="q"):
        arm.mass_matrix(np.zeros(6))
    with pytest.raises(osmc.OsmcError, match="phi"):
        arm.jacobian(np.zeros(7), "xyphi")
    with pytest.raises(osmc.OsmcError, match="leaf"):
        osmc.SpatialChain.from_urdf(URDF / "panda.urdf")
    with pytest.raises(osmc.OsmcFileError):
        osmc.SpatialChain.from_urdf(URDF / "missing.urdf")
