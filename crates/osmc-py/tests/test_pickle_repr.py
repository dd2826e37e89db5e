"""Pickling (a round trip gives an object with identical outputs) and reprs in Python syntax
(no Rust Debug formatting: no Some(…), None/True/False as Python writes them)."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
PANDA_URDF = ROOT / "models" / "urdf" / "panda.urdf"
PLANAR_URDF = ROOT / "models" / "urdf" / "planar3.urdf"
PANDA_MODEL = ROOT / "models" / "panda_pose_inverse_mass" / "model.safetensors"
PLANAR_MODEL = ROOT / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"

#: Rust Debug spellings that must not reach a repr.
RUST_ISMS = ["Some(", "true", "false", "\\\"", "Task {"]


def round_trip(obj):
    return pickle.loads(pickle.dumps(obj))


@pytest.fixture(scope="module")
def panda():
    return osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")


def test_chains_pickle_to_equal_chains(panda):
    rng = np.random.default_rng(41)
    made = osmc.PlanarChain([0.4, 0.3, 0.2], [1.0, 2.0, 0.5], [[0.2, 0.01], [0.1, 0.0], [0.1, -0.02]],
                            [0.02, 0.03, 0.01], gravity=3.5)
    read = osmc.PlanarChain.from_urdf(PLANAR_URDF, gravity=9.0)
    for chain, task in [(made, "xy"), (read, "xyphi"), (panda, "pose")]:
        copy = round_trip(chain)
        assert type(copy) is type(chain) and copy.joint_names == chain.joint_names
        q, qd = rng.uniform(-1, 1, chain.dof), rng.uniform(-1, 1, chain.dof)
        for f in ["mass_matrix", "gravity_torques"]:
            np.testing.assert_array_equal(getattr(copy, f)(q), getattr(chain, f)(q))
        np.testing.assert_array_equal(copy.coriolis_matrix(q, qd), chain.coriolis_matrix(q, qd))
        np.testing.assert_array_equal(copy.jacobian(q, task), chain.jacobian(q, task))
        np.testing.assert_array_equal(copy.task_vector(q, task), chain.task_vector(q, task))


def test_coordinates_pickle_to_equal_coordinates(panda, tmp_path):
    """Learned coordinates keep their weights in the pickle (the file may be gone), with their
    precision; analytic ones are made again from their arguments."""
    rng = np.random.default_rng(42)
    moved = tmp_path / "model.safetensors"
    moved.write_bytes(PLANAR_MODEL.read_bytes())
    learned = osmc.Coordinates.load(moved, precision="f32")
    data = pickle.dumps(learned)
    moved.unlink()
    planar = osmc.PlanarChain([0.5, 0.4, 0.3])
    cases = [
        (pickle.loads(data), learned, 3),
        (None, osmc.Coordinates.load(PANDA_MODEL), 7),
        (None, osmc.Coordinates.analytic("joint_subset", planar, joints=[2, 3], task="x"), 3),
        (None, osmc.Coordinates.analytic("swivel", panda, joints=[2, 4, 6], task="pose"), 7),
    ]
    for copy, coords, n in cases:
        copy = copy if copy is not None else round_trip(coords)
        assert (copy.kind, copy.precision, copy.task, copy.dim) == (coords.kind, coords.precision, coords.task, coords.dim)
        assert repr(copy) == repr(coords)
        Q = np.array([[0.1, -0.4, 0.2, -2.1, 0.1, 1.2, 0.3][:n]]) + rng.normal(0.0, 0.05, (5, n))
        np.testing.assert_array_equal(copy.phis(Q), coords.phis(Q))
        np.testing.assert_array_equal(copy.jacobians(Q), coords.jacobians(Q))


def test_controllers_pickle_to_equal_controllers(panda):
    rng = np.random.default_rng(43)
    swivel = osmc.Coordinates.analytic("swivel", panda, task="pose")
    q, qd = np.array([0.1, -0.4, 0.2, -2.1, 0.1, 1.9, 0.7]), 0.2 * rng.standard_normal(7)
    x_d = panda.task_vector(q) + 0.01
    xi_d = swivel.phi(q) + 0.1
    steps = [
        (osmc.Controller("augmented_impedance", panda, swivel, stiffness_x=200.0, stiffness_xi=5.0,
                         damping_design="independent"), lambda c: c.step(q, qd, np.r_[x_d, xi_d])),
        (osmc.Controller("nullspace", panda, task="pose", stiffness=100.0, joint_stiffness=2.0,
                         joint_damping=1.0, joints=[3]), lambda c: c.step(q, qd, np.r_[x_d, 0.3])),
        (osmc.AugmentedImpedance(panda, swivel, 100.0, damping_ratio=0.8), lambda c: c.torque(q, qd, x_d, xi_d)),
        (osmc.FeedforwardController(panda, swivel, 100.0), lambda c: c.torque(q, qd, np.r_[x_d, xi_d], np.zeros(7), np.zeros(7))),
        (osmc.KinematicController(panda, swivel, 2.0), lambda c: c.velocity(q, x_d, xi_d)),
        (osmc.TaskImpedance(panda, "xyz", 100.0), lambda c: c.torque(q, qd, x_d[:3], np.zeros(3))),
        (osmc.NullspaceImpedance(panda, "pose", 100.0, 2.0, 1.0), lambda c: c.torque(q, qd, x_d, np.zeros(6), q)),
        (osmc.PseudoInverseResolver(panda, "pose"), lambda c: c.toward(q, x_d)),
        (osmc.AugmentedResolver(panda, swivel, xi_gain=0.5), lambda c: c.toward(q, x_d, xi_d)),
    ]
    for ctl, step in steps:
        copy = round_trip(ctl)
        assert type(copy) is type(ctl)
        (a, log_a), (b, log_b) = step(ctl), step(copy)
        np.testing.assert_array_equal(a, b)
        assert log_a.keys() == log_b.keys()
    ctl = steps[0][0]
    assert round_trip(ctl).name == ctl.name and round_trip(ctl).setpoint_dim == ctl.setpoint_dim


def test_a_prefilter_refuses_pickling_by_name():
    """Its state is its integration so far: pickle says so rather than losing it."""
    with pytest.raises(TypeError, match="Prefilter"):
        pickle.dumps(osmc.Prefilter([0.0, 1.0]))


def test_reprs_are_python(panda):
    planar = osmc.PlanarChain([0.5, 0.25], gravity=0.0)
    copy = eval(repr(planar), {"PlanarChain": osmc.PlanarChain})
    np.testing.assert_array_equal(copy.mass_matrix([0.3, 0.2]), planar.mass_matrix([0.3, 0.2]))
    objects = [
        planar,
        panda,
        osmc.Coordinates.load(PLANAR_MODEL),
        osmc.Coordinates.load(PLANAR_MODEL, precision="mixed"),
        osmc.Coordinates.analytic("joint_differences", planar),
        osmc.Coordinates.analytic("joint_subset", panda, joints=[3], task="pose"),
        osmc.Controller("task_impedance", panda, task="xyz", stiffness=10.0),
        osmc.TaskImpedance(panda, "xyz", 10.0),
        osmc.Prefilter([0.0]),
    ]
    for obj in objects:
        r = repr(obj)
        assert not any(bad in r for bad in RUST_ISMS), r
    analytic = repr(objects[4])
    assert "task=None" in analytic and "metric=None" in analytic, analytic
    assert "joints=[3]" in repr(objects[5]) and "task='pose'" in repr(objects[5])
    assert "path='" in repr(objects[2]) and "metric='inverse_mass'" in repr(objects[2])
    assert "tip='panda_hand_tcp'" in repr(panda) and "'panda_joint1'" in repr(panda)
    assert repr(objects[6]) == "Controller('task_impedance', task='xyz', command_kind='torque', setpoint_dim=3)"
