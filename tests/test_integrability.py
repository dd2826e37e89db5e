"""scripts/integrability.py: the Frobenius check of span(A Jᵀ), against cases whose answer is known.

* m = 2 in three joints, A = I: the twist equals |n · (∇ × n)| of the unit self-motion direction
  n = (∇x × ∇y)/|·| — the classical integrability condition for a field of planes, computed here
  by a second route (finite differences of n itself);
* a Cartesian gantry (prismatic joints only: J and M constant) is involutive for every task and
  metric — the check does not report twist where there is none;
* one task coordinate (m = 1) is always involutive;
* the Panda's pose task is not: no exact orthogonal coordinates exist for it, in either metric.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("integrability", ROOT / "scripts" / "integrability.py")
integrability = importlib.util.module_from_spec(spec)
spec.loader.exec_module(integrability)

#: Agreement of two difference quotients of O(1) quantities (both with steps of 1e-6).
CURL_TOL = 1e-6
#: The Panda's pose task: measured twist ≥ 0.1 at every sampled configuration (median ≈ 1).
PANDA_MIN_TWIST = 0.05
STEP = 1e-6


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
        got = integrability.twist(chain, "xy", q, inverse_mass=False)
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
            f'<inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0.02" izz="0.3"/></inertial></link>'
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
    res = integrability.survey(chain, "xyz", inverse_mass, qs)
    assert res["involutive"], res


def test_one_task_coordinate_is_involutive():
    chain = osmc.PlanarChain.from_urdf(ROOT / "models" / "urdf" / "planar3.urdf")
    qs = np.asarray(chain.sample_configurations(5, "x", seed=1))
    assert integrability.survey(chain, "x", True, qs)["max"] == 0.0


@pytest.mark.parametrize("inverse_mass", [True, False])
def test_the_panda_pose_task_is_not_involutive(inverse_mass):
    arm = osmc.SpatialChain.from_urdf(ROOT / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
    qs = np.asarray(arm.sample_configurations(8, "pose", seed=5))
    res = integrability.survey(arm, "pose", inverse_mass, qs)
    assert not res["involutive"]
    assert min(integrability.twist(arm, "pose", q, inverse_mass) for q in qs) > PANDA_MIN_TWIST


def test_cli_on_a_shipped_model(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = integrability.main([str(ROOT / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"), "--samples", "5", "--json", str(out)])
    assert rc == 0
    assert "involutive: exact orthogonal coordinates exist locally" in capsys.readouterr().out
    assert out.is_file()
