"""The coordinate network ξ = φ_θ(q) (thesis eq. 5.5) and its input–output Jacobian N_θ(q) (eq. 5.6).

φ_θ(q) = W_L tanh(… tanh(W_1 tanh(W_0 q̃ + b_0) + b_1) …) + b_L,   q̃ = (q − offset) ⊙ scale.

The Jacobian is the product of the layer Jacobians,

    N_θ(q) = W_L diag(1 − h_{L−1}²) W_{L−1} … diag(1 − h_0²) W_0 diag(scale),

evaluated right-to-left from the output ("reverse mode") because r = n − m < n rows is the thin side:
each product is one (K·r × d) @ (d × d') GEMM. This is differentiable in θ by ordinary autograd, so the
loss on N needs one backward pass instead of autograd through autograd.
"""

from __future__ import annotations

import torch
from torch import nn


class CoordinateMLP(nn.Module):
    """tanh MLP from n joint angles to r self-motion coordinates."""

    def __init__(
        self,
        n: int,
        r: int,
        hidden: list[int],
        offset: torch.Tensor | None = None,
        scale: torch.Tensor | None = None,
    ) -> None:
        super().__init__()
        if n < 1 or r < 1 or not hidden:
            raise ValueError(f"CoordinateMLP needs n >= 1, r >= 1 and hidden layers (got n={n}, r={r}, hidden={hidden})")
        widths = [n, *hidden, r]
        self.n, self.r = n, r
        self.hidden = list(hidden)
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))
        self.normalised = offset is not None
        if (offset is None) != (scale is None):
            raise ValueError("offset and scale must be given together")
        self.register_buffer("offset", torch.zeros(n) if offset is None else torch.as_tensor(offset, dtype=torch.float32).clone())
        self.register_buffer("scale", torch.ones(n) if scale is None else torch.as_tensor(scale, dtype=torch.float32).clone())
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Xavier (Glorot) uniform weights and zero biases (thesis sec. 5.3)."""
        for layer in self.layers:
            nn.init.xavier_uniform_(layer.weight)
            nn.init.zeros_(layer.bias)

    def _hidden_states(self, q: torch.Tensor) -> list[torch.Tensor]:
        h = (q - self.offset) * self.scale
        states = []
        for layer in self.layers[:-1]:
            h = torch.tanh(layer(h))
            states.append(h)
        return states

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        """φ_θ(q) for q of shape (K, n) → (K, r)."""
        return self.layers[-1](self._hidden_states(q)[-1])

    def _jacobian_of_states(self, states: list[torch.Tensor]) -> torch.Tensor:
        # G starts as W_L (r × d_{L-1}) and is pulled back through each tanh layer.
        g = self.layers[-1].weight.unsqueeze(0)  # (1, r, d)
        for layer, h in zip(reversed(self.layers[:-1]), reversed(states)):
            g = (g * (1.0 - h * h).unsqueeze(1)) @ layer.weight  # (K, r, d_prev)
        return g * self.scale

    def phi_and_jacobian(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """φ_θ(q) (K, r) and N_θ(q) (K, r, n), the Jacobian as the product of layer Jacobians."""
        states = self._hidden_states(q)
        return self.layers[-1](states[-1]), self._jacobian_of_states(states)

    def jacobian(self, q: torch.Tensor) -> torch.Tensor:
        """N_θ(q) alone: the loss needs no φ, so the training step skips the output layer's forward."""
        return self._jacobian_of_states(self._hidden_states(q))

    def normalisation(self) -> dict[str, list[float]] | None:
        if not self.normalised:
            return None
        return {"offset": self.offset.tolist(), "scale": self.scale.tolist()}
