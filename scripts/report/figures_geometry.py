"""Shared pieces of the thesis-figure sections (figures.py, figures_dynamics.py): where the
inputs live, the table-cell helpers, the models' domains and the self-motion manifolds of the
3-DoF arm as sheets over a joint grid."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from .base import ROOT, model_dir

RESULTS = ROOT / "trainer" / "results"
SCENARIOS = ROOT / "scenarios"
#: Fig. 5.4's settings: steps per epoch → panel letter. The thesis names (a) = 50 only; the other three are ours.
SPE_SETTINGS = [(50, "a"), (100, "b"), (250, "c"), (500, "d")]
SPE_RUN = "fig54_4dof_xy_spe{}"
#: Stability limit of the classical RK4 method on the negative real axis (|1 + z + z²/2 + z³/6 + z⁴/24| = 1).
RK4_REAL_LIMIT = 2.785
#: Table 6.2: the ξ offset between neighbouring configurations (model 4's ξ are unit-scaled: ≈ 1 rad per unit).
TABLE62_DELTA = 0.5


def table_row(s: Any, quantity: str, thesis: str, ours: str, holds: str) -> None:
    """A table row; "|" (absolute values, norms) would split the markdown cell, so it becomes "∣"."""
    s.row(*(c.replace("|", "∣") for c in (quantity, thesis, ours, holds)))


def missing_row(s: Any, quantity: str, thesis: str, why: str) -> None:
    s.missing(quantity.replace("|", "∣"), thesis.replace("|", "∣"), why)


def rel_path(p: Path) -> str:
    try:
        return str(p.relative_to(ROOT))
    except ValueError:
        return str(p)


def load_model(s: Any, models_dir: Path, name: str, label: str, thesis: str):
    """osmc.Coordinates of models/<name>, or None after a "not available" row."""
    path = model_dir(models_dir, name) / "model.safetensors"
    if not path.is_file():
        missing_row(s, label, thesis, f"{rel_path(path)} is missing (not trained yet?)")
        return None
    try:
        import osmc
    except ImportError as e:
        missing_row(s, label, thesis, f"the osmc Python package is not importable ({e}): run scripts/setup.sh")
        return None
    return osmc.Coordinates.load(str(path))


def model_domain(coords) -> dict[str, Any]:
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
    d = model_domain(coords)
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



def read_log(path: Path) -> list[dict[str, float]]:
    import csv

    with path.open() as f:
        return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]


def load_note(readme: Path) -> tuple[float | None, float | None]:
    """(mean, max) of the 1-min load average during the run, from the run's README.md."""
    if not readme.is_file():
        return None, None
    m = re.search(r"load average \(1 min\)[^:]*: mean ([0-9.]+), max ([0-9.]+)", readme.read_text())
    return (float(m.group(1)), float(m.group(2))) if m else (None, None)


def draw_sheets(ax, sheets, color, alpha, stride: int = 1) -> np.ndarray:
    """Draws the sheets' quads; returns their centres (F, 3)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    centres = []
    for sh in sheets:
        quads, c = sheet_quads({k: (v[::stride, ::stride] if isinstance(v, np.ndarray) else v) for k, v in sh.items()})
        if len(quads):
            ax.add_collection3d(Poly3DCollection(quads, facecolor=color, edgecolor="none", alpha=alpha, zorder=1, axlim_clip=True))
            centres.append(c)
    return np.concatenate(centres) if centres else np.zeros((0, 3))


def face_on(ax, box: list[tuple[float, float]], chain, Q: np.ndarray, turn: float = 0.0, tilt: float = 0.0) -> None:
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
