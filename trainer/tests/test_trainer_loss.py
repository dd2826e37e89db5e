"""Eq. 5.10/5.11 on hand-made cases and against a literal loop transcription of the formula."""

import math

import numpy as np
import torch

from osmc_trainer.loss import HUBER_DELTA_RAD, angles_deg, orthogonality_loss, per_sample_loss, residual, self_cosines, task_cosines

#: Both sides are float64 evaluations of the same few terms.
EXACT = 1e-14


def test_hand_made_case_with_metric():
    # J = [1 0 0], N = [[1 1 0], [0 1 1]], A = diag(1, 2, 1):
    # task term: (Av)·n1 = 1, |Av| = 1, |n1| = √2 → cos² = 1/2; (Av)·n2 = 0. Sum 1/2 over 2·m·r = 4 → 1/8.
    # self term (i=2 > j=1): (A n2)·n1 = [0,2,1]·[1,1,0] = 2, |A n2| = √5, |n1| = √2 → cos² = 4/10,
    # over 2·C(2,2) = 2 → 1/5.  Total 1/8 + 1/5 = 0.325.
    j = torch.tensor([[[1.0, 0.0, 0.0]]], dtype=torch.float64)
    n = torch.tensor([[[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]]], dtype=torch.float64)
    a = torch.diag(torch.tensor([1.0, 2.0, 1.0], dtype=torch.float64)).unsqueeze(0)
    assert abs(float(per_sample_loss(j, n, a)[0]) - 0.325) < EXACT


def test_hand_made_case_identity_r1_and_batch_mean():
    # J = [3 4]: N = [4 -3] is orthogonal (loss 0); N = [1 0] has cos = 3/5 → (9/25)/(2·1·1) = 0.18.
    j = torch.tensor([[[3.0, 4.0]], [[3.0, 4.0]]], dtype=torch.float64)
    n = torch.tensor([[[4.0, -3.0]], [[1.0, 0.0]]], dtype=torch.float64)
    per = per_sample_loss(j, n, None)
    assert abs(float(per[0])) < EXACT
    assert abs(float(per[1]) - 0.18) < EXACT
    assert abs(float(orthogonality_loss(j, n, None)) - 0.09) < EXACT  # eq. 5.11: mean over K
    # the evaluation angle is arccos of the same quotient
    assert abs(float(angles_deg(task_cosines(j, n, None))[1, 0, 0]) - math.degrees(math.acos(0.6))) < 1e-12


def _loop_formula(j, n, a):
    """Eq. 5.10 transcribed literally with Python loops."""
    m, r = j.shape[0], n.shape[0]
    t1 = sum(
        (j[i] @ a @ n[k] / (np.linalg.norm(a @ j[i]) * np.linalg.norm(n[k]))) ** 2 for i in range(m) for k in range(r)
    ) / (2 * m * r)
    t2 = 0.0
    if r >= 2:
        t2 = sum(
            (n[i] @ a @ n[k] / (np.linalg.norm(a @ n[i]) * np.linalg.norm(n[k]))) ** 2 * (i > k)
            for i in range(r)
            for k in range(r)
        ) / (2 * math.comb(r, 2))
    return t1 + t2


def test_matches_literal_formula_random_spd_metric():
    rng = np.random.default_rng(7)
    for (n_dof, m) in [(3, 1), (4, 2), (5, 2), (2, 1)]:
        r = n_dof - m
        k = 6
        j = rng.normal(size=(k, m, n_dof))
        nn = rng.normal(size=(k, r, n_dof))
        b = rng.normal(size=(k, n_dof, n_dof))
        a = b @ np.swapaxes(b, 1, 2) + n_dof * np.eye(n_dof)
        got = per_sample_loss(torch.from_numpy(j), torch.from_numpy(nn), torch.from_numpy(a)).numpy()
        want = np.array([_loop_formula(j[s], nn[s], a[s]) for s in range(k)])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
        got_i = per_sample_loss(torch.from_numpy(j), torch.from_numpy(nn), None).numpy()
        want_i = np.array([_loop_formula(j[s], nn[s], np.eye(n_dof)) for s in range(k)])
        np.testing.assert_allclose(got_i, want_i, rtol=1e-12, atol=0)


def test_scale_invariant_in_rows_of_n():
    # normalised cosines: stretching N must not change the loss (no pull towards the constant map)
    rng = np.random.default_rng(3)
    j = torch.from_numpy(rng.normal(size=(4, 1, 3)))
    n = torch.from_numpy(rng.normal(size=(4, 2, 3)))
    base = per_sample_loss(j, n, None)
    scaled = per_sample_loss(j, n * torch.tensor([[[7.0], [0.01]]], dtype=torch.float64), None)
    torch.testing.assert_close(base, scaled, rtol=1e-12, atol=0)


def test_metric_angle_hand_made_case():
    # A = diag(1, 4), v = J = [1, 1], n = [4, -1]: vᵀAn = 4 − 4 = 0 → orthogonal in the metric,
    # while the thesis normalisation agrees (the numerator is the same).
    j = torch.tensor([[[1.0, 1.0]]], dtype=torch.float64)
    a = torch.diag(torch.tensor([1.0, 4.0], dtype=torch.float64)).unsqueeze(0)
    n = torch.tensor([[[4.0, -1.0]]], dtype=torch.float64)
    assert abs(float(task_cosines(j, n, a, "metric")[0, 0, 0])) < EXACT
    # n = [1, 0]: vᵀAn = 1, vᵀAv = 5, nᵀAn = 1 → cos = 1/√5 in the metric (63.43°), while the
    # thesis's quotient is 1/(|Av| |n|) = 1/√17 (75.96°): the thesis normalisation under-reports.
    n = torch.tensor([[[1.0, 0.0]]], dtype=torch.float64)
    cm = float(task_cosines(j, n, a, "metric")[0, 0, 0])
    ct = float(task_cosines(j, n, a, "thesis")[0, 0, 0])
    assert abs(cm - 1 / math.sqrt(5)) < EXACT and abs(ct - 1 / math.sqrt(17)) < EXACT
    assert abs(float(angles_deg(torch.tensor(cm, dtype=torch.float64))) - math.degrees(math.acos(1 / math.sqrt(5)))) < 1e-12
    # Self term in the metric: n1 = [1, 0], n2 = [0, 1] are A-orthogonal for diagonal A;
    # n2 = [1, 1]: n1ᵀAn2 = 1, |n1|_A = 1, |n2|_A = √5.
    nn = torch.tensor([[[1.0, 0.0], [1.0, 1.0]]], dtype=torch.float64)
    c = self_cosines(nn, a, "metric")
    assert abs(float(c[0, 1, 0]) - 1 / math.sqrt(5)) < EXACT and abs(float(c[0, 0, 0]) - 1.0) < EXACT


def test_metric_equals_thesis_for_identity():
    rng = np.random.default_rng(11)
    j = torch.from_numpy(rng.normal(size=(5, 2, 4)))
    n = torch.from_numpy(rng.normal(size=(5, 2, 4)))
    torch.testing.assert_close(task_cosines(j, n, None, "metric"), task_cosines(j, n, None, "thesis"), rtol=1e-12, atol=0)


def test_residuals_and_self_weight():
    c = torch.tensor([0.0, math.sin(math.radians(1.0)), math.sin(math.radians(30.0))], dtype=torch.float64)
    torch.testing.assert_close(residual(c, "l2"), 0.5 * c * c)
    torch.testing.assert_close(residual(c, "l1"), torch.tensor([0.0, math.radians(1.0), math.radians(30.0)], dtype=torch.float64))
    d = HUBER_DELTA_RAD
    hub = residual(c, "huber")
    assert abs(float(hub[1]) - 0.5 * math.radians(1.0) ** 2 / d) < 1e-12  # quadratic below δ
    assert abs(float(hub[2]) - (math.radians(30.0) - 0.5 * d)) < 1e-12  # linear above
    lc = residual(c, "logcosh")
    assert float(lc[0]) == 0.0 and abs(float(lc[2]) - d * math.log(math.cosh(math.radians(30.0) / d))) < 1e-12
    # the self term scales with self_weight and vanishes at 0
    rng = np.random.default_rng(5)
    j = torch.from_numpy(rng.normal(size=(3, 1, 3)))
    n = torch.from_numpy(rng.normal(size=(3, 2, 3)))
    base = per_sample_loss(j, n, None, self_weight=0.0)
    full = per_sample_loss(j, n, None, self_weight=1.0)
    half = per_sample_loss(j, n, None, self_weight=0.5)
    torch.testing.assert_close(half - base, 0.5 * (full - base), rtol=1e-12, atol=1e-15)
