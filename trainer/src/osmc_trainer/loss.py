"""The training loss of thesis eq. 5.10/5.11 and the angles of the evaluation (Fig. 6.3).

With v_i the rows of the task Jacobian J (m × n), n_j the rows of N_θ (r × n) and the metric A (n × n,
symmetric positive definite; I or M⁻¹):

    L(q, θ) = 1/(2 m r) Σ_i Σ_j ( v_iᵀ A n_j / (|A v_i| |n_j|) )²
            + 1/(2 C(r,2)) Σ_i Σ_j [i > j] ( n_iᵀ A n_j / (|A n_i| |n_j|) )²          (eq. 5.10)

and L(θ) is its mean over the K samples (eq. 5.11). The second term is absent for r = 1 (C(1,2) = 0).
The quotients are cosines of the angle between A v_i and n_j (resp. A n_i and n_j); the evaluation
reports that angle, arccos of the same quotient.
"""

from __future__ import annotations

import math

import torch

#: Added under each norm so an exactly vanishing row gives a finite (zero) cosine instead of NaN;
#: far below any norm a trained network or a non-singular J produces.
NORM_EPS = 1e-30


def _metric_rows(a: torch.Tensor | None, rows: torch.Tensor) -> torch.Tensor:
    """Rows of (A Xᵀ)ᵀ = X A (A symmetric); A = None means the identity."""
    return rows if a is None else rows @ a


def _norms(x: torch.Tensor) -> torch.Tensor:
    return torch.sqrt((x * x).sum(-1) + NORM_EPS)


def task_cosines(j: torch.Tensor, n: torch.Tensor, a: torch.Tensor | None) -> torch.Tensor:
    """(K, m, r) cosines v_iᵀ A n_j / (|A v_i| |n_j|)."""
    av = _metric_rows(a, j)  # (K, m, n): rows (A v_i)ᵀ
    num = av @ n.transpose(-1, -2)  # (K, m, r): (A v_i)·n_j = v_iᵀ A n_j
    return num / (_norms(av).unsqueeze(-1) * _norms(n).unsqueeze(-2))


def self_cosines(n: torch.Tensor, a: torch.Tensor | None) -> torch.Tensor:
    """(K, r, r) cosines n_iᵀ A n_j / (|A n_i| |n_j|) (all i, j; the loss uses i > j)."""
    an = _metric_rows(a, n)
    num = an @ n.transpose(-1, -2)
    return num / (_norms(an).unsqueeze(-1) * _norms(n).unsqueeze(-2))


def per_sample_loss(j: torch.Tensor, n: torch.Tensor, a: torch.Tensor | None) -> torch.Tensor:
    """Eq. 5.10 for each sample: (K,)."""
    m, r = j.shape[-2], n.shape[-2]
    loss = task_cosines(j, n, a).pow(2).sum((-1, -2)) / (2.0 * m * r)
    if r >= 2:
        c = self_cosines(n, a).pow(2)
        lower = torch.tril(torch.ones(r, r, dtype=torch.bool, device=n.device), diagonal=-1)  # i > j
        loss = loss + (c * lower).sum((-1, -2)) / (2.0 * math.comb(r, 2))
    return loss


def orthogonality_loss(j: torch.Tensor, n: torch.Tensor, a: torch.Tensor | None) -> torch.Tensor:
    """Eq. 5.11: the mean of eq. 5.10 over the batch."""
    return per_sample_loss(j, n, a).mean()


def angles_deg(cosines: torch.Tensor) -> torch.Tensor:
    """Angle in degrees for the given cosines (clamped to [-1, 1] against rounding)."""
    return torch.rad2deg(torch.arccos(cosines.clamp(-1.0, 1.0)))
