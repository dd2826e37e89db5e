"""The scenario runs of the report: the `osmc` binary on every shipped scenario (plus the
generated naive 4-DoF comparison), their metrics and logs, and what the sections read from them."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .base import NAIVE_4DOF, ROOT, Report, Section, plt, say


@dataclass
class Run:
    name: str
    ok: bool
    why: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    log: Any = None  # osmc.plot.Log
    wall: float = 0.0
    duration: float = 0.0
    steps: int = 0


def plot_module():
    """osmc.plot (the installed wheel's; scripts/setup.sh installs it)."""
    from osmc import plot

    return plot


def find_osmc(arg: str | None) -> Path | None:
    tgt = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for c in [arg, os.environ.get("OSMC_BIN"), tgt / "release/osmc", ROOT / "target/release/osmc", shutil.which("osmc"), tgt / "debug/osmc"]:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return Path(c)
    return None


def naive_4dof_scenario(src: Path, dst_dir: Path) -> Path | None:
    """The schedule and gains of a_kinematic_4dof with xi = (q3, q4) instead of model 4 (sec. 7.4)."""
    text = src.read_text()
    text2, n = re.subn(r"(?ms)^\[coordinates\]\n.*?(?=^\[)", '[coordinates]\nanalytic = "joint_subset"\njoints = [3, 4]\n\n', text)
    if n != 1:
        return None
    text2 = re.sub(r'(?m)^name = ".*"', f'name = "{NAIVE_4DOF}"', text2, count=1)
    text2 = re.sub(r'(?m)^description = ".*"', 'description = "schedule of (a) with the naive xi = (q3, q4)"', text2, count=1)
    # Paths in a scenario are relative to its file: make them absolute for the copy.
    text2 = re.sub(r'(?m)^(urdf\s*=\s*)"(\.\./[^"]+)"', lambda m: f'{m.group(1)}"{(src.parent / m.group(2)).resolve()}"', text2)
    dst = dst_dir / f"{NAIVE_4DOF}.toml"
    dst.write_text(text2)
    return dst


def run_scenario(osmc_bin: Path, path: Path, out_dir: Path, duration: float | None) -> Run:
    name = path.stem
    mcap = out_dir / f"{name}.mcap"
    cmd = [str(osmc_bin), "simulate", str(path), "--json", "--out", str(mcap)]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return Run(name, False, "timed out after 900 s")
    wall = time.perf_counter() - t0
    if p.returncode == 2:
        return Run(name, False, (p.stderr.strip().splitlines() or ["bad input"])[-1].replace("error: ", ""))
    try:
        res = json.loads(p.stdout)
    except json.JSONDecodeError:
        return Run(name, False, f"exit {p.returncode}, no JSON: {(p.stderr.strip().splitlines() or [''])[-1]}")
    m = res.get("metrics") or {}
    run = Run(name, res.get("status") == "ok", res.get("reason") or "", m, None, wall, float(m.get("t_end", 0.0)), int(m.get("steps", 0)))
    if not run.ok:
        run.why = f"run failed: {run.why}"
    if mcap.is_file():
        try:
            run.log = plot_module().read_log(mcap)
        except Exception as e:  # noqa: BLE001
            run.why += f" (log unreadable: {e})"
    return run


def scenario_duration(path: Path) -> float | None:
    try:
        return float(tomllib.loads(path.read_text()).get("duration"))
    except (OSError, ValueError, TypeError, tomllib.TOMLDecodeError):
        return None


def run_all(osmc_bin: Path | None, scen_dir: Path, work: Path, duration: float | None, max_duration: float | None = None, jobs: int = 1) -> dict[str, Run]:
    runs: dict[str, Run] = {}
    files = sorted(scen_dir.glob("*.toml"))
    if osmc_bin is None:
        for f in files:
            runs[f.stem] = Run(f.stem, False, "the osmc binary was not found (build it: cargo build --release -p osmc-sim)")
        return runs
    a = scen_dir / "a_kinematic_4dof.toml"
    if a.is_file():
        naive = naive_4dof_scenario(a, work)
        if naive is not None:
            files.append(naive)

    def one(f: Path) -> Run:
        d = duration
        full = scenario_duration(f)
        if max_duration is not None and (full is None or full > max_duration):
            d = max_duration if d is None else min(d, max_duration)
        say(f"simulate {f.stem}" + (f" (first {d:g} s of {full:g} s)" if d is not None and full else ""))
        r = run_scenario(osmc_bin, f, work, d)
        if r.ok and d is not None and full is not None and d < full:
            r.why = f"truncated to {d:g} of {full:g} s"
        msg = f"ok, {r.duration:g} s simulated in {r.wall:.1f} s" if r.ok else r.why
        say(f"  {f.stem}: {msg}")
        return r

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
        for f, r in zip(files, ex.map(one, files)):
            runs[f.stem] = r
    return runs


def phases(run: Run, kind: str) -> list[dict[str, Any]]:
    return [p for p in run.metrics.get("phases", []) if p.get("kind") == kind]


def peak(run: Run, kind: str, key: str) -> float | None:
    ps = phases(run, kind)
    return max(float(p[key]) for p in ps) if ps else None


def joint_travel_per_phase(run: Run, kind: str) -> list[float]:
    """‖q(end) − q(start)‖ (rad) of each phase of a kind, from the simulator's metrics."""
    return [float(p["joint_travel"]) for p in phases(run, kind)]


def coupling_per_rad(run: Run) -> float | None:
    """The task deviation per radian of self-motion of a run (``osmc.coupling_per_rad``: max over
    the ξ-only phases of peak ‖x − x_set‖ / joint travel, phases that barely moved skipped)."""
    import osmc

    return osmc.coupling_per_rad(run.metrics.get("phases", []))


def shade_phases(ax, run: Run) -> None:
    colours = {"self_only": "tab:green", "task_only": "tab:blue", "both": "tab:purple"}
    for p in run.metrics.get("phases", []):
        c = colours.get(p.get("kind"))
        if c:
            ax.axvspan(p["start"], p["end"], color=c, alpha=0.06, lw=0)


def not_run(s: Section, runs: dict[str, Run], names: list[str], quantity: str, thesis: str) -> bool:
    bad = [n for n in names if n not in runs or not runs[n].ok]
    if bad:
        why = "; ".join(f"{n}: {runs[n].why if n in runs else 'scenario file missing'}" for n in bad)
        s.missing(quantity, thesis, why)
        return True
    return False


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(a * a, axis=1)))) if a.size else float("nan")


def fig_panels(rep: Report, s: Section, run: Run, fname: str, caption: str) -> None:
    if run.log is None:
        raise ValueError(f"no readable log of {run.name}")
    fig = plot_module().plot_panels(run.log, rep.fig_dir / fname, title=f"{run.name}: {caption}")
    plt().close(fig) if fig is not None else None
    s.figures.append((fname, f"{run.name}: {caption} — task coordinate, ξ, disturbing accelerations (eq. 6.5), joint angles"))

