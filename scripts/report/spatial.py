"""Report sections for the spatial arms and for sweeps.

* **Which coordinates can exist** (scripts/integrability.py): the twist of span(A Jᵀ) for every
  shipped model's robot, task and metric — zero exactly where exact orthogonal coordinates exist;
* **OSMC against the projector on the Panda** (scripts/panda_decoupling.py): the hold-pose/move-
  elbow schedule, speed-matched, with both damping designs and the exact-orthogonality control run;
* **MuJoCo** (crates/osmc-py/tests/test_spatial_mujoco.py): M and the bias forces against an
  independent engine, and osmc's controller closed around MuJoCo's integrator;
* **a sweep** (`osmc sweep`): experiment (b) from many starts around its own, the coupling
  statistics and the throughput on both cores.

The two scripts it runs (scripts/integrability.py, scripts/panda_decoupling.py) stay command-line
tools beside the package; integrability's survey is imported from scripts/ (the entry point's directory).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .base import ROOT, Section, fmt, guarded

#: The sweep of the report: experiment (b) from starts within ±SWEEP_SPREAD rad of its own.
SWEEP_SCENARIO, SWEEP_SPREAD = "b_interleaved_3dof_zeta07.toml", 0.2



def section_spatial(rep: Any, models_dir: Path, osmc_bin: Path | None, fast: bool) -> None:
    s = rep.add(Section(
        "Spatial arms, which coordinates can exist, and sweeps",
        "Frobenius' theorem decides whether exact orthogonal coordinates exist at all: their level sets must be "
        "integral manifolds of span(A Jᵀ), which must therefore be involutive (scripts/integrability.py). With one task "
        "coordinate (m = 1) it always is; with m ≥ 2 generically not — the thesis's existence argument (sec. 4.2.1, "
        "Observation 3) applies Frobenius to ker J, the self-motion manifolds' tangents, which are always integrable. "
        "Then the Panda: OSMC against the projector on the hold-pose/move-elbow schedule (scripts/panda_decoupling.py), "
        "the MuJoCo cross-check, and a sweep of experiment (b) over starts around its own (`osmc sweep`).",
    ))
    guarded("integrability", s, lambda: part_integrability(s, models_dir, fast))
    guarded("Panda decoupling", s, lambda: part_panda(s, fast))
    guarded("MuJoCo", s, lambda: part_mujoco(s))
    guarded("sweep", s, lambda: part_sweep(rep, s, osmc_bin, fast))


def part_integrability(s: Any, models_dir: Path, fast: bool) -> None:
    import osmc

    from integrability import load_chain, survey

    tab = ["| model | robot, task | metric A | m | twist of span(A Jᵀ): median / p95 / max | exact coordinates | model's \\|angle − 90°\\| over its "
           "domain (median / p95) |",
           "|---|---|---|---|---|---|---|"]
    exist, absent = [], []
    for path in sorted(models_dir.glob("*/model.safetensors")):
        coords = osmc.Coordinates.load(str(path))
        robot = coords.metadata.get("robot") or {}
        chain = load_chain(path.parent / robot["urdf"], robot.get("tip")) if robot.get("kind") == "spatial" else coords.chain()
        dom = coords.metadata.get("domain") or {}
        kw: dict[str, Any] = {"seed": 1, "threshold": float(dom.get("min_sigma", 1e-3))}
        if "q_min" in dom:
            kw["bounds"] = list(zip(dom["q_min"], dom["q_max"]))
        qs = np.asarray(chain.sample_configurations(5 if fast else 40, coords.task, **kw))
        res = survey(chain, coords.task, coords.metric == "inverse_mass", qs)
        ev = path.parent / "evaluation.json"
        angle = "—"
        if ev.is_file():
            st = json.loads(ev.read_text()).get("sets", {}).get("training", {}).get("task_vs_self_motion", {})
            if "median_abs_dev_deg" in st:
                angle = f"{st['median_abs_dev_deg']:.2f}° / {st['p95_abs_dev_deg']:.1f}°"
        m = int(np.asarray(chain.jacobian(qs[0], coords.task)).shape[0])
        (exist if res["involutive"] else absent).append(path.parent.name)
        tab.append(f"| {path.parent.name} | {robot.get('urdf', 'planar').split('/')[-1]}, {coords.task} | "
                   f"{'M⁻¹' if coords.metric == 'inverse_mass' else 'I'} | {m} | {fmt(res['median'])} / {fmt(res['p95'])} / {fmt(res['max'])} | "
                   f"{'exist (involutive)' if res['involutive'] else '**do not exist**'} | {angle} |")
    s.tables.append("\n".join(tab))
    s.row("existence of orthogonal self-motion coordinates (Frobenius on span(A Jᵀ))",
          "\"orthogonal self-motion foliations exist\" (Observation 3)",
          f"exact coordinates exist for {', '.join(exist) or 'none'} (one task coordinate); not for {', '.join(absent) or 'none'} "
          "(the twist is far from 0: no φ has J A Nᵀ = 0 on any open set, and the learned angle has a floor no training removes)",
          "only for m = 1")


def part_panda(s: Any, fast: bool) -> None:
    out: dict[str, dict] = {}
    for design in ("augmented", "independent"):
        with tempfile.TemporaryDirectory() as tmp:
            js = Path(tmp) / "p.json"
            cmd = [sys.executable, str(ROOT / "scripts" / "panda_decoupling.py"), "--trials", "1" if fast else "6",
                   "--damping-design", design, "--json", str(js)] + (["--no-exact"] if fast else [])
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0 or not js.is_file():
                s.missing(f"Panda OSMC vs projector ({design})", "within 2×", f"panda_decoupling.py failed: {p.stderr.strip()[-300:]}")
                return
            out[design] = json.loads(js.read_text())
    tab = ["| trial | q₀ | Δξ | projector (per rad) | OSMC, augmented damping | OSMC, independent damping | exact orthogonality (independent) | peak "
           "J M⁻¹Nᵀη / J̇q̇ / J M⁻¹Cq̇ |",
           "|---|---|---|---|---|---|---|---|"]
    for i, (a, b) in enumerate(zip(out["augmented"]["trials"], out["independent"]["trials"]), 1):
        ex = "—" if b.get("exact_per_rad") is None else f"{fmt(b['exact_per_rad'])} ({b['ratio_exact']:.2f}×)"
        t = b["terms_matched"]
        tab.append(f"| {i} | {[round(v, 2) for v in a['q0']]} | {a['dxi']:+.1f} | {fmt(a['projector_per_rad'])} | "
                   f"{fmt(a['matched_per_rad'])} ({a['ratio_matched']:.1f}×) | {fmt(b['matched_per_rad'])} ({b['ratio_matched']:.1f}×) | {ex} | "
                   f"{fmt(t['xdd_err'])} / {fmt(t['xdd_curv'])} / {fmt(t['xdd_cc'])} |")
    s.tables.append("\n".join(tab))
    a, b = out["augmented"], out["independent"]
    s.row("Panda, pose held while ξ swings the elbow: OSMC / projector per rad, speed-matched",
          "goal: within 2× of the projector",
          f"augmented damping (eq. 4.28): median {a['ratio_matched']:.1f}×, worst {a['worst_ratio_matched']:.1f}×; "
          f"independent damping (eq. 4.20–4.24, the Panda scenario's): median {b['ratio_matched']:.1f}×, worst {b['worst_ratio_matched']:.1f}×",
          "no")
    if "ratio_exact" in b:
        s.row("control run: the same with exact orthogonality (J M⁻¹ Nᵀη projected out: projected OSMC without μ)",
              "what is left when the coordinates are perfect",
              f"median {b['ratio_exact']:.2f}× the projector: with perfect coordinates OSMC would match it; the rest is the "
              "learned N's fit error, which has a floor here because exact coordinates do not exist for the pose task (above)",
              "the cause")


def part_mujoco(s: Any) -> None:
    test = ROOT / "crates" / "osmc-py" / "tests" / "test_spatial_mujoco.py"
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", str(test)], capture_output=True, text=True, cwd=ROOT)
    text = p.stdout
    mm = re.findall(r"([\w-]+\.urdf): \|M - M_mujoco\| <= (\S+), \|C qd \+ g - qfrc_bias\| <= (\S+)", text)
    dq = re.search(r"max \|dq\| = (\S+) rad", text)
    if p.returncode != 0 or not mm or not dq:
        s.missing("MuJoCo cross-check", "—", f"pytest {test.name} failed or printed nothing: {(p.stdout + p.stderr).strip()[-300:]}")
        return
    s.row("M and C q̇ + g against MuJoCo (mj_fullM, qfrc_bias), 20 random states",
          "(an independent physics engine)", "; ".join(f"{f}: max abs ΔM ≤ {m}, max abs Δbias ≤ {b}" for f, m, b in mm), "yes")
    s.row("osmc's controller around MuJoCo's RK4 (g_panda_nullspace_elbow's schedule unfiltered, 1 kHz, 5 s) against osmc-sim",
          "within 1e-3 rad", f"max abs Δq = {dq.group(1)} rad", "yes" if float(dq.group(1)) <= 1e-3 else "no")


def part_sweep(rep: Any, s: Any, osmc_bin: Path | None, fast: bool) -> None:
    if osmc_bin is None:
        s.missing("sweep of experiment (b)", "—", "the osmc binary was not found")
        return
    samples = 4 if fast else 200
    with tempfile.TemporaryDirectory() as tmp:
        table = Path(tmp) / "sweep.csv"
        cmd = [str(osmc_bin), "sweep", str(ROOT / "scenarios" / SWEEP_SCENARIO), "--samples", str(samples),
               "--spread", str(SWEEP_SPREAD), "--out", str(table)] + (["--duration", "6.5"] if fast else [])
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0 or not table.is_file():
            s.missing("sweep of experiment (b)", "—", f"osmc sweep failed: {p.stderr.strip()[-300:]}")
            return
        from osmc import plot

        t = plot.read_sweep(table)
        fig = "sweep_b.png"
        plot.plot_sweep(t, rep.fig_dir / fig, title=f"osmc sweep {SWEEP_SCENARIO} --samples {samples} --spread {SWEEP_SPREAD}")
    c = t["coupling_per_rad"][t["ok"] & np.isfinite(t["coupling_per_rad"])]
    left = int((t["left_domain"] == 1.0).sum())
    thr = re.search(r"([\d.]+) s wall on (\d+) threads: ([\d.]+) runs/s", p.stdout)
    s.row(f"experiment (b) from {samples} starts within ±{SWEEP_SPREAD} rad of its own (`osmc sweep`)",
          "the coupling across the domain, not on one schedule",
          f"task deviation per rad in the ξ-only phases: median {fmt(float(np.median(c)))}, p95 {fmt(float(np.percentile(c, 95)))}, "
          f"max {fmt(float(c.max()))}; {left} runs left the model's domain"
          + (f"; {thr.group(1)} s wall on {thr.group(2)} threads ({thr.group(3)} runs/s)" if thr else ""),
          "—")
    s.figures.append((fig, f"Sweep of {SWEEP_SCENARIO}: the coupling per radian of reconfiguration across {samples} starts (orange: left model 5's domain)"))
