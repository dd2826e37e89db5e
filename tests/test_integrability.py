"""`osmc.integrability` (osmc-core's Frobenius check of span(A Jᵀ)), against cases whose answer is
known and against the pure-NumPy reference route of tests/integrability_reference.py (`twist`):

* m = 2 in three joints, A = I: the twist equals |n · (∇ × n)| of the unit self-motion direction
  n = (∇x × ∇y)/|·| — the classical integrability condition for a field of planes, computed here
  by a second route (finite differences of n itself);
* a Cartesian gantry (prismatic joints only: J and M constant) is involutive for every task and
  metric — the check does not report twist where there is none;
* one task coordinate (m = 1) is always involutive;
* the Panda's pose task is not: no exact orthogonal coordinates exist for it, in either metric;
* the library and the NumPy route agree configuration by configuration, the library samples as
  ``sample_configurations`` does, bad arguments are refused by name, and the script's CLI runs.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import osmc

import integrability_reference

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("integrability", ROOT / "scripts" / "integrability.py")
integrability = importlib.util.module_from_spec(spec)
spec.loader.exec_module(integrability)

#: Agreement of two difference quotients of O(1) quantities (both with steps of 1e-6).
CURL_TOL = 1e-6
#: The Panda's pose task: measured twist ≥ 0.1 at every sampled configuration (median ≈ 1).
PANDA_MIN_TWIST = 0.05
STEP = 1e-6


def metric(inverse_mass: bool) -> str:
    return "inverse_mass" if inverse_mass else "identity"


def twist_at(chain, task: str, q, inverse_mass: bool) -> float:
    """The library's twist at one configuration."""
    return osmc.integrability(chain, task, metric(inverse_mass), configurations=[q])["max"]


def unit_normal(chain, q):
    jac = np.asarray(chain.jacobian(q, "xy"))
    v = np.cross(jac[0], jac[1])
    return v / np.linalg.norm(v)


def test_twist_is_n_dot_curl_n_for_planes_in_three_joints():
    chain = osmc.PlanarChain.from_urdf(ROOT / "models" / "urdf" / "planar3.urdf")
    qs = np.asarray(chain.sample_configurations(10, "xy", seed=4))
    worst = 0.0
    for q in qs:
        d = np.zeros((3, 3))
        for k in range(3):
            e = np.zeros(3)
            e[k] = STEP
            d[:, k] = (unit_normal(chain, q + e) - unit_normal(chain, q - e)) / (2 * STEP)
        curl = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
        expected = abs(unit_normal(chain, q) @ curl)
        got = twist_at(chain, "xy", q, inverse_mass=False)
        assert expected > 0.01, "a configuration with no twist tests nothing"
        worst = max(worst, abs(got - expected))
    assert worst < CURL_TOL


def gantry_urdf() -> str:
    """Four prismatic joints (x, y, z, x) with tilted links: constant J and M."""
    axes = ["1 0 0", "0 1 0", "0 0 1", "1 0 0"]
    links, joints, parent = ['<link name="base"/>'], [], "base"
    for k, ax in enumerate(axes):
        links.append(
            f'<link name="l{k}"><inertial><origin xyz="0.1 0.05 0" rpy="0.3 0.2 0.1"/><mass value="{1.0 + k}"/>'
            f'<inertia ixx="0.2" ixy="0.01" ixz="0" iyy="0.25" iyz="0.02" izz="0.3"/></inertial></link>'
        )
        joints.append(
            f'<joint name="j{k}" type="prismatic"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="{ax}"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
        )
        parent = f"l{k}"
    return f'<robot name="gantry">{"".join(links)}{"".join(joints)}</robot>'


@pytest.mark.parametrize("inverse_mass", [True, False])
def test_a_gantry_is_involutive(tmp_path, inverse_mass):
    path = tmp_path / "gantry.urdf"
    path.write_text(gantry_urdf())
    chain = osmc.SpatialChain.from_urdf(path, tip="l3")
    qs = np.random.default_rng(2).uniform(-0.5, 0.5, (5, 4))
    res = osmc.integrability(chain, "xyz", metric(inverse_mass), configurations=qs)
    assert res["involutive"], res


def test_one_task_coordinate_is_involutive():
    chain = osmc.PlanarChain.from_urdf(ROOT / "models" / "urdf" / "planar3.urdf")
    assert osmc.integrability(chain, "x", "inverse_mass", samples=5, seed=1)["max"] == 0.0


@pytest.mark.parametrize("inverse_mass", [True, False])
def test_the_panda_pose_task_is_not_involutive(inverse_mass):
    arm = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    qs = np.asarray(arm.sample_configurations(8, "pose", seed=5))
    res = osmc.integrability(arm, "pose", metric(inverse_mass), configurations=qs)
    assert not res["involutive"]
    assert "nullspace" in res["recommendation"]
    assert min(twist_at(arm, "pose", q, inverse_mass) for q in qs) > PANDA_MIN_TWIST


@pytest.mark.parametrize("inverse_mass", [True, False])
@pytest.mark.parametrize(("robot", "task"), [("planar4", "xy"), ("planar4", "xyphi"), ("panda", "pose"), ("panda", "xyz")])
def test_library_agrees_with_the_numpy_route(robot, task, inverse_mass):
    if robot == "panda":
        arm = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    else:
        arm = osmc.PlanarChain([0.25] * 4)
    qs = np.asarray(arm.sample_configurations(4, task, threshold=0.05, seed=7))
    for q in qs:
        want = integrability_reference.twist(arm, task, q, inverse_mass)
        got = twist_at(arm, task, q, inverse_mass)
        assert got == pytest.approx(want, rel=1e-5, abs=1e-7), q
    res = osmc.integrability(arm, task, metric(inverse_mass), configurations=qs)
    ref = np.array([integrability_reference.twist(arm, task, q, inverse_mass) for q in qs])
    assert res["samples"] == 4 and res["task"] == task and res["metric"] == metric(inverse_mass)
    for key, value in [("median", np.median(ref)), ("p95", np.percentile(ref, 95)), ("max", ref.max())]:
        assert res[key] == pytest.approx(value, rel=1e-5), key


def test_library_samples_as_sample_configurations():
    """Default bounds: the URDF's joint limits for a SpatialChain, [−π, π] for a PlanarChain."""
    arm = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    planar = osmc.PlanarChain.from_urdf(ROOT / "models" / "urdf" / "planar3.urdf")
    for chain, task in [(arm, "pose"), (planar, "xy")]:
        qs = chain.sample_configurations(6, task, threshold=1e-3, seed=3)
        assert osmc.integrability(chain, task, samples=6, seed=3) == osmc.integrability(chain, task, configurations=qs)
    box = [(-0.5, 0.5)] * 3
    qs = planar.sample_configurations(5, "xy", threshold=0.1, bounds=box, seed=2)
    assert osmc.integrability(planar, "xy", samples=5, seed=2, bounds=box, threshold=0.1) == osmc.integrability(planar, "xy", configurations=qs)


def test_bad_arguments_are_refused_by_name():
    arm = osmc.PlanarChain.from_urdf(ROOT / "models" / "urdf" / "planar3.urdf")
    for kwargs, name in [
        ({"metric": "mass"}, "metric"),
        ({"samples": 0}, "samples"),
        ({"samples": -3}, "samples"),
        ({"bounds": [(0.0, 1.0)]}, "bounds"),
        ({"configurations": np.zeros((2, 4))}, "configurations"),
    ]:
        with pytest.raises(ValueError, match=name):
            osmc.integrability(arm, "xy", **kwargs)
    with pytest.raises(ValueError, match="chain"):
        osmc.integrability("planar3.urdf", "xy")
    with pytest.raises(ValueError, match='"z"'):
        osmc.integrability(arm, "xz")
    with pytest.raises(ArithmeticError, match="configuration 1"):  # q = 0: stretched out, J singular
        osmc.integrability(arm, "xy", configurations=[[0.3, 0.9, -0.7], [0.0, 0.0, 0.0]])


def test_cli_on_a_shipped_model(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = integrability.main([str(ROOT / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"), "--samples", "5", "--json", str(out)])
    assert rc == 0
    assert "involutive: exact orthogonal coordinates exist locally" in capsys.readouterr().out
    assert out.is_file()
    res = json.loads(out.read_text())
    assert res["involutive"] and res["samples"] == 5 and "augmented_impedance" in res["recommendation"]
