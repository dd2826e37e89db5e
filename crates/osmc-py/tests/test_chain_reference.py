"""Every PlanarChain function against the NumPy reference of appendix B (tests/reference.py)."""

from __future__ import annotations

import numpy as np
import pytest

import osmc

import osmc_reference as ref

#: Analytic vs analytic (different formulas): round-off only.
EXACT = 1e-11
#: Quantities whose reference uses central differences of M (C, τ, q̈): O(h²) error.
FD = 1e-7
#: Configurations per chain.
SAMPLES = 5
TASKS = ["x", "y", "phi", "xy", "yx", "xyphi", "phix"]


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def states(rng, n):
    for _ in range(SAMPLES):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)


def test_properties_and_defaults():
    arm = osmc.PlanarChain([0.5, 0.3])
    assert arm.dof == 2
    np.testing.assert_array_equal(arm.lengths, [0.5, 0.3])
    np.testing.assert_array_equal(arm.masses, [1.0, 1.0])
    np.testing.assert_array_equal(arm.com, [[0.25, 0.0], [0.15, 0.0]])
    np.testing.assert_allclose(arm.inertia, [0.25 / 12, 0.09 / 12], rtol=0, atol=1e-16)
    assert arm.gravity == 9.81
    assert arm.joint_names == ["joint1", "joint2"]
    r = repr(arm)
    assert r.startswith("PlanarChain(") and "0.5" in r and "gravity=9.81" in r
    with pytest.raises(AttributeError):
        arm.dof = 3  # type: ignore[misc]
    # Rod about its end: m l²/3 (thesis Fig. 6.9).
    assert osmc.PlanarChain([1.0], [3.0]).mass_matrix([0.4])[0, 0] == pytest.approx(1.0, abs=1e-14)


def test_kinematics(chains):
    ch, arm, rng = chains
    for q, qd, _ in states(rng, ch.n):
        f = arm.forward_kinematics(q)
        want = ref.forward_kinematics(ch, q)
        np.testing.assert_allclose(f[:2], want[:2], atol=EXACT, rtol=0)
        assert abs(wrap(f[2] - want[2])) < EXACT
        assert f[2] == pytest.approx(q.sum(), abs=EXACT)  # φ = Σ q, not wrapped
        np.testing.assert_allclose(arm.joint_positions(q), ref.joint_positions(ch, q), atol=EXACT, rtol=0)
        for task in TASKS:
            np.testing.assert_allclose(arm.jacobian(q, task), ref.jacobian(ch, q, task), atol=EXACT, rtol=0)
            np.testing.assert_allclose(arm.jacobian_dot(q, qd, task), ref.jacobian_dot(ch, q, qd, task), atol=EXACT, rtol=0)
            J = ref.jacobian(ch, q, task)
            m = J.shape[0]
            sv = np.linalg.svd(J, compute_uv=False)
            want_sigma = sv[m - 1] if ch.n >= m else 0.0
            assert arm.min_singular_value(q, task) == pytest.approx(want_sigma, abs=1e-8)


def test_dynamics(chains):
    ch, arm, rng = chains
    for q, qd, qdd in states(rng, ch.n):
        M = arm.mass_matrix(q)
        np.testing.assert_allclose(M, ref.mass_matrix(ch, q), atol=EXACT, rtol=0)
        np.testing.assert_array_equal(M, M.T)
        np.testing.assert_allclose(arm.coriolis_matrix(q, qd), ref.coriolis_matrix(ch, q, qd), atol=FD, rtol=0)
        np.testing.assert_allclose(arm.gravity_torques(q), ref.gravity_torques(ch, q), atol=EXACT, rtol=0)
        tau = arm.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(tau, ref.inverse_dynamics(ch, q, qd, qdd), atol=FD, rtol=0)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, atol=1e-9, rtol=0)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), ref.forward_dynamics(ch, q, qd, tau), atol=FD, rtol=0)
        assert arm.kinetic_energy(q, qd) == pytest.approx(ref.kinetic_energy(ch, q, qd), abs=EXACT)
        assert arm.potential_energy(q) == pytest.approx(ref.potential_energy(ch, q), abs=EXACT)


def test_gravity_is_the_potential_gradient(chains):
    """g = ∂V/∂q by central differences of osmc's own V (a second route)."""
    ch, arm, rng = chains
    h = 1e-6
    for q, _, _ in states(rng, ch.n):
        grad = [(arm.potential_energy(q + h * e) - arm.potential_energy(q - h * e)) / (2 * h) for e in np.eye(ch.n)]
        np.testing.assert_allclose(arm.gravity_torques(q), grad, atol=1e-7, rtol=0)
