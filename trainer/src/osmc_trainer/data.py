"""Training data from the robot model, all through the `osmc` package (no kinematics or dynamics here).

A batch is Algorithm 2 lines 4–6: configurations from the osmc rejection sampler (Algorithm 1) with the
config's bounds, singularity threshold and task region, the task Jacobians J(q) and the metric A(q)
(None for the identity, M⁻¹(q) for "inverse_mass").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

import osmc

from .config import ConfigError, TrainConfig
from .paths import repo_root  # noqa: F401 - re-exported

#: Streams of the per-epoch sampler seeds, so training, validation and evaluation never share draws.
STREAM_TRAIN, STREAM_VAL, STREAM_EVAL = 0, 1, 2


def load_chain(cfg: TrainConfig) -> osmc.PlanarChain | osmc.SpatialChain:
    """The robot from the config's URDF (``TrainConfig.load`` resolved a path of the file against
    the file): an osmc.PlanarChain, or an osmc.SpatialChain for ``robot = "spatial"``."""
    path = Path(cfg.urdf)
    if not path.exists():
        raise ConfigError(f"key 'urdf': file '{cfg.urdf}' not found (looked at {path.absolute()}; a path in a "
                          "config file is relative to that file, one given with --set to the working directory)")
    if cfg.robot == "spatial":
        return osmc.SpatialChain.from_urdf(str(path), tip=cfg.tip, gravity=cfg.gravity)
    return osmc.PlanarChain.from_urdf(str(path), tip=cfg.tip, gravity=cfg.gravity)


def joint_limits(chain: osmc.PlanarChain | osmc.SpatialChain) -> list[tuple[float, float]] | None:
    """A spatial chain's URDF joint limits (the default sampling box); None for a planar chain."""
    limits = getattr(chain, "limits", None)
    if limits is None:
        return None
    return [(float(a), float(b)) for a, b in np.asarray(limits)]


def derive_seed(seed: int, stream: int, epoch: int) -> int:
    """A sampler seed for (config seed, stream, epoch), decorrelated by numpy's SeedSequence."""
    return int(np.random.SeedSequence([seed, stream, epoch]).generate_state(1, np.uint64)[0] >> 1)


@dataclass
class Batch:
    q: torch.Tensor  # (K, n)
    j: torch.Tensor  # (K, m, n)
    a: torch.Tensor | None  # (K, n, n) or None = identity

    def __len__(self) -> int:
        return self.q.shape[0]


class Sampler:
    """Draws batches for one config from one chain."""

    def __init__(self, cfg: TrainConfig, chain: osmc.PlanarChain, dtype: torch.dtype = torch.float32, device: torch.device | None = None) -> None:
        self.cfg = cfg
        self.chain = chain
        self.dtype = dtype
        self.device = torch.device("cpu") if device is None else device
        self.n = chain.dof
        self.bounds = cfg.bounds(self.n, joint_limits(chain))
        self.region = cfg.region()

    def configurations(self, count: int, seed: int, threshold: float | None = None, use_region: bool = True) -> np.ndarray:
        thr = self.cfg.threshold if threshold is None else threshold
        region = self.region if use_region else None
        q = self.chain.sample_configurations(
            count, self.cfg.task, threshold=thr, bounds=self.bounds, region=region, seed=seed
        )
        return np.asarray(q, dtype=np.float64)

    def batch_at(self, q: np.ndarray) -> Batch:
        j = np.asarray(self.chain.jacobians(q, self.cfg.task))
        a = np.asarray(self.chain.inverse_mass_matrices(q)) if self.cfg.metric == "inverse_mass" else None
        t = lambda x: torch.from_numpy(np.ascontiguousarray(x)).to(device=self.device, dtype=self.dtype)  # noqa: E731
        return Batch(t(q), t(j), None if a is None else t(a))

    def batch(self, count: int, stream: int, epoch: int, threshold: float | None = None, use_region: bool = True) -> Batch:
        seed = derive_seed(self.cfg.seed, stream, epoch)
        return self.batch_at(self.configurations(count, seed, threshold, use_region))
