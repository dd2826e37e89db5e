"""The task vector, the task error x ⊖ x_d the controllers feed back and its Jacobian, on both
chain classes: the Jacobian against central differences, the error zero at x_d = x(q), and
the orientation error continuous across the half turn where rotation vectors jump."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
PANDA_URDF = ROOT / "models" / "urdf" / "panda.urdf"

#: Central-difference step (rad) and the agreement asked of the Jacobian.
FD_STEP = 1e-6
FD_TOL = 1e-6
#: x ⊖ x equals zero to rounding.
ZERO_TOL = 1e-12
#: Distance (rad) to the half turn of the configurations the boundary test starts from.
NEAR_PI = (1e-3, 0.05)


@pytest.fixture(scope="module")
def panda():
    return osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")


def fd_jacobian(chain, q, x_d, task):
    cols = []
    for e in np.eye(len(q)):
        plus = chain.task_error(q + FD_STEP * e, x_d, task)
        minus = chain.task_error(q - FD_STEP * e, x_d, task)
        cols.append((plus - minus) / (2 * FD_STEP))
    return np.array(cols).T


def pose_target(chain, q, rng):
    """[p + δp; log(exp(δ) R)]: a pose set point a finite rotation away from the tip's."""
    T = chain.frame_pose(q)
    delta = rng.normal(size=3)
    delta *= rng.uniform(0.2, 1.5) / np.linalg.norm(delta)
    return np.r_[T[:3, 3] + rng.normal(0.0, 0.05, 3), pin.log3(pin.exp3(delta) @ T[:3, :3])]


@pytest.mark.parametrize("task", ["pose", "xyz", "xz"])
def test_spatial_error_jacobian_is_the_derivative_of_the_error(panda, task):
    rng = np.random.default_rng(31)
    for _ in range(4):
        q = rng.uniform(*panda.limits.T) * 0.8
        x_d = pose_target(panda, q, rng)
        rows = {"pose": slice(0, 6), "xyz": slice(0, 3), "xz": [0, 2]}[task]
        x_d = x_d[rows]
        J = panda.task_error_jacobian(q, x_d, task)
        assert J.shape == (len(x_d), 7)
        np.testing.assert_allclose(J, fd_jacobian(panda, q, x_d, task), atol=FD_TOL)
        if task != "pose":
            np.testing.assert_allclose(J, panda.jacobian(q, task), atol=ZERO_TOL)


def test_planar_error_jacobian_is_the_task_jacobian():
    rng = np.random.default_rng(32)
    arm = osmc.PlanarChain([0.4, 0.3, 0.2, 0.1])
    for task in ["xyphi", "y", "xphi"]:
        q = rng.uniform(-2, 2, 4)
        x = arm.task_vector(q, task)
        rows = {"xyphi": [0, 1, 2], "y": [1], "xphi": [0, 2]}[task]
        np.testing.assert_allclose(x, arm.forward_kinematics(q)[rows], atol=ZERO_TOL)
        x_d = x + rng.normal(size=len(x))
        np.testing.assert_allclose(arm.task_error(q, x_d, task), x - x_d, atol=ZERO_TOL)
        J = arm.task_error_jacobian(q, x_d, task)
        np.testing.assert_allclose(J, arm.jacobian(q, task), atol=ZERO_TOL)
        np.testing.assert_allclose(J, fd_jacobian(arm, q, x_d, task), atol=FD_TOL)


def test_the_error_vanishes_at_the_task_vector(panda):
    rng = np.random.default_rng(33)
    for task in ["pose", "xyz", "z"]:
        q = rng.uniform(*panda.limits.T) * 0.8
        x = panda.task_vector(q, task)
        np.testing.assert_allclose(panda.task_error(q, x, task), 0.0, atol=ZERO_TOL)
    T = panda.frame_pose(q)
    np.testing.assert_allclose(panda.task_vector(q, "pose"), np.r_[T[:3, 3], pin.log3(T[:3, :3])], atol=ZERO_TOL)
    with pytest.raises(osmc.OsmcValueError, match=r"x_d: expected shape \(6,\), got \(3,\)"):
        panda.task_error(q, [0.0, 0.0, 0.0], "pose")
    with pytest.raises(osmc.OsmcValueError, match="orientation task needs all three"):
        panda.task_error(q, [0.0, 0.0], "rxry")


def near_half_turn(panda, rng):
    """A configuration whose tip rotation angle is within NEAR_PI of π (by bisection along a
    random line from the zero pose, whose hand points down: a half turn)."""
    lo, hi = NEAR_PI
    while True:
        v = rng.normal(size=7) * 0.1
        angle = lambda s: np.linalg.norm(panda.task_vector(s * v, "pose")[3:])  # noqa: E731
        if angle(1.0) >= np.pi - hi:
            continue
        a, b = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (a + b)
            a, b = (mid, b) if angle(mid) > np.pi - lo else (a, mid)
        if np.pi - hi <= angle(b) <= np.pi - lo:
            return b * v


def test_the_rotation_error_is_continuous_across_the_half_turn(panda):
    """R(q) a little short of a half turn about a, R_d = exp(ε a) R(q) swept across it: the
    rotation vector of R_d flips (|x_d − x| ≈ 2π in the rotation rows), the error stays
    log(R R_dᵀ) = −ε a, small and continuous, and its Jacobian finite."""
    rng = np.random.default_rng(34)
    q = near_half_turn(panda, rng)
    x = panda.task_vector(q, "pose")
    theta = np.linalg.norm(x[3:])
    axis = x[3:] / theta
    R = pin.exp3(x[3:])
    eps = np.linspace(-0.02, 0.02, 41) + (np.pi - theta)
    errors, jumps = [], []
    for e in eps:
        x_d = np.r_[x[:3], pin.log3(pin.exp3(e * axis) @ R)]
        err = panda.task_error(q, x_d, "pose")
        np.testing.assert_allclose(err[3:], -e * axis, atol=1e-9)
        np.testing.assert_allclose(err[:3], 0.0, atol=ZERO_TOL)
        errors.append(err)
        jumps.append(np.linalg.norm(x[3:] - x_d[3:]))
        assert np.isfinite(panda.task_error_jacobian(q, x_d, "pose")).all()
    assert max(jumps) > 6.0, "the set points' rotation vectors flip across the half turn"
    steps = np.linalg.norm(np.diff(errors, axis=0), axis=1)
    assert steps.max() < 2 * (eps[1] - eps[0])
