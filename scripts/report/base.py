"""What every section of the report shares: the report object, its sections, the number
format, the log line, the guard that turns a failure into a row, and matplotlib."""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent.parent


#: The thesis's figures this report compares against (sec. 6.1.1 and 5.3).
THESIS_M1_LOSS = 5.4e-3
THESIS_SPEED_RUN_S = 2.71 * 60.0
#: The goal for every model: median |angle - 90 deg| <= 1 deg (Fig. 6.3: the histogram peaks at 90 deg).
ANGLE_GOAL_DEG = 1.0
#: Decoupling counts as shown when OSMC's coupling is at most this fraction of the baseline's.
DECOUPLING_RATIO = 0.5
#: Square tracing: a cycle "returns" when the joint-space distance between cycle starts is below this (rad).
RETURN_TOL = 1e-3

MODELS = [
    ("m1_2dof_x_identity", "1", "2-DoF, task x, identity, 512/128"),
    ("m2_3dof_xy_identity", "2", "3-DoF, task xy, identity, 512/256"),
    ("m3_3dof_x_identity", "3", "3-DoF, task x, identity, 512/256"),
    ("m4_4dof_xy_identity", "4", "4-DoF, task xy, identity, 1024/512"),
    ("m5_3dof_x_inverse_mass", "5", "3-DoF, task x, inverse mass, 512/256"),
]
NAIVE_4DOF = "a_kinematic_4dof_naive"


def model_dir(models_dir: Path, name: str) -> Path:
    """The folder of model ``name`` under ``models_dir``. For the thesis-sized models
    (``models/thesis/``): where no compact network was as accurate, the thesis-sized one is itself the
    default and lives in ``models/<name>/`` only."""
    d = Path(models_dir) / name
    if not d.is_dir() and Path(models_dir).name == "thesis":
        return Path(models_dir).parent / name
    return d


def say(msg: str) -> None:
    print(f"[reproduce {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def fmt(v: float | None, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if v == 0:
        return "0"
    a = abs(v)
    if a >= 1e4 or a < 1e-3:
        m, e = f"{v:.{digits - 1}e}".split("e")
        return f"{m}·10^{int(e)}"
    return f"{v:.{digits}g}"




@dataclass
class Section:
    title: str
    intro: str = ""
    rows: list[tuple[str, str, str, str]] = field(default_factory=list)
    figures: list[tuple[str, str]] = field(default_factory=list)  # (file name in report dir, caption)
    tables: list[str] = field(default_factory=list)  # extra markdown tables / text after the rows

    def row(self, quantity: str, thesis: str, ours: str, holds: str) -> None:
        self.rows.append((quantity, thesis, ours, holds))

    def missing(self, quantity: str, thesis: str, why: str) -> None:
        why = " ".join(why.split()).replace("|", "/")
        self.rows.append((quantity, thesis, f"not available: {why[:400]}", "—"))

    def markdown(self, figdir: str) -> str:
        out = [f"## {self.title}", ""]
        if self.intro:
            out += [self.intro, ""]
        if self.rows:
            out += ["| quantity | thesis | ours | holds? |", "|---|---|---|---|"]
            out += [f"| {q} | {t} | {o} | {h} |" for q, t, o, h in self.rows]
            out.append("")
        for t in self.tables:
            out += [t, ""]
        for f, cap in self.figures:
            out += [f"![{cap}]({figdir}/{f})", "", f"*{cap}*", ""]
        return "\n".join(out)


class Report:
    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        self.fig_dir = out_dir / "report"
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        self.sections: list[Section] = []
        self.notes: list[str] = []

    def add(self, s: Section) -> Section:
        self.sections.append(s)
        return s


def guarded(name: str, section: Section, fn: Callable[[], None]) -> None:
    """Runs one part of the report; an unexpected error becomes a row, not a crash."""
    try:
        fn()
    except Exception as e:  # noqa: BLE001 - the report must be written whatever fails
        say(f"{name}: failed: {type(e).__name__}: {e}")
        tb = traceback.format_exc(limit=3).strip().splitlines()[-1]
        section.missing(name, "—", f"{type(e).__name__}: {e} ({tb})".replace("|", "/"))


def plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as p

    p.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})
    return p

