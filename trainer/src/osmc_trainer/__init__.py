"""osmc_trainer: learn orthogonal self-motion coordinates ξ = φ(q) with PyTorch (thesis ch. 5).

Robot quantities (J, M⁻¹, the sampler) come from the `osmc` package; the trained model is exported in the
safetensors format that `osmc.Coordinates` and the Rust runtime load.

The torch-backed names are imported on first use, so that ``python -m osmc_trainer`` checks its
arguments, installs its signal handlers and refuses a bad config before the seconds of importing torch.
"""

from __future__ import annotations

from typing import Any

from .config import ConfigError, TrainConfig

__all__ = ["ConfigError", "CoordinateMLP", "TrainConfig", "orthogonality_loss", "per_sample_loss"]

_LAZY = {"CoordinateMLP": "model", "orthogonality_loss": "loss", "per_sample_loss": "loss"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
