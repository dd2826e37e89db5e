"""Geometric evaluation of a trained model (thesis sec. 6.1, Fig. 6.3–6.6).

The headline is the angle between every row v_i of J and every row n_j of N *in the metric A*,
arccos(v_iᵀ A n_j / √(v_iᵀ A v_i · n_jᵀ A n_j)) — the angle that sets the dynamic coupling (J M⁻¹ Nᵀ
enters ẍ, eq. 6.5). Beside it, for comparison with the thesis, the normalisation of eq. 5.10,
arccos(v_iᵀ A n_j / (|A v_i| |n_j|)); both for task-vs-ξ and ξ-vs-ξ. The two agree for A = I.

A row of N that vanishes at a sample has no direction: its angles are undefined, they are counted as
90° off (never as orthogonal), and the model is reported as degenerate.

It is measured on fresh samples twice: over the whole sampling box with no singularity threshold
("all", near-singular configurations included) and over the model's domain, the training distribution
(joint box, training threshold and task region, "training"). N comes from the runtime
(`osmc.Coordinates` on the exported file) when the installed osmc has it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

import osmc

from . import export, plots
from .config import ConfigError, TrainConfig, plain_name_problem, task_letters
from .data import STREAM_EVAL, Sampler, derive_seed
from .files import write_text
from .loss import angles_deg, per_sample_loss, self_cosines, task_cosines
from .outdir import check_evaluation_target, figure_names
from .paths import recorded_urdf

#: A row of N at a sample is vanishing when its A-norm is below this fraction of the row's median
#: A-norm over the set (or exactly zero): a smooth network's rows vary by a few orders at most.
VANISHING_ROW_FRACTION = 1e-6

#: Half-width of the task-space slabs used to draw self-motion manifolds (Fig. 6.5/6.6).
SLAB_HALF_WIDTH = 0.004


def chain_from_metadata(robot: dict[str, Any], model: str | Path) -> Any:
    """The osmc chain the robot record of the model file ``model`` describes (a spatial one from
    its URDF, recorded relative to the model's directory)."""
    if robot.get("kind") == "spatial":
        path = recorded_urdf(model, robot["urdf"])
        return osmc.SpatialChain.from_urdf(str(path), tip=robot["tip"], gravity=robot["gravity"])
    return osmc.PlanarChain(robot["lengths"], masses=robot["masses"], com=robot["com"], inertia=robot["inertia"], gravity=robot["gravity"])


class Evaluator:
    def __init__(self, model_path: str | Path) -> None:
        self.path = Path(model_path)
        self.model, self.meta = export.load_model(self.path)
        self.model = self.model.double()
        recorded = dict(self.meta["training"]["config"])
        if isinstance(recorded.get("name"), str) and plain_name_problem(recorded["name"]) is not None:
            recorded["name"] = "model"  # trained before names had to be plain; the name only labels figures here
        if isinstance(recorded.get("urdf"), str):
            recorded["urdf"] = str(recorded_urdf(self.path, recorded["urdf"]))
        self.cfg = TrainConfig.from_dict(recorded, source=f"{self.path} metadata")
        self.chain = chain_from_metadata(self.meta["robot"], self.path)
        self.sampler = Sampler(self.cfg, self.chain, dtype=torch.float64)
        self.runtime = osmc.Coordinates.load(str(self.path)) if hasattr(osmc, "Coordinates") else None

    def phis_and_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.runtime is not None:
            return np.asarray(self.runtime.phis(q)), np.asarray(self.runtime.jacobians(q))
        with torch.no_grad():
            phi, n = self.model.phi_and_jacobian(torch.from_numpy(q))
        return phi.numpy(), n.numpy()

    def angles(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Angles (deg) for samples q: "task" (K, m, r) and "self" (K, C(r,2)) in the metric, the same
        with the thesis's normalisation ("task_thesis", "self_thesis"), eq. 5.10 per sample ("loss"),
        and the (K, r) mask of vanishing rows ("vanishing"), whose angles are set to 90° off."""
        batch = self.sampler.batch_at(q)
        _, n = self.phis_and_jacobians(q)
        nt = torch.from_numpy(n)
        vanishing = vanishing_rows(nt, batch.a)
        out: dict[str, np.ndarray] = {"loss": per_sample_loss(batch.j, nt, batch.a).numpy(), "vanishing": vanishing}
        r = n.shape[1]
        i, j = np.tril_indices(r, -1)
        for suffix, norm in (("", "metric"), ("_thesis", "thesis")):
            task = angles_deg(task_cosines(batch.j, nt, batch.a, norm)).numpy()
            task[np.broadcast_to(vanishing[:, None, :], task.shape)] = 0.0  # undefined: counted 90° off
            out["task" + suffix] = task
            if r >= 2:
                c = angles_deg(self_cosines(nt, batch.a, norm)).numpy()[:, i, j]  # (K, C(r,2))
                c[vanishing[:, i] | vanishing[:, j]] = 0.0
                out["self" + suffix] = c
        return out


def vanishing_rows(n: torch.Tensor, a: torch.Tensor | None) -> np.ndarray:
    """(K, r) mask: row j of N at sample k vanishes (A-norm zero or below VANISHING_ROW_FRACTION of the
    row's median A-norm over the samples)."""
    an = n if a is None else n @ a
    norms = torch.sqrt((n * an).sum(-1).clamp_min(0.0)).numpy()  # (K, r)
    med = np.median(norms, axis=0, keepdims=True)
    return ~(norms > VANISHING_ROW_FRACTION * med) | ~(norms > 0.0)


def deviation_stats(angles: np.ndarray) -> dict[str, float]:
    dev = np.abs(angles.ravel() - 90.0)
    return {
        "median_abs_dev_deg": float(np.median(dev)),
        "p5_abs_dev_deg": float(np.percentile(dev, 5)),
        "p95_abs_dev_deg": float(np.percentile(dev, 95)),
        "mean_abs_dev_deg": float(dev.mean()),
        "max_abs_dev_deg": float(dev.max()),
        "fraction_within_1deg": float((dev <= 1.0).mean()),
        "fraction_within_5deg": float((dev <= 5.0).mean()),
        "pairs": int(dev.size),
    }


def evaluate(model_path: str | Path, out: str | Path | None = None, samples: int | None = None, figures: bool = True,
             update_model: bool = False, force: bool = False) -> dict[str, Any]:
    """Evaluate the model at ``model_path`` and return the numbers. The model is only read, and nothing is
    written unless ``out`` is given: then the evaluation goes to that JSON file and its figures beside it
    (:func:`figure_names`), each file replaced atomically, after :func:`check_evaluation_target` (which
    ``force`` relaxes). ``update_model`` (the trainer, on its own fresh output) also merges the numbers
    into the model's metadata, rewriting the file atomically with its tensors unchanged."""
    ev = Evaluator(model_path)
    out_path = None if out is None else Path(out)
    if out_path is not None:
        check_evaluation_target(out_path, ev.path, samples, force)
    cfg, count = ev.cfg, samples or ev.cfg.eval_samples
    if count <= 0:
        raise ConfigError(f"samples must be positive (got {count})")
    q_all = ev.sampler.configurations(count, derive_seed(cfg.seed, STREAM_EVAL, 0), threshold=0.0, use_region=False)
    q_train = ev.sampler.configurations(count, derive_seed(cfg.seed, STREAM_EVAL, 1))
    sets = {"all": ev.angles(q_all), "training": ev.angles(q_train)}
    result: dict[str, Any] = {
        "model": ev.path.name,
        "n_source": "osmc.Coordinates" if ev.runtime is not None else "torch (osmc.Coordinates unavailable)",
        "samples": count,
        "angle_definition": "arccos(v_i^T A n_j / sqrt(v_i^T A v_i * n_j^T A n_j)) in degrees (the angle in the metric A), all rows of J against all rows of N",
        "angle_definition_thesis": "arccos(v_i^T A n_j / (|A v_i| |n_j|)) in degrees (thesis eq. 5.10), in the *_thesis entries",
        "loss_definition": "thesis eq. 5.10 (least squares, thesis normalisation, self term weight 1), mean over the samples",
        "sets": {
            "all": {"description": f"bounds only, threshold 0 (near-singular included), {count} samples"},
            "training": {"description": f"training threshold {cfg.threshold} and region {cfg.region()}, {count} samples"},
        },
    }
    for key, res in sets.items():
        entry = result["sets"][key]
        entry["task_vs_self_motion"] = deviation_stats(res["task"])
        entry["task_vs_self_motion_thesis"] = deviation_stats(res["task_thesis"])
        entry["loss"] = float(res["loss"].mean())
        if "self" in res:
            entry["self_motion_vs_self_motion"] = deviation_stats(res["self"])
            entry["self_motion_vs_self_motion_thesis"] = deviation_stats(res["self_thesis"])
        entry["vanishing_row_fraction"] = float(res["vanishing"].mean())
        entry["degenerate"] = bool(res["vanishing"].any())
    # The model's domain is the training distribution: a vanishing row there makes it degenerate.
    result["degenerate"] = result["sets"]["training"]["degenerate"]
    if out_path is not None:
        if figures:
            result["figures"] = [p.name for p in make_figures(ev, sets, out_path)]
        write_text(out_path, json.dumps(result, indent=2) + "\n")
    if update_model:
        keep = ("task_vs_self_motion", "task_vs_self_motion_thesis", "self_motion_vs_self_motion", "self_motion_vs_self_motion_thesis", "loss", "degenerate")
        summary = {k: {f: v[f] for f in keep if f in v} for k, v in result["sets"].items()}
        summary["degenerate"] = result["degenerate"]
        export.update_training_metadata(ev.path, {"evaluation": summary})
    return result


def make_figures(ev: Evaluator, sets: dict[str, dict[str, np.ndarray]], out: Path) -> list[Path]:
    """The figures of an evaluation written to ``out`` (:func:`figure_names`); returns their paths."""
    cfg, n = ev.cfg, ev.chain.dof
    name = f"{cfg.name}: {n}-DoF, task {cfg.task}, metric {cfg.metric}"
    files = figure_names(out, n)
    plots.angle_histogram(
        {"all samples (threshold 0)": sets["all"]["task"], "training region": sets["training"]["task"]},
        files[0],
        f"{name}\nangles between rows of J and N",
    )
    if n == 2:
        isolines(ev, files[1], name)
    elif n == 3:
        self_motion_picture(ev, files[1], name)
    return files


def isolines(ev: Evaluator, path: Path, title: str, points: int = 161) -> None:
    (lo0, hi0), (lo1, hi1) = ev.sampler.bounds
    g0, g1 = np.linspace(lo0, hi0, points), np.linspace(lo1, hi1, points)
    if (lo0, hi0) != (lo1, hi1):
        raise ValueError("isoline plot expects equal bounds for both joints")
    a, b = np.meshgrid(g0, g1)  # rows: q2, cols: q1
    q = np.stack([a.ravel(), b.ravel()], axis=1)
    task_index = 0
    x = np.array([ev.chain.forward_kinematics(qi)[task_index] for qi in q]).reshape(a.shape)
    phi, _ = ev.phis_and_jacobians(q)
    ang = ev.angles(q)["task"][:, 0, 0]
    plots.isolines_2dof(g0, x, phi[:, 0].reshape(a.shape), np.abs(ang - 90.0).reshape(a.shape), path, title + "\nisolines of f and φ")


def self_motion_picture(ev: Evaluator, path: Path, title: str) -> None:
    """Joint-space points on a few self-motion manifolds (thin task-space slabs drawn by the osmc sampler),
    coloured by the first self-motion coordinate."""
    cfg = ev.cfg
    region = cfg.region()
    dims = len(task_letters(cfg.task, cfg.robot))
    if region is None:
        region = [(-0.8, 0.8)] * dims
    targets = []
    fractions = [0.2, 0.5, 0.8] if dims == 1 else [0.3, 0.7]
    if dims == 1:
        targets = [[lo + f * (hi - lo)] for f in fractions for (lo, hi) in region]
    else:
        (lx, hx), (ly, hy) = region[0], region[1]
        targets = [[lx + f * (hx - lx), ly + g * (hy - ly)] for f in fractions for g in fractions]
    pts, cols = [], []
    half = SLAB_HALF_WIDTH if dims == 1 else 4 * SLAB_HALF_WIDTH  # a 2-D window needs a wider box to fill
    for k, t in enumerate(targets):
        slab = [(v - half, v + half) for v in t]
        for per in (1500, 300) if dims == 1 else (300, 100):
            try:
                q = np.asarray(
                    ev.chain.sample_configurations(
                        per, cfg.task, threshold=cfg.threshold, bounds=ev.sampler.bounds, region=slab, seed=derive_seed(cfg.seed, STREAM_EVAL, 10 + k)
                    )
                )
                break
            except osmc.OsmcError:  # the sampler's draw budget ran out for this thin window: try fewer points
                q = None
        if q is None:
            continue
        phi, _ = ev.phis_and_jacobians(q)
        pts.append(q)
        cols.append(phi[:, 0])
    if not pts:
        return
    plots.scatter_3d(
        np.concatenate(pts), np.concatenate(cols), path, title + f"\nself-motion manifolds at {cfg.task} = {np.round(targets, 2).tolist()}", "ξ₁ = φ₁(q)"
    )
