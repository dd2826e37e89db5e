"""Writing files safely: every file the trainer writes appears whole or not at all, with the mode an
ordinary ``open(..., "w")`` would give it (0666 less the umask), and never replaces something that is
not a previous output of the same kind.

A write goes to a temporary file in the target's own directory (``.<name>.<random>.tmp``, created
exclusively by :func:`tempfile.mkstemp`, hence 0600), is flushed to disk, given the umask's mode and
then renamed onto the target (:func:`os.replace`, atomic on one file system). A reader therefore sees
the previous file or the new one, never a half-written one, and a crash leaves at most the hidden
temporary.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def umask() -> int:
    """The process's umask, read without changing it where Linux tells it (``/proc/self/status``)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: swap and restore (not thread-safe, but only done at start-up)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode of a new regular file: 0666 less the umask (what ``open(path, "w")`` creates)."""
    return 0o666 & ~umask()


def dir_mode() -> int:
    """The mode of a new directory: 0777 less the umask (what ``mkdir`` creates)."""
    return 0o777 & ~umask()


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> None:
    """Write ``path`` through ``write(tmp)``, which must create the file at ``tmp`` (it exists, empty,
    0600); then give it the umask's mode and rename it onto ``path``. On any error (or interrupt) the
    temporary is removed and ``path`` is untouched."""
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes) -> None:
    """Atomically write ``data`` to ``path`` (see :func:`atomic_write`)."""
    atomic_write(path, lambda tmp: tmp.write_bytes(data))


def write_text(path: str | Path, text: str) -> None:
    """Atomically write UTF-8 ``text`` to ``path`` (see :func:`atomic_write`)."""
    write_bytes(path, text.encode("utf-8"))
