"""Where the repository is and how config paths resolve (no torch, no osmc: used before they load)."""

from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    """The repository root (trainer/src/osmc_trainer/paths.py → three levels up from trainer/)."""
    return Path(__file__).resolve().parents[3]


def resolve_in(directory: str | Path, path: str | Path) -> Path:
    """The one rule for relative paths (docs/logs.md, "Paths"): a path written in a file (a
    config's ``urdf``, a model's recorded URDF) is relative to the directory of that file; a path
    given on the command line or to a function, to the working directory (``directory`` = ".").
    The result is normalised (``a/b/../c`` → ``a/c``) and relative if both inputs are."""
    p = Path(path)
    return p if p.is_absolute() else Path(os.path.normpath(Path(directory) / p))


def relative_to(path: str | Path, directory: str | Path) -> str:
    """``path`` written as a file in ``directory`` refers to it: relative to that directory."""
    return os.path.relpath(Path(path).absolute(), Path(directory).absolute())


def recorded_urdf(model: str | Path, recorded: str) -> Path:
    """The URDF a model file records (relative to the model's directory)."""
    model = Path(model)
    return resolve_in(model if model.is_dir() else model.parent, recorded)
