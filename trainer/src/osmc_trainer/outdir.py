"""Output folders that are either complete or visibly incomplete.

``train`` writes into a staging folder beside the target (``.<name>.<random>.partial``); only
when training *and* evaluation are done is it swapped in for the target. A run that is
interrupted or fails leaves the target untouched (the previous complete results, or nothing)
and moves what it wrote to ``<name>.incomplete/``, with ``INCOMPLETE.txt`` saying why.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from .config import ConfigError

INCOMPLETE_SUFFIX = ".incomplete"
MARKER = "INCOMPLETE.txt"


def check_target(out: Path) -> None:
    """Refuse a target that is not a directory (or absent), or whose parent is a file."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out '{out}' exists and is not a directory")
    for parent in out.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"--out '{out}': '{parent}' exists and is not a directory")
            break


class Staging:
    """``with Staging(out) as tmp:`` write into ``tmp``; on success it replaces ``out``."""

    def __init__(self, out: Path) -> None:
        check_target(out)
        self.out = out
        out.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))
        # mkdtemp makes the folder private (0700); the result should look like any mkdir.
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(self.tmp, 0o777 & ~mask)
        self.incomplete = out.with_name(out.name + INCOMPLETE_SUFFIX)

    def __enter__(self) -> Path:
        (self.tmp / MARKER).write_text("training in progress (or killed before it finished)\n")
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self._commit()
        else:
            self._abandon(exc_type, exc)
        return False

    def _commit(self) -> None:
        (self.tmp / MARKER).unlink(missing_ok=True)
        old = None
        if self.out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".old", dir=self.out.parent))
            old.rmdir()
            self.out.rename(old)
        self.tmp.rename(self.out)
        if old is not None:
            if old.is_symlink():  # --out was a link to a folder: drop the link, not its target
                old.unlink()
            else:
                shutil.rmtree(old, ignore_errors=True)
        shutil.rmtree(self.incomplete, ignore_errors=True)

    def _abandon(self, exc_type, exc) -> None:
        why = "interrupted (KeyboardInterrupt / SIGINT)" if issubclass(exc_type, KeyboardInterrupt) else f"failed: {exc_type.__name__}: {exc}"
        try:
            if {p.name for p in self.tmp.iterdir()} <= {MARKER}:  # nothing written yet: nothing to keep
                shutil.rmtree(self.tmp, ignore_errors=True)
                return
            (self.tmp / MARKER).write_text(f"this folder is INCOMPLETE: the run {why}.\n'{self.out}' was left as it was.\n")
            shutil.rmtree(self.incomplete, ignore_errors=True)
            self.tmp.rename(self.incomplete)
        except OSError:
            pass
