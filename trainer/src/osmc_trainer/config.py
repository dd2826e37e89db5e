"""The one training configuration (nanoGPT style): a dataclass read from TOML, overridable from
the command line with ``--set key=value``, checked field by field, and saved beside every output.

Unknown keys and values of the wrong type are refused with a :class:`ConfigError` whose message
names the key, the expected type and the value that was given.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .paths import repo_root, resolve_in

METRICS = ("identity", "inverse_mass")
LR_SCHEDULES = ("exponential", "cosine")
# The loss's choices (loss.py); here so that a config is checked without importing torch.
NORMALISATIONS = ("metric", "thesis")
RESIDUALS = ("l2", "l1", "huber", "logcosh")
#: Where the training steps run: "cpu", "cuda" (an NVIDIA GPU through torch), or "auto" (cuda when
#: torch sees one, else cpu). Sampling (osmc), evaluation and export stay on the CPU.
DEVICES = ("cpu", "cuda", "auto")
#: Whether the training step goes through torch.compile: "on", "off", or "auto" (on for runs of at
#: least train.COMPILE_MIN_STEPS steps, where the one-off compilation is paid back).
COMPILE_MODES = ("auto", "on", "off")
TASK_LETTERS = ("x", "y", "phi")
#: The robot models: a planar chain (tasks of x, y, phi) or a spatial chain (osmc.SpatialChain; tasks
#: of x, y, z, rx, ry, rz, "pose" = all six).
ROBOTS = ("planar", "spatial")
SPATIAL_AXES = ("x", "y", "z", "rx", "ry", "rz")


#: Largest seed (torch's manual_seed takes 64-bit seeds) and thread count accepted.
MAX_SEED = 2**63 - 1
MAX_THREADS = 1024


class ConfigError(ValueError):
    """A configuration value is unknown, has the wrong type, or is out of range."""


@dataclass
class TrainConfig:
    """Everything one training run depends on (thesis ch. 5, Algorithm 2)."""

    #: Model name; also the default output directory name under ``models/``.
    name: str = "model"
    #: Robot model (ROBOTS): "planar" (osmc.PlanarChain.from_urdf) or "spatial" (osmc.SpatialChain).
    robot: str = "planar"
    #: URDF of the robot: in a config file relative to that file, given on the command line or to
    #: this class relative to the working directory (docs/logs.md, "Paths"); default the thesis's
    #: 2-link arm shipped in models/urdf/.
    urdf: str = field(default_factory=lambda: str(repo_root() / "models" / "urdf" / "planar2.urdf"))
    #: Tip link of the URDF chain (None = the last link).
    tip: str | None = None
    #: Gravity along -y of the base (planar) or -z (spatial); a URDF carries none. M⁻¹ does not depend
    #: on it, it is recorded in the exported robot metadata for the simulator.
    gravity: float = 9.81
    #: Task coordinates, an ordered subset of x, y, phi ("x", "xy", ...); on a spatial robot of
    #: x, y, z, rx, ry, rz ("xyz", "pose" = all six).
    task: str = "x"
    #: Metric A(q) of the orthogonality condition J A Nᵀ = 0 (eq. 5.1): "identity" or "inverse_mass".
    metric: str = "identity"
    #: Hidden layer widths of the tanh MLP (eq. 5.5 has two hidden layers of 512/128–1024/512; any
    #: depth works). Three of 64 are the measured best of the accuracy–cost fronts (trainer/README.md,
    #: "Compact coordinates"): at least the thesis-sized networks' accuracy at 1/4–1/15 of the work.
    hidden: list[int] = field(default_factory=lambda: [64, 64, 64])
    #: Normalise the input: q̃ = (q - offset) * scale maps the sampling bounds onto [-1, 1].
    normalise: bool = False
    #: Joint sampling bounds (Algorithm 1, line 4): one value (all joints) or one per joint; on a
    #: spatial robot empty lists = the URDF's joint limits.
    q_min: list[float] = field(default_factory=lambda: [-math.pi])
    q_max: list[float] = field(default_factory=lambda: [math.pi])
    #: Singularity threshold on the task Jacobian's smallest singular value (Algorithm 1, line 6),
    #: as the osmc sampler interprets it.
    threshold: float = 0.2
    #: Axis-aligned task-space region (Algorithm 1, line 8): one [lo, hi] per task coordinate,
    #: empty lists = no region.
    region_min: list[float] = field(default_factory=list)
    region_max: list[float] = field(default_factory=list)
    #: Algorithm 2: number of epochs, Adam steps per epoch, fresh samples per epoch.
    epochs: int = 100
    steps_per_epoch: int = 50
    samples_per_epoch: int = 1000
    #: Fresh validation samples after each epoch.
    val_samples: int = 1000
    #: Adam learning rate; optional decay to ``lr_final`` over the whole run, along ``lr_schedule``:
    #: "exponential" (geometric from lr to lr_final) or "cosine" (half a cosine from lr to lr_final).
    lr: float = 1e-3
    lr_final: float | None = None
    lr_schedule: str = "cosine"
    #: The loss (loss.py): cosine normalisation "metric" (vᵀAn/√(vᵀAv·nᵀAn), the angle that sets the
    #: dynamic coupling) or "thesis" (eq. 5.10: vᵀAn/(|Av||n|)); residual "l2" (eq. 5.10), "l1",
    #: "huber" or "logcosh" of the residual angle (sec. 8.2); weight of the ξ-vs-ξ term (1 = eq. 5.10).
    #: The defaults are what measured best (trainer/README.md); eq. 5.10 exactly is
    #: normalisation = "thesis", residual = "l2", self_weight = 1.
    normalisation: str = "metric"
    residual: str = "logcosh"
    self_weight: float = 0.1
    #: Seed for the weights (torch) and, derived per epoch, for the osmc sampler.
    seed: int = 0
    #: torch intra-op threads; default: the physical cores this process may run on (physical_cores()).
    #: One thread per core is fastest on an idle machine (4-DoF speed run: 97 vs 63 steps/s with 2 vs
    #: 1 threads on 2 cores); hyper-threads add nothing to these GEMMs. On a machine busy with other
    #: jobs use fewer (`--set threads=1`): each parallel op waits for its slowest thread.
    threads: int = field(default_factory=lambda: physical_cores())
    #: Arithmetic of the training steps: "float32", or "bf16" (autocast of the network's matrix
    #: products to bfloat16; validation, evaluation and export stay float32).
    precision: str = "float32"
    #: Device of the training steps (DEVICES); "auto" uses a GPU where torch finds one.
    device: str = "auto"
    #: torch.compile of the training step (COMPILE_MODES): the loss and its backward as fused kernels,
    #: ≈ 15 % less time per step on a CPU, for a one-off compilation of ≈ 40 s (seconds once cached);
    #: "auto" compiles runs of at least train.COMPILE_MIN_STEPS (20000) steps. Compiled and eager runs
    #: round differently, so long runs drift apart as runs on different thread counts do. A failed
    #: compilation warns and the run goes on without it.
    compile: str = "auto"
    #: Rescale each output ξ_j after training so that a unit step of ξ_j (x and the other ξ held)
    #: moves the joints by a median of one radian over the domain: gains and jumps in ξ then compare
    #: with joint-space ones. Orthogonality is invariant to it (rows scale, angles do not).
    unit_scale: bool = True
    #: Samples for the evaluation (thesis Fig. 6.3 uses 10⁴).
    eval_samples: int = 10000
    #: Weight dtype in the exported file: "float32" or "float64".
    export_dtype: str = "float32"

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "config") -> TrainConfig:
        """Build a config from a dict, refusing unknown keys and wrong types (naming the key)."""
        known = {f.name: f for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise ConfigError(
                    f"{source}: unknown key '{key}' (known keys: {', '.join(sorted(known))})"
                )
            values[key] = _check_type(key, value, _field_type(cls, key), source)
        cfg = cls(**values)
        cfg.validate(source)
        return cfg

    @classmethod
    def load(cls, path: str | Path, overrides: list[str] | None = None) -> TrainConfig:
        """Read a TOML file and apply ``key=value`` overrides (values parsed as TOML)."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError as e:
            raise ConfigError(f"config file '{path}' does not exist") from e
        except IsADirectoryError as e:
            raise ConfigError(f"config file '{path}' is a directory") from e
        except UnicodeDecodeError as e:
            raise ConfigError(f"config file '{path}' is not UTF-8 text (byte {e.start}: {e.object[e.start:e.start + 1]!r}); TOML must be UTF-8") from e
        except OSError as e:
            raise ConfigError(f"config file '{path}' cannot be read: {e}") from e
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"config file '{path}' is not valid TOML: {e}") from e
        except RecursionError as e:
            raise ConfigError(f"config file '{path}' is nested too deeply to be read") from e
        except ValueError as e:  # e.g. a NUL byte in the path
            raise ConfigError(f"config file '{path}' cannot be read: {e}") from e
        # A path in the file is relative to the file; one given by --set, to the working directory.
        if isinstance(data.get("urdf"), str):
            data["urdf"] = str(resolve_in(path.parent, data["urdf"]))
        for item in overrides or []:
            key, value = parse_override(item)
            data[key] = value
        return cls.from_dict(data, source=str(path))

    def replace(self, **changes: Any) -> TrainConfig:
        """A checked copy with some fields changed."""
        data = self.to_dict()
        data.update(changes)
        return TrainConfig.from_dict({k: v for k, v in data.items() if v is not None})

    # ------------------------------------------------------------------ checks
    def validate(self, source: str = "config") -> None:
        """Range and consistency checks beyond the types; messages name the key."""

        def bad(key: str, why: str) -> ConfigError:
            return ConfigError(f"{source}: key '{key}' {why} (got {getattr(self, key)!r})")

        name_problem = plain_name_problem(self.name)
        if name_problem is not None:
            raise bad("name", f"must be a plain name (it names the output folder out/<name>): {name_problem}")
        if self.metric not in METRICS:
            raise bad("metric", f"must be one of {METRICS}")
        if self.robot not in ROBOTS:
            raise bad("robot", f"must be one of {ROBOTS}")
        if not _task_ok(self.task, self.robot):
            axes = "x, y, z, rx, ry, rz (or 'pose')" if self.robot == "spatial" else "x, y, phi"
            raise bad("task", f"must be a non-empty ordered subset of {axes} without repeats for a {self.robot} robot")
        if not self.hidden or any(h < 1 for h in self.hidden):
            raise bad("hidden", "must be a non-empty list of positive widths")
        for key in ("epochs", "steps_per_epoch", "samples_per_epoch", "val_samples", "threads", "eval_samples"):
            if getattr(self, key) < 1:
                raise bad(key, "must be >= 1")
        if not 0 <= self.seed <= MAX_SEED:
            raise bad("seed", f"must be in [0, {MAX_SEED}]")
        if self.threads > MAX_THREADS:
            raise bad("threads", f"must be <= {MAX_THREADS}")
        for key in ("lr", "gravity", "threshold"):
            if not math.isfinite(getattr(self, key)):
                raise bad(key, "must be finite")
        if self.lr <= 0:
            raise bad("lr", "must be > 0")
        if self.lr_final is not None and not (math.isfinite(self.lr_final) and self.lr_final > 0):
            raise bad("lr_final", "must be finite and > 0")
        if self.lr_final is not None and self.lr_final > self.lr:
            raise bad("lr_final", f"{self.lr_final} is above lr = {self.lr}: the schedule decays from lr to lr_final")
        if self.threshold < 0:
            raise bad("threshold", "must be >= 0")
        for key in ("q_min", "q_max"):
            vals = getattr(self, key)
            if (len(vals) == 0 and self.robot != "spatial") or not all(math.isfinite(v) for v in vals):
                raise bad(key, "must be a non-empty list of finite numbers (empty = the URDF's limits on a spatial robot only)")
        if (len(self.q_min) == 0) != (len(self.q_max) == 0):
            raise bad("q_max", "and q_min must both be empty (the URDF's limits) or both given")
        if len(self.region_min) != len(self.region_max):
            raise bad("region_max", f"must have as many entries as region_min ({len(self.region_min)})")
        if self.region_min and len(self.region_min) != len(task_letters(self.task, self.robot)):
            raise bad("region_min", f"must have one entry per task coordinate of '{self.task}'")
        for lo, hi in zip(self.region_min, self.region_max):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise bad("region_max", "must be finite and above region_min entry by entry")
        if self.lr_schedule not in LR_SCHEDULES:
            raise bad("lr_schedule", f"must be one of {LR_SCHEDULES}")
        if self.normalisation not in NORMALISATIONS:
            raise bad("normalisation", f"must be one of {NORMALISATIONS}")
        if self.residual not in RESIDUALS:
            raise bad("residual", f"must be one of {RESIDUALS}")
        if not (math.isfinite(self.self_weight) and self.self_weight >= 0):
            raise bad("self_weight", "must be finite and >= 0")
        if self.precision not in ("float32", "bf16"):
            raise bad("precision", "must be 'float32' or 'bf16'")
        if self.device not in DEVICES:
            raise bad("device", f"must be one of {DEVICES}")
        if self.compile not in COMPILE_MODES:
            raise bad("compile", f"must be one of {COMPILE_MODES}")
        if self.export_dtype not in ("float32", "float64"):
            raise bad("export_dtype", "must be 'float32' or 'float64'")

    def bounds(self, dof: int, limits: list[tuple[float, float]] | None = None) -> list[tuple[float, float]]:
        """Per-joint sampling bounds, broadcasting a single value to all joints; empty q_min/q_max take
        ``limits`` (a spatial robot's URDF limits, which must then be finite)."""
        lo, hi = self.q_min, self.q_max
        if not lo and not hi:
            if limits is None or len(limits) != dof:
                raise ConfigError(f"keys 'q_min'/'q_max' are empty but the robot gives no joint limits for its {dof} joints")
            for i, (a, b) in enumerate(limits):
                if not (math.isfinite(a) and math.isfinite(b) and a < b):
                    raise ConfigError(f"keys 'q_min'/'q_max' are empty and joint {i + 1}'s URDF limits [{a}, {b}] are not a finite box: give q_min/q_max")
            return [(float(a), float(b)) for a, b in limits]
        for key, vals in (("q_min", lo), ("q_max", hi)):
            if len(vals) not in (1, dof):
                raise ConfigError(f"key '{key}' must have 1 or {dof} entries for a {dof}-dof robot (got {len(vals)})")
        lo = lo * dof if len(lo) == 1 else lo
        hi = hi * dof if len(hi) == 1 else hi
        for i, (a, b) in enumerate(zip(lo, hi)):
            if not a < b:
                raise ConfigError(f"key 'q_max' entry {i} ({b}) must be above q_min ({a})")
        return list(zip(lo, hi))

    def region(self) -> list[tuple[float, float]] | None:
        return list(zip(self.region_min, self.region_max)) if self.region_min else None

    # ------------------------------------------------------------------ output
    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_toml(self) -> str:
        lines = ["# osmc_trainer configuration (written by the trainer; re-run with `train` on this file)"]
        for key, value in self.to_dict().items():
            if value is None:
                continue  # TOML has no null: an omitted optional key means None
            lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> None:
        from .files import write_text

        write_text(path, self.to_toml())


# ---------------------------------------------------------------------- utilities
#: Linux's CPU topology; a parameter of physical_cores() so that tests can give a fake one.
SYSFS_CPU = Path("/sys/devices/system/cpu")


def physical_cores(cpus: set[int] | None = None, sysfs: Path = SYSFS_CPU) -> int:
    """Physical cores among ``cpus`` (default: the CPUs this process may run on, its affinity mask),
    hyper-thread siblings counted once, from the Linux topology files; without them (another OS) every
    CPU counts as a core (os.cpu_count()). At least 1."""
    if cpus is None:
        try:
            cpus = os.sched_getaffinity(0)
        except (AttributeError, OSError):  # not Linux
            return max(1, os.cpu_count() or 1)
    cores = set()
    for cpu in cpus:
        try:
            # Siblings of one core share this list ("0,2" or "0-1"); a core without SMT lists itself.
            cores.add((sysfs / f"cpu{cpu}" / "topology" / "thread_siblings_list").read_text().strip())
        except OSError:
            cores.add(str(cpu))
    return max(1, len(cores))


#: Longest model name (bytes of UTF-8): a file name on common file systems, with room for suffixes.
MAX_NAME_BYTES = 200


def plain_name_problem(name: str) -> str | None:
    """None if ``name`` can be a folder name of its own — letters, digits, ``_ - . +`` and spaces, not
    empty, not starting with ``.`` (so never ``.``/``..``, a path or an absolute path) — else why not."""
    if not name:
        return "it is empty"
    if name.startswith("."):
        return "it starts with '.'"
    if len(name.encode("utf-8", "surrogatepass")) > MAX_NAME_BYTES:
        return f"it is longer than {MAX_NAME_BYTES} bytes"
    bad = next((c for c in name if not (c.isalnum() or c in "_-.+ ")), None)
    if bad is not None:
        what = "a path separator" if bad in "/\\" else f"the character {bad!r}"
        return f"it contains {what} (allowed: letters, digits, '_', '-', '.', '+', spaces; give the folder with --out)"
    return None


def task_letters(task: str, robot: str = "planar") -> list[str]:
    """Split a task string into its axes: "xyphi" → ["x", "y", "phi"] (planar), "xyz" → ["x", "y", "z"]
    and "pose" → x, y, z, rx, ry, rz (spatial); raise on anything else."""
    if robot == "spatial":
        if task == "pose":
            return list(SPATIAL_AXES)
        tokens, what = ("rx", "ry", "rz", "x", "y", "z"), "x, y, z, rx, ry, rz"
    else:
        tokens, what = ("phi", "x", "y"), "x, y, phi"
    out: list[str] = []
    i = 0
    while i < len(task):
        tok = next((t for t in tokens if task.startswith(t, i)), None)
        if tok is None:
            raise ConfigError(f"key 'task': '{task}' is not made of {what}")
        out.append(tok)
        i += len(tok)
    return out


def _task_ok(task: str, robot: str = "planar") -> bool:
    try:
        letters = task_letters(task, robot)
    except ConfigError:
        return False
    return 0 < len(letters) == len(set(letters))


def parse_override(item: str) -> tuple[str, Any]:
    """``key=value`` with the value parsed as TOML (``lr=3e-4``, ``hidden=[64, 32]``,
    ``normalise=false``); ``none`` / ``null`` clears an optional key. A value that is not TOML is
    taken as a bare string (``task=xy``) for a key of type string only; for any other key it is
    refused (``epochs=[1,`` is a typo, not the string "[1,")."""
    if "=" not in item:
        raise ConfigError(f"override '{item}' is not of the form key=value")
    key, raw = item.split("=", 1)
    key, raw = key.strip(), raw.strip()
    if not key:
        raise ConfigError(f"override '{item}' has an empty key")
    if raw.lower() in ("none", "null"):
        return key, None
    if "\n" in raw or "\r" in raw:
        raise ConfigError(f"override '{item}': the value spans several lines; give one TOML value")
    try:
        return key, tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError as e:
        known = {f.name for f in dataclasses.fields(TrainConfig)}
        if key in known and not _takes_string(_field_type(TrainConfig, key)):
            raise ConfigError(
                f"override '{item}': '{raw}' is not a valid TOML value for key '{key}' "
                f"(of type {_type_name(_field_type(TrainConfig, key))}): {e}"
            ) from None
        return key, raw
    except RecursionError:
        raise ConfigError(f"override '{item}': the value is nested too deeply") from None


def _takes_string(tp: Any) -> bool:
    """Whether a field of type ``tp`` accepts a string (str, or str | None)."""
    if tp is str:
        return True
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and str in typing.get_args(tp)


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)  # evaluates every annotation string: once per class, not per key


def _field_type(cls: type, name: str) -> Any:
    return _type_hints(cls)[name]


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _short(value: Any, limit: int = 80) -> str:
    """repr(value), cut to ``limit`` characters for a message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 4] + " ..."


def _check_type(key: str, value: Any, tp: Any, source: str) -> Any:
    """Return ``value`` converted to ``tp`` (int -> float allowed) or raise naming the key."""

    def fail() -> ConfigError:
        return ConfigError(
            f"{source}: key '{key}' must be of type {_type_name(tp)}, got {type(value).__name__} {_short(value)}"
        )

    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _check_type(key, value, arg, source)
            except ConfigError:
                pass
        raise fail()
    if origin is list:
        (inner,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise fail()
        out = []
        for i, v in enumerate(value):
            try:
                out.append(_check_type(key, v, inner, source))
            except ConfigError:
                why = ("is too large for a float" if inner is float and isinstance(v, int) and not isinstance(v, bool)
                       else f"is {type(v).__name__} {_short(v)}, not {_type_name(inner)}")
                raise ConfigError(
                    f"{source}: key '{key}' must be a list of {_type_name(inner)}, but element {i} {why} (in {_short(value)})"
                ) from None
        return out
    if tp is bool:
        if not isinstance(value, bool):
            raise fail()
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail()
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail()
        try:
            return float(value)
        except OverflowError:  # an integer beyond the float range
            raise ConfigError(f"{source}: key '{key}': {_short(value)} is too large for a float") from None
    if tp is str:
        if not isinstance(value, str):
            raise fail()
        return value
    raise fail()


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        # JSON's string escapes (\\ \" \n \t \uXXXX ...) are TOML's; TOML also forbids a raw DEL.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ConfigError(f"cannot write {value!r} as TOML")
