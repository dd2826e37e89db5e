"""Output folders that are either complete or visibly incomplete, and that replace only outputs.

``train`` writes into a staging folder beside the target (``.<name>.<random>.partial``); only
when training *and* evaluation are done is it swapped in for the target. A run that is
interrupted or fails leaves the target untouched (the previous complete results, or nothing)
and moves what it wrote to ``<name>.incomplete/``, with ``INCOMPLETE.txt`` saying why.

What a run may replace (:func:`check_target`, before anything is written):

* never an **input** of the run — the config file, a directory holding it, the URDF it reads —
  not even with ``--force``;
* without ``--force``, only an absent path, an empty directory, or a **previous trainer output**:
  a directory whose entries are all regular files with names the trainer writes
  (:data:`OUTPUT_NAMES`) and which holds the trainer's manifest :data:`MANIFEST` (written by every
  run since the manifest was introduced: ``{"written_by": "osmc_trainer train", "files": [...]}``),
  or — outputs from before the manifest — ``config.toml``, ``log.csv`` and a ``model.safetensors``
  whose metadata holds the trainer's training record. Anything else (a stray file, a
  sub-directory, a symlink inside) is refused with the path named;
* ``<out>.incomplete`` likewise only when it is a previous incomplete output (it holds
  ``INCOMPLETE.txt`` and only names the trainer writes), or absent, or empty.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import tempfile
from collections.abc import Iterable
from pathlib import Path

from . import signals
from .config import ConfigError
from .files import dir_mode, write_text
from .paths import recorded_urdf

INCOMPLETE_SUFFIX = ".incomplete"
MARKER = "INCOMPLETE.txt"
#: The manifest every training output holds: who wrote the folder and which files.
MANIFEST = "manifest.json"
WRITTEN_BY = "osmc_trainer train"
#: Every name a training run (with its evaluation) writes into its output folder.
OUTPUT_NAMES = frozenset({
    "config.toml", "log.csv", "loss.png", "model.safetensors", "evaluation.json",
    "angles.png", "isolines.png", "selfmotion.png", MANIFEST,
})
#: What a folder from before the manifest must hold to count as a trainer output.
LEGACY_REQUIRED = frozenset({"config.toml", "log.csv", "model.safetensors"})


def _real(p: Path) -> Path:
    """The absolute path with every symlink resolved except the last component (the path itself is
    what gets renamed or replaced; a link is dropped, never followed into its target)."""
    p = Path(os.path.abspath(p))
    return Path(os.path.realpath(p.parent)) / p.name


def _named(out: Path) -> Path:
    """``out`` itself, or its absolute form where it ends in ``.`` or ``..`` (which have no name of their own)."""
    return Path(os.path.abspath(out)) if out.name in ("", ".", "..") else out


def _contains(outer: Path, inner: Path) -> bool:
    return inner == outer or outer in inner.parents


def _entries(d: Path) -> list[Path]:
    try:
        return sorted(d.iterdir())
    except OSError as e:
        raise ConfigError(f"'{d}' cannot be listed: {e.strerror}") from e


def model_metadata(model: Path) -> dict | None:
    """The ``osmc`` metadata of a safetensors file, read from its header only (8 bytes of length, then
    JSON; no torch needed), or None if it has none or is no safetensors file."""
    try:
        with model.open("rb") as f:
            (size,) = struct.unpack("<Q", f.read(8))
            if size > 100_000_000:
                return None
            header = json.loads(f.read(size))
        meta = json.loads(header["__metadata__"]["osmc"])
    except (OSError, ValueError, KeyError, TypeError, struct.error):
        return None
    return meta if isinstance(meta, dict) else None


def _has_training_record(model: Path) -> bool:
    """Whether a safetensors file's metadata holds the trainer's training record."""
    meta = model_metadata(model)
    return meta is not None and isinstance(meta.get("training"), dict)


def output_problem(d: Path, names: Iterable[str] = OUTPUT_NAMES, marker: str | None = None) -> str | None:
    """None if directory ``d`` may be replaced as a previous output (see the module doc), else why not.
    With ``marker`` (an incomplete folder), that file must be there instead of the manifest."""
    entries = _entries(d)
    if not entries:
        return None
    allowed = set(names) | ({marker} if marker else set())
    for e in entries:
        if e.is_symlink() or not e.is_file():
            return f"it holds '{e.name}', which is not a regular file"
        if e.name not in allowed:
            return f"it holds '{e.name}', which the trainer does not write"
    present = {e.name for e in entries}
    if marker is not None:
        return None if marker in present else f"it has no {marker}"
    if MANIFEST in present:
        try:
            manifest = json.loads((d / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            return f"its {MANIFEST} cannot be read ({e})"
        if not isinstance(manifest, dict) or manifest.get("written_by") != WRITTEN_BY:
            return f"its {MANIFEST} was not written by {WRITTEN_BY}"
        return None
    if LEGACY_REQUIRED <= present and _has_training_record(d / "model.safetensors"):
        return None
    return f"it has no {MANIFEST} (the mark of a training output) and is not an older training output"


def check_target(out: Path, inputs: Iterable[Path] = (), force: bool = False) -> None:
    """Refuse (ConfigError) an output that would replace an input of the run, or — without ``force``
    — anything but an absent path, an empty directory or a previous trainer output; also a target
    that is not a directory or whose parent is a file."""
    if not Path(os.path.abspath(out)).name:
        raise ConfigError(f"--out '{out}' names no folder (the root of the file system)")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out '{out}' exists and is not a directory")
    for parent in out.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"--out '{out}': '{parent}' exists and is not a directory")
            break
    out = _named(out)
    incomplete = out.with_name(out.name + INCOMPLETE_SUFFIX)
    for target in (out, incomplete):
        real = _real(target)
        if _contains(real, Path(os.path.realpath(os.getcwd()))):
            raise ConfigError(f"--out '{out}': '{target}' is or contains the working directory; a run never replaces it "
                              f"(choose another --out)")
        for inp in inputs:
            if _contains(real, Path(os.path.realpath(inp))):
                what = "is" if real == Path(os.path.realpath(inp)) else "contains"
                raise ConfigError(f"--out '{out}': '{target}' {what} '{inp}', an input of this run; "
                                  f"a run never replaces its own inputs (choose another --out)")
    if force:
        return
    if out.is_dir() and not out.is_symlink():
        why = output_problem(out)
        if why is not None:
            raise ConfigError(f"--out '{out}' exists and is not a previous training output: {why}; "
                              f"choose another --out, remove it yourself, or pass --force to replace it")
    if incomplete.is_symlink() or incomplete.exists():
        why = ("it is a symlink" if incomplete.is_symlink() else "it is not a directory" if not incomplete.is_dir()
               else output_problem(incomplete, marker=MARKER))
        if why is not None:
            raise ConfigError(f"'{incomplete}' (where this run would leave its partial outputs) exists and is not "
                              f"a previous incomplete training output: {why}; remove it, or pass --force")


def write_manifest(d: Path) -> None:
    """The mark of a complete training output: who wrote the folder and the files it holds."""
    files = sorted(p.name for p in d.iterdir() if p.name != MARKER) + [MANIFEST]
    write_text(d / MANIFEST, json.dumps({"written_by": WRITTEN_BY, "version": 1, "files": sorted(set(files))}, indent=2) + "\n")


def _remove(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink(missing_ok=True)
    elif p.exists():
        shutil.rmtree(p, ignore_errors=True)


class Staging:
    """``with Staging(out) as tmp:`` write into ``tmp``; on success it replaces ``out``."""

    def __init__(self, out: Path, inputs: Iterable[Path] = (), force: bool = False) -> None:
        out = _named(out)
        check_target(out, inputs, force)
        self.out, self.inputs, self.force = out, list(inputs), force
        self.incomplete = out.with_name(out.name + INCOMPLETE_SUFFIX)
        self.tmp: Path | None = None
        #: True once ``out`` holds this run's results.
        self.committed = False
        #: Where the partial outputs were left (``incomplete``), if the run ended early.
        self.left: Path | None = None

    def __enter__(self) -> Path:
        try:
            with signals.deferred():  # a signal now would leave the staging folder behind: held until set up
                self.out.parent.mkdir(parents=True, exist_ok=True)
                self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".partial", dir=self.out.parent))
                # mkdtemp makes the folder private (0700); the result should look like any mkdir.
                os.chmod(self.tmp, dir_mode())
                (self.tmp / MARKER).write_text("training in progress (or killed before it finished)\n")
        except BaseException:
            if self.tmp is not None:
                shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        with signals.deferred():  # an interrupt now would leave the folders half-moved: held until done
            if exc_type is None:
                self._commit()
                self.committed = True
            else:
                self._abandon(exc_type, exc)
        return False

    def _commit(self) -> None:
        try:  # again: the run may have taken hours, and someone may have put a file into --out meanwhile
            check_target(self.out, self.inputs, self.force)
        except ConfigError as e:
            self._abandon(ConfigError, e)
            raise ConfigError(f"{e} (it changed during the run; the results are in '{self.left}')") from None
        (self.tmp / MARKER).unlink(missing_ok=True)
        write_manifest(self.tmp)
        old = None
        if self.out.is_symlink() or self.out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".old", dir=self.out.parent))
            old.rmdir()
            self.out.rename(old)
        self.tmp.rename(self.out)
        if old is not None:
            _remove(old)  # a link is dropped, not its target
        _remove(self.incomplete)

    def _abandon(self, exc_type, exc) -> None:
        if issubclass(exc_type, KeyboardInterrupt):
            why = f"was interrupted ({getattr(exc, 'signal_name', 'SIGINT')})"
        else:
            why = f"failed: {exc_type.__name__}: {exc}"
        try:
            if {p.name for p in self.tmp.iterdir()} <= {MARKER}:  # nothing written yet: nothing to keep
                shutil.rmtree(self.tmp, ignore_errors=True)
                return
            (self.tmp / MARKER).write_text(f"this folder is INCOMPLETE: the run {why}.\n'{self.out}' was left as it was.\n")
            _remove(self.incomplete)
            self.tmp.rename(self.incomplete)
            self.left = self.incomplete
        except OSError:
            self.left = self.tmp if self.tmp.exists() else None


# ------------------------------------------------------------------ evaluations (evaluate --out)


def figure_names(out: Path, count: int) -> list[Path]:
    """Where the figures of an evaluation written to ``out`` go: beside it, ``angles.png`` and
    ``isolines.png`` (2 joints) or ``selfmotion.png`` (3 joints) for ``evaluation.json`` — the layout
    of a training output —, ``<stem>.angles.png`` etc. for any other name."""
    names = ["angles.png"] + (["isolines.png"] if count == 2 else ["selfmotion.png"] if count == 3 else [])
    prefix = "" if out.name == "evaluation.json" else f"{out.stem}."
    return [out.with_name(prefix + n) for n in names]


def _evaluation_samples(path: Path) -> int | None:
    """The ``samples`` of an evaluation file the trainer wrote, or None if ``path`` is not one."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("sets"), dict):
        return None
    samples = data.get("samples")
    return samples if isinstance(samples, int) and not isinstance(samples, bool) else None


def check_evaluation_target(out: Path, model: Path, samples: int | None = None, force: bool = False) -> None:
    """Refuse (ConfigError) writing an evaluation to ``out`` when it would replace the model or its
    URDF (never allowed), something that is not a regular file, or — without ``force`` — a file that
    is not an evaluation or an evaluation made with more samples than this one."""
    meta = model_metadata(model)
    if meta is None:
        raise ConfigError(f"model '{model}' has no readable osmc metadata")
    count = samples or int(meta["training"]["config"].get("eval_samples", 10000))
    inputs = [model]
    if meta.get("robot", {}).get("kind") == "spatial":
        inputs.append(recorded_urdf(model, meta["robot"]["urdf"]))
    dof = len(meta["domain"]["q_min"]) if isinstance(meta.get("domain"), dict) else 0
    for target in [out, *figure_names(out, dof)]:
        if any(target.resolve() == Path(i).resolve() for i in inputs):
            raise ConfigError(f"--out '{out}': '{target}' is an input of this evaluation (the model or its URDF); choose another file")
        if target.is_symlink() or (target.exists() and not target.is_file()):
            raise ConfigError(f"--out '{out}': '{target}' exists and is not a regular file")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"--out '{out}': the folder '{parent}' does not exist")
    if force or not out.exists():
        return
    previous = _evaluation_samples(out)
    if previous is None:
        raise ConfigError(f"--out '{out}' exists and is not an evaluation written by the trainer; choose another file or pass --force")
    if previous > count:
        raise ConfigError(f"--out '{out}' holds an evaluation on {previous} samples per set; this one would use only {count} "
                          f"(--samples {previous} to redo it, another --out, or --force to replace it)")
