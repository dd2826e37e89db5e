#!/usr/bin/env python3
"""Thesis figures of chapters 5 and 6 that the report draws itself (issue 15).

One section for docs/REPORT.md (called from scripts/reproduce.py's main):

* Fig. 5.4 — the steps-per-epoch study of sec. 5.3, read from the four runs shipped in
  trainer/results/fig54_4dof_xy_spe*/ (trained once; their README.md gives the command and the load);
* Fig. 6.3(b) — model 1's test samples in joint space coloured by |angle − 90°|;
* Fig. 6.5 — model 2: self-motion curves and iso-surfaces of ξ₁;
* Fig. 6.6 — model 3: one self-motion manifold with the isolines of ξ₁ and ξ₂;
* Fig. 6.7 / A.4 — model 4: numerical stiffness of the kinematic loop (eq. 6.3);
* Table 6.2 — model 4: configurations for ξ₀ + (iΔ, jΔ) at the same tip position;
* Fig. 6.12 / A.7 — model 5: the long runs' joint trajectories on the self-motion manifolds.

Every number in a row is measured here; a missing model, log or package becomes a "not available" row.
The helpers (Section, fmt, plt, say, guarded) are those of the module that defines the report object
(scripts/reproduce.py), taken from ``type(rep)``'s module so that this file never imports the
script that imports it.

    python scripts/report_figures.py [--fast] [--out DIR]   # this section alone, into DIR/REPORT_figures.md
"""

from __future__ import annotations

import math
import re
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "trainer" / "results"
SCENARIOS = ROOT / "scenarios"
#: Fig. 5.4's settings: steps per epoch → panel letter. The thesis names (a) = 50 only; the other three are ours.
SPE_SETTINGS = [(50, "a"), (100, "b"), (250, "c"), (500, "d")]
SPE_RUN = "fig54_4dof_xy_spe{}"
#: Stability limit of the classical RK4 method on the negative real axis (|1 + z + z²/2 + z³/6 + z⁴/24| = 1).
RK4_REAL_LIMIT = 2.785
#: Table 6.2: the ξ offset between neighbouring configurations (model 4's ξ are unit-scaled: ≈ 1 rad per unit).
TABLE62_DELTA = 0.5


def _helpers(rep: Any):
    """The module that defines the report's classes (reproduce.py as __main__, or imported)."""
    mod = sys.modules.get(type(rep).__module__)
    if mod is not None and all(hasattr(mod, a) for a in ("Section", "fmt", "plt", "say", "guarded")):
        return mod
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import reproduce as mod  # noqa: PLC0415 - only when called with a foreign report object

    return mod


def _row(s: Any, quantity: str, thesis: str, ours: str, holds: str) -> None:
    """A table row; "|" (absolute values, norms) would split the markdown cell, so it becomes "∣"."""
    s.row(*(c.replace("|", "∣") for c in (quantity, thesis, ours, holds)))


def _missing(s: Any, quantity: str, thesis: str, why: str) -> None:
    s.missing(quantity.replace("|", "∣"), thesis.replace("|", "∣"), why)


def _rel(p: Path) -> str:
    try:
        return str(p.relative_to(ROOT))
    except ValueError:
        return str(p)


def section_thesis_figures(rep: Any, models_dir: Path, fast: bool) -> None:
    """Adds the section "Thesis figures of chapters 5 and 6" to ``rep`` (fast: coarse grids, short runs)."""
    R = _helpers(rep)
    R.say("thesis figures of chapters 5 and 6 (scripts/report_figures.py)")
    s = rep.add(R.Section(
        "Thesis figures of chapters 5 and 6 (geometry, training study)",
        "Figures of the thesis that the sections above do not draw, each recomputed here from the shipped models, "
        "scenarios and training logs (`scripts/report_figures.py`); every row names the figure and states what was "
        "measured for it." + (" FAST MODE: few samples, coarse grids, 2 s runs — the numbers are not the real ones." if fast else ""),
    ))
    models_dir = Path(models_dir)
    parts = [
        ("Fig. 5.4", lambda: fig_5_4(R, rep, s)),
        ("Fig. 6.3(b)", lambda: fig_6_3b(R, rep, s, models_dir, fast)),
        ("Fig. 6.5", lambda: fig_6_5(R, rep, s, models_dir, fast)),
        ("Fig. 6.6", lambda: fig_6_6(R, rep, s, models_dir, fast)),
        ("Fig. 6.7 / A.4", lambda: fig_6_7(R, rep, s, models_dir, fast)),
        ("Table 6.2", lambda: table_6_2(R, rep, s, models_dir, fast)),
        ("Fig. 6.12 / A.7", lambda: fig_6_12(R, rep, s, models_dir, fast)),
    ]
    for name, fn in parts:
        t0 = time.time()
        R.guarded(name, s, fn)
        R.say(f"  {name}: {time.time() - t0:.1f} s")


# ----------------------------------------------------------------------------------------------
# Shared geometry


def _model(s: Any, models_dir: Path, name: str, label: str, thesis: str):
    """osmc.Coordinates of models/<name>, or None after a "not available" row."""
    path = models_dir / name / "model.safetensors"
    if not path.is_file():
        _missing(s, label, thesis, f"{_rel(path)} is missing (not trained yet?)")
        return None
    try:
        import osmc
    except ImportError as e:
        _missing(s, label, thesis, f"the osmc Python package is not importable ({e}): run scripts/setup.sh")
        return None
    return osmc.Coordinates.load(str(path))


def _domain(coords) -> dict[str, Any]:
    d = dict(coords.metadata.get("domain") or {})
    n = coords.dof
    lo = list(d.get("q_min") or [-math.pi])
    hi = list(d.get("q_max") or [math.pi])
    d["q_min"] = lo * n if len(lo) == 1 else lo
    d["q_max"] = hi * n if len(hi) == 1 else hi
    d["min_sigma"] = float(d.get("min_sigma") or 0.0)
    return d


def fk_batch(lengths: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Tip positions (K, 2) of a planar chain with joint angles Q (K, n) (the chain's forward_kinematics, batched)."""
    c = np.cumsum(Q, axis=1)
    return np.stack([(lengths * np.cos(c)).sum(1), (lengths * np.sin(c)).sum(1)], axis=1)


def in_domain(chain, coords, Q: np.ndarray) -> np.ndarray:
    """(K,) mask: Q inside the model's joint box, with σ_min(J) ≥ its threshold and the tip in its task region."""
    d = _domain(coords)
    ok = np.all((Q >= np.asarray(d["q_min"]) - 1e-12) & (Q <= np.asarray(d["q_max"]) + 1e-12), axis=1)
    if len(Q) == 0:
        return ok
    if d["min_sigma"] > 0:
        ok &= np.asarray(chain.min_singular_values(Q, coords.task)) >= d["min_sigma"]
    if d.get("task_min") is not None and d.get("task_max") is not None:
        x = fk_batch(np.asarray(chain.lengths), Q)
        axes = {"x": 0, "y": 1}
        for k, letter in enumerate(coords.task):
            ok &= (x[:, axes[letter]] >= d["task_min"][k]) & (x[:, axes[letter]] <= d["task_max"][k])
    return ok


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def iso_triangles(axes: tuple[np.ndarray, np.ndarray, np.ndarray], v: np.ndarray, level: float) -> np.ndarray:
    """Triangles (T, 3, 3) of the surface v = level over a 3-D grid (marching tetrahedra, 6 per cube)."""
    off = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]])
    tets = [(0, 5, 1, 6), (0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6)]
    I, J, K = (a.ravel() for a in np.meshgrid(*(np.arange(m - 1) for m in v.shape), indexing="ij"))
    others = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])

    def cross(p0, v0, p1, v1):
        return p0 + (v0 / (v0 - v1))[:, None] * (p1 - p0)

    out = []
    for tet in tets:
        idx = [(I + off[c, 0], J + off[c, 1], K + off[c, 2]) for c in tet]
        P = np.stack([np.stack([axes[0][a], axes[1][b], axes[2][c]], -1) for a, b, c in idx], 1)  # (C, 4, 3)
        val = np.stack([v[a, b, c] for a, b, c in idx], 1) - level
        inside = val < 0
        cnt = inside.sum(1)
        for lone in (1, 3):
            m = cnt == lone
            if not m.any():
                continue
            a = (inside[m] if lone == 1 else ~inside[m]).argmax(1)
            o = others[a]
            Pm, Vm, r = P[m], val[m], np.arange(int(m.sum()))
            out.append(np.stack([cross(Pm[r, a], Vm[r, a], Pm[r, o[:, k]], Vm[r, o[:, k]]) for k in range(3)], 1))
        m = cnt == 2
        if m.any():
            a, b, c, d = np.argsort(~inside[m], axis=1, kind="stable").T  # inside vertices first
            Pm, Vm, r = P[m], val[m], np.arange(int(m.sum()))

            def e(i, j):
                return cross(Pm[r, i], Vm[r, i], Pm[r, j], Vm[r, j])

            ac, ad, bd, bc = e(a, c), e(a, d), e(b, d), e(b, c)
            out += [np.stack([ac, ad, bd], 1), np.stack([ac, bd, bc], 1)]
    return np.concatenate(out) if out else np.zeros((0, 3, 3))


def leaf_sheets(lengths: np.ndarray, x: float, box: list[tuple[float, float]], points: int) -> list[dict[str, np.ndarray]]:
    """The self-motion manifold {q : x-coordinate of the tip = x} of a 3-DoF planar arm inside a joint box,
    as two sheets over a (q1, q2) grid: q3 = ±arccos(u) − q1 − q2 with u = (x − l1 cos q1 − l2 cos(q1+q2))/l3.
    Each sheet: grid q1, q2 (P, P), q3 (P, P; NaN off the manifold or outside the box)."""
    l1, l2, l3 = (float(v) for v in lengths)
    g1 = np.linspace(box[0][0], box[0][1], points)
    g2 = np.linspace(box[1][0], box[1][1], points)
    q1, q2 = np.meshgrid(g1, g2, indexing="ij")
    u = (x - l1 * np.cos(q1) - l2 * np.cos(q1 + q2)) / l3
    ok = np.abs(u) <= 1.0
    acos = np.arccos(np.clip(u, -1.0, 1.0))
    sheets = []
    for sign in (1.0, -1.0):
        q3 = wrap(sign * acos - q1 - q2)
        bad = ~ok | (q3 < box[2][0]) | (q3 > box[2][1])
        sheets.append({"q1": q1, "q2": q2, "q3": np.where(bad, np.nan, q3), "sign": sign})
    return sheets


def sheet_q3(lengths: np.ndarray, x: float, q1: np.ndarray, q2: np.ndarray, sign: float) -> np.ndarray:
    l1, l2, l3 = (float(v) for v in lengths)
    u = np.clip((x - l1 * np.cos(q1) - l2 * np.cos(q1 + q2)) / l3, -1.0, 1.0)
    return wrap(sign * np.arccos(u) - q1 - q2)


def sheet_quads(sh: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Quads (F, 4, 3) of a sheet's grid cells whose four corners are on the manifold (no wrap across a cell),
    and their centres (F, 3)."""
    q1, q2, q3 = sh["q1"], sh["q2"], sh["q3"]
    P = np.stack([q1, q2, q3], -1)
    c = [P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]]
    quads = np.stack(c, 2).reshape(-1, 4, 3)
    z = quads[:, :, 2]
    fin = np.all(np.isfinite(z), 1)
    spread = np.full(len(z), np.inf)
    spread[fin] = z[fin].max(1) - z[fin].min(1)
    keep = fin & (spread < 0.5)
    quads = quads[keep]
    return quads, quads.mean(1)


def sheet_isolines(sh: dict[str, np.ndarray], values: np.ndarray, levels: np.ndarray, lengths: np.ndarray, x: float) -> list[np.ndarray]:
    """Isolines of ``values`` (on the sheet's grid, NaN off it) lifted onto the manifold: list of (P, 3)."""
    import contourpy

    gen = contourpy.contour_generator(sh["q1"], sh["q2"], np.ma.masked_invalid(values), line_type="Separate")
    out = []
    for lev in levels:
        for seg in gen.lines(float(lev)):
            if len(seg) < 2:
                continue
            q3 = sheet_q3(lengths, x, seg[:, 0], seg[:, 1], sh["sign"])
            line = np.column_stack([seg, q3])
            # Split where q3 wraps.
            cuts = np.where(np.abs(np.diff(q3)) > 0.5)[0] + 1
            out += [p for p in np.split(line, cuts) if len(p) >= 2]
    return out


# ----------------------------------------------------------------------------------------------
# Fig. 5.4: steps per epoch


def _read_log(path: Path) -> list[dict[str, float]]:
    import csv

    with path.open() as f:
        return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]


def _load_note(readme: Path) -> tuple[float | None, float | None]:
    """(mean, max) of the 1-min load average during the run, from the run's README.md."""
    if not readme.is_file():
        return None, None
    m = re.search(r"load average \(1 min\)[^:]*: mean ([0-9.]+), max ([0-9.]+)", readme.read_text())
    return (float(m.group(1)), float(m.group(2))) if m else (None, None)


def fig_5_4(R: Any, rep: Any, s: Any) -> None:
    thesis = "4-DoF, xy, 1024/512, 5000 steps, 100 samples/epoch, four settings of steps/epoch; (a) 50 chosen"
    runs = []
    for spe, letter in SPE_SETTINGS:
        d = RESULTS / SPE_RUN.format(spe)
        if not (d / "log.csv").is_file():
            _missing(s, f"Fig. 5.4 ({letter}) {spe} steps/epoch", thesis, f"{_rel(d)}/log.csv missing (train it: python -m osmc_trainer train trainer/configs/speed_4dof_xy_hyper.toml --set steps_per_epoch={spe} --set epochs={5000 // spe} --out {_rel(d)})")
            continue
        rows = _read_log(d / "log.csv")
        runs.append((spe, letter, rows, _load_note(d / "README.md")))
    if not runs:
        return
    p = R.plt()
    fig, axs = p.subplots(2, 2, figsize=(11, 7.5), sharey=True)
    gaps: dict[int, tuple[float, float, float]] = {}
    walls: dict[int, float] = {}
    for ax, (spe, letter, rows, load) in zip(axs.ravel(), runs):
        step = np.array([r["step"] for r in rows])
        tr = np.array([r["train_loss"] for r in rows])
        va = np.array([r["val_loss"] for r in rows])
        trm = np.array([r.get("train_loss_mean", np.nan) for r in rows])
        wall = rows[-1].get("elapsed_s", float("nan"))
        walls[spe] = wall
        mk = "o" if len(rows) <= 30 else None
        ax.semilogy(step[1:], trm[1:], color="tab:blue", alpha=0.45, lw=1, label="train (mean over the epoch's steps)")
        ax.semilogy(step, tr, color="tab:blue", marker=mk, ms=3, label="train (end of epoch, its own samples)")
        ax.semilogy(step, va, color="tab:orange", marker=mk, ms=3, label="validation (end of epoch, fresh samples)")
        # Epoch ends after the first 10 % of the steps (the start is the same fall for every setting).
        late = step >= 500
        ratio = va[late] / tr[late]
        gaps[spe] = (float(np.median(ratio)), float(np.median(va[late] - tr[late])), float(va[-1]))
        ld = f", load {load[0]:.1f}" if load[0] is not None else ""
        ax.set_title(f"({letter}) {spe} steps/epoch × {5000 // spe} epochs: {wall:.0f} s{ld}", fontsize=10)
        ax.set_xlabel("training step")
        ax.set_ylabel("loss (eq. 5.10)")
    axs.ravel()[0].legend(fontsize=7, loc="upper right")
    fig.suptitle("Fig. 5.4: steps per epoch, 4-DoF arm, task xy, 1024/512, 100 samples/epoch, 5000 steps each (CPU, 1 thread)")
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig5_4_steps_per_epoch.png")
    p.close(fig)
    loads = [ld for *_, ld in runs if ld[0] is not None]
    load_txt = f"; 1-min load average during the runs {min(l[0] for l in loads):.1f}–{max(l[1] for l in loads):.1f} (shared 2-core VM)" if loads else ""
    s.figures.append(("fig5_4_steps_per_epoch.png",
                      "Fig. 5.4: training and validation loss for 50 (a), 100 (b), 250 (c) and 500 (d) steps per epoch, 5000 steps each; "
                      "panel titles give the wall time. The thesis names only (a) = 50; (b)–(d) are our choice."))
    order = sorted(walls)
    w_txt = ", ".join(f"{spe}: {walls[spe]:.0f} s ({5000 / walls[spe]:.0f} steps/s)" for spe in order)
    # Setting (a) is the configuration of trainer/results/speed_4dof_xy_hyper (seed 0): the same losses, another day's load.
    old = RESULTS / "speed_4dof_xy_hyper" / "log.csv"
    a_rows = next((rows for spe, _, rows, _ in runs if spe == 50), None)
    if old.is_file() and a_rows is not None:
        o = _read_log(old)
        same = len(o) == len(a_rows) and all(abs(x["train_loss"] - y["train_loss"]) <= 1e-12 + 1e-6 * abs(y["train_loss"]) and
                                             abs(x["val_loss"] - y["val_loss"]) <= 1e-12 + 1e-6 * abs(y["val_loss"]) for x, y in zip(o, a_rows))
        if same:
            w_txt += f"; (a) repeats speed_4dof_xy_hyper's run loss for loss, which took {o[-1].get('elapsed_s', float('nan')):.0f} s under a heavier load"
    slowest, fastest = max(walls, key=lambda k: walls[k]), min(walls, key=lambda k: walls[k])
    holds = ("yes: (a) slowest, (d) fastest" if (slowest == 50 and fastest == 500) else
             f"no: slowest {slowest}, fastest {fastest} steps/epoch — on the CPU there is no transfer to a GPU and sampling 100 configurations "
             "per epoch is cheap, so a step costs about the same in every setting; the differences follow the shared machine's load")
    _row(s, "Fig. 5.4: wall time of 5000 steps per setting (steps/epoch: elapsed_s of the last log row)",
          "physical time: (a) slowest, (d) fastest (sampling + GPU transfer per epoch); (a) 2.71 min on a GPU",
          w_txt + load_txt, holds)
    g_txt = "; ".join(f"{spe}: {gaps[spe][0]:.1f}× (val − train {R.fmt(gaps[spe][1])}, final val {R.fmt(gaps[spe][2])})" for spe in order if spe in gaps)
    rising = [gaps[spe][0] for spe in order if spe in gaps]
    mono = all(b >= a for a, b in zip(rising, rising[1:]))
    a_ok = 50 in gaps and gaps[50][0] <= 1.5
    holds = ("yes: the gap grows with the steps per epoch and (a) shows none" if mono and a_ok else
             ("partly: the gap grows with the steps per epoch, but (a) is not free of it (100 samples/epoch against "
              "≈ 5·10⁵ weights: the network overfits each epoch's samples within 50 steps here)" if mono else
              "no: the gap does not grow monotonically with the steps per epoch"))
    _row(s, "Fig. 5.4: epoch-wise overfitting — median over epoch ends (after step 500) of validation/training loss",
          "(c), (d): validation significantly above training by the end of each epoch; (a): basically no drift", g_txt, holds)


# ----------------------------------------------------------------------------------------------
# Fig. 6.3(b): model 1's test samples in joint space


def fig_6_3b(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label, thesis = "Fig. 6.3(b): |angle − 90°| over joint space, model 1", "worse in regions singular or close to singular"
    path = models_dir / "m1_2dof_x_identity" / "model.safetensors"
    if not path.is_file():
        _missing(s, label, thesis, f"{_rel(path)} is missing")
        return
    try:
        from osmc_trainer.evaluate import Evaluator
    except ImportError as e:
        _missing(s, label, thesis, f"the trainer (osmc_trainer) is not importable ({e}): pip install -e trainer")
        return
    ev = Evaluator(path)
    count = 600 if fast else 10000
    q = ev.sampler.configurations(count, seed=1503)
    dev = np.abs(ev.angles(q)["task"][:, 0, 0] - 90.0)
    sig = np.asarray(ev.chain.min_singular_values(q, ev.cfg.task))
    from matplotlib.colors import LogNorm

    p = R.plt()
    fig, ax = p.subplots(figsize=(7.2, 6))
    sc = ax.scatter(q[:, 0], q[:, 1], c=np.maximum(dev, 1e-3), s=3, cmap="viridis", norm=LogNorm(vmin=max(1e-3, float(np.percentile(dev, 1))), vmax=max(float(dev.max()), 1.0)))
    fig.colorbar(sc, ax=ax, label="|angle(J, N) − 90°| (deg, log scale)")
    ax.set_xlabel("q₁ (rad)")
    ax.set_ylabel("q₂ (rad)")
    ax.set_aspect("equal")
    ax.set_title(f"Fig. 6.3(b): model 1 (2-DoF, task x), {count} fresh test samples")
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_3b_angles_joint_space.png")
    p.close(fig)
    s.figures.append(("fig6_3b_angles_joint_space.png",
                      f"Fig. 6.3(b): model 1's {count} fresh test samples (its domain: the joint square, σ_min ≥ {ev.cfg.threshold}) in joint space, "
                      "coloured by |angle − 90°| between J and N (log scale)"))
    near = sig <= np.percentile(sig, 10)
    far = sig >= np.percentile(sig, 50)
    m_near, m_far = float(np.median(dev[near])), float(np.median(dev[far]))
    _row(s, "Fig. 6.3(b): median |angle − 90°| of the 10 % test samples nearest a singularity (smallest σ_min) vs the better-conditioned half",
          thesis, f"{R.fmt(m_near)}° vs {R.fmt(m_far)}° (all {count}: median {R.fmt(float(np.median(dev)))}°, 95th percentile {R.fmt(float(np.percentile(dev, 95)))}°)",
          f"yes: {m_near / max(m_far, 1e-12):.1f}× worse near singularities" if m_near > 1.2 * m_far else
          f"no: near-singular samples are not worse ({m_near / max(m_far, 1e-12):.2f}×)")


# ----------------------------------------------------------------------------------------------
# Fig. 6.5: model 2, self-motion curves and ξ₁ iso-surfaces


def self_motion_curve(lengths: np.ndarray, tip: tuple[float, float], points: int, elbow: float = 1.0) -> np.ndarray:
    """The self-motion curve {q : tip(q) = tip} of a 3-DoF planar arm, parametrised by the absolute angle θ
    of the last link (elbow sign of q₂); rows with the wrist out of reach are NaN. (points, 3)."""
    l1, l2, l3 = (float(v) for v in lengths)
    th = np.linspace(-np.pi, np.pi, points, endpoint=False)
    w = np.stack([tip[0] - l3 * np.cos(th), tip[1] - l3 * np.sin(th)], 1)
    c2 = ((w**2).sum(1) - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    ok = np.abs(c2) <= 1.0
    q2 = elbow * np.arccos(np.clip(c2, -1, 1))
    q1 = np.arctan2(w[:, 1], w[:, 0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q = np.stack([wrap(q1), q2, wrap(th - q1 - q2)], 1)
    q[~ok] = np.nan
    return q


def _segments(q: np.ndarray, mask: np.ndarray) -> list[np.ndarray]:
    """Runs of consecutive rows where mask holds, split where an angle wraps."""
    out, cur = [], []
    for i in range(len(q)):
        if mask[i] and (not cur or np.max(np.abs(q[i] - cur[-1])) < 0.5):
            cur.append(q[i])
        else:
            if len(cur) >= 2:
                out.append(np.array(cur))
            cur = [q[i]] if mask[i] else []
    if len(cur) >= 2:
        out.append(np.array(cur))
    return out


def _eval_median(model_dir: Path) -> str:
    """Median abs(angle − 90°) over the model's domain from its evaluation.json, as text."""
    import json

    try:
        ev = json.loads((model_dir / "evaluation.json").read_text())
        return f"{ev['sets']['training']['task_vs_self_motion']['median_abs_dev_deg']:.2f}"
    except (OSError, KeyError, ValueError):
        return "—"


def fig_6_5(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.5: angle between the self-motion curves' tangents and the ξ₁ iso-surface normals (N), model 2"
    thesis = "the iso-surfaces of ξ₁ are normal to the self-motion curves"
    coords = _model(s, models_dir, "m2_3dof_xy_identity", label, thesis)
    if coords is None:
        return
    chain, d = coords.chain(), _domain(coords)
    lengths = np.asarray(chain.lengths)
    box = list(zip(d["q_min"], d["q_max"]))
    (tx0, tx1), (ty0, ty1) = (list(zip(d["task_min"], d["task_max"])) if d.get("task_min") else [(0.4, 1.0), (-0.5, 0.5)])
    tips = [(tx0 + fx * (tx1 - tx0), ty0 + fy * (ty1 - ty0)) for fx, fy in ((0.25, 0.5), (0.45, 0.75), (0.45, 0.25), (0.65, 0.5))]
    curves, tangents_ok = [], []
    for tip in tips:
        q = self_motion_curve(lengths, tip, 200 if fast else 1500)
        fin = np.all(np.isfinite(q), 1)
        mask = np.zeros(len(q), bool)
        mask[fin] = in_domain(chain, coords, q[fin])
        curves.append((tip, q, mask))
        if mask.any():
            tangents_ok.append(q[mask])
    pts = np.concatenate(tangents_ok) if tangents_ok else np.zeros((0, 3))
    if len(pts) == 0:
        _missing(s, label, thesis, "no self-motion curve point inside model 2's domain")
        return
    J = np.asarray(chain.jacobians(pts, coords.task))  # (K, 2, 3)
    t = np.cross(J[:, 0], J[:, 1])
    n = np.asarray(coords.jacobians(pts))[:, 0]
    ang = np.degrees(np.arccos(np.clip(np.abs((t * n).sum(1)) / (np.linalg.norm(t, axis=1) * np.linalg.norm(n, axis=1)), 0, 1)))
    sizes = np.cumsum([0] + [len(c) for c in tangents_ok])
    per_curve = [float(np.median(ang[a:b])) for a, b in zip(sizes[:-1], sizes[1:])]
    # ξ₁ on a grid over the joint box; iso-surfaces at three quantiles of ξ₁ over the domain.
    g = 12 if fast else 30
    axes = tuple(np.linspace(lo, hi, g) for lo, hi in box)
    G = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    phi = np.asarray(coords.phis(G))[:, 0].reshape(g, g, g)
    # Levels that every drawn curve crosses: quantiles of ξ₁ along the curves.
    levels = np.percentile(np.asarray(coords.phis(pts))[:, 0], [20, 50, 80])
    near = pts[:: max(1, len(pts) // 400)]
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    # Zoom to the drawn curves (the domain is a small part of the joint box).
    lims = [(max(lo, float(pts[:, k].min()) - 0.3), min(hi, float(pts[:, k].max()) + 0.3)) for k, (lo, hi) in enumerate(box)]
    p = R.plt()
    fig = p.figure(figsize=(11, 5.6))
    ntri = 0
    for k, (elev, azim) in enumerate(((12, 105), (30, 35))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        for lev in levels:
            tri = iso_triangles(axes, phi, float(lev))
            if len(tri):
                tri = tri[in_domain(chain, coords, tri.mean(1))]
            if len(tri):
                # Light: the whole iso-surface in the domain; strong: its part within 0.5 rad of a drawn curve.
                c = tri.mean(1)
                dist = np.min(np.linalg.norm(c[:, None, :] - near[None, :, :], axis=2), axis=1)
                ntri += len(tri) if k == 0 else 0
                ax.add_collection3d(Poly3DCollection(tri[dist >= 0.5], facecolor="tab:orange", edgecolor="none", alpha=0.1, axlim_clip=True))
                ax.add_collection3d(Poly3DCollection(tri[dist < 0.5], facecolor="tab:orange", edgecolor="none", alpha=0.6, axlim_clip=True))
        for tip, q, mask in curves:
            for seg in _segments(q, mask):
                ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="tab:blue", lw=1.8, axlim_clip=True)
        ax.set_xlim(*lims[0])
        ax.set_ylim(*lims[1])
        ax.set_zlim(*lims[2])
        ax.set_xlabel("q₁")
        ax.set_ylabel("q₂")
        ax.set_zlabel("q₃")
        ax.view_init(elev=elev, azim=azim)
    fig.suptitle(f"Fig. 6.5: model 2 (3-DoF, task xy): self-motion curves at tips {[tuple(round(v, 2) for v in t) for t in tips]} (blue)\n"
                 f"and iso-surfaces ξ₁ = {', '.join(f'{v:.2f}' for v in levels)} (orange), both inside the model's domain", fontsize=10)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_5_iso_surfaces.png")
    p.close(fig)
    s.figures.append(("fig6_5_iso_surfaces.png",
                      "Fig. 6.5: model 2 — self-motion curves (leaves of the task foliation, exact inverse kinematics, blue) and iso-surfaces of ξ₁ "
                      "(marching tetrahedra on a grid, orange; strong within 0.5 rad of a drawn curve, light elsewhere), at three values of ξ₁ "
                      "that every curve crosses, drawn only inside the model's domain; two views"))
    _row(s, label, thesis,
          f"{len(pts)} points on {len(tangents_ok)} curves: median {R.fmt(float(np.median(ang)))}°, 95th percentile {R.fmt(float(np.percentile(ang, 95)))}°, "
          f"max {R.fmt(float(ang.max()))}° ({ntri} iso-surface triangles drawn)",
          "yes (median ≤ 1°)" if np.median(ang) <= 1.0 else
          f"partly: normal to within {R.fmt(float(np.median(ang)))}° in median, above the 1° goal, with a tail to {R.fmt(float(np.percentile(ang, 95)))}° "
          f"(model 2's evaluation: median {_eval_median(models_dir / 'm2_3dof_xy_identity')}° over its domain, but per row of J — the angle to the null line of both rows is the larger one); the error depends on the leaf: "
          f"median per curve {', '.join(f'{v:.2f}°' for v in per_curve)}")


# ----------------------------------------------------------------------------------------------
# Fig. 6.6: model 3, a self-motion manifold with ξ₁/ξ₂ isolines


def _draw_sheets(ax, sheets, color, alpha, stride: int = 1) -> np.ndarray:
    """Draws the sheets' quads; returns their centres (F, 3)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    centres = []
    for sh in sheets:
        quads, c = sheet_quads({k: (v[::stride, ::stride] if isinstance(v, np.ndarray) else v) for k, v in sh.items()})
        if len(quads):
            ax.add_collection3d(Poly3DCollection(quads, facecolor=color, edgecolor="none", alpha=alpha, zorder=1, axlim_clip=True))
            centres.append(c)
    return np.concatenate(centres) if centres else np.zeros((0, 3))


def _face_on(ax, box: list[tuple[float, float]], chain, Q: np.ndarray, turn: float = 0.0, tilt: float = 0.0) -> None:
    """Equal data scale on the three axes and a camera along the leaf's mean normal ∇x (turned by ``turn``°
    in azimuth, ``tilt``° in elevation), so that a leaf x = const is seen face-on rather than edge-on."""
    ax.set_xlim(*box[0])
    ax.set_ylim(*box[1])
    ax.set_zlim(*box[2])
    ax.set_box_aspect([hi - lo for lo, hi in box])
    if len(Q) == 0:
        return
    n = np.asarray(chain.jacobians(Q, "x"))[:, 0]
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    n = n * np.sign(n @ n[0])[:, None]
    v = n.mean(0)
    v = v / np.linalg.norm(v) * (1.0 if v[2] >= 0 else -1.0)
    ax.view_init(elev=float(np.degrees(np.arcsin(np.clip(v[2], -1, 1)))) + tilt, azim=float(np.degrees(np.arctan2(v[1], v[0]))) + turn)


def fig_6_6(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.6: median |angle − 90°| between the ξ₁ and ξ₂ isoline directions on the manifold x = 0.1, model 3"
    thesis = "ξ₁/ξ₂ isolines on a 2-sphere self-motion manifold (x > 1/3), crossing orthogonally"
    coords = _model(s, models_dir, "m3_3dof_x_identity", label, thesis)
    if coords is None:
        return
    chain, d = coords.chain(), _domain(coords)
    lengths = np.asarray(chain.lengths)
    box = list(zip(d["q_min"], d["q_max"]))
    x = 0.1
    sheets = leaf_sheets(lengths, x, box, 40 if fast else 150)
    on, all_on = [], 0
    for sh in sheets:
        fin = np.isfinite(sh["q3"])
        Q = np.stack([sh["q1"][fin], sh["q2"][fin], sh["q3"][fin]], 1)
        all_on += len(Q)
        dom = in_domain(chain, coords, Q)
        phi = np.full(sh["q1"].shape + (2,), np.nan)
        vals = np.asarray(coords.phis(Q))
        vals[~dom] = np.nan
        phi[fin] = vals
        sh["phi"] = phi
        on.append(Q[dom])
    Q = np.concatenate(on) if on else np.zeros((0, 3))
    if len(Q) == 0:
        _missing(s, label, thesis, f"the leaf x = {x} has no point inside model 3's domain")
        return
    Jx = np.asarray(chain.jacobians(Q, coords.task))[:, 0]
    N = np.asarray(coords.jacobians(Q))
    d1, d2 = np.cross(Jx, N[:, 0]), np.cross(Jx, N[:, 1])
    ang = np.degrees(np.arccos(np.clip(np.abs((d1 * d2).sum(1)) / (np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)), 0, 1)))
    dev = 90.0 - ang
    allphi = np.concatenate([sh["phi"][np.isfinite(sh["phi"][..., 0])] for sh in sheets])
    p = R.plt()
    fig = p.figure(figsize=(11, 5.6))
    for k, (turn, tilt) in enumerate(((15.0, 0.0), (-40.0, 25.0))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d", computed_zorder=False)
        _draw_sheets(ax, sheets, "#5b8db8", 0.6, stride=2 if not fast else 1)
        for j, colour in ((0, "black"), (1, "white")):
            levels = np.linspace(*np.percentile(allphi[:, j], [3, 97]), 9)
            for sh in sheets:
                for line in sheet_isolines(sh, sh["phi"][..., j], levels, lengths, x):
                    ax.plot(line[:, 0], line[:, 1], line[:, 2], color=colour, lw=1.2, zorder=3)
        ax.set_xlabel("q₁")
        ax.set_ylabel("q₂")
        ax.set_zlabel("q₃")
        _face_on(ax, box, chain, Q, turn, tilt)
        ax.set_title("view along the leaf's mean normal" if k == 0 else "turned by −40° in azimuth, +25° in elevation", fontsize=9)
    fig.suptitle(f"Fig. 6.6: model 3 (3-DoF, task x): the self-motion manifold x = {x} inside the model's joint box,\n"
                 "isolines of ξ₁ (black) and ξ₂ (white) where it lies in the domain", fontsize=10)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_6_manifold_isolines.png")
    p.close(fig)
    frac = len(Q) / max(all_on, 1)
    s.figures.append(("fig6_6_manifold_isolines.png",
                      f"Fig. 6.6: model 3 — the leaf x = {x} (exact, two sheets q₃ = ±arccos(…) − q₁ − q₂) with isolines of ξ₁ (black) and ξ₂ (white). "
                      f"The thesis draws a closed 2-sphere leaf at x > 1/3; model 3's domain (task band [−0.3, 0.3], joint box) holds only a patch "
                      "of a leaf, so the extrema of ξ that the hairy-ball theorem forces on a sphere are not in the picture"))
    _row(s, label, thesis,
          f"{len(Q)} grid points of the leaf in the domain ({100 * frac:.0f} % of its part inside the joint box): median {R.fmt(float(np.median(dev)))}°, "
          f"95th percentile {R.fmt(float(np.percentile(dev, 95)))}° (isoline directions Jᵀ × n₁ and Jᵀ × n₂)",
          "yes (median ≤ 1°)" if np.median(dev) <= 1.0 else f"no: median {R.fmt(float(np.median(dev)))}° > 1°")


# ----------------------------------------------------------------------------------------------
# Fig. 6.7 / A.4: numerical stiffness of the kinematic loop


def _scenario(name: str) -> dict[str, Any] | None:
    path = SCENARIOS / f"{name}.toml"
    return tomllib.loads(path.read_text()) if path.is_file() else None


def _gains(sc: dict[str, Any], m: int, r: int) -> np.ndarray:
    c = sc["controller"]
    kx, kxi = c["stiffness_x"], c["stiffness_xi"]
    kx = list(kx) if isinstance(kx, list) else [float(kx)] * m
    kxi = list(kxi) if isinstance(kxi, list) else [float(kxi)] * r
    return np.array(kx + kxi, dtype=float)


def fig_6_7(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.7: numerical stiffness ratio |λ_max|/|λ_min| of Ã(q) = J_aᵀ diag(K_x, K_ξ) J_a (eq. 6.3), model 4"
    thesis = "histogram over random configurations; \"sufficiently non-stiff\" for explicit RK4"
    sc = _scenario("a_kinematic_4dof")
    if sc is None:
        _missing(s, label, thesis, "scenarios/a_kinematic_4dof.toml missing")
        return
    coords = _model(s, models_dir, "m4_4dof_xy_identity", label, thesis)
    if coords is None:
        return
    import osmc

    chain, d = coords.chain(), _domain(coords)
    m, r = len(coords.task), coords.dim
    K = _gains(sc, m, r)
    h = float(sc.get("step", 0.001))
    count = 300 if fast else 5000
    bounds = np.array([d["q_min"], d["q_max"]]).T
    region = np.array([d["task_min"], d["task_max"]]).T if d.get("task_min") else None
    Q = np.asarray(chain.sample_configurations(count, coords.task, threshold=d["min_sigma"], bounds=bounds, region=region, seed=67))
    Ja = np.concatenate([np.asarray(chain.jacobians(Q, coords.task)), np.asarray(coords.jacobians(Q))], 1)  # (K, n, n)
    A = np.einsum("kai,a,kaj->kij", Ja, K, Ja)
    # Cross-check against the runtime's linearisation (−Ã) at a few samples.
    kc = osmc.KinematicController(chain, coords, K.tolist())
    err = max(float(np.abs(np.asarray(kc.linearisation(Q[i])) + A[i]).max()) for i in range(min(5, len(Q))))
    lam = -np.linalg.eigvals(A)  # eigenvalues of the system matrix −Ã (real: Ã is symmetric)
    order = np.argsort(-np.abs(lam), axis=1)
    lam = np.take_along_axis(lam, order, 1)
    ratio = np.abs(lam[:, 0]) / np.abs(lam[:, -1])
    p = R.plt()
    fig, ax = p.subplots(figsize=(7.5, 4.4))
    bins = np.logspace(0, math.log10(max(float(ratio.max()), 10.0)) + 0.05, 50)
    ax.hist(ratio, bins=bins, color="tab:blue")
    ax.set_xscale("log")
    ax.set_xlabel("numerical stiffness ratio |λ_max| / |λ_min|")
    ax.set_ylabel("configurations")
    ax.set_title(f"Fig. 6.7: kinematic loop (eq. 6.3), model 4, K = diag{tuple(K.tolist())}, {count} samples of its domain", fontsize=9)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_7_stiffness_ratio.png")
    p.close(fig)
    fig, axs = p.subplots(1, lam.shape[1], figsize=(12, 3.4), sharey=True)
    for k, ax in enumerate(np.atleast_1d(axs)):
        ax.hist(lam[:, k].real, bins=50, color="tab:purple")
        ax.set_title(f"λ_{k + 1} (rank {k + 1} by magnitude)", fontsize=9)
        ax.set_xlabel("Re λ (1/s)")
    np.atleast_1d(axs)[0].set_ylabel("configurations")
    fig.suptitle("Fig. A.4: real parts of the eigenvalues of −Ã(q), sorted by magnitude (descending), model 4", fontsize=10)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "figA_4_eigenvalues.png")
    p.close(fig)
    s.figures.append(("fig6_7_stiffness_ratio.png", "Fig. 6.7: histogram of the numerical stiffness ratio of the kinematic loop (eq. 6.3) over random configurations of model 4's domain, gains of scenario (a)"))
    s.figures.append(("figA_4_eigenvalues.png", "Fig. A.4: histograms of the real parts of the eigenvalues of −Ã(q), sorted by magnitude"))
    _row(s, label, thesis,
          f"{count} configurations: median {R.fmt(float(np.median(ratio)))}, 95th percentile {R.fmt(float(np.percentile(ratio, 95)))}, max {R.fmt(float(ratio.max()))} "
          f"(Ã matches the runtime's KinematicController.linearisation to {R.fmt(err)})",
          "yes: non-stiff (ratio < 10³)" if np.percentile(ratio, 95) < 1e3 else "no: stiff (95th percentile ≥ 10³)")
    worst = h * float(np.abs(lam[:, 0]).max())
    _row(s, "Fig. A.4: RK4 stability at the scenario's step — h·max|λ| against the RK4 limit 2.785 on the negative real axis",
          "explicit RK4 suitable",
          f"h = {h:g} s: h·max|λ| = {R.fmt(worst)} (max |λ| = {R.fmt(float(np.abs(lam[:, 0]).max()))} 1/s, all eigenvalues real and negative: "
          f"{bool(np.all(np.abs(lam.imag) < 1e-9) and np.all(lam.real < 0))}; slowest mode: median |λ_min| {R.fmt(float(np.median(np.abs(lam[:, -1]))))} 1/s, "
          f"5th percentile {R.fmt(float(np.percentile(np.abs(lam[:, -1]), 5)))} 1/s, i.e. time constants up to {R.fmt(1.0 / float(np.percentile(np.abs(lam[:, -1]), 5)))} s "
          "in 95 % of the configurations)",
          f"yes: {RK4_REAL_LIMIT / worst:.0f}× below the limit" if worst < RK4_REAL_LIMIT else "no: the step is unstable")


# ----------------------------------------------------------------------------------------------
# Table 6.2: configurations of the 4-DoF arm for values of ξ


def augmented_ik(chain, coords, q: np.ndarray, x: np.ndarray, xi: np.ndarray, iters: int = 60) -> tuple[np.ndarray, float]:
    """Newton on [f; φ](q) = [x; ξ] (J_a square), continued from q in 4 increments of the target; residual norm."""
    q = np.array(q, float)
    x0 = np.asarray(chain.forward_kinematics(q))[: len(x)]
    xi0 = np.asarray(coords.phi(q))
    res = float("inf")
    for frac in (0.25, 0.5, 0.75, 1.0):
        tx, txi = x0 + frac * (x - x0), xi0 + frac * (xi - xi0)
        for _ in range(iters):
            e = np.concatenate([tx - np.asarray(chain.forward_kinematics(q))[: len(x)], txi - np.asarray(coords.phi(q))])
            res = float(np.linalg.norm(e))
            if res < 1e-11:
                break
            Ja = np.vstack([np.asarray(chain.jacobian(q, coords.task)), np.asarray(coords.jacobian(q))])
            dq = np.linalg.lstsq(Ja, e, rcond=None)[0]
            nrm = np.linalg.norm(dq)
            q = q + (dq if nrm < 0.2 else dq * (0.2 / nrm))
    e = np.concatenate([x - np.asarray(chain.forward_kinematics(q))[: len(x)], xi - np.asarray(coords.phi(q))])
    return q, float(np.linalg.norm(e))


def table_6_2(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = f"Table 6.2: the 4-DoF arm at x₀ = (0.5, 0.5) for ξ = ξ₀ + (iΔ, jΔ), Δ = {TABLE62_DELTA}, i, j ∈ {{−1, 0, 1}}, model 4"
    thesis = "same tip position, visibly different configurations"
    sc = _scenario("a_kinematic_4dof")
    if sc is None:
        _missing(s, label, thesis, "scenarios/a_kinematic_4dof.toml missing")
        return
    coords = _model(s, models_dir, "m4_4dof_xy_identity", label, thesis)
    if coords is None:
        return
    import osmc

    chain = coords.chain()
    # q₀ as the simulator finds it (its inverse kinematics from the scenario's q_guess).
    run = osmc.simulate(str(SCENARIOS / "a_kinematic_4dof.toml"), model=str(models_dir / "m4_4dof_xy_identity" / "model.safetensors"), duration=2 * float(sc.get("step", 0.001)))
    q0 = np.asarray(run["arrays"]["q"][0], float)
    x0 = np.asarray(sc["initial"]["x0"], float)
    xi0 = np.asarray(coords.phi(q0))
    D = TABLE62_DELTA
    grid: dict[tuple[int, int], tuple[np.ndarray, float]] = {}
    for j in (1, 0, -1):  # rows: ξ₂
        for i in (-1, 0, 1):  # columns: ξ₁
            grid[(i, j)] = (q0, 0.0) if i == j == 0 else augmented_ik(chain, coords, q0, x0, xi0 + D * np.array([i, j], float))
    Q = np.array([grid[k][0] for k in grid])
    dom = in_domain(chain, coords, Q)
    p = R.plt()
    fig, axs = p.subplots(3, 3, figsize=(9.5, 9.5), sharex=True, sharey=True)
    P0 = np.asarray(chain.joint_positions(q0))
    for (i, j), ax, inside in zip(grid, axs.ravel(), dom):
        q, res = grid[(i, j)]
        P = np.asarray(chain.joint_positions(q))
        ax.plot(P0[:, 0], P0[:, 1], "-", color="0.8", lw=2, zorder=1)
        ax.plot(P[:, 0], P[:, 1], "-o", color="tab:blue" if inside else "tab:red", lw=2.5, ms=4, zorder=2)
        ax.plot([x0[0]], [x0[1]], "x", color="k", ms=8, zorder=3)
        ax.set_aspect("equal")
        ax.set_title(f"ξ₀ + ({i:+d}Δ, {j:+d}Δ): |q − q₀| = {np.linalg.norm(q - q0):.2f} rad" + ("" if inside else " (outside domain)"), fontsize=8)
        ax.set_xlim(-0.3, 1.0)
        ax.set_ylim(-0.3, 1.0)
    for ax in axs[-1]:
        ax.set_xlabel("x (m)")
    for ax in axs[:, 0]:
        ax.set_ylabel("y (m)")
    fig.suptitle(f"Table 6.2: model 4, tip at x₀ = (0.5, 0.5) (×), ξ₀ = φ(q₀) = ({xi0[0]:.2f}, {xi0[1]:.2f}), Δ = {D}\n"
                 "columns: ξ₁ − Δ, ξ₁, ξ₁ + Δ; rows: ξ₂ + Δ, ξ₂, ξ₂ − Δ; grey: q₀", fontsize=10)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "table6_2_configurations.png")
    p.close(fig)
    s.figures.append(("table6_2_configurations.png", f"Table 6.2: configurations of the 4-DoF arm (model 4) for the same tip position x₀ = (0.5, 0.5) and ξ = ξ₀ + (iΔ, jΔ), Δ = {D}; columns vary ξ₁, rows ξ₂"))
    tab = [f"Table 6.2 (joint angles q₁…q₄ in rad; columns: ξ₁ offset, rows: ξ₂ offset, Δ = {D}; ξ₀ = φ(q₀) = ({xi0[0]:.3f}, {xi0[1]:.3f}))", "",
           "| ξ₂ \\ ξ₁ | −Δ | 0 | +Δ |", "|---|---|---|---|"]
    for j in (1, 0, -1):
        cells = [("(" + ", ".join(f"{v:.3f}" for v in grid[(i, j)][0]) + ")") for i in (-1, 0, 1)]
        tab.append(f"| {'+Δ' if j > 0 else ('0' if j == 0 else '−Δ')} | " + " | ".join(cells) + " |")
    s.tables.append("\n".join(tab))
    res = max(v[1] for v in grid.values())
    tips = np.array([np.asarray(chain.forward_kinematics(q))[:2] for q in Q])
    dist = [np.linalg.norm(q - q0) for (k, (q, _)) in grid.items() if k != (0, 0)]
    _row(s, label, thesis,
          f"max ‖[f; φ](q) − [x₀; ξ]‖ = {R.fmt(res)}, tip spread {R.fmt(float(np.abs(tips - x0).max()))} m; joint distance from q₀ "
          f"{min(dist):.2f}–{max(dist):.2f} rad; {int(dom.sum())}/9 inside model 4's domain",
          ("yes: same tip, reconfigurations of ≥ 0.3 rad" if min(dist) >= 0.3 and res < 1e-6 else
           "partly: " + ("Newton did not converge everywhere" if res >= 1e-6 else f"the smallest reconfiguration is only {min(dist):.2f} rad"))
          + ("" if dom.all() else f"; {9 - int(dom.sum())} outside the domain (red)"))


# ----------------------------------------------------------------------------------------------
# Fig. 6.12 / A.7: trajectories on the self-motion manifolds (model 5)


def _traj_box(q: np.ndarray, margin: float = 0.5) -> list[tuple[float, float]]:
    """The joint box drawn around a trajectory: its extent plus ``margin`` rad, within [−π, π]."""
    lo = np.maximum(q.min(0) - margin, -np.pi)
    hi = np.minimum(q.max(0) + margin, np.pi)
    return list(zip(lo.tolist(), hi.tolist()))


def fig_6_12(R: Any, rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.12: joint trajectory of the long run (c), first 14 s, on the leaf x = 0"
    thesis = "x_d = 0 held for 14 s while ξ jumps: the trajectory stays on one leaf (passing regions of high curvature)"
    coords = _model(s, models_dir, "m5_3dof_x_inverse_mass", label, thesis)
    if coords is None:
        return
    import osmc

    chain = coords.chain()
    lengths = np.asarray(chain.lengths)
    model = str(models_dir / "m5_3dof_x_inverse_mass" / "model.safetensors")
    dur_c = 2.0 if fast else 14.0
    sc_path = SCENARIOS / "c_long_3dof.toml"
    if not sc_path.is_file():
        _missing(s, label, thesis, f"{_rel(sc_path)} missing")
    else:
        run = osmc.simulate(str(sc_path), model=model, duration=dur_c)
        a = run["arrays"]
        t, q, x = a["t"][:, 0], a["q"], a["x"][:, 0]
        box = _traj_box(q)
        sheets = leaf_sheets(lengths, 0.0, box, 40 if fast else 110)
        p = R.plt()
        fig = p.figure(figsize=(8.5, 7))
        ax = fig.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
        centres = _draw_sheets(ax, sheets, "tab:cyan", 0.3)
        ax.plot(q[:, 0], q[:, 1], q[:, 2], color="k", lw=2, label=f"q(t), 0–{dur_c:g} s")
        # Label the configuration at each commanded jump (merging labels of configurations that coincide).
        sched = [e for e in (_scenario("c_long_3dof") or {}).get("schedule", []) if e["t"] <= dur_c]
        marks: list[tuple[np.ndarray, list[str]]] = [(q[0], ["start"])]
        for k, e in enumerate(sched):
            qi = q[min(int(np.searchsorted(t, e["t"])), len(t) - 1)]
            name = f"{chr(65 + k)} ({e['t']:g} s)"
            for mq, names in marks:
                if np.linalg.norm(mq - qi) < 0.03:
                    names.append(name)
                    break
            else:
                marks.append((qi, [name]))
        for mq, names in marks:
            ax.scatter(*mq, color="tab:green" if names[0] == "start" else "tab:red", s=30, depthshade=False, zorder=5)
            ax.text(*mq, " " + " = ".join(names), fontsize=8, zorder=6)
        ax.set_xlabel("q₁")
        ax.set_ylabel("q₂")
        ax.set_zlabel("q₃")
        _face_on(ax, box, chain, q, 20.0, 10.0)
        ax.legend(fontsize=8, loc="upper left")
        ax.set_title(f"Fig. 6.12: scenario c_long_3dof (model 5, ζ = 0.7), first {dur_c:g} s on the leaf x = 0\n"
                     "letters: configurations at the commanded jumps (time of the jump)", fontsize=10)
        fig.tight_layout()
        fig.savefig(rep.fig_dir / "fig6_12_trajectory_on_leaf.png")
        p.close(fig)
        s.figures.append(("fig6_12_trajectory_on_leaf.png", f"Fig. 6.12: joint trajectory of the long run (c) (first {dur_c:g} s, ξ jumps at x_d = 0) drawn on the self-motion manifold x = 0 (exact leaf); labels at the commanded jumps"))
        path_len = float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())
        _row(s, label, thesis,
              f"max |x| = {R.fmt(float(np.abs(x).max()))} m over {dur_c:g} s while the joints travel {path_len:.2f} rad; "
              f"{100 * float(a['in_domain'][:, 0].mean()):.0f} % of the samples inside model 5's domain",
              f"yes: within {R.fmt(1000 * float(np.abs(x).max()))} mm of the leaf" if np.abs(x).max() < 0.01 else f"partly: it leaves the leaf by up to {R.fmt(float(np.abs(x).max()))} m")
    # Fig. A.7: the feed-forward long run on the three leaves it visits.
    label = "Fig. A.7: the feed-forward long run (d) on the three leaves it visits"
    thesis = "joint trajectory on three leaves of the task foliation"
    sc_path = SCENARIOS / "d_feedforward_long_3dof.toml"
    if not sc_path.is_file():
        _missing(s, label, thesis, f"{_rel(sc_path)} missing")
        return
    dur_d = 2.0 if fast else None
    run = osmc.simulate(str(sc_path), model=model, duration=dur_d)
    a = run["arrays"]
    t, q, x, xs = a["t"][:, 0], a["q"], a["x"][:, 0], a["x_set"][:, 0]
    leaves = sorted({round(float(v), 6) for v in np.unique(np.round(xs, 6))} | {0.0, 0.15, -0.1})
    box = _traj_box(q)
    p = R.plt()
    fig = p.figure(figsize=(15, 6.2))
    devs = []
    for k, c in enumerate(leaves[:3] if len(leaves) >= 3 else leaves):
        ax = fig.add_subplot(1, min(3, len(leaves)), k + 1, projection="3d", computed_zorder=False)
        centres = _draw_sheets(ax, leaf_sheets(lengths, c, box, 30 if fast else 90), "tab:cyan", 0.28)
        ax.plot(q[:, 0], q[:, 1], q[:, 2], color="0.6", lw=0.8)
        on = np.abs(xs - c) < 1e-6
        # On the leaf: x_set = c and at least 1.5 s after the jump onto it (the task transient has settled).
        settled = on.copy()
        for i in np.where(np.diff(on.astype(int)) == 1)[0]:
            settled[(t > t[i]) & (t < t[i] + 1.5)] = False
        for seg in np.split(np.arange(len(t)), np.where(np.diff(on.astype(int)) != 0)[0] + 1):
            if on[seg[0]]:
                ax.plot(q[seg, 0], q[seg, 1], q[seg, 2], color="k", lw=2)
        visited = bool(on.any())
        dev = float(np.abs(x[settled] - c).max()) if settled.any() else None
        devs.append((c, visited, float((t[on][-1] - t[on][0]) if visited else 0.0), dev))
        ax.set_xlabel("q₁")
        ax.set_ylabel("q₂")
        ax.set_zlabel("q₃")
        _face_on(ax, box, chain, q[on] if on.any() else centres, 20.0, 10.0)
        ax.set_title(f"leaf x = {c:+.2f}" + ("" if visited else " (not visited in this run)"), fontsize=10)
    fig.suptitle(f"Fig. A.7: scenario d_feedforward_long_3dof (model 5, feed-forward + prefilter), {t[-1]:.0f} s: black while x_set is the leaf's x, grey elsewhere", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(rep.fig_dir / "figA_7_trajectory_three_leaves.png")
    p.close(fig)
    s.figures.append(("figA_7_trajectory_three_leaves.png", "Fig. A.7: joint trajectory of the feed-forward long run (d) on the three leaves x = −0.1, 0, 0.15 it visits (exact leaves)"))
    _row(s, label + " — max |x − leaf| while x_set is the leaf, from 1.5 s after arriving",
          thesis,
          "; ".join(f"x = {c:+.2f}: " + (f"{R.fmt(dv)} m" if dv is not None else "—") + ("" if vis else " (not visited)") for c, vis, _, dv in devs),
          "yes: on the leaves within 1 cm" if all(dv is not None and dv < 0.01 for _, vis, _, dv in devs if vis) and all(v for _, v, _, _ in devs) else
          "partly (see the values; fast mode visits one leaf only)" if fast else "partly: see the values")


# ----------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "target" / "report-figures"))
    ap.add_argument("--models", default=str(ROOT / "models"))
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import reproduce

    out = Path(args.out).resolve()
    rep = reproduce.Report(out)
    t0 = time.time()
    section_thesis_figures(rep, Path(args.models), args.fast)
    (out / "REPORT_figures.md").write_text("\n\n".join(s.markdown("report") for s in rep.sections) + "\n")
    reproduce.say(f"section in {time.time() - t0:.1f} s: {out / 'REPORT_figures.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
