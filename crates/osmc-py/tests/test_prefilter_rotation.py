"""``osmc.Prefilter`` on a pose task's rotation group (``chain=``, ``task=``): at the Panda's
ready pose the hand is a half turn from the base frame, where rotation vectors wrap. Filtered
componentwise, a 0.3 rad turn about z passes through rotations far off the turn (the vector
jumps from near +π to near −π in one component); on the chart log(R R₀ᵀ) the desired rotation
stays on the turn, ends at the target, and ω_d is the angular velocity of R_d."""

from pathlib import Path

import numpy as np
import pytest

import osmc

PANDA = Path(__file__).resolve().parents[3] / "models" / "urdf" / "panda.urdf"
READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
STEP = 1e-3
#: Every desired rotation lies on the turn from R₀ about z (rounding of exp/log).
ON_THE_TURN_RAD = 1e-9
#: ω_d against central differences of R_d over ±1 ms (O(h²) of a filtered trajectory).
RATE_TOL = 1e-4


def exp_so3(v):
    th = np.linalg.norm(v)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(th) / th * k + (1 - np.cos(th)) / th**2 * k @ k


def angle(r):
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0)))


def log_so3(r):
    th = angle(r)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if th < 1e-9:
        return 0.5 * w
    if th > np.pi - 1e-3:
        # Near a half turn w/(2 sin θ) loses the axis; (R + I)/2 ≈ u uᵀ keeps it.
        b = 0.5 * (r + np.eye(3))
        u = b[:, int(np.argmax(np.diag(b)))]
        u = u / np.linalg.norm(u)
        return th * (u if u @ w >= 0 else -u)
    return th / (2 * np.sin(th)) * w


@pytest.fixture(scope="module")
def arm():
    return osmc.SpatialChain.from_urdf(PANDA, tip="panda_hand_tcp")


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_turn_at_the_ready_pose_stays_on_the_rotation_group(arm, sign):
    x0 = np.asarray(arm.task_vector(READY, "pose"))
    r0 = exp_so3(x0[3:])
    assert abs(angle(r0) - np.pi) < 1e-9
    turn = exp_so3(np.array([0.0, 0.0, 0.3]))
    goal = turn @ r0
    assert abs(angle(goal) - np.pi) < 1e-9
    target = x0.copy()
    # Rz(0.3) R₀ is a half turn too: its rotation vector is ±π u, both the same rotation.
    target[3:] = sign * log_so3(goal)
    np.testing.assert_allclose(exp_so3(target[3:]), goal, atol=1e-12)
    charted = osmc.Prefilter(x0, chain=arm, task="pose")
    plain = osmc.Prefilter(x0)
    off_turn_plain = 0.0
    rotations = []
    for _ in range(3000):
        pos, vel, _ = charted.step(target, STEP)
        p_plain, _, _ = plain.step(target, STEP)
        r = exp_so3(pos[3:])
        rotations.append((r, vel[3:]))
        # R_d R₀ᵀ is a turn about z: its rotation vector has no x, y part.
        rel = log_so3(r @ r0.T)
        assert np.abs(rel[:2]).max() < ON_THE_TURN_RAD, rel
        np.testing.assert_allclose(pos[:3], x0[:3], atol=1e-15)
        rel_plain = log_so3(exp_so3(p_plain[3:]) @ r0.T)
        off_turn_plain = max(off_turn_plain, float(np.abs(rel_plain[:2]).max()))
    assert angle(rotations[-1][0] @ goal.T) < 1e-4
    if sign < 0:
        # Componentwise, the filtered vector runs from +π u₀ to −π u through the identity:
        # the hand would turn upside down on the way.
        assert off_turn_plain > 1.0
    # ω_d = the angular velocity of R_d(t): (R(t + h) R(t − h)ᵀ) ≈ exp(2 h ω).
    for k in (10, 200, 800):
        (ra, _), (r, w), (rb, _) = rotations[k - 1], rotations[k], rotations[k + 1]
        fd = log_so3(rb @ ra.T) / (2 * STEP)
        assert np.abs(fd - w).max() < RATE_TOL, (k, fd, w)


def test_chain_and_task_come_together(arm):
    with pytest.raises(ValueError, match="chain and task"):
        osmc.Prefilter(np.zeros(7), chain=arm)
    with pytest.raises(osmc.OsmcError, match="prefilter x0"):
        osmc.Prefilter(np.zeros(3), chain=arm, task="pose")
