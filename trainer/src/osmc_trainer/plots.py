"""Figures: loss curves (thesis Fig. 5.4), angle histograms (Fig. 6.3), 2-DoF isolines (Fig. 6.4) and
3-DoF self-motion pictures (Fig. 6.5/6.6). matplotlib with the Agg backend (no display)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .files import atomic_write  # noqa: E402


def _save(fig: Any, path: str | Path) -> None:
    """PNG, written atomically (a reader sees the old figure or the new one)."""
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))


def loss_curves(rows: list[dict[str, Any]], path: str | Path, title: str) -> None:
    steps = [r["step"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.semilogy(steps, [r["train_loss"] for r in rows], label="training loss (epoch mean)")
    ax.semilogy(steps, [r["val_loss"] for r in rows], label="validation loss (fresh samples)")
    ax.set_xlabel("Adam step")
    ax.set_ylabel("loss L(θ), eq. 5.11")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def angle_histogram(sets: dict[str, np.ndarray], path: str | Path, title: str) -> None:
    """Histograms of the angle between rows of J and rows of N under the metric, in degrees."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    bins = np.linspace(0.0, 180.0, 181)
    for label, angles in sets.items():
        ax.hist(angles.ravel(), bins=bins, histtype="step", linewidth=1.4, label=f"{label} ({angles.size} pairs)")
    ax.set_yscale("log")
    ax.set_xlim(45, 135)
    ax.axvline(90.0, color="k", linewidth=0.6)
    ax.set_xlabel("angle between rows of J and N under the metric A [deg]")
    ax.set_ylabel("count")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def isolines_2dof(grid: np.ndarray, x: np.ndarray, xi: np.ndarray, deviation: np.ndarray, path: str | Path, title: str) -> None:
    """Fig. 6.4: isolines of f (task x) and of φ over the joint square, |angle − 90°| as background."""
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    mesh = ax.pcolormesh(grid, grid, deviation, cmap="Greys", vmin=0.0, vmax=20.0, shading="auto")
    fig.colorbar(mesh, ax=ax, label="|angle(J, N) − 90°| [deg] (clipped at 20°)")
    ax.contour(grid, grid, x, levels=15, colors="tab:blue", linewidths=0.8, linestyles="solid")
    ax.contour(grid, grid, xi, levels=25, colors="tab:orange", linewidths=0.8, linestyles="solid")
    ax.plot([], [], color="tab:blue", label="isolines of x = f(q)")
    ax.plot([], [], color="tab:orange", label="isolines of ξ = φ(q)")
    ax.set_xlabel("q₁ [rad]")
    ax.set_ylabel("q₂ [rad]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_aspect("equal")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def scatter_3d(points: np.ndarray, colour: np.ndarray, path: str | Path, title: str, colour_label: str) -> None:
    """Fig. 6.5/6.6: joint-space points on self-motion manifolds, coloured by a self-motion coordinate."""
    fig = plt.figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(points[:, 0], points[:, 1], points[:, 2], c=colour, s=2, cmap="viridis")
    fig.colorbar(sc, ax=ax, shrink=0.7, label=colour_label)
    ax.set_xlabel("q₁ [rad]")
    ax.set_ylabel("q₂ [rad]")
    ax.set_zlabel("q₃ [rad]")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def front_figure(doc: dict[str, Any], path: str | Path) -> None:
    """The accuracy–cost front (``front.json``): the metric angle (median, p95) and the eq. 5.10 loss
    against the multiply–adds of φ + N, log–log; the reference as a star, architectures no worse than
    it in every statistic filled, the others hollow."""
    points, ref = doc["points"], doc.get("reference")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    panels = ((axes[0], (("median", "o", "median"), ("p95", "s", "p95")), "|angle − 90°| in the metric [deg]"),
              (axes[1], (("loss", "o", "eq. 5.10 loss"),), "eq. 5.10 loss"))
    for ax, series, ylabel in panels:
        for key, marker, name in series:
            xs = [p["macs_phi_n"] for p in points]
            ys = [p[key] for p in points]
            filled = [bool(p.get("no_worse")) for p in points]
            line = ax.plot(xs, ys, linestyle="none", marker=marker, markerfacecolor="none", label=name)[0]
            ax.plot([x for x, f in zip(xs, filled) if f], [y for y, f in zip(ys, filled) if f], linestyle="none", marker=marker,
                    color=line.get_color())
            for p in points:
                ax.annotate("×".join(str(w) for w in p["widths"][1:-1]), (p["macs_phi_n"], p[key]), fontsize=6,
                            xytext=(3, 2), textcoords="offset points")
            if ref is not None:
                ax.plot([ref["macs_phi_n"]], [ref[key]], marker="*", markersize=12, color=line.get_color(), linestyle="none")
                ax.axhline(ref[key], color=line.get_color(), linewidth=0.6, alpha=0.5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("multiply–adds per φ + N")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8, title="★ reference (thesis-sized), ● no worse", title_fontsize=7)
    fig.suptitle(f"{doc['config']}: accuracy against cost on fresh samples of the model's domain", fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
