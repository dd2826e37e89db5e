"""Write and read the agreed safetensors weight format (docs/weights.md, WEIGHTS_FORMAT.md).

Tensors ``layers.{i}.weight`` (out × in) and ``layers.{i}.bias``; layers 0..L−2 are followed by tanh,
layer L−1 is linear. ``__metadata__`` has one key, ``"osmc"``, holding one JSON document with
format_version, robot, task, metric, activation, normalisation and a free-form training record.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import safe_open
from safetensors.numpy import load_file, save_file

from .files import atomic_write
from .model import CoordinateMLP

FORMAT_VERSION = 1


def robot_metadata(chain: Any, cfg: Any = None, bounds: list[tuple[float, float]] | None = None) -> dict[str, Any]:
    """The robot record of docs/weights.md. Planar: the parameters as the osmc chain reports them
    (lengths, masses, CoM, inertia, gravity). Spatial (an osmc.SpatialChain): kind, the config's URDF
    path, tip, gravity, joint names, and a reference — tip position and diag M at the centre of the
    sampling box, from osmc — by which a runtime checks that its URDF is the same robot."""
    if cfg is not None and cfg.robot == "spatial":
        lo = np.array([b[0] for b in bounds]) if bounds else np.zeros(chain.dof)
        hi = np.array([b[1] for b in bounds]) if bounds else np.zeros(chain.dof)
        q = (lo + hi) / 2
        pose = np.asarray(chain.frame_pose(q))
        return {
            "kind": "spatial",
            "urdf": str(cfg.urdf) if cfg is not None else "",
            "tip": str(chain.tip),
            "gravity": float(cfg.gravity) if cfg is not None else 9.81,
            "joint_names": [str(j) for j in chain.joint_names],
            "reference": {
                "q": [float(v) for v in q],
                "tip_position": [float(v) for v in pose[:3, 3]],
                "mass_diagonal": [float(v) for v in np.diag(np.asarray(chain.mass_matrix(q)))],
            },
        }
    return {
        "lengths": [float(v) for v in chain.lengths],
        "masses": [float(v) for v in chain.masses],
        "com": [[float(c) for c in row] for row in np.asarray(chain.com).reshape(-1, 2)],
        "inertia": [float(v) for v in chain.inertia],
        "gravity": float(chain.gravity),
    }


def domain_metadata(bounds: list[tuple[float, float]], threshold: float, region: list[tuple[float, float]] | None) -> dict[str, Any]:
    """The model's domain (docs/weights.md): the training distribution of Algorithm 1 — joint box,
    σ_min(J) threshold and task region — where the coordinates were fitted and may be trusted."""
    return {
        "q_min": [float(lo) for lo, _ in bounds],
        "q_max": [float(hi) for _, hi in bounds],
        "min_sigma": float(threshold),
        "task_min": None if region is None else [float(lo) for lo, _ in region],
        "task_max": None if region is None else [float(hi) for _, hi in region],
    }


def build_metadata(
    model: CoordinateMLP,
    robot: dict[str, Any],
    task: str,
    metric: str,
    training: dict[str, Any],
    domain: dict[str, Any] | None = None,
) -> dict[str, Any]:
    meta = {
        "format_version": FORMAT_VERSION,
        "robot": robot,
        "task": task,
        "metric": metric,
        "activation": "tanh",
        "normalisation": model.normalisation(),
        "training": training,
    }
    if domain is not None:
        meta["domain"] = domain
    return meta


def save_model(path: str | Path, model: CoordinateMLP, metadata: dict[str, Any], dtype: str = "float32") -> None:
    np_dtype = {"float32": np.float32, "float64": np.float64}[dtype]
    tensors: dict[str, np.ndarray] = {}
    for i, layer in enumerate(model.layers):
        tensors[f"layers.{i}.weight"] = layer.weight.detach().cpu().numpy().astype(np_dtype)
        tensors[f"layers.{i}.bias"] = layer.bias.detach().cpu().numpy().astype(np_dtype)
    atomic_write(path, lambda tmp: save_file(tensors, str(tmp), metadata={"osmc": json.dumps(metadata, allow_nan=False)}))


def read_metadata(path: str | Path) -> dict[str, Any]:
    with safe_open(str(path), framework="numpy") as f:
        meta = f.metadata() or {}
    if "osmc" not in meta:
        raise ValueError(f"'{path}' has no 'osmc' metadata key")
    return json.loads(meta["osmc"])


def load_model(path: str | Path) -> tuple[CoordinateMLP, dict[str, Any]]:
    """The torch model (float32 parameters as stored, or float64 for an f64 file) and its metadata."""
    meta = read_metadata(path)
    with safe_open(str(path), framework="numpy") as f:
        keys = set(f.keys())
        count = 0
        while f"layers.{count}.weight" in keys:
            count += 1
        weights = [f.get_tensor(f"layers.{i}.weight") for i in range(count)]
        biases = [f.get_tensor(f"layers.{i}.bias") for i in range(count)]
    if count < 2:
        raise ValueError(f"'{path}' has {count} layers; a coordinate MLP needs at least one hidden layer")
    n, r = weights[0].shape[1], weights[-1].shape[0]
    hidden = [w.shape[0] for w in weights[:-1]]
    norm = meta.get("normalisation")
    offset = None if norm is None else torch.tensor(norm["offset"])
    scale = None if norm is None else torch.tensor(norm["scale"])
    model = CoordinateMLP(n, r, hidden, offset, scale)
    if weights[0].dtype == np.float64:
        model = model.double()
    with torch.no_grad():
        for layer, w, b in zip(model.layers, weights, biases):
            layer.weight.copy_(torch.from_numpy(w))
            layer.bias.copy_(torch.from_numpy(b))
    if norm is not None:  # keep the exact stored numbers
        model.offset = torch.tensor(norm["offset"], dtype=model.offset.dtype)
        model.scale = torch.tensor(norm["scale"], dtype=model.scale.dtype)
    return model, meta


def update_training_metadata(path: str | Path, extra: dict[str, Any]) -> None:
    """Merge ``extra`` into the training record (e.g. the evaluation numbers), rewriting the file
    atomically with its tensors as they are (dtype and values unchanged)."""
    meta = read_metadata(path)
    meta["training"].update(extra)
    tensors = load_file(str(path))
    atomic_write(path, lambda tmp: save_file(tensors, str(tmp), metadata={"osmc": json.dumps(meta, allow_nan=False)}))
