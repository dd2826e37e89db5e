"""The training loss (thesis eq. 5.10/5.11, and the variants of sec. 8.2) and the angles of the evaluation.

With v_i the rows of the task Jacobian J (m × n), n_j the rows of N_θ (r × n) and the metric A (n × n,
symmetric positive definite; I or M⁻¹) there are two ways to normalise the inner product vᵀAn:

* ``"metric"`` — the cosine of the angle *in the metric A itself*,

      c = vᵀ A n / √(vᵀ A v · nᵀ A n).

  This is the quantity that sets the dynamic coupling: J M⁻¹ Nᵀ enters ẍ (thesis eq. 6.5), and
  for unit rows in the A-norm c is exactly that entry. It is the headline of every evaluation.
* ``"thesis"`` — the normalisation written in eq. 5.10, c = vᵀ A n / (|A v| · |n|), the Euclidean cosine
  between A v and n. Zero at the same places, but weighted differently away from them (for A = M⁻¹ it
  under-reports the metric angle); kept so the thesis's numbers can be reproduced.

The loss of one sample is

    L(q, θ) = 1/(m r) Σ_i Σ_j ρ(c_ij)  +  w_self · 1/C(r,2) Σ_{i>j} ρ(c'_ij)                 (eq. 5.10)

with ρ(c) = c²/2 (the thesis's least squares; with w_self = 1 and the thesis normalisation this is
eq. 5.10 exactly) or one of the sparser residuals of sec. 8.2 on the residual angle δ = arcsin|c|:
``"l1"`` (δ), ``"huber"`` and ``"logcosh"`` (quadratic below HUBER_DELTA_RAD, linear above), which do not
spread the error of the few configurations the network cannot fit over the whole domain. The mean over
the batch is eq. 5.11.

Why a weight on the self term: with r ≥ 2 the rows of N can be made orthogonal to J exactly (the
orthogonal foliation exists locally) but in general not also to each other (the metric induced on the
leaves varies along them), so the two terms compete; only the first one decouples ξ from the task.
"""

from __future__ import annotations

import math

import torch

from .config import NORMALISATIONS, RESIDUALS

#: Added under each norm so an exactly vanishing row gives a finite (zero) cosine instead of NaN;
#: far below any norm a trained network or a non-singular J produces. A vanishing row is *not*
#: orthogonal: the evaluation detects it separately (see evaluate.degenerate_rows).
NORM_EPS = 1e-30


#: Residual angle (rad) where "huber"/"logcosh" turn from quadratic to linear: 2° — below it every
#: configuration is pulled as in least squares, above it each one pulls with bounded force.
HUBER_DELTA_RAD = math.radians(2.0)


def _metric_rows(a: torch.Tensor | None, rows: torch.Tensor) -> torch.Tensor:
    """Rows of (A Xᵀ)ᵀ = X A (A symmetric); A = None means the identity."""
    return rows if a is None else rows @ a


def _norms(x: torch.Tensor) -> torch.Tensor:
    return torch.sqrt((x * x).sum(-1) + NORM_EPS)


def _metric_norms(x: torch.Tensor, ax: torch.Tensor) -> torch.Tensor:
    """√(xᵀ A x) per row, given the rows x and (A x)."""
    return torch.sqrt((x * ax).sum(-1).clamp_min(0.0) + NORM_EPS)


def task_cosines(j: torch.Tensor, n: torch.Tensor, a: torch.Tensor | None, normalisation: str = "thesis") -> torch.Tensor:
    """(K, m, r) cosines between the rows of J and of N: vᵀAn over the chosen normalisation."""
    av = _metric_rows(a, j)  # (K, m, n): rows (A v_i)ᵀ
    num = av @ n.transpose(-1, -2)  # (K, m, r): v_iᵀ A n_j
    if normalisation == "thesis":
        return num / (_norms(av).unsqueeze(-1) * _norms(n).unsqueeze(-2))
    if normalisation == "metric":
        an = _metric_rows(a, n)
        return num / (_metric_norms(j, av).unsqueeze(-1) * _metric_norms(n, an).unsqueeze(-2))
    raise ValueError(f"normalisation must be one of {NORMALISATIONS}, got {normalisation!r}")


def self_cosines(n: torch.Tensor, a: torch.Tensor | None, normalisation: str = "thesis") -> torch.Tensor:
    """(K, r, r) cosines between rows of N: n_iᵀAn_j over the chosen normalisation (the loss uses i > j)."""
    an = _metric_rows(a, n)
    num = an @ n.transpose(-1, -2)
    if normalisation == "thesis":
        return num / (_norms(an).unsqueeze(-1) * _norms(n).unsqueeze(-2))
    if normalisation == "metric":
        s = _metric_norms(n, an)
        return num / (s.unsqueeze(-1) * s.unsqueeze(-2))
    raise ValueError(f"normalisation must be one of {NORMALISATIONS}, got {normalisation!r}")


def residual(c: torch.Tensor, kind: str = "l2") -> torch.Tensor:
    """ρ(c) of a cosine: c²/2 ("l2"), or a function of the residual angle δ = arcsin|c| (rad)."""
    if kind == "l2":
        return 0.5 * c * c
    # arcsin has an infinite slope at |c| = 1; clamping just below keeps the gradient finite there.
    delta = torch.arcsin(c.abs().clamp(max=1.0 - 1e-6))
    if kind == "l1":
        return delta
    d = HUBER_DELTA_RAD
    if kind == "huber":
        return torch.where(delta <= d, 0.5 * delta * delta / d, delta - 0.5 * d)
    if kind == "logcosh":
        # d·log cosh(δ/d), written stably: |x| + log1p(e^{-2|x|}) − log 2.
        x = delta / d
        return d * (x + torch.log1p(torch.exp(-2.0 * x)) - math.log(2.0))
    raise ValueError(f"residual must be one of {RESIDUALS}, got {kind!r}")


def per_sample_loss(
    j: torch.Tensor,
    n: torch.Tensor,
    a: torch.Tensor | None,
    normalisation: str = "thesis",
    residual_kind: str = "l2",
    self_weight: float = 1.0,
) -> torch.Tensor:
    """The loss of each sample, (K,). The defaults are eq. 5.10 exactly."""
    m, r = j.shape[-2], n.shape[-2]
    loss = residual(task_cosines(j, n, a, normalisation), residual_kind).sum((-1, -2)) / (m * r)
    if r >= 2 and self_weight != 0.0:
        c = residual(self_cosines(n, a, normalisation), residual_kind)
        lower = torch.tril(torch.ones(r, r, dtype=torch.bool, device=n.device), diagonal=-1)  # i > j
        loss = loss + self_weight * (c * lower).sum((-1, -2)) / math.comb(r, 2)
    return loss


def orthogonality_loss(
    j: torch.Tensor,
    n: torch.Tensor,
    a: torch.Tensor | None,
    normalisation: str = "thesis",
    residual_kind: str = "l2",
    self_weight: float = 1.0,
) -> torch.Tensor:
    """Eq. 5.11: the mean of the per-sample loss over the batch."""
    return per_sample_loss(j, n, a, normalisation, residual_kind, self_weight).mean()


def angles_deg(cosines: torch.Tensor) -> torch.Tensor:
    """Angle in degrees for the given cosines (clamped to [-1, 1] against rounding)."""
    return torch.rad2deg(torch.arccos(cosines.clamp(-1.0, 1.0)))
