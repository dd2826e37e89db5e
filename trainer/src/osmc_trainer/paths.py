"""Where the repository is and how config paths resolve (no torch, no osmc: used before they load)."""

from __future__ import annotations

from pathlib import Path


def repo_root() -> Path:
    """The repository root (trainer/src/osmc_trainer/paths.py → three levels up from trainer/)."""
    return Path(__file__).resolve().parents[3]


def resolve_path(path: str) -> Path:
    """A path of a config (``urdf``): absolute, relative to the working directory if it exists there,
    else relative to the repository root."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return repo_root() / p
