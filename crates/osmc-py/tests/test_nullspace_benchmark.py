"""The null-space benchmark (`osmc.nullspace_benchmark`): bad arguments are refused by name, the
projected controller with velocity compensation decouples to integration error in the library's
simulator, and the MuJoCo loop with a perturbed model is deterministic for a seed."""

import subprocess
import sys

import numpy as np
import pytest

import osmc

nb = pytest.importorskip("osmc.nullspace_benchmark")

#: Decoupled to integration error: the criterion for projected OSMC with μ (m per rad).
DECOUPLED_PER_RAD = 1e-8


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"robot": "ur5"}, "robot"),
        ({"plants": ["sim", "gazebo"]}, "plants"),
        ({"experiments": ["dance"]}, "experiments"),
        ({"starts": 0}, "starts"),
        ({"starts": 1000}, "starts"),
        ({"starts": 1.5}, "starts"),
        ({"controllers": ["PID"]}, "controllers"),
        ({"plants": ["sim"], "experiments": ["contact"]}, "contact"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, match):
    args = {"robot": "panda", "plants": ["sim"], "experiments": ["swing"], "starts": 1} | kwargs
    with pytest.raises(ValueError, match=match):
        nb.benchmark(**args, quiet=True)


def test_cli_refuses_with_exit_2():
    r = subprocess.run([sys.executable, "-m", "osmc.nullspace_benchmark", "--robot", "ur5", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "robot" in r.stderr and "ur5" in r.stderr


def test_projected_osmc_with_compensation_decouples_in_the_simulator():
    rows = nb.benchmark("panda", ["sim"], ["swing"], 1, controllers=[nb.REFERENCE, "DC projector, swivel angle + mu"],
                        quiet=True)
    by = {r["controller"]: r for r in rows}
    ref, proj = by[nb.REFERENCE], by["DC projector, swivel angle + mu"]
    assert ref["failure"] is None and proj["failure"] is None
    # Matched peak joint speed (the self-motion stiffness rescaled), a real swing.
    assert abs(proj["peak_speed"] / ref["peak_speed"] - 1) < 0.05
    assert proj["per_rad"] < DECOUPLED_PER_RAD < ref["per_rad"]


def test_mujoco_loop_with_model_error_is_deterministic_for_a_seed():
    pytest.importorskip("mujoco")
    rb = nb.ROBOTS["panda"]
    arm = osmc.SpatialChain.from_urdf(str(rb.urdf), tip=rb.tip)
    case = next(c for c in nb.CONTROLLERS if c.label == "DC projector, swivel angle")
    q0 = np.asarray(rb.q0)
    a = nb.run_mujoco(rb, arm, case, q0, "goal", nb.STIFFNESS_XI, "mujoco_10", seed=3)
    b = nb.run_mujoco(rb, arm, case, q0, "goal", nb.STIFFNESS_XI, "mujoco_10", seed=3)
    c = nb.run_mujoco(rb, arm, case, q0, "goal", nb.STIFFNESS_XI, "mujoco_10", seed=4)
    assert a.failure is None and c.failure is None
    assert np.array_equal(a.q, b.q)
    assert not np.array_equal(a.q, c.q)
    # The goal was reached despite the model error (the chart's residual, not the posture's).
    assert abs(a.xi[-1] - a.xi_goal[-1]) < 0.05
