#!/usr/bin/env python3
"""Thesis figures of chapters 5 and 6 that the report draws itself.

One section for docs/REPORT.md (run by report.main):

* Fig. 5.4 — the steps-per-epoch study of sec. 5.3, read from the four runs shipped in
  trainer/results/fig54_4dof_xy_spe*/ (trained once; their README.md gives the command and the load);
* Fig. 6.3(b) — model 1's test samples in joint space coloured by |angle − 90°|;
* Fig. 6.5 — model 2: self-motion curves and iso-surfaces of ξ₁;
* Fig. 6.6 — model 3: one self-motion manifold with the isolines of ξ₁ and ξ₂;
* Fig. 6.7 / A.4 — model 4: numerical stiffness of the kinematic loop (eq. 6.3);
* Table 6.2 — model 4: configurations for ξ₀ + (iΔ, jΔ) at the same tip position;
* Fig. 6.12 / A.7 — model 5: the long runs' joint trajectories on the self-motion manifolds.

Every number in a row is measured here; a missing model, log or package becomes a "not available" row.
Figs. 6.7, 6.12 and Table 6.2 (the closed-loop ones) are in figures_dynamics.py, the shared geometry
in figures_geometry.py.

    cd scripts && python -m report.figures [--fast] [--out DIR]   # this section alone, into DIR/REPORT_figures.md
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .base import ROOT, Report, Section, fmt, guarded, model_dir, plt, say
from .figures_dynamics import fig_6_7, fig_6_12, table_6_2
from .figures_geometry import (
    RESULTS,
    SPE_RUN,
    SPE_SETTINGS,
    draw_sheets,
    face_on,
    in_domain,
    iso_triangles,
    leaf_sheets,
    load_model,
    load_note,
    missing_row,
    model_domain,
    read_log,
    rel_path,
    sheet_isolines,
    table_row,
    wrap,
)


def section_thesis_figures(rep: Any, models_dir: Path, fast: bool) -> None:
    """Adds the section "Thesis figures of chapters 5 and 6" to ``rep`` (fast: coarse grids, short runs)."""
    say("thesis figures of chapters 5 and 6 (scripts/report/figures.py)")
    s = rep.add(Section(
        "Thesis figures of chapters 5 and 6 (geometry, training study)",
        "Figures of the thesis that the sections above do not draw, each recomputed here from the shipped models, "
        "scenarios and training logs (`scripts/report/figures.py`); every row names the figure and states what was "
        "measured for it." + (" FAST MODE: few samples, coarse grids, 2 s runs — the numbers are not the real ones." if fast else ""),
    ))
    models_dir = Path(models_dir)
    parts = [
        ("Fig. 5.4", lambda: fig_5_4(rep, s)),
        ("Fig. 6.3(b)", lambda: fig_6_3b(rep, s, models_dir, fast)),
        ("Fig. 6.5", lambda: fig_6_5(rep, s, models_dir, fast)),
        ("Fig. 6.6", lambda: fig_6_6(rep, s, models_dir, fast)),
        ("Fig. 6.7 / A.4", lambda: fig_6_7(rep, s, models_dir, fast)),
        ("Table 6.2", lambda: table_6_2(rep, s, models_dir, fast)),
        ("Fig. 6.12 / A.7", lambda: fig_6_12(rep, s, models_dir, fast)),
    ]
    for name, fn in parts:
        t0 = time.time()
        guarded(name, s, fn)
        say(f"  {name}: {time.time() - t0:.1f} s")



def fig_5_4(rep: Any, s: Any) -> None:
    thesis = "4-DoF, xy, 1024/512, 5000 steps, 100 samples/epoch, four settings of steps/epoch; (a) 50 chosen"
    runs = []
    for spe, letter in SPE_SETTINGS:
        d = RESULTS / SPE_RUN.format(spe)
        if not (d / "log.csv").is_file():
            missing_row(s, f"Fig. 5.4 ({letter}) {spe} steps/epoch", thesis, f"{rel_path(d)}/log.csv missing (train it: python -m osmc_trainer train "
                                                                             f"trainer/configs/speed_4dof_xy_hyper.toml --set steps_per_epoch={spe} "
                                                                             f"--set epochs={5000 // spe} --out {rel_path(d)})")
            continue
        rows = read_log(d / "log.csv")
        runs.append((spe, letter, rows, load_note(d / "README.md")))
    if not runs:
        return
    p = plt()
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
        o = read_log(old)
        same = len(o) == len(a_rows) and all(abs(x["train_loss"] - y["train_loss"]) <= 1e-12 + 1e-6 * abs(y["train_loss"]) and
                                             abs(x["val_loss"] - y["val_loss"]) <= 1e-12 + 1e-6 * abs(y["val_loss"]) for x, y in zip(o, a_rows))
        if same:
            w_txt += f"; (a) repeats speed_4dof_xy_hyper's run loss for loss, which took {o[-1].get('elapsed_s', float('nan')):.0f} s under a heavier load"
    slowest, fastest = max(walls, key=lambda k: walls[k]), min(walls, key=lambda k: walls[k])
    holds = ("yes: (a) slowest, (d) fastest" if (slowest == 50 and fastest == 500) else
             f"no: slowest {slowest}, fastest {fastest} steps/epoch — on the CPU there is no transfer to a GPU and sampling 100 configurations "
             "per epoch is cheap, so a step costs about the same in every setting; the differences follow the shared machine's load")
    table_row(s, "Fig. 5.4: wall time of 5000 steps per setting (steps/epoch: elapsed_s of the last log row)",
          "physical time: (a) slowest, (d) fastest (sampling + GPU transfer per epoch); (a) 2.71 min on a GPU",
          w_txt + load_txt, holds)
    g_txt = "; ".join(f"{spe}: {gaps[spe][0]:.1f}× (val − train {fmt(gaps[spe][1])}, final val {fmt(gaps[spe][2])})" for spe in order if spe in gaps)
    rising = [gaps[spe][0] for spe in order if spe in gaps]
    mono = all(b >= a for a, b in zip(rising, rising[1:]))
    a_ok = 50 in gaps and gaps[50][0] <= 1.5
    holds = ("yes: the gap grows with the steps per epoch and (a) shows none" if mono and a_ok else
             ("partly: the gap grows with the steps per epoch, but (a) is not free of it (100 samples/epoch against "
              "≈ 5·10⁵ weights: the network overfits each epoch's samples within 50 steps here)" if mono else
              "no: the gap does not grow monotonically with the steps per epoch"))
    table_row(s, "Fig. 5.4: epoch-wise overfitting — median over epoch ends (after step 500) of validation/training loss",
          "(c), (d): validation significantly above training by the end of each epoch; (a): basically no drift", g_txt, holds)


# ----------------------------------------------------------------------------------------------
# Fig. 6.3(b): model 1's test samples in joint space


def fig_6_3b(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label, thesis = "Fig. 6.3(b): |angle − 90°| over joint space, model 1", "worse in regions singular or close to singular"
    path = model_dir(models_dir, "m1_2dof_x_identity") / "model.safetensors"
    if not path.is_file():
        missing_row(s, label, thesis, f"{rel_path(path)} is missing")
        return
    try:
        from osmc_trainer.evaluate import Evaluator
    except ImportError as e:
        missing_row(s, label, thesis, f"the trainer (osmc_trainer) is not importable ({e}): pip install -e trainer")
        return
    ev = Evaluator(path)
    count = 600 if fast else 10000
    q = ev.sampler.configurations(count, seed=1503)
    dev = np.abs(ev.angles(q)["task"][:, 0, 0] - 90.0)
    sig = np.asarray(ev.chain.min_singular_values(q, ev.cfg.task))
    from matplotlib.colors import LogNorm

    p = plt()
    fig, ax = p.subplots(figsize=(7.2, 6))
    norm = LogNorm(vmin=max(1e-3, float(np.percentile(dev, 1))), vmax=max(float(dev.max()), 1.0))
    sc = ax.scatter(q[:, 0], q[:, 1], c=np.maximum(dev, 1e-3), s=3, cmap="viridis", norm=norm)
    fig.colorbar(sc, ax=ax, label="|angle(J, N) − 90°| (deg, log scale)")
    ax.set_xlabel("q₁ (rad)")
    ax.set_ylabel("q₂ (rad)")
    ax.set_aspect("equal")
    ax.set_title(f"Fig. 6.3(b): model 1 (2-DoF, task x), {count} fresh test samples")
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_3b_angles_joint_space.png")
    p.close(fig)
    s.figures.append(
        (
            "fig6_3b_angles_joint_space.png",
            f"Fig. 6.3(b): model 1's {count} fresh test samples (its domain: the joint square, σ_min ≥ {ev.cfg.threshold}) in joint space, "
            "coloured by |angle − 90°| between J and N (log scale)",
        )
    )
    near = sig <= np.percentile(sig, 10)
    far = sig >= np.percentile(sig, 50)
    m_near, m_far = float(np.median(dev[near])), float(np.median(dev[far]))
    table_row(
        s,
        "Fig. 6.3(b): median |angle − 90°| of the 10 % test samples nearest a singularity (smallest σ_min) vs the better-conditioned half",
        thesis,
        f"{fmt(m_near)}° vs {fmt(m_far)}° (all {count}: median {fmt(float(np.median(dev)))}°, 95th percentile {fmt(float(np.percentile(dev, 95)))}°)",
        f"yes: {m_near / max(m_far, 1e-12):.1f}× worse near singularities"
        if m_near > 1.2 * m_far
        else f"no: near-singular samples are not worse ({m_near / max(m_far, 1e-12):.2f}×)",
    )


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


def fig_6_5(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.5: angle between the self-motion curves' tangents and the ξ₁ iso-surface normals (N), model 2"
    thesis = "the iso-surfaces of ξ₁ are normal to the self-motion curves"
    coords = load_model(s, models_dir, "m2_3dof_xy_identity", label, thesis)
    if coords is None:
        return
    chain, d = coords.chain(), model_domain(coords)
    lengths = np.asarray(chain.lengths)
    box = list(zip(d["q_min"], d["q_max"]))
    (tx0, tx1), (ty0, ty1) = list(zip(d["task_min"], d["task_max"])) if d.get("task_min") else [(0.4, 1.0), (-0.5, 0.5)]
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
        missing_row(s, label, thesis, "no self-motion curve point inside model 2's domain")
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
    p = plt()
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
    fig.suptitle(
        f"Fig. 6.5: model 2 (3-DoF, task xy): self-motion curves at tips {[tuple(round(v, 2) for v in t) for t in tips]} (blue)\n"
        f"and iso-surfaces ξ₁ = {', '.join(f'{v:.2f}' for v in levels)} (orange), both inside the model's domain",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_5_iso_surfaces.png")
    p.close(fig)
    s.figures.append(
        (
            "fig6_5_iso_surfaces.png",
            "Fig. 6.5: model 2 — self-motion curves (leaves of the task foliation, exact inverse kinematics, blue) and iso-surfaces of ξ₁ "
            "(marching tetrahedra on a grid, orange; strong within 0.5 rad of a drawn curve, light elsewhere), at three values of ξ₁ "
            "that every curve crosses, drawn only inside the model's domain; two views",
        )
    )
    table_row(
        s,
        label,
        thesis,
        f"{len(pts)} points on {len(tangents_ok)} curves: median {fmt(float(np.median(ang)))}°, 95th percentile {fmt(float(np.percentile(ang, 95)))}°, "
        f"max {fmt(float(ang.max()))}° ({ntri} iso-surface triangles drawn)",
        "yes (median ≤ 1°)"
        if np.median(ang) <= 1.0
        else f"partly: normal to within {fmt(float(np.median(ang)))}° in median, above the 1° goal, with a tail to {fmt(float(np.percentile(ang, 95)))}° "
        f"(model 2's evaluation: median {_eval_median(model_dir(models_dir, 'm2_3dof_xy_identity'))}° over its domain, but per row of J — the angle to the "
        "null line of both rows is the larger one); the error depends on the leaf: "
        f"median per curve {', '.join(f'{v:.2f}°' for v in per_curve)}",
    )


# ----------------------------------------------------------------------------------------------
# Fig. 6.6: model 3, a self-motion manifold with ξ₁/ξ₂ isolines


def fig_6_6(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.6: median |angle − 90°| between the ξ₁ and ξ₂ isoline directions on the manifold x = 0.1, model 3"
    thesis = "ξ₁/ξ₂ isolines on a 2-sphere self-motion manifold (x > 1/3), crossing orthogonally"
    coords = load_model(s, models_dir, "m3_3dof_x_identity", label, thesis)
    if coords is None:
        return
    chain, d = coords.chain(), model_domain(coords)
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
        missing_row(s, label, thesis, f"the leaf x = {x} has no point inside model 3's domain")
        return
    Jx = np.asarray(chain.jacobians(Q, coords.task))[:, 0]
    N = np.asarray(coords.jacobians(Q))
    d1, d2 = np.cross(Jx, N[:, 0]), np.cross(Jx, N[:, 1])
    ang = np.degrees(np.arccos(np.clip(np.abs((d1 * d2).sum(1)) / (np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)), 0, 1)))
    dev = 90.0 - ang
    allphi = np.concatenate([sh["phi"][np.isfinite(sh["phi"][..., 0])] for sh in sheets])
    p = plt()
    fig = p.figure(figsize=(11, 5.6))
    for k, (turn, tilt) in enumerate(((15.0, 0.0), (-40.0, 25.0))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d", computed_zorder=False)
        draw_sheets(ax, sheets, "#5b8db8", 0.6, stride=2 if not fast else 1)
        for j, colour in ((0, "black"), (1, "white")):
            levels = np.linspace(*np.percentile(allphi[:, j], [3, 97]), 9)
            for sh in sheets:
                for line in sheet_isolines(sh, sh["phi"][..., j], levels, lengths, x):
                    ax.plot(line[:, 0], line[:, 1], line[:, 2], color=colour, lw=1.2, zorder=3)
        ax.set_xlabel("q₁")
        ax.set_ylabel("q₂")
        ax.set_zlabel("q₃")
        face_on(ax, box, chain, Q, turn, tilt)
        ax.set_title("view along the leaf's mean normal" if k == 0 else "turned by −40° in azimuth, +25° in elevation", fontsize=9)
    fig.suptitle(
        f"Fig. 6.6: model 3 (3-DoF, task x): the self-motion manifold x = {x} inside the model's joint box,\n"
        "isolines of ξ₁ (black) and ξ₂ (white) where it lies in the domain",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "fig6_6_manifold_isolines.png")
    p.close(fig)
    frac = len(Q) / max(all_on, 1)
    s.figures.append(
        (
            "fig6_6_manifold_isolines.png",
            f"Fig. 6.6: model 3 — the leaf x = {x} (exact, two sheets q₃ = ±arccos(…) − q₁ − q₂) with isolines of ξ₁ (black) and ξ₂ (white). "
            f"The thesis draws a closed 2-sphere leaf at x > 1/3; model 3's domain (task band [−0.3, 0.3], joint box) holds only a patch "
            "of a leaf, so the extrema of ξ that the hairy-ball theorem forces on a sphere are not in the picture",
        )
    )
    table_row(
        s,
        label,
        thesis,
        f"{len(Q)} grid points of the leaf in the domain ({100 * frac:.0f} % of its part inside the joint box): median {fmt(float(np.median(dev)))}°, "
        f"95th percentile {fmt(float(np.percentile(dev, 95)))}° (isoline directions Jᵀ × n₁ and Jᵀ × n₂)",
        "yes (median ≤ 1°)" if np.median(dev) <= 1.0 else f"no: median {fmt(float(np.median(dev)))}° > 1°",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "target" / "report-figures"))
    ap.add_argument("--models", default=str(ROOT / "models"))
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    rep = Report(out)
    t0 = time.time()
    section_thesis_figures(rep, Path(args.models), args.fast)
    (out / "REPORT_figures.md").write_text("\n\n".join(s.markdown("report") for s in rep.sections) + "\n")
    say(f"section in {time.time() - t0:.1f} s: {out / 'REPORT_figures.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
