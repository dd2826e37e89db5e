"""One joint convention: joint numbers 1..n (q₁…qₙ, panda_joint1…7) in every ``joints``
argument, as in a scenario's ``joints``, checked by the same core function with the same
message."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
PANDA_URDF = ROOT / "models" / "urdf" / "panda.urdf"

SCENARIO = """
name = "joint_numbers"
duration = 0.02
step = 0.001
[robot]
lengths = [0.4, 0.3, 0.3]
masses = [1.0, 1.0, 1.0]
task = "xy"
[coordinates]
analytic = "joint_subset"
joints = {joints}
[controller]
kind = "{kind}"
stiffness = 20.0
{extra}
[initial]
q0 = [0.7, -0.4, 0.9]
"""


def scenario(tmp_path, joints="[3]", kind="augmented_impedance", extra=""):
    path = tmp_path / "joints.toml"
    path.write_text(SCENARIO.format(joints=joints, kind=kind, extra=extra))
    return path


def test_joint_subset_three_is_q3_in_python_and_in_a_scenario(tmp_path):
    arm = osmc.PlanarChain([0.4, 0.3, 0.3])
    xi = osmc.Coordinates.analytic("joint_subset", arm, joints=[3], task="xy")
    q = np.array([0.7, -0.4, 0.9])
    assert xi.phi(q).tolist() == [q[2]]
    np.testing.assert_array_equal(xi.jacobian(q), [[0.0, 0.0, 1.0]])
    run = osmc.simulate(scenario(tmp_path))
    assert run["failure"] is None
    Q, XI = run["arrays"]["q"], run["arrays"]["xi"]
    assert len(Q) > 2
    np.testing.assert_array_equal(XI[:, 0], Q[:, 2])
    np.testing.assert_array_equal(xi.phis(Q), XI)


def test_a_joint_number_out_of_range_is_refused_alike(tmp_path):
    """0 and n + 1 are refused naming joints[k], the number and n, in Python (coordinates,
    controller keywords, the joint-impedance design) and in a scenario — the core's message."""
    arm = osmc.PlanarChain([0.4, 0.3, 0.3])
    reason = "joints[0] = 0 is invalid: not a joint number in 1..=3"
    with pytest.raises(osmc.OsmcValueError, match=reason.replace("[", r"\[").replace("]", r"\]")) as py:
        osmc.Coordinates.analytic("joint_subset", arm, joints=[0])
    with pytest.raises(osmc.OsmcValueError) as sim:
        osmc.simulate(scenario(tmp_path, joints="[0]"))
    assert "coordinates.joints" in str(sim.value) and f"coordinates.{reason}" in str(sim.value), str(sim.value)
    assert str(py.value).startswith(reason)
    with pytest.raises(osmc.OsmcValueError, match=r"joints\[1\] = 4 is invalid: not a joint number in 1..=3"):
        osmc.nullspace_joint_impedance(arm, [0.1, 0.2, 0.3], [2, 4], [1.0, 1.0], [0.7, 0.7])
    with pytest.raises(osmc.OsmcValueError, match=r"joints\[1\] = 2 is invalid: joint 2 is listed twice \(also at joints\[0\]\)"):
        osmc.Controller("nullspace", arm, task="xy", stiffness=1.0, joint_stiffness=1.0, joint_damping=1.0,
                        joints=[2, 2])
    with pytest.raises(osmc.OsmcValueError) as sim:
        osmc.simulate(scenario(tmp_path, kind="nullspace", extra="joints = [2, 2]"))
    assert "controller.joints[1] = 2 is invalid: joint 2 is listed twice" in str(sim.value), str(sim.value)


def test_controller_joints_drive_the_numbered_joints():
    """The null-space baseline's ``joints=[3]`` drives q₃: a set point on it alone gives the
    torque of a full-posture set point that differs from q in joint 3 only."""
    arm = osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")
    q = np.array([0.1, -0.4, 0.2, -2.1, 0.1, 1.9, 0.7])
    x = arm.task_vector(q)
    kw = dict(task="pose", stiffness_x=100.0, stiffness_xi=0.0, joint_stiffness=5.0, joint_damping=1.0)
    one = osmc.Controller("nullspace", arm, joints=[3], **kw)
    every = osmc.Controller("nullspace", arm, joints=list(range(1, 8)), **kw)
    q_d = q.copy()
    q_d[2] += 0.2
    np.testing.assert_allclose(
        one.step(q, np.zeros(7), np.r_[x, q_d[2]])[0], every.step(q, np.zeros(7), np.r_[x, q_d])[0], atol=1e-9
    )
    swivel = osmc.Coordinates.analytic("swivel", arm, joints=[2, 4, 6])
    np.testing.assert_array_equal(swivel.phi(q), osmc.Coordinates.analytic("swivel", arm).phi(q))
