"""The twist of span(A Jᵀ) in pure NumPy: the independent second route to `osmc.integrability`
(osmc-core's integrability module) that tests/test_integrability.py checks the library against.
The definition is in scripts/integrability.py's docstring."""

from __future__ import annotations

import numpy as np

#: Central-difference step (rad) of the reference route's Lie brackets (the library's `H`).
H = 1e-6


def frame(chain, task: str, q: np.ndarray, inverse_mass: bool) -> tuple[np.ndarray, np.ndarray]:
    """(X, B): an A⁻¹-orthonormal frame X (n × m) of span(A Jᵀ) and the metric B = A⁻¹ on vectors."""
    jac = np.asarray(chain.jacobian(q, task), dtype=float)
    n = jac.shape[1]
    if inverse_mass:
        mass = np.asarray(chain.mass_matrix(q), dtype=float)
        u, metric = np.linalg.solve(mass, jac.T), mass
    else:
        u, metric = jac.T.copy(), np.eye(n)
    chol = np.linalg.cholesky(u.T @ metric @ u)
    return np.linalg.solve(chol, u.T).T, metric


def twist(chain, task: str, q, inverse_mass: bool) -> float:
    """NumPy reference: largest A⁻¹-norm of the part of [Xᵢ, Xⱼ] normal to span(A Jᵀ) at q (0: involutive).

    The product is `osmc.integrability`; this second route exists for the tests."""
    q = np.asarray(q, dtype=float)
    x, metric = frame(chain, task, q, inverse_mass)
    n, m = x.shape
    if m < 2:
        return 0.0
    dx = np.zeros((n, m, n))  # dx[:, i, k] = ∂X_i/∂q_k
    for k in range(n):
        e = np.zeros(n)
        e[k] = H
        dx[:, :, k] = (frame(chain, task, q + e, inverse_mass)[0] - frame(chain, task, q - e, inverse_mass)[0]) / (2 * H)
    worst = 0.0
    for i in range(m):
        for j in range(i + 1, m):
            bracket = dx[:, j, :] @ x[:, i] - dx[:, i, :] @ x[:, j]
            normal = bracket - x @ (x.T @ metric @ bracket)
            worst = max(worst, float(np.sqrt(max(normal @ metric @ normal, 0.0))))
    return worst
