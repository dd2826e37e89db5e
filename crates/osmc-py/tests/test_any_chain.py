"""One Python API for every robot: the classes and calls that took only a PlanarChain run on
the Panda with its learned pose model, and coordinates are refused on a chain, task or robot
they were not made for — with the simulator's message."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
PANDA_URDF = ROOT / "models" / "urdf" / "panda.urdf"
PANDA_MODEL = ROOT / "models" / "panda_pose_inverse_mass" / "model.safetensors"
XARM_MODEL = ROOT / "models" / "xarm7_pose_inverse_mass" / "model.safetensors"
PLANAR_MODEL = ROOT / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"
PANDA_SCENARIO = ROOT / "scenarios" / "g_panda_osmc_elbow.toml"

#: Two routes to one quantity (matrix products, solves) agree to this.
ROUTE_TOL = 1e-9
#: A configuration inside the Panda model's domain (its reference configuration, perturbed).
Q_REF = np.array([0.0, -0.3, 0.0, -2.1, 0.0, 0.95, -1.6])


@pytest.fixture(scope="module")
def panda():
    return osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")


@pytest.fixture(scope="module")
def model():
    return osmc.Coordinates.load(PANDA_MODEL)


def state(seed):
    rng = np.random.default_rng(seed)
    return Q_REF + 0.05 * rng.standard_normal(7), 0.2 * rng.standard_normal(7), rng


def test_the_planar_only_calls_run_on_the_panda(panda, model):
    """KinematicController, PseudoInverseResolver, AugmentedResolver, task_accelerations and
    nullspace_joint_impedance on the Panda (task "pose", the learned model), against
    osmc.Controller for the same law or against J, M, C, J̇ from the chain."""
    q, qd, rng = state(21)
    x = panda.task_vector(q, "pose")
    x_d = x + np.r_[0.01, -0.02, 0.01, 0.0, 0.0, 0.0]
    xi_d = model.phi(q) + 0.05

    kin = osmc.KinematicController(panda, model, stiffness=3.0)
    ref = osmc.Controller("kinematic", panda, model, stiffness=3.0)
    qd_cmd, log = kin.velocity(q, x_d, xi_d)
    np.testing.assert_allclose(qd_cmd, ref.step(q, qd, np.r_[x_d, xi_d])[0], atol=ROUTE_TOL)
    Ja = np.vstack([panda.jacobian(q, "pose"), model.jacobian(q)])
    np.testing.assert_allclose(kin.linearisation(q), -3.0 * Ja.T @ Ja, atol=ROUTE_TOL)
    np.testing.assert_allclose(log["x_error"], panda.task_error(q, x_d), atol=ROUTE_TOL)

    pinv = osmc.PseudoInverseResolver(panda, "pose")
    dq, _ = pinv.toward(q, x_d)
    J = panda.jacobian(q, "pose")
    np.testing.assert_allclose(dq, -np.linalg.pinv(J) @ panda.task_error(q, x_d), atol=ROUTE_TOL)
    ref = osmc.Controller("resolved_rate_pseudoinverse", panda, task="pose")
    np.testing.assert_allclose(10.0 * dq, ref.step(q, qd, x_d)[0], atol=ROUTE_TOL)

    res = osmc.AugmentedResolver(panda, model, xi_gain=1.0)
    dq, log = res.toward(q, x_d, xi_d)
    rhs = np.r_[-panda.task_error(q, x_d), xi_d - model.phi(q)]
    np.testing.assert_allclose(dq, np.linalg.solve(Ja, rhs), atol=ROUTE_TOL)
    ref = osmc.Controller("resolved_rate_augmented_inverse", panda, model, xi_gain=1.0)
    np.testing.assert_allclose(10.0 * dq, ref.step(q, qd, np.r_[x_d, xi_d])[0], atol=ROUTE_TOL)

    tau = rng.standard_normal(7)
    err, curv, cc = osmc.task_accelerations(panda, q, qd, tau, "pose")
    M = panda.mass_matrix(q)
    np.testing.assert_allclose(err, J @ np.linalg.solve(M, tau), atol=ROUTE_TOL)
    np.testing.assert_allclose(curv, panda.jacobian_dot(q, qd, "pose") @ qd, atol=ROUTE_TOL)
    np.testing.assert_allclose(cc, J @ np.linalg.solve(M, panda.coriolis_matrix(q, qd) @ qd), atol=ROUTE_TOL)

    k0, d0 = osmc.nullspace_joint_impedance(panda, q, [3], [20.0], [0.7])
    assert k0[2] == 20.0 and d0[2] == pytest.approx(2 * 0.7 * np.sqrt(20.0 * M[2, 2]), rel=ROUTE_TOL)
    np.testing.assert_allclose(np.delete(k0, 2), 20.0)


def core_reason(message: str) -> str:
    """The core's reason in a binding message "coordinates: <model>: <reason>"."""
    assert message.startswith("coordinates: "), message
    return message.split(": ", 2)[2]


def test_a_model_for_another_robot_is_refused_by_name_as_the_simulator_does(panda):
    """The xArm7's model on the Panda: every class taking coordinates refuses it, naming the
    model file, both robots' joints and the joint that differs; the simulator refuses the
    same model on a Panda scenario with the same reason."""
    xarm = osmc.Coordinates.load(XARM_MODEL)
    makers = [
        lambda: osmc.Controller("augmented_impedance", panda, xarm, stiffness=10.0),
        lambda: osmc.AugmentedImpedance(panda, xarm, 10.0),
        lambda: osmc.FeedforwardController(panda, xarm, 10.0),
        lambda: osmc.KinematicController(panda, xarm, 1.0),
        lambda: osmc.AugmentedResolver(panda, xarm),
    ]
    messages = []
    for make in makers:
        with pytest.raises(osmc.OsmcValueError) as err:
            make()
        messages.append(str(err.value))
    assert len(set(messages)) == 1, messages
    msg = messages[0]
    for words in [str(XARM_MODEL), "xarm7.urdf", "joint1", "panda_joint1", "link_eef", "panda_hand_tcp"]:
        assert words in msg, (words, msg)
    with pytest.raises(osmc.OsmcValueError) as sim:
        osmc.simulate(PANDA_SCENARIO, model=XARM_MODEL, duration=0.01)
    assert "coordinates.model" in str(sim.value) and core_reason(msg) in str(sim.value), (msg, str(sim.value))


def test_a_planar_model_on_other_links_or_another_task_is_refused():
    """The 3-link model on a chain whose first link is longer: refused naming link 1's length
    in both; the same model for task "y" (it completes "x"): refused naming both tasks."""
    coords = osmc.Coordinates.load(PLANAR_MODEL)
    own = coords.chain()
    lengths = own.lengths.copy()
    lengths[0] += 0.1
    other = osmc.PlanarChain(lengths, own.masses, own.com, own.inertia, gravity=own.gravity)
    with pytest.raises(osmc.OsmcValueError, match=r"link 1 length 0\.333.* in the model vs 0\.433"):
        osmc.Controller("augmented_impedance", other, coords, stiffness=10.0)
    with pytest.raises(osmc.OsmcValueError, match=r"model is for task \"x\", the controller's task is \"y\""):
        osmc.Controller("augmented_impedance", own, coords, task="y", stiffness=10.0)
    with pytest.raises(osmc.OsmcValueError, match=r"model is for task \"x\", the controller's task is \"y\""):
        osmc.AugmentedResolver(own, coords, task="y")
    # Its own chain is accepted, and analytic coordinates carry their chain's n.
    osmc.Controller("augmented_impedance", own, coords, stiffness=10.0)
    two = osmc.Coordinates.analytic("joint_differences", osmc.PlanarChain([0.5, 0.5]), task="phi")
    with pytest.raises(osmc.OsmcValueError, match=r"analytic joint_differences: made for 2 joints, this chain has 3"):
        osmc.Controller("augmented_impedance", own, two, stiffness=10.0)
