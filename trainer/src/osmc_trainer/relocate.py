"""Copying a trained model folder elsewhere with the paths it records still pointing at the same files.

A training output records its URDF relative to its own folder (docs/logs.md, "Paths"): the config's
``urdf`` in ``config.toml`` and in the model's metadata (``training.config.urdf``), and for a spatial
robot the robot record's ``urdf``, which the runtime loads. Copying the folder to another depth breaks
them; :func:`copy_model` rewrites each one relative to the new folder (the tensors unchanged), through
the same staging as ``train``: the target is replaced only when it is absent, empty or a previous
training output, and it appears whole or not at all.

    python -m osmc_trainer copy trainer/results/front/m5_3dof_x_inverse_mass/h64-64-64 models/m5_3dof_x_inverse_mass
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

from safetensors.numpy import load_file, save_file

from .config import ConfigError
from .files import atomic_write, write_text
from .outdir import Staging, check_target, output_problem
from .paths import recorded_urdf

_URDF_LINE = re.compile(r'(?m)^urdf = "([^"]*)"$')


def _moved(path: str, src: Path, dst: Path) -> str:
    """A path recorded relative to ``src``, written relative to ``dst`` (absolute paths stay). Both
    ends are taken with their symlinks resolved, so the new path does not depend on a link that
    happened to lie on the old one."""
    if Path(path).is_absolute():
        return path
    return os.path.relpath(os.path.realpath(recorded_urdf(src, path)), os.path.realpath(dst))


def copy_model(src: Path, dst: Path, force: bool = False) -> Path:
    """Copies the training output ``src`` to ``dst`` with its recorded URDF paths rewritten; returns ``dst``."""
    src = Path(src)
    problem = output_problem(src) if src.is_dir() else "not a folder"
    if problem is None and not (src / "model.safetensors").is_file():
        problem = "it holds no model.safetensors"
    if problem is not None:
        raise ConfigError(f"copy: '{src}' is not a training output: {problem}")
    check_target(Path(dst), [src], force)
    with Staging(Path(dst), [src], force) as tmp:
        for f in sorted(p for p in src.iterdir() if p.is_file()):
            shutil.copyfile(f, tmp / f.name)
        _rewrite_config(tmp / "config.toml", src, Path(dst))
        _rewrite_model(tmp / "model.safetensors", src, Path(dst))
    return Path(dst)


def _rewrite_config(path: Path, src: Path, dst: Path) -> None:
    if not path.is_file():
        return
    text = path.read_text()
    write_text(path, _URDF_LINE.sub(lambda m: f'urdf = {json.dumps(_moved(m.group(1), src, dst))}', text, count=1))


def _rewrite_model(path: Path, src: Path, dst: Path) -> None:
    from safetensors import safe_open

    with safe_open(str(path), framework="numpy") as f:
        meta = dict(f.metadata() or {})
    doc = json.loads(meta["osmc"])
    robot = doc.get("robot", {})
    if isinstance(robot.get("urdf"), str):
        robot["urdf"] = _moved(robot["urdf"], src, dst)
    config = doc.get("training", {}).get("config", {})
    if isinstance(config.get("urdf"), str):
        config["urdf"] = _moved(config["urdf"], src, dst)
    meta["osmc"] = json.dumps(doc, allow_nan=False)
    tensors = load_file(str(path))
    atomic_write(path, lambda tmp: save_file(tensors, str(tmp), metadata=meta))
