"""osmc_trainer: learn orthogonal self-motion coordinates ξ = φ(q) with PyTorch (thesis ch. 5).

Robot quantities (J, M⁻¹, the sampler) come from the `osmc` package; the trained model is exported in the
safetensors format that `osmc.Coordinates` and the Rust runtime load.
"""

from .config import ConfigError, TrainConfig
from .loss import orthogonality_loss, per_sample_loss
from .model import CoordinateMLP

__all__ = ["ConfigError", "CoordinateMLP", "TrainConfig", "orthogonality_loss", "per_sample_loss"]
