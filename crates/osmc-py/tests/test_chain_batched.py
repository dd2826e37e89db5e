"""Batched calls equal looped ones; the sampler's samples pass its own test, deterministically."""

from __future__ import annotations

import numpy as np
import pytest

import osmc

import osmc_reference as ref

#: Batched and single calls run the same Rust code: equal to round-off.
SAME = 1e-13
TASKS = ["x", "xy", "xyphi", "yphi"]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_batched_equals_looped(n):
    rng = np.random.default_rng(100 + n)
    ch = ref.random_chain(rng, n)
    arm = osmc.PlanarChain(ch.lengths, ch.masses, ch.com, ch.inertia)
    Q = rng.uniform(-np.pi, np.pi, (600, n))  # several rayon chunks
    for task in TASKS:
        Js = arm.jacobians(Q, task)
        sig = arm.min_singular_values(Q, task)
        assert Js.shape == (600, len(ref.task_rows(task)), n) and sig.shape == (600,)
        for q, J, s in zip(Q[::37], Js[::37], sig[::37]):
            np.testing.assert_allclose(J, arm.jacobian(q, task), atol=SAME, rtol=0)
            assert s == pytest.approx(arm.min_singular_value(q, task), abs=SAME)
    Ms, Minv = arm.mass_matrices(Q), arm.inverse_mass_matrices(Q)
    assert Ms.shape == Minv.shape == (600, n, n)
    for q, M, Mi in zip(Q[::13], Ms[::13], Minv[::13]):
        np.testing.assert_allclose(M, arm.mass_matrix(q), atol=SAME, rtol=0)
        np.testing.assert_allclose(Mi @ M, np.eye(n), atol=1e-10, rtol=0)
        np.testing.assert_array_equal(Mi, Mi.T)


def test_min_singular_values_match_numpy_svd():
    arm = osmc.PlanarChain([0.4, 0.3, 0.2, 0.1])
    Q = np.random.default_rng(5).uniform(-np.pi, np.pi, (300, 4))
    for task in TASKS:
        want = np.linalg.svd(arm.jacobians(Q, task), compute_uv=False)[:, -1]
        np.testing.assert_allclose(arm.min_singular_values(Q, task), want, atol=1e-9, rtol=0)


def test_batched_accepts_lists_ints_and_empty():
    arm = osmc.PlanarChain([1.0, 1.0])
    np.testing.assert_array_equal(arm.jacobians([[0, 0], [1, 2]]), arm.jacobians(np.array([[0.0, 0.0], [1.0, 2.0]])))
    assert arm.mass_matrices(np.zeros((0, 2))).shape == (0, 2, 2)
    # A non-contiguous view is copied, not misread.
    Q = np.random.default_rng(0).uniform(-1, 1, (10, 4))[:, ::2]
    np.testing.assert_array_equal(arm.mass_matrices(Q), arm.mass_matrices(np.ascontiguousarray(Q)))


def _check_samples(arm, Q, task, threshold, bounds, region):
    assert Q.shape[1] == arm.dof
    assert (arm.min_singular_values(Q, task) >= threshold).all()
    lo, hi = np.asarray(bounds, float).T
    assert ((Q >= lo) & (Q <= hi)).all()
    if region is not None:
        rows = ref.task_rows(task)
        X = np.array([arm.forward_kinematics(q)[rows] for q in Q])
        rlo, rhi = np.asarray(region, float).T
        assert ((X >= rlo) & (X <= rhi)).all()


def test_sampler_samples_pass_its_test():
    arm = osmc.PlanarChain([1 / 3] * 3, [1 / 3] * 3)
    bounds = [[-np.pi, np.pi]] * 3
    Q = arm.sample_configurations(2000, "xy", threshold=0.2, seed=3)
    assert Q.shape == (2000, 3)
    _check_samples(arm, Q, "xy", 0.2, bounds, None)
    # The thesis's region: x >= 0, |y| <= 0.5 (Fig. 5.3), and custom bounds.
    region = [[0.0, np.inf], [-0.5, 0.5]]
    bounds = [[-2.0, 2.0], [-1.0, 3.0], [0.0, 1.0]]
    Q = arm.sample_configurations(1000, "xy", threshold=0.1, bounds=bounds, region=region, seed=4)
    _check_samples(arm, Q, "xy", 0.1, bounds, region)
    # Rejection really happens: some uniform draws are below the threshold.
    U = np.random.default_rng(0).uniform(-np.pi, np.pi, (5000, 3))
    assert (arm.min_singular_values(U, "xy") < 0.2).any()
    Q = arm.sample_configurations(500, "xyphi", threshold=0.05, region=[[-1, 1], [-1, 1], [-np.inf, np.inf]])
    _check_samples(arm, Q, "xyphi", 0.05, [[-np.pi, np.pi]] * 3, [[-1, 1], [-1, 1], [-np.inf, np.inf]])


def test_sampler_is_deterministic():
    arm = osmc.PlanarChain([0.5, 0.3, 0.2])
    a = arm.sample_configurations(3000, "xy", seed=7)
    np.testing.assert_array_equal(a, arm.sample_configurations(3000, "xy", seed=7))
    np.testing.assert_array_equal(a[:100], arm.sample_configurations(100, "xy", seed=7))
    assert not np.array_equal(a, arm.sample_configurations(3000, "xy", seed=8))
    assert arm.sample_configurations(0, "xy").shape == (0, 3)


def test_sampler_exhaustion_raises():
    arm = osmc.PlanarChain([0.5, 0.5])
    with pytest.raises(osmc.OsmcSamplingError, match="only 0 of 10 samples"):
        arm.sample_configurations(10, "xy", region=[[5.0, 6.0], [0.0, 1.0]], max_draws=10_000)
    with pytest.raises(osmc.OsmcError):
        arm.sample_configurations(10, "xy", threshold=100.0, max_draws=10_000)
