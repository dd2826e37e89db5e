#!/usr/bin/env python3
"""Reproduce the thesis's chapter 6 and 7 results and write docs/REPORT.md with its figures.

Uses the shipped models (models/m*/: config, log, evaluation, figures — no training) and runs every
shipped scenario (scenarios/*.toml) through the `osmc` CLI at full length, plus one comparison run
generated here: the schedule of experiment (a) with the naive augmentation xi = (q3, q4). Then it
measures the performance figures in the same run (phi + N, mass matrices, training steps/s,
simulation speed), each as a ratio against a baseline measured beside it.

    python scripts/reproduce.py [--osmc target/release/osmc] [--out docs] [--fast]

`--fast` (the test) runs every scenario for 5 s, tiny timing loops and 20 training steps.
Anything missing (a model, a scenario, the binary, Pinocchio, torch) becomes a row saying
"not available: ..." instead of an error. Usually called by scripts/reproduce.sh (`make reproduce`).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

#: The thesis's figures this report compares against (sec. 6.1.1 and 5.3).
THESIS_M1_LOSS = 5.4e-3
THESIS_SPEED_RUN_S = 2.71 * 60.0
#: "Median |angle - 90 deg| <= 1 deg" is the goal of issue 5 for every model (Fig. 6.3: peak at 90 deg).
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


# ----------------------------------------------------------------------------------------------
# Report assembly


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


# ----------------------------------------------------------------------------------------------
# Simulations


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
    """osmc.plot from the installed wheel, else from the source tree (crates/osmc-py/python/osmc/plot.py)."""
    try:
        import osmc.plot as mod

        return mod
    except ImportError:
        import importlib.util

        src = ROOT / "crates" / "osmc-py" / "python" / "osmc" / "plot.py"
        spec = importlib.util.spec_from_file_location("osmc_plot_src", src)
        if spec is None or spec.loader is None or not src.is_file():
            raise
        mod = importlib.util.module_from_spec(spec)
        sys.modules["osmc_plot_src"] = mod
        spec.loader.exec_module(mod)
        return mod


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
    from concurrent.futures import ThreadPoolExecutor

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


def joint_motion_per_phase(run: Run, kind: str) -> list[tuple[float, float]]:
    """(peak coupling, joint-space distance between phase start and end) for each phase of a kind."""
    out = []
    if run.log is None:
        return out
    t, q = run.log.t, run.log["q"]
    key = "peak_task_deviation" if kind == "self_only" else "peak_self_deviation"
    for p in phases(run, kind):
        i0 = int(np.searchsorted(t, p["start"]))
        i1 = min(int(np.searchsorted(t, p["end"])) - 1, len(t) - 1)
        if i1 > i0:
            out.append((float(p[key]), float(np.linalg.norm(q[i1] - q[i0]))))
    return out


def coupling_per_rad(run: Run, kind: str) -> float | None:
    pairs = [(c, d) for c, d in joint_motion_per_phase(run, kind) if d > 1e-6]
    return max(c / d for c, d in pairs) if pairs else None


def shade_phases(ax, run: Run) -> None:
    colours = {"self_only": "tab:green", "task_only": "tab:blue", "both": "tab:purple"}
    for p in run.metrics.get("phases", []):
        c = colours.get(p.get("kind"))
        if c:
            ax.axvspan(p["start"], p["end"], color=c, alpha=0.06, lw=0)


# ----------------------------------------------------------------------------------------------
# Training section


def read_log_csv(path: Path) -> list[dict[str, float]]:
    with path.open() as f:
        return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]


def section_training(rep: Report, models_dir: Path) -> float | None:
    s = rep.add(Section(
        "Training: the five models of thesis Table 6.1 (sec. 6.1, Fig. 6.3–6.6)",
        "Read from the shipped models (`models/<name>/`: `config.toml`, `log.csv`, `evaluation.json` and the "
        "trainer's figures, copied here). Final loss = training loss (eq. 5.10) at the last logged step; "
        "angles = |angle(v_i, n_j) − 90°| *in the model's metric A* (cos = vᵀAn / √(vᵀAv · nᵀAn), the angle that "
        "sets the dynamic coupling J M⁻¹ Nᵀ), beside it the thesis's normalisation vᵀAn / (|Av|·|n|) (equal for A = I), "
        "on 10⁴ fresh samples of the model's domain (its joint box, σ_min threshold and task region; `evaluation.json`, "
        "set `training`). A model whose N has a vanishing row in its domain is reported as degenerate.",
    ))
    total_wall = 0.0
    have_wall = False
    for name, num, desc in MODELS:
        d = models_dir / name
        if not (d / "model.safetensors").is_file():
            s.missing(f"model {num} ({desc})", "trained (Table 6.1)", f"{d.relative_to(ROOT) if d.is_relative_to(ROOT) else d}/model.safetensors is missing (not trained yet?)")
            continue
        loss_txt, holds = "—", "—"
        if (d / "log.csv").is_file():
            rows = read_log_csv(d / "log.csv")
            last = rows[-1]
            tl, vl = last.get("train_loss"), last.get("val_loss")
            steps = int(last.get("step", 0))
            if "elapsed_s" in last:
                total_wall += last["elapsed_s"]
                have_wall = True
            loss_txt = f"{fmt(tl)} train / {fmt(vl)} validation after {steps} steps ({int(last.get('epoch', 0))} epochs)"
            if num == "1":
                fresh = None
                if (d / "evaluation.json").is_file():
                    fresh = json.loads((d / "evaluation.json").read_text()).get("sets", {}).get("training", {}).get("loss")
                if fresh is not None:
                    loss_txt += f"; eq. 5.10 on 10⁴ fresh samples: {fmt(fresh)}"
                judged = fresh if fresh is not None else tl
                ok = judged is not None and judged <= THESIS_M1_LOSS
                holds = "yes" if ok else f"no: {judged / THESIS_M1_LOSS:.1f}× the thesis's loss on fresh samples"
                if not ok:
                    holds += " — on the whole joint square no coordinate exists (closed level sets around q = 0); the least-squares loss is bounded by the cuts the network must make (trainer/README.md)"
                s.row(f"model {num} final loss ({desc})", "5.4·10⁻³ after 5000 steps / 100 epochs", loss_txt, holds)
            else:
                s.row(f"model {num} final loss ({desc})", "trained, loss not given", loss_txt, "n/a (no thesis value)")
        else:
            s.missing(f"model {num} final loss", "—", "log.csv missing")
        ev_path = d / "evaluation.json"
        if ev_path.is_file():
            ev = json.loads(ev_path.read_text())
            st = ev.get("sets", {}).get("training", {})
            tv = st.get("task_vs_self_motion", {})
            med, p95 = tv.get("median_abs_dev_deg"), tv.get("p95_abs_dev_deg")
            ours = f"in the metric: median {fmt(med)}°, 95th percentile {fmt(p95)}°, within 1°: {fmt(100 * tv.get('fraction_within_1deg', float('nan')))} %"
            th = st.get("task_vs_self_motion_thesis")
            if th:
                ours += f"; thesis normalisation: median {fmt(th.get('median_abs_dev_deg'))}°, 95th {fmt(th.get('p95_abs_dev_deg'))}°"
            ss = st.get("self_motion_vs_self_motion")
            if ss:
                ours += f"; ξ_i vs ξ_j (metric): median {fmt(ss.get('median_abs_dev_deg'))}°"
            if ev.get("degenerate"):
                ours += "; DEGENERATE (a row of N vanishes in the domain)"
            allset = ev.get("sets", {}).get("all", {}).get("task_vs_self_motion", {})
            if allset:
                ours += f"; all samples incl. near-singular: median {fmt(allset.get('median_abs_dev_deg'))}°"
            ok = med is not None and med <= ANGLE_GOAL_DEG and not ev.get("degenerate")
            s.row(f"model {num} angle J vs N", "histogram peaked at 90° (Fig. 6.3); goal median ≤ 1°", ours,
                  "yes" if ok else f"no: median {fmt(med)}° > 1° — the network does not fit orthogonality to within 1° (loss {fmt(st.get('loss'))})")
        else:
            s.missing(f"model {num} angles", "peak at 90° (Fig. 6.3)", "evaluation.json missing")
        for png, cap in [("loss.png", "loss curves"), ("angles.png", "angle histogram (cf. Fig. 6.3)"),
                         ("isolines.png", "isolines of f and φ over the joint square, angle as background (cf. Fig. 6.4)"),
                         ("selfmotion.png", "points on a few self-motion manifolds coloured by ξ₁ (the trainer's evaluation figure; the thesis's Fig. 6.5 and Fig. 6.6 are drawn in \"Thesis figures of chapters 5 and 6\" below)")]:
            if (d / png).is_file():
                dst = f"{name}_{png}"
                shutil.copyfile(d / png, rep.fig_dir / dst)
                s.figures.append((dst, f"Model {num} ({desc}): {cap}"))
    if not any(f[0].endswith("isolines.png") for f in s.figures):
        s.missing("2-DoF isolines (Fig. 6.4)", "isolines of f and φ cross orthogonally", "models/m1_2dof_x_identity/isolines.png missing")
    return total_wall if have_wall else None


# ----------------------------------------------------------------------------------------------
# Simulation sections


def not_run(s: Section, runs: dict[str, Run], names: list[str], quantity: str, thesis: str) -> bool:
    bad = [n for n in names if n not in runs or not runs[n].ok]
    if bad:
        why = "; ".join(f"{n}: {runs[n].why if n in runs else 'scenario file missing'}" for n in bad)
        s.missing(quantity, thesis, why)
        return True
    return False


def section_kinematic(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "Kinematic decoupling, 4-DoF (sec. 6.2, Fig. 6.8)",
        "Scenario `a_kinematic_4dof` (first-order loop q̇ = Jᵀ K_x(x_d − f) + Nᵀ K_ξ(ξ_d − φ), eq. 6.2, model 4) "
        f"and the comparison `{NAIVE_4DOF}`, generated by this script from the same file with the naive "
        "ξ = (q₃, q₄) (sec. 7.4) in place of the learned coordinates: same gains, same schedule. The learned ξ "
        "and joint angles have different scales, so the coupling is also given per radian of joint motion "
        "(peak ‖x − x_d‖ divided by ‖q(end) − q(start)‖ of the phase).",
    ))
    a, b = "a_kinematic_4dof", NAIVE_4DOF
    if not not_run(s, runs, [a], "peak task deviation during ξ jumps", "small disturbances only (Fig. 6.8)"):
        ra = runs[a]
        pa, ka = peak(ra, "self_only", "peak_task_deviation"), coupling_per_rad(ra, "self_only")
        dq = [d for _, d in joint_motion_per_phase(ra, "self_only")]
        ours = f"OSMC {fmt(pa)} m ({fmt(ka)} m/rad; joint motion per jump up to {fmt(max(dq) if dq else None)} rad)"
        holds = "—"
        if b in runs and runs[b].ok:
            pb, kb = peak(runs[b], "self_only", "peak_task_deviation"), coupling_per_rad(runs[b], "self_only")
            ours += f" vs naive {fmt(pb)} m ({fmt(kb)} m/rad)"
            if ka is not None and kb:
                ratio = ka / kb
                holds = (f"yes: {1 / ratio:.1f}× less coupling per rad than naive" if ratio <= DECOUPLING_RATIO
                         else f"no: OSMC couples {ratio:.2f}× as much per rad as the naive ξ")
        else:
            ours += f"; naive comparison not available: {runs[b].why if b in runs else 'not run'}"
        s.row("peak ‖x − x_d‖ during ξ-only jumps", "small disturbances in x; naive ξ not decoupled", ours, holds)
        pself = peak(ra, "task_only", "peak_self_deviation")
        s.row("peak ‖ξ − ξ_d‖ during x-only jumps", "task jumps disturb ξ (\"in contrast to the task coordinates, the OSMCs show good decoupling\")",
              f"{fmt(pself)}", "n/a (qualitative)")
        settle = [p["settling_time"] for p in phases(ra, "self_only") if p.get("settling_time") is not None]
        s.row("settling of ξ jumps", "settles within the 5 s phase", f"{len(settle)}/{len(phases(ra, 'self_only'))} ξ jumps settle, max {fmt(max(settle) if settle else None)} s",
              "yes" if settle and len(settle) == len(phases(ra, "self_only")) else "partly")
        guarded("Fig. 6.8 figure", s, lambda: fig_kinematic(rep, s, runs, a, b))


def fig_kinematic(rep: Report, s: Section, runs: dict[str, Run], a: str, b: str) -> None:
    p = plt()
    fig, ax = p.subplots(4, 1, figsize=(10, 11.5), sharex=True)
    la = runs[a].log
    ax[0].plot(la.t, la["x"][:, 0], label="x (OSMC)")
    ax[0].plot(la.t, la["x"][:, 1], label="y (OSMC)")
    ax[0].plot(la.t, la["x_set"][:, 0], "k--", lw=0.8, label="set points")
    ax[0].plot(la.t, la["x_set"][:, 1], "k--", lw=0.8)
    ax[0].set_ylabel("task position (m)")
    for k in range(la["xi"].shape[1]):
        ax[1].plot(la.t, la["xi"][:, k], label=f"ξ{k + 1}")
        ax[1].plot(la.t, la["xi_set"][:, k], "k--", lw=0.8)
    ax[1].set_ylabel("ξ (model 4, 1)")
    for k in range(la["q"].shape[1]):
        ax[2].plot(la.t, la["q"][:, k], label=f"q{k + 1}")
    ax[2].set_ylabel("joint angles (rad)")
    dev = np.linalg.norm(la["x"] - la["x_set"], axis=1)
    ax[3].semilogy(la.t, np.maximum(dev, 1e-9), label="OSMC (model 4)")
    if b in runs and runs[b].ok and runs[b].log is not None:
        lb = runs[b].log
        ax[3].semilogy(lb.t, np.maximum(np.linalg.norm(lb["x"] - lb["x_set"], axis=1), 1e-9), label="naive ξ = (q₃, q₄)", alpha=0.8)
    ax[3].set_ylabel("‖x − x_set‖ (m)")
    ax[3].set_xlabel("time (s)")
    for x in ax:
        shade_phases(x, runs[a])
        x.legend(loc="upper right", fontsize=8)
    ax[0].set_title("Kinematic loop, 4-DoF, task xy (cf. Fig. 6.8); green: ξ-only phases, blue: x-only")
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "kinematic_4dof.png")
    p.close(fig)
    s.figures.append(("kinematic_4dof.png", "Fig. 6.8: kinematic decoupling — task coordinates, ξ, joint angles (the ξ jumps reconfigure the arm by 0.5–0.9 rad), and the task deviation of OSMC vs the naive augmentation on the same schedule"))


ZETAS = [("b_interleaved_3dof_zeta03", 0.3), ("b_interleaved_3dof_zeta07", 0.7), ("b_interleaved_3dof_zeta10", 1.0)]


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(a * a, axis=1)))) if a.size else float("nan")


def section_dynamic(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "Dynamic decoupling, 3-DoF, ζ = 0.3 / 0.7 / 1.0 (sec. 6.3, Fig. 6.10, 6.11)",
        "Scenarios `b_interleaved_3dof_zeta03/07/10`: augmented impedance controller (eq. 6.4) with model 5 "
        "(metric M⁻¹), interleaved jumps in x and ξ₁. Coupling = peak ‖x − x_set‖ in ξ-only phases and peak "
        "‖ξ − ξ_set‖ in x-only phases (simulator metrics).",
    ))
    ok = [(n, z) for n, z in ZETAS if n in runs and runs[n].ok]
    for n, z in ZETAS:
        if n not in runs or not runs[n].ok:
            s.missing(f"ζ = {z}", "—", runs[n].why if n in runs else "scenario file missing")
    if not ok:
        return
    pt = {z: peak(runs[n], "self_only", "peak_task_deviation") for n, z in ok}
    ps = {z: peak(runs[n], "task_only", "peak_self_deviation") for n, z in ok}
    ours = ", ".join(f"ζ={z}: {fmt(pt[z])} m" for _, z in ok)
    trend = None
    if all(z in pt and pt[z] is not None for z in (0.3, 0.7, 1.0)):
        trend = pt[0.3] >= pt[0.7] >= pt[1.0]
    s.row("peak ‖x − x_set‖ during ξ₁ jumps", "grows as ζ falls: larger at ζ = 0.3, smaller at ζ = 1.0 (Fig. 6.11)", ours,
          "—" if trend is None else ("yes" if trend else "no: not monotone in ζ"))
    ours = ", ".join(f"ζ={z}: {fmt(ps[z])}" for _, z in ok)
    trend = None
    if all(z in ps and ps[z] is not None for z in (0.3, 0.7, 1.0)):
        trend = ps[0.3] >= ps[0.7] >= ps[1.0]
    s.row("peak ‖ξ − ξ_set‖ during x jumps", "same trend", ours, "—" if trend is None else ("yes" if trend else "no: not monotone in ζ"))
    # Disturbing accelerations (eq. 6.5) of the zeta = 0.7 run and all three.
    tab = ["| run | RMS ‖ẍ_curv‖ = ‖J̇q̇‖ | peak | RMS ‖ẍ_CC‖ | peak | RMS ‖ẍ_err‖ | peak |", "|---|---|---|---|---|---|---|"]
    verdicts = []
    for n, z in ok:
        lg = runs[n].log
        if lg is None:
            continue
        c, cc, e = lg["xdd_curv"], lg["xdd_cc"], lg["xdd_err"]
        pk = lambda a: float(np.max(np.linalg.norm(a, axis=1))) if a.size else float("nan")  # noqa: E731
        tab.append(f"| ζ = {z} | {fmt(rms(c))} | {fmt(pk(c))} | {fmt(rms(cc))} | {fmt(pk(cc))} | {fmt(rms(e))} | {fmt(pk(e))} |")
        verdicts.append((z, rms(c), rms(cc), rms(e)))
    s.tables.append("Disturbing task accelerations (eq. 6.5), m/s², over the whole run:\n\n" + "\n".join(tab))
    rc = __import__("report_control")
    for z, c, cc, e in verdicts:
        if z == 0.7:
            per_phase = rc.dominance_summary(rc.phase_terms(runs["b_interleaved_3dof_zeta07"]))
            s.row("ẍ_curv vs ẍ_CC vs ẍ_err (ζ = 0.7): RMS over the run, and per phase", "J̇q̇ dominates; the training error ẍ_err is small (Fig. 6.10)",
                  f"RMS: curv {fmt(c)}, CC {fmt(cc)}, err {fmt(e)} m/s²; peaks per phase: {per_phase}",
                  "per phase, see \"Coupling terms per phase\" below: ẍ_err peaks at each ξ jump (η largest, q̇ = 0), the velocity terms later")
    guarded("Fig. 6.11 figure", s, lambda: fig_dynamic(rep, s, runs, ok))


def fig_dynamic(rep: Report, s: Section, runs: dict[str, Run], ok: list[tuple[str, float]]) -> None:
    ok = [(n, z) for n, z in ok if runs[n].log is not None]
    if not ok:
        raise ValueError("no readable logs of the b_* runs")
    p = plt()
    fig, ax = p.subplots(1, 1, figsize=(7, 6))
    for n, z in ok:
        lg = runs[n].log
        ax.plot(lg["x"][:, 0], lg["xi"][:, 0], label=f"ζ = {z}")
    lg = runs[ok[0][0]].log
    ax.plot(lg["x_set"][:, 0], lg["xi_set"][:, 0], "ko", ms=5, label="set points")
    ax.set_xlabel("task coordinate x (m)")
    ax.set_ylabel("self-motion coordinate ξ₁ (1)")
    ax.set_title("Interleaved jumps in x and ξ₁ in the xξ₁-plane (cf. Fig. 6.11)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "dynamic_x_xi1.png")
    p.close(fig)
    s.figures.append(("dynamic_x_xi1.png", "Trajectories in the xξ₁-plane for ζ = 0.3, 0.7, 1.0 (Fig. 6.11): straight segments mean decoupled"))
    n07 = next((n for n, z in ok if z == 0.7), ok[0][0])
    fig_panels(rep, s, runs[n07], "dynamic_zeta07_panels.png", "ζ = 0.7, feedback only (cf. Fig. 6.10)")


def fig_panels(rep: Report, s: Section, run: Run, fname: str, caption: str) -> None:
    if run.log is None:
        raise ValueError(f"no readable log of {run.name}")
    fig = plot_module().plot_panels(run.log, rep.fig_dir / fname, title=f"{run.name}: {caption}")
    plt().close(fig) if fig is not None else None
    s.figures.append((fname, f"{run.name}: {caption} — task coordinate, ξ, disturbing accelerations (eq. 6.5), joint angles"))


def section_long(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "Long 3-DoF run with all coordinates (sec. 6.3, Fig. 6.13)",
        "`c_long_3dof`: augmented impedance, ζ = 0.7, model 5, jumps in ξ₁, ξ₂ and x. The thesis: \"the major "
        "contribution to the disturbances without the feed-forward controller is the acceleration corresponding "
        "to the self-motion manifold curvature\" (sec. 6.3.1).",
    ))
    n = "c_long_3dof"
    if not_run(s, runs, [n], "disturbing accelerations", "J̇q̇ dominates"):
        return
    lg = runs[n].log
    if lg is not None:
        c, cc, e = rms(lg["xdd_curv"]), rms(lg["xdd_cc"]), rms(lg["xdd_err"])
        rc = __import__("report_control")
        per_phase = rc.dominance_summary(rc.phase_terms(runs[n]))
        s.row("RMS ‖ẍ_curv‖ / ‖ẍ_CC‖ / ‖ẍ_err‖ (m/s²), and the largest peak per phase", "curvature term J̇q̇ is the major contribution",
              f"{fmt(c)} / {fmt(cc)} / {fmt(e)}; {per_phase}",
              ("yes over the run" if c >= max(cc, e) else ("no over the run: " + ("ẍ_CC" if cc > e else "ẍ_err") + " is larger"))
              + "; per phase see \"Coupling terms per phase\" below")
    for kind, key, what in [("self_only", "peak_task_deviation", "peak ‖x − x_set‖ in ξ jumps (m)"), ("task_only", "peak_self_deviation", "peak ‖ξ − ξ_set‖ in x jumps")]:
        v = peak(runs[n], kind, key)
        s.row(what, "small, delayed disturbance after jumps through high curvature (t_AB)", fmt(v), "n/a (qualitative)")
    guarded("Fig. 6.13 figure", s, lambda: fig_panels(rep, s, runs[n], "long_3dof_panels.png", "feedback only, all coordinates (cf. Fig. 6.13)"))


def section_feedforward(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "Feed-forward + prefilter (sec. 6.3.1, Fig. 6.16, 6.17)",
        "`d_feedforward_interleaved_3dof` (schedule of (b), ζ = 0.7) and `d_feedforward_long_3dof` (schedule of (c)) "
        "with the feed-forward controller (6.12) on a prefiltered trajectory (ω₀ = 2π, ζ_p = 0.7), against the "
        "feedback-only runs `b_interleaved_3dof_zeta07` and `c_long_3dof`. Reduction factor = peak coupling "
        "feedback-only / peak coupling with feed-forward.",
    ))
    for ff, fb, fig in [("d_feedforward_interleaved_3dof", "b_interleaved_3dof_zeta07", "Fig. 6.16"), ("d_feedforward_long_3dof", "c_long_3dof", "Fig. 6.17")]:
        if not_run(s, runs, [ff, fb], f"{fig}: peak cross-coupling reduction", "almost perfect decoupling"):
            continue
        for kind, key, what in [("self_only", "peak_task_deviation", "‖x − x_set‖ in ξ jumps"), ("task_only", "peak_self_deviation", "‖ξ − ξ_set‖ in x jumps")]:
            a, b = peak(runs[fb], kind, key), peak(runs[ff], kind, key)
            if a is None or b is None:
                s.missing(f"{fig}: {what}", "—", f"no {kind} phases in the schedule")
                continue
            factor = a / b if b > 0 else float("inf")
            s.row(f"{fig}: peak {what}", "\"almost perfect decoupling\"", f"feedback {fmt(a)} → feed-forward {fmt(b)}: reduced {fmt(factor)}×",
                  "yes" if factor >= 1 / DECOUPLING_RATIO else ("partly: reduced, but less than 2×" if factor > 1 else "no: not reduced"))
        guarded(f"{fig} figure", s, lambda ff=ff, fb=fb, fig=fig: fig_ff(rep, s, runs, ff, fb, fig))


def fig_ff(rep: Report, s: Section, runs: dict[str, Run], ff: str, fb: str, figname: str) -> None:
    p = plt()
    fig, ax = p.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for n, lab in [(fb, "feedback only"), (ff, "feed-forward + prefilter")]:
        lg = runs[n].log
        ax[0].plot(lg.t, lg["x"][:, 0] - lg["x_set"][:, 0], label=lab)
        ax[1].plot(lg.t, lg["xi"][:, 0] - lg["xi_set"][:, 0], label=lab)
    ax[0].set_ylabel("x − x_set (m)")
    ax[1].set_ylabel("ξ₁ − ξ₁,set (1)")
    ax[1].set_xlabel("time (s)")
    for x in ax:
        shade_phases(x, runs[fb])
        x.legend(fontsize=8)
    ax[0].set_title(f"Cross-coupling with and without feed-forward (cf. {figname}); green: ξ-only phases, blue: x-only")
    fig.tight_layout()
    fname = f"feedforward_{ff}.png"
    fig.savefig(rep.fig_dir / fname)
    p.close(fig)
    s.figures.append((fname, f"{figname}: tracking errors of the feedback-only run `{fb}` and the feed-forward run `{ff}` (errors during a jump are the commanded transient; errors in the other coordinate are coupling)"))
    if ff == "d_feedforward_long_3dof":
        fig_panels(rep, s, runs[ff], "feedforward_long_panels.png", "feed-forward + prefilter, all coordinates (cf. Fig. 6.17)")


def section_baselines(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "OSMC against the null-space projection baseline and the naive augmentation (ch. 7)",
        "The schedule of (b), ζ = 0.7: OSMC (`b_interleaved_3dof_zeta07`, model 5), the null-space projection "
        "τ = Jᵀf + (I − JᵀJ^{M#ᵀ})τ₀ + g with a joint impedance τ₀ on ξ = (q₂, q₃) (`e_nullspace_interleaved_3dof`, "
        "eq. 3.33/7.1), and the naive augmentation ξ = (q₂, q₃) without projection (`e_naive_joint_subset_3dof`). "
        "ξ has different units in the three (learned vs rad), so task coupling is also given per radian of joint motion.",
    ))
    names = [("b_interleaved_3dof_zeta07", "OSMC"), ("e_nullspace_interleaved_3dof", "null-space projection"), ("e_naive_joint_subset_3dof", "naive ξ = q_k")]
    tab = ["| controller | peak ‖x − x_set‖ in ξ jumps (m) | per rad of joint motion (m/rad) | peak ‖ξ − ξ_set‖ in x jumps | ξ settling (max, s) |", "|---|---|---|---|---|"]
    vals = {}
    for n, lab in names:
        if n not in runs or not runs[n].ok:
            s.missing(lab, "—", runs[n].why if n in runs else "scenario file missing")
            continue
        r = runs[n]
        st = [p["settling_time"] for p in phases(r, "self_only")]
        stxt = "never (within phase)" if any(x is None for x in st) else fmt(max(st) if st else None)
        vals[lab] = (peak(r, "self_only", "peak_task_deviation"), coupling_per_rad(r, "self_only"))
        tab.append(f"| {lab} | {fmt(vals[lab][0])} | {fmt(vals[lab][1])} | {fmt(peak(r, 'task_only', 'peak_self_deviation'))} | {stxt} |")
    s.tables.append("\n".join(tab))
    if "OSMC" in vals and "naive ξ = q_k" in vals and vals["OSMC"][1] and vals["naive ξ = q_k"][1]:
        r = vals["OSMC"][1] / vals["naive ξ = q_k"][1]
        s.row("task coupling of ξ jumps, OSMC vs naive (per rad)", "naive joint-subset coordinates \"do not provide dynamical decoupling\" (sec. 7.4)",
              f"OSMC/naive = {r:.2f}", "yes" if r <= DECOUPLING_RATIO else f"no: OSMC couples {r:.2f}× as much as naive")
    if "OSMC" in vals and "null-space projection" in vals and vals["OSMC"][1] and vals["null-space projection"][1]:
        r = vals["OSMC"][1] / vals["null-space projection"][1]
        s.row("task coupling of ξ jumps, OSMC vs null-space projection (per rad), schedule of (b)", "the two \"work equally well\" (ch. 7); goal: OSMC at most 2× the projector",
              f"OSMC/null-space = {r:.2f} (the projector commanded to the configuration OSMC reaches)",
              ("yes: within 2×" if r <= 2 else f"no: OSMC couples {r:.1f}× more")
              + "; across model 5's domain see \"OSMC against the null-space projector across model 5's domain\"")
    guarded("baseline figure", s, lambda: fig_baselines(rep, s, runs, names))


def section_domain_decoupling(rep: Report, models_dir: Path, fast: bool) -> None:
    """OSMC against the projector on random starts and schedules across model 5's domain
    (scripts/decoupling.py: both controllers make the same reconfigurations)."""
    s = rep.add(Section(
        "OSMC against the null-space projector across model 5's domain",
        "`scripts/decoupling.py`: random start configurations drawn from model 5's domain (the middle half of its joint "
        "box and of its task band), each with an interleaved schedule like (b) — Δx = ±0.1, a random ξ jump of norm 0.4, "
        "x back, ξ back — run under OSMC (augmented impedance, no projector) and under the dynamically consistent "
        "null-space projector (eq. 3.33) commanded to the *same joint configurations* the OSMC run reached, same gains "
        "(K_x = 50, K = 5), ζ = 0.7. Measure: peak task deviation per radian of joint reconfiguration in the ξ-only phases. "
        "The headline is speed-matched (K_ξ of the OSMC run scaled so that both reach the same peak joint speed); a control run "
        "repeats it with the fit error removed from the torque (τ − Jᵀ Λ J M⁻¹ Nᵀη), i.e. with exactly orthogonal coordinates.",
    ))
    model = models_dir / "m5_3dof_x_inverse_mass" / "model.safetensors"
    if not model.is_file():
        s.missing("OSMC vs projector across the domain", "comparable", f"{model} missing")
        return
    trials = 2 if fast else 12
    with tempfile.TemporaryDirectory() as tmp:
        js = Path(tmp) / "decoupling.json"
        cmd = [sys.executable, str(ROOT / "scripts" / "decoupling.py"), str(model), "--trials", str(trials), "--seed", "7", "--json", str(js)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0 or not js.is_file():
            s.missing("OSMC vs projector across the domain", "comparable", f"scripts/decoupling.py failed: {p.stderr.strip()[-300:]}")
            return
        res = json.loads(js.read_text())
    ratios = [t["ratio"] for t in res["trials"]]
    exact = [t["exact_ratio"] for t in res["trials"] if t.get("exact_ratio") is not None]
    tab = ["| trial | q₀ | Δx | Δξ | OSMC (m/rad) | projector (m/rad) | ratio | ratio, exact orthogonality | ratio at equal K_ξ |",
           "|---|---|---|---|---|---|---|---|---|"]
    for i, t in enumerate(res["trials"], 1):
        ex = "—" if t.get("exact_ratio") is None else f"{t['exact_ratio']:.2f}"
        tab.append(f"| {i} | {[round(v, 2) for v in t['q0']]} | {t['dx']:+.2f} | {[round(v, 2) for v in t['dxi']]} | {fmt(t['osmc_per_rad'])} | "
                   f"{fmt(t['nullspace_per_rad'])} | {t['ratio']:.2f} | {ex} | {t['equal_gain_ratio']:.2f} |")
    s.tables.append("\n".join(tab))
    worst = max(ratios)
    within = sum(r <= 2.0 for r in ratios)
    s.row("task coupling of ξ jumps per rad, OSMC / null-space projector, across the domain (speed-matched)",
          "the two \"work equally well\" (ch. 7); goal: OSMC at most 2× the projector",
          f"{len(ratios)} trials: median {float(np.median(ratios)):.2f}, worst {worst:.2f}, {within}/{len(ratios)} within 2×",
          "yes" if worst <= 2.0 else f"no: worst trial {worst:.2f}×")
    eq = [t["equal_gain_ratio"] for t in res["trials"]]
    s.row("the same at equal nominal stiffness (K_ξ = K₀ = 5)", "(same gains)",
          f"median {float(np.median(eq)):.2f}, worst {max(eq):.2f}: the OSMC run moves faster (its damping is designed on Λ_a, the "
          "projector's on diag M), and the coupling per rad grows with the speed", "—")
    if exact:
        ex_within = sum(r <= 2.0 for r in exact)
        s.row("control run: the speed-matched OSMC schedule with exact orthogonality (the fit error J M⁻¹ Nᵀη projected out)",
              "what is left when the coordinates are perfect",
              f"median {float(np.median(exact)):.2f}, worst {max(exact):.2f}, {ex_within}/{len(exact)} within 2×",
              (f"learned/exact {float(np.median(ratios)) / float(np.median(exact)):.2f} in median: the learned coordinates couple "
               "about as much as exact ones; the rest is the path (J̇q̇ − J M⁻¹ C q̇ along the joint motion the ξ controller makes, "
               "quadratic in q̇ and direction-dependent), which neither controller compensates")
              if float(np.median(ratios)) <= 1.25 * float(np.median(exact)) else
              f"learned/exact {float(np.median(ratios)) / float(np.median(exact)):.2f} in median: the fit error still adds to the coupling")


def fig_baselines(rep: Report, s: Section, runs: dict[str, Run], names: list[tuple[str, str]]) -> None:
    p = plt()
    fig, ax = p.subplots(1, 1, figsize=(10, 4))
    first = None
    for n, lab in names:
        if n in runs and runs[n].ok and runs[n].log is not None:
            lg = runs[n].log
            first = first or runs[n]
            ax.semilogy(lg.t, np.maximum(np.abs(lg["x"][:, 0] - lg["x_set"][:, 0]), 1e-9), label=lab)
    if first is None:
        return
    shade_phases(ax, first)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|x − x_set| (m)")
    ax.set_title("Task error on the schedule of (b): OSMC vs null-space projection vs naive ξ = q_k")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "baselines.png")
    p.close(fig)
    s.figures.append(("baselines.png", "Task error of the three controllers on the same schedule (green: ξ-only phases, where any task error is coupling)"))


def section_square(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "Square tracing, 10 cycles (sec. 7.1, Fig. 7.2)",
        "`f_square_pseudoinverse` (q̇ = J⁺(ẋ_d + k(x_d − f)), eq. 7.3) and `f_square_augmented_inverse` "
        "(q̇ = J_a⁻¹[ẋ_d + k(x_d − f); 0], eq. 7.4, ξ open loop, model 4). Drift = ‖q(t_{k+1}) − q(t_k)‖ "
        "between the configurations at consecutive cycle starts.",
    ))
    res = {}
    for n, lab, claim in [("f_square_pseudoinverse", "J⁺", "configuration drifts from cycle to cycle"), ("f_square_augmented_inverse", "J_a⁻¹", "returns to the same configuration every cycle")]:
        if not_run(s, runs, [n], f"drift per cycle, {lab}", claim):
            continue
        cyc = runs[n].metrics.get("cycles") or {}
        jd = cyc.get("joint_distance") or []
        if not jd:
            s.missing(f"drift per cycle, {lab}", claim, "no cycle metrics (run shorter than one cycle?)")
            continue
        res[lab] = (n, jd, cyc.get("distance_from_start") or [])
        mean = float(np.mean(jd))
        ours = f"mean {fmt(mean)} rad/cycle (max {fmt(max(jd))}, {len(jd)} cycles; after the last: {fmt((cyc.get('distance_from_start') or [float('nan')])[-1])} rad from the start)"
        if lab == "J⁺":
            holds = "yes" if mean > RETURN_TOL else f"no: drift below {RETURN_TOL} rad"
        else:
            holds = "yes" if max(jd) <= RETURN_TOL else f"no: drift above {RETURN_TOL} rad"
        s.row(f"drift per cycle, {lab}", claim, ours, holds)
    if len(res) == 2:
        a, b = float(np.mean(res["J⁺"][1])), float(np.mean(res["J_a⁻¹"][1]))
        s.row("drift J⁺ / drift J_a⁻¹", "J_a⁻¹ is integrable, J⁺ is not", f"{fmt(a / b) if b > 0 else '∞'}×", "yes" if b == 0 or a / b > 10 else "partly")
    if res:
        guarded("Fig. 7.2 figure", s, lambda: fig_square(rep, s, runs, res))


def fig_square(rep: Report, s: Section, runs: dict[str, Run], res: dict[str, Any]) -> None:
    p = plt()
    fig, ax = p.subplots(1, len(res) + 1, figsize=(5 * (len(res) + 1), 4.6))
    for i, (lab, (n, jd, ds)) in enumerate(res.items()):
        lg = runs[n].log
        a = ax[i]
        # Arm at the start of each cycle (from the joint angles and the link lengths of the log's scene).
        if lg.arm_points:
            period = (runs[n].duration or 1.0) / max(len(jd), 1)  # len(jd) cycles fill the run
            starts = [k * period for k in range(len(jd) + 1)]
            cmap = p.get_cmap("viridis")
            for k, ts in enumerate(starts):
                j = int(np.argmin(np.abs(lg.arm_t - ts)))
                pts = lg.arm_points[j]
                a.plot(pts[:, 0], pts[:, 1], "-o", ms=3, color=cmap(k / max(len(starts) - 1, 1)), lw=1.2)
        tip = lg.arm_points[-1][-1] if lg.arm_points else None
        if lg.arm_points:
            tips = np.array([pp[-1] for pp in lg.arm_points])
            a.plot(tips[:, 0], tips[:, 1], "r-", lw=0.8, label="tip path")
        a.set_aspect("equal")
        a.set_xlabel("x (m)")
        a.set_ylabel("y (m)")
        a.set_title(f"{lab}: arm at each cycle start")
        a.legend(fontsize=8)
        del tip
        ax[-1].semilogy(range(1, len(jd) + 1), np.maximum(jd, 1e-12), "o-", label=lab)
    ax[-1].set_xlabel("cycle")
    ax[-1].set_ylabel("‖q(t_{k+1}) − q(t_k)‖ (rad)")
    ax[-1].set_title("configuration drift per cycle")
    ax[-1].legend()
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "square_tracing.png")
    p.close(fig)
    s.figures.append(("square_tracing.png", "Square tracing (Fig. 7.2): configurations at the start of every cycle (colour: cycle number) and the drift per cycle"))


def section_passive(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section("Integration check: passive pendulum", "`p_passive_3dof`: τ = 0 under gravity; RK4 at 1 ms should conserve the energy."))
    n = "p_passive_3dof"
    if not_run(s, runs, [n], "energy drift", "—"):
        return
    ed = runs[n].metrics.get("energy_drift") or {}
    if not ed:
        s.missing("energy drift", "—", "no energy_drift in the metrics")
        return
    rel = ed.get("max_abs", float("nan")) / max(abs(ed.get("initial", 0.0)), 1e-12)
    s.row("max abs(E − E(0)) over the run", "(RK4 [26], non-stiff)", f"{fmt(ed.get('max_abs'))} J (relative {fmt(rel)})", "yes" if rel < 1e-5 else "partly: above 10⁻⁵ relative")


def section_runs_table(rep: Report, runs: dict[str, Run]) -> tuple[float, float]:
    s = rep.add(Section("All scenario runs", "Every scenario of `scenarios/` (plus the generated naive 4-DoF comparison), full length, as run by this command."))
    tab = ["| scenario | status | simulated (s) | steps | wall (s) | × real time |", "|---|---|---|---|---|---|"]
    sim_t = wall = 0.0
    for n, r in runs.items():
        if r.ok:
            w = float(r.metrics.get("wall_time", r.wall)) or r.wall
            sim_t += r.duration
            wall += w
            tab.append(f"| `{n}` | ok{' (' + r.why + ')' if r.why else ''} | {fmt(r.duration)} | {r.steps} | {w:.2f} | {fmt(r.duration / w if w > 0 else None)} |")
        else:
            tab.append(f"| `{n}` | not available: {r.why} | | | | |")
    s.tables.append("\n".join(tab))
    return sim_t, wall


# ----------------------------------------------------------------------------------------------
# Performance


def read_safetensors(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Minimal safetensors reader (8-byte header length, JSON header, raw little-endian data)."""
    raw = path.read_bytes()
    (hl,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + hl])
    meta = header.pop("__metadata__", {}) or {}
    dt = {"F32": np.float32, "F64": np.float64}
    out = {}
    for k, v in header.items():
        a, b = v["data_offsets"]
        out[k] = np.frombuffer(raw[8 + hl + a:8 + hl + b], dtype=dt[v["dtype"]]).reshape(v["shape"]).astype(np.float64)
    return out, meta


def mlp_layers(path: Path) -> tuple[list[tuple[np.ndarray, np.ndarray]], Any]:
    t, meta = read_safetensors(path)
    layers = []
    i = 0
    while f"layers.{i}.weight" in t:
        layers.append((t[f"layers.{i}.weight"], t[f"layers.{i}.bias"]))
        i += 1
    md = json.loads(meta.get("osmc", meta.get("metadata", "{}"))) if isinstance(meta, dict) and any(k in meta for k in ("osmc", "metadata")) else {}
    norm = md.get("normalisation") if isinstance(md, dict) else None
    return layers, norm


def numpy_phi_n(layers, norm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ and N = ∂φ/∂q of the tanh MLP (eq. 5.5) in NumPy, as the product of layer Jacobians."""
    if norm:
        s = np.asarray(norm["scale"])
        a = (q - np.asarray(norm["offset"])) * s
        jac = np.diag(s)
    else:
        a = q
        jac = np.eye(q.shape[0])
    for w, b in layers[:-1]:
        a = np.tanh(w @ a + b)
        jac = (1.0 - a * a)[:, None] * (w @ jac)
    w, b = layers[-1]
    return w @ a + b, w @ jac


def timeit(fn: Callable[[], Any], min_time: float, max_reps: int = 100000) -> float:
    """Median seconds per call over batches lasting ~min_time/5 each."""
    fn()
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-7)
    reps = max(1, min(max_reps, int(min_time / 5 / one)))
    samples = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        samples.append((time.perf_counter() - t0) / reps)
    return float(np.median(samples))


def us(t: float) -> str:
    return f"{t * 1e6:.3g} µs" if t < 1e-3 else f"{t * 1e3:.3g} ms"


def section_performance(rep: Report, models_dir: Path, fast: bool, sim: tuple[float, float], runs: dict[str, Run], speed_steps: int) -> None:
    s = rep.add(Section(
        "Performance (measured in this run)",
        "Every figure is a ratio against a baseline measured beside it in the same process, on the shared "
        "2-core VM (other jobs running: absolute times vary by ±30 %, ratios less).",
    ))
    budget = 0.05 if fast else 1.0
    tab = ["| what | time | baseline | baseline time | speed-up |", "|---|---|---|---|---|"]

    def phi_n() -> None:
        import osmc

        path = models_dir / "m5_3dof_x_inverse_mass" / "model.safetensors"
        if not path.is_file():
            s.missing("φ + N, 3→512→256→2", "—", f"{path} missing")
            return
        co = osmc.Coordinates.load(str(path))
        layers, norm = mlp_layers(path)
        rng = np.random.default_rng(0)
        q = rng.uniform(-math.pi, math.pi, 3)
        phi_np, n_np = numpy_phi_n(layers, norm, q)
        err = max(float(np.max(np.abs(phi_np - co.phi(q)))), float(np.max(np.abs(n_np - co.jacobian(q)))))
        t_osmc = timeit(lambda: (co.phi(q), co.jacobian(q)), budget)
        t_np = timeit(lambda: numpy_phi_n(layers, norm, q), budget)
        tab.append(f"| φ + N, one q, osmc (Rust via Python) | {us(t_osmc)} | NumPy (layer-Jacobian product) | {us(t_np)} | {t_np / t_osmc:.1f}× |")
        Q = rng.uniform(-math.pi, math.pi, (200 if fast else 2000, 3))
        t_ob = timeit(lambda: (co.phis(Q), co.jacobians(Q)), budget, 50) / len(Q)
        tab.append(f"| φ + N, batched per sample, osmc `phis` + `jacobians` | {us(t_ob)} | the one-q NumPy call | {us(t_np)} | {t_np / t_ob:.1f}× |")
        try:
            import torch
            from torch.func import jacrev, vmap

            torch.set_num_threads(1)
            ws = [(torch.from_numpy(w), torch.from_numpy(b)) for w, b in layers]

            def f(x):
                if norm:
                    x = (x - torch.tensor(norm["offset"], dtype=torch.float64)) * torch.tensor(norm["scale"], dtype=torch.float64)
                for w, b in ws[:-1]:
                    x = torch.tanh(w @ x + b)
                return ws[-1][0] @ x + ws[-1][1]

            qt = torch.from_numpy(q)
            jf = jacrev(f)
            err = max(err, float((jf(qt) - torch.from_numpy(n_np)).abs().max()))
            with torch.no_grad():
                t_tj = timeit(lambda: (f(qt), jf(qt)), budget, 20000)
            tab.append(f"| φ + N, one q, osmc | {us(t_osmc)} | PyTorch `torch.func.jacrev` (1 thread, f64) | {us(t_tj)} | {t_tj / t_osmc:.1f}× |")
            Qt = torch.from_numpy(Q)
            vj = vmap(jacrev(f))
            with torch.no_grad():
                t_tb = timeit(lambda: (vmap(f)(Qt), vj(Qt)), budget, 50) / len(Q)
            tab.append(f"| φ + N, batched per sample, osmc | {us(t_ob)} | PyTorch `vmap(jacrev)` batched | {us(t_tb)} | {t_tb / t_ob:.1f}× |")
        except ImportError as e:
            tab.append(f"| φ + N vs PyTorch | not available: {e} | | | |")
        rep.notes.append(f"φ + N of model 5 agree between osmc, NumPy and PyTorch to {fmt(err)} (max abs).")
        # The controller step in Rust, measured in this run through the simulator: wall time per RK4 step
        # (4 controller evaluations, 4 forward dynamics, logging) of the ζ = 0.7 scenario.
        r = runs.get("b_interleaved_3dof_zeta07")
        if r is not None and r.ok and r.steps:
            w = float(r.metrics.get("wall_time", r.wall))
            per = w / r.steps
            tab.append(f"| one RK4 step of the closed loop (4 × augmented controller + forward dynamics, model 5, logging), Rust | {us(per)} | one NumPy φ + N (a fraction of one controller evaluation) | {us(t_np)} | {t_np / per:.2f}× (4 controller evaluations vs 1 NumPy φ + N) |")

    def mass() -> None:
        import osmc

        urdf = models_dir / "urdf" / "planar3.urdf"
        arm = osmc.PlanarChain.from_urdf(str(urdf)) if urdf.is_file() else osmc.PlanarChain([1 / 3] * 3)
        K = 1000 if fast else 10000
        Q = np.random.default_rng(1).uniform(-math.pi, math.pi, (K, 3))
        t_b = timeit(lambda: arm.mass_matrices(Q), budget, 50) / K
        t_1 = timeit(lambda: arm.mass_matrix(Q[0]), budget)
        try:
            import pinocchio as pin

            if not urdf.is_file():
                raise ImportError(f"{urdf} missing")
            model = pin.buildModelFromUrdf(str(urdf))
            data = model.createData()
            def pin_q(q: np.ndarray) -> np.ndarray:
                """Pinocchio's configuration: continuous joints (nq = 2) take (cos θ, sin θ)."""
                out, k = [], 0
                for j in list(model.joints)[1:]:
                    out += [math.cos(q[k]), math.sin(q[k])] if j.nq == 2 else [q[k]]
                    k += 1
                return np.array(out)

            PQ = [pin_q(qq) for qq in Q[:1000]]
            Mp = pin.crba(model, data, PQ[0])
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            d = float(np.max(np.abs(Mp - arm.mass_matrix(Q[0]))))
            rep.notes.append(f"Mass matrix of planar3.urdf: osmc vs Pinocchio crba differ by {fmt(d)} (max abs) at a random q.")

            def loop():
                for qq in PQ:
                    pin.crba(model, data, qq)

            t_p = timeit(loop, budget, 20) / 1000
            tab.append(f"| mass matrix per sample, osmc `mass_matrices` (batched, {K}) | {us(t_b)} | Pinocchio {pin.__version__} `crba` per call from Python | {us(t_p)} | {t_p / t_b:.1f}× |")
            tab.append(f"| mass matrix, one call, osmc `mass_matrix` | {us(t_1)} | Pinocchio `crba` per call | {us(t_p)} | {t_p / t_1:.2f}× |")
        except ImportError as e:
            tab.append(f"| mass matrix vs Pinocchio | not available: {e} | | | |")

    def training() -> None:
        cfg = ROOT / "trainer" / "configs" / "speed_4dof_xy_hyper.toml"
        if not cfg.is_file():
            s.missing("training steps/s (4-DoF hyper-parameter run)", "2.71 min on a GPU", f"{cfg} missing")
            return
        if speed_steps <= 0:
            s.missing("training steps/s (4-DoF hyper-parameter run)", "2.71 min on a GPU", "skipped (--speed-steps 0)")
            return
        c = tomllib.loads(cfg.read_text())
        total = int(c.get("epochs", 100)) * int(c.get("steps_per_epoch", 50))
        spe = int(c.get("steps_per_epoch", 50))
        epochs = max(1, -(-speed_steps // spe))
        steps = epochs * spe
        out = Path(os.environ.get("TMPDIR", "/tmp")) / f"osmc-report-speed-{os.getpid()}"
        shutil.rmtree(out, ignore_errors=True)
        cmd = [sys.executable, "-m", "osmc_trainer", "train", str(cfg), "--out", str(out), "--no-eval", "--quiet", "--set", f"epochs={epochs}"]
        say(f"training speed: {steps} of the {total} steps of {cfg.name}")
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=900)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            s.missing("training steps/s", "2.71 min on a GPU", f"trainer exit {p.returncode}: {(p.stderr.strip().splitlines() or [''])[-1]}")
            return
        rows = read_log_csv(out / "log.csv") if (out / "log.csv").is_file() else []
        el = rows[-1].get("elapsed_s") if rows else None
        el = el if el else wall
        sps = steps / el
        est = total / sps
        shutil.rmtree(out, ignore_errors=True)
        extra = "" if steps == total else f"; ran {steps} of {total} steps ({epochs} epochs) and extrapolated linearly"
        tab.append(f"| 4-DoF hyper-parameter run (1024/512, {total} steps, 100 samples/epoch), CPU, the trainer's default threads (one per physical core) | {sps:.1f} steps/s → {est:.0f} s for {total} steps{extra} | thesis, GPU | 162.6 s (2.71 min) | {THESIS_SPEED_RUN_S / est:.2f}× |")
        full = ROOT / "trainer" / "results" / "speed_4dof_xy_hyper" / "log.csv"
        fr: list[dict[str, float]] = []
        if full.is_file():
            fr = read_log_csv(full)
            if fr and fr[-1].get("elapsed_s"):
                fe, fs = fr[-1]["elapsed_s"], int(fr[-1].get("step", 0))
                tab.append(f"| the same run in full, recorded by the trainer (`trainer/results/speed_4dof_xy_hyper/log.csv`, not re-run) | {fs} steps in {fe:.0f} s = {fs / fe:.1f} steps/s | thesis, GPU | 162.6 s | {THESIS_SPEED_RUN_S / fe:.2f}× |")
        verdict = "yes: faster" if est < THESIS_SPEED_RUN_S else f"no: {est / THESIS_SPEED_RUN_S:.1f}× slower than the thesis's GPU"
        if full.is_file() and fr and fr[-1].get("elapsed_s") and (fr[-1]["elapsed_s"] < THESIS_SPEED_RUN_S) != (est < THESIS_SPEED_RUN_S):
            verdict = f"partly: {verdict} in this run, but the trainer's recorded full run took {fr[-1]['elapsed_s']:.0f} s (machine load differs)"
        s.row("training time of the 4-DoF hyper-parameter run", "2.71 min on a GPU", f"{est:.0f} s on 1 CPU thread ({sps:.1f} steps/s{extra})", verdict)

    guarded("φ + N timing", s, phi_n)
    guarded("mass matrix timing", s, mass)
    guarded("training speed", s, training)
    sim_t, wall = sim
    if wall > 0:
        tab.append(f"| simulation (all scenarios, RK4 1 ms, logging on) | {sim_t:.0f} s simulated in {wall:.1f} s | real time | {sim_t:.0f} s | {sim_t / wall:.1f}× real time |")
        for n in ("b_interleaved_3dof_zeta07", "a_kinematic_4dof"):
            r = runs.get(n)
            if r is not None and r.ok:
                w = float(r.metrics.get("wall_time", r.wall))
                tab.append(f"| simulation `{n}` | {r.duration:g} s simulated in {w:.1f} s | real time | {r.duration:g} s | {r.duration / w:.1f}× real time |")
        r = runs.get("b_interleaved_3dof_zeta07")
        if r is not None and r.ok:
            w = float(r.metrics.get("wall_time", r.wall))
            s.row("simulation speed, 3-DoF 512/256 model, 1 ms RK4", "(issue goal ≥ 20× real time)", f"{r.duration / w:.1f}× real time", "yes" if r.duration / w >= 20 else "no: below 20×")
    s.tables.append("\n".join(tab))
    base = ROOT / "benches" / "BASELINES.md"
    if base.is_file():
        txt = base.read_text()
        m = re.search(r"(?ms)^## Controllers.*?(?=^## |\Z)", txt)
        if m:
            s.tables.append("Rust criterion figures for the controller step, quoted from `benches/BASELINES.md` (not re-measured here; "
                            "`cargo bench -p osmc-benches --bench control`):\n\n" + "\n".join("> " + ln if ln else ">" for ln in m.group(0).strip().splitlines()[1:]))
        else:
            s.tables.append("`benches/BASELINES.md` has no \"Controllers\" section yet (criterion controller figures not available).")


# ----------------------------------------------------------------------------------------------


def write_report(rep: Report, started: float, cmdline: str, retrain_s: float | None, fast: bool) -> Path:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip() or "unknown"
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    took = time.time() - started
    lines = [
        "# osmc against the thesis: reproduction report",
        "",
        f"Generated by `{cmdline}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit `{commit}`{' (with local changes)' if dirty else ''}, "
        f"in {took / 60:.1f} min on a shared 2-core VM{' — FAST MODE (short runs, tiny timing loops): numbers are not the real ones' if fast else ''}. "
        "Regenerate with `make reproduce` (`bash scripts/reproduce.sh`); it uses the shipped models and runs every shipped scenario at full length.",
        "",
        "Thesis: A. Sachtler, *Orthogonal Manifold Foliations for Impedance Control of Redundant Kinematic Structures* (TUM 2020), chapters 6 and 7. "
        "Every row: the quantity, the thesis's value or claim, ours, and whether it holds (with the reason when it does not). "
        "\"not available\" rows name the missing file or the failed run.",
        "",
    ]
    if retrain_s is not None:
        lines += [f"**Retraining** (`make retrain`, the five models from `trainer/configs/`): the shipped models' logs record "
                  f"{retrain_s / 60:.1f} min of training in total (sum of the last `elapsed_s` of each `log.csv`; evaluation not included).", ""]
    lines += ["## Contents", ""] + [f"- {s.title}" for s in rep.sections] + [""]
    for s in rep.sections:
        lines += [s.markdown("report"), ""]
    if rep.notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in rep.notes] + [""]
    path = rep.out_dir / "REPORT.md"
    path.write_text("\n".join(lines))
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--osmc", default=None, help="the osmc binary (default: $OSMC_BIN, target/release/osmc, PATH)")
    ap.add_argument("--out", default=str(ROOT / "docs"), help="directory for REPORT.md and report/*.png")
    ap.add_argument("--models", default=str(ROOT / "models"))
    ap.add_argument("--scenarios", default=str(ROOT / "scenarios"))
    ap.add_argument("--work", default=None, help="directory for the MCAP logs (default: target/reproduce)")
    ap.add_argument("--fast", action="store_true", help="5 s runs, tiny loops, 20 training steps (for the test)")
    ap.add_argument("--max-duration", type=float, default=None, help="cap every run at this many simulated seconds (the report says which runs were truncated)")
    ap.add_argument("--jobs", type=int, default=2, help="simulations run in parallel (default 2)")
    ap.add_argument("--speed-steps", type=int, default=None, help="training steps of the speed run, rounded up to whole epochs (default 250; fast: 20; 0: skip)")
    args = ap.parse_args(argv)
    started = time.time()
    out = Path(args.out).resolve()
    rep = Report(out)
    for old in [*rep.fig_dir.glob("*.png"), *rep.fig_dir.glob("*.gif")]:
        old.unlink()
    work = Path(args.work) if args.work else ROOT / "target" / ("reproduce-fast" if args.fast else "reproduce")
    work.mkdir(parents=True, exist_ok=True)
    models_dir = Path(args.models).resolve()
    osmc_bin = find_osmc(args.osmc)
    try:
        import osmc  # noqa: F401
    except ImportError as e:
        say(f"the osmc Python package is not importable ({e}): run scripts/setup.sh; writing what is possible")
    say(f"osmc binary: {osmc_bin or 'NOT FOUND'}; models: {models_dir}; scenarios: {args.scenarios}")
    say("training section (shipped models)")
    train_sec_wall: list[float | None] = [None]

    def tr() -> None:
        train_sec_wall[0] = section_training(rep, models_dir)

    tr_safe(rep, tr)
    runs = run_all(osmc_bin, Path(args.scenarios), work, 5.0 if args.fast else None, args.max_duration, args.jobs)
    truncated = [n for n, r in runs.items() if r.ok and r.why.startswith("truncated")]
    if truncated:
        rep.notes.append("Truncated runs (--max-duration): " + ", ".join(f"`{n}` ({runs[n].why})" for n in truncated) + "; their rows cover only the simulated part of the schedule.")
    say("simulation sections and figures")
    for fn in (section_kinematic, section_dynamic, section_long, section_feedforward, section_baselines, section_square, section_passive):
        sec_before = len(rep.sections)
        try:
            fn(rep, runs)
        except Exception as e:  # noqa: BLE001
            sec = rep.sections[-1] if len(rep.sections) > sec_before else rep.add(Section(fn.__name__))
            sec.missing(fn.__name__, "—", f"{type(e).__name__}: {e}")
            say(f"{fn.__name__} failed: {e}")
    say("decoupling across model 5's domain")
    tr_safe(rep, lambda: section_domain_decoupling(rep, models_dir, args.fast))
    tr_safe(rep, lambda: __import__("report_figures").section_thesis_figures(rep, models_dir, args.fast))
    say("spatial arms, integrability, MuJoCo, a sweep")
    tr_safe(rep, lambda: __import__("report_spatial").section_spatial(rep, models_dir, osmc_bin, args.fast))
    say("null-space control on 7-DoF arms (projected OSMC and the practitioners' controllers)")
    tr_safe(rep, lambda: __import__("report_nullspace").section_nullspace(rep, args.fast))
    say("control experiments, the loop, springs, animations")
    tr_safe(rep, lambda: __import__("report_control").section_control(rep, runs, args.fast))
    sim = section_runs_table(rep, runs)
    say("performance section")
    section_performance(rep, models_dir, args.fast, sim, runs, args.speed_steps if args.speed_steps is not None else (20 if args.fast else 250))
    path = write_report(rep, started, "python scripts/reproduce.py" + (" --fast" if args.fast else ""), train_sec_wall[0], args.fast)
    n_png = len(list(rep.fig_dir.glob("*.png")))
    say(f"done in {(time.time() - started) / 60:.1f} min: report at {path} ({n_png} figures in {rep.fig_dir})")
    return 0


def tr_safe(rep: Report, fn: Callable[[], None]) -> None:
    try:
        fn()
    except Exception as e:  # noqa: BLE001
        sec = rep.sections[-1] if rep.sections else rep.add(Section("Training"))
        sec.missing("training section", "—", f"{type(e).__name__}: {e}")
        say(f"training section failed: {e}")


if __name__ == "__main__":
    sys.exit(main())
