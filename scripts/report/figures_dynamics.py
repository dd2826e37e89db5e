"""The closed-loop thesis figures of the figure section: the numerical stiffness of the
kinematic loop (Fig. 6.7 / A.4), Table 6.2 (configurations for ξ₀ + (iΔ, jΔ) at one tip
position) and the long runs' joint trajectories on the self-motion manifolds (Fig. 6.12 / A.7)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .base import fmt, model_dir, plt
from .figures_geometry import (
    RK4_REAL_LIMIT,
    SCENARIOS,
    TABLE62_DELTA,
    draw_sheets,
    face_on,
    in_domain,
    leaf_sheets,
    load_model,
    missing_row,
    model_domain,
    rel_path,
    table_row,
)


def _scenario(name: str) -> dict[str, Any] | None:
    path = SCENARIOS / f"{name}.toml"
    return tomllib.loads(path.read_text()) if path.is_file() else None


def _gains(sc: dict[str, Any], m: int, r: int) -> np.ndarray:
    c = sc["controller"]
    kx, kxi = c["stiffness_x"], c["stiffness_xi"]
    kx = list(kx) if isinstance(kx, list) else [float(kx)] * m
    kxi = list(kxi) if isinstance(kxi, list) else [float(kxi)] * r
    return np.array(kx + kxi, dtype=float)


def fig_6_7(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.7: numerical stiffness ratio |λ_max|/|λ_min| of Ã(q) = J_aᵀ diag(K_x, K_ξ) J_a (eq. 6.3), model 4"
    thesis = "histogram over random configurations; \"sufficiently non-stiff\" for explicit RK4"
    sc = _scenario("a_kinematic_4dof")
    if sc is None:
        missing_row(s, label, thesis, "scenarios/a_kinematic_4dof.toml missing")
        return
    coords = load_model(s, models_dir, "m4_4dof_xy_identity", label, thesis)
    if coords is None:
        return
    import osmc

    chain, d = coords.chain(), model_domain(coords)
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
    p = plt()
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
    s.figures.append(("fig6_7_stiffness_ratio.png", "Fig. 6.7: histogram of the numerical stiffness ratio of the kinematic loop (eq. 6.3) over "
                                                    "random configurations of model 4's domain, gains of scenario (a)"))
    s.figures.append(("figA_4_eigenvalues.png", "Fig. A.4: histograms of the real parts of the eigenvalues of −Ã(q), sorted by magnitude"))
    table_row(s, label, thesis,
          f"{count} configurations: median {fmt(float(np.median(ratio)))}, 95th percentile {fmt(float(np.percentile(ratio, 95)))}, max "
          f"{fmt(float(ratio.max()))} "
          f"(Ã matches the runtime's KinematicController.linearisation to {fmt(err)})",
          "yes: non-stiff (ratio < 10³)" if np.percentile(ratio, 95) < 1e3 else "no: stiff (95th percentile ≥ 10³)")
    worst = h * float(np.abs(lam[:, 0]).max())
    table_row(s, "Fig. A.4: RK4 stability at the scenario's step — h·max|λ| against the RK4 limit 2.785 on the negative real axis",
          "explicit RK4 suitable",
          f"h = {h:g} s: h·max|λ| = {fmt(worst)} (max |λ| = {fmt(float(np.abs(lam[:, 0]).max()))} 1/s, all eigenvalues real and negative: "
          f"{bool(np.all(np.abs(lam.imag) < 1e-9) and np.all(lam.real < 0))}; slowest mode: median |λ_min| {fmt(float(np.median(np.abs(lam[:, -1]))))} 1/s, "
          f"5th percentile {fmt(float(np.percentile(np.abs(lam[:, -1]), 5)))} 1/s, i.e. time constants up to "
          f"{fmt(1.0 / float(np.percentile(np.abs(lam[:, -1]), 5)))} s "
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


def table_6_2(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = f"Table 6.2: the 4-DoF arm at x₀ = (0.5, 0.5) for ξ = ξ₀ + (iΔ, jΔ), Δ = {TABLE62_DELTA}, i, j ∈ {{−1, 0, 1}}, model 4"
    thesis = "same tip position, visibly different configurations"
    sc = _scenario("a_kinematic_4dof")
    if sc is None:
        missing_row(s, label, thesis, "scenarios/a_kinematic_4dof.toml missing")
        return
    coords = load_model(s, models_dir, "m4_4dof_xy_identity", label, thesis)
    if coords is None:
        return
    import osmc

    chain = coords.chain()
    # q₀ as the simulator finds it (its inverse kinematics from the scenario's q_guess).
    run = osmc.simulate(
        str(SCENARIOS / "a_kinematic_4dof.toml"), model=str(model_dir(models_dir, "m4_4dof_xy_identity") / "model.safetensors"),
        duration=2 * float(sc.get("step", 0.001)),
    )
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
    p = plt()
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
    fig.suptitle(
        f"Table 6.2: model 4, tip at x₀ = (0.5, 0.5) (×), ξ₀ = φ(q₀) = ({xi0[0]:.2f}, {xi0[1]:.2f}), Δ = {D}\n"
        "columns: ξ₁ − Δ, ξ₁, ξ₁ + Δ; rows: ξ₂ + Δ, ξ₂, ξ₂ − Δ; grey: q₀",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "table6_2_configurations.png")
    p.close(fig)
    s.figures.append(
        (
            "table6_2_configurations.png",
            "Table 6.2: configurations of the 4-DoF arm (model 4) for the same tip position x₀ = (0.5, "
            f"0.5) and ξ = ξ₀ + (iΔ, jΔ), Δ = {D}; columns vary ξ₁, rows ξ₂",
        )
    )
    tab = [
        f"Table 6.2 (joint angles q₁…q₄ in rad; columns: ξ₁ offset, rows: ξ₂ offset, Δ = {D}; ξ₀ = φ(q₀) = ({xi0[0]:.3f}, {xi0[1]:.3f}))",
        "",
        "| ξ₂ \\ ξ₁ | −Δ | 0 | +Δ |",
        "|---|---|---|---|",
    ]
    for j in (1, 0, -1):
        cells = [("(" + ", ".join(f"{v:.3f}" for v in grid[(i, j)][0]) + ")") for i in (-1, 0, 1)]
        tab.append(f"| {'+Δ' if j > 0 else ('0' if j == 0 else '−Δ')} | " + " | ".join(cells) + " |")
    s.tables.append("\n".join(tab))
    res = max(v[1] for v in grid.values())
    tips = np.array([np.asarray(chain.forward_kinematics(q))[:2] for q in Q])
    dist = [np.linalg.norm(q - q0) for (k, (q, _)) in grid.items() if k != (0, 0)]
    table_row(
        s,
        label,
        thesis,
        f"max ‖[f; φ](q) − [x₀; ξ]‖ = {fmt(res)}, tip spread {fmt(float(np.abs(tips - x0).max()))} m; joint distance from q₀ "
        f"{min(dist):.2f}–{max(dist):.2f} rad; {int(dom.sum())}/9 inside model 4's domain",
        (
            "yes: same tip, reconfigurations of ≥ 0.3 rad"
            if min(dist) >= 0.3 and res < 1e-6
            else "partly: " + ("Newton did not converge everywhere" if res >= 1e-6 else f"the smallest reconfiguration is only {min(dist):.2f} rad")
        )
        + ("" if dom.all() else f"; {9 - int(dom.sum())} outside the domain (red)"),
    )


# ----------------------------------------------------------------------------------------------
# Fig. 6.12 / A.7: trajectories on the self-motion manifolds (model 5)


def _traj_box(q: np.ndarray, margin: float = 0.5) -> list[tuple[float, float]]:
    """The joint box drawn around a trajectory: its extent plus ``margin`` rad, within [−π, π]."""
    lo = np.maximum(q.min(0) - margin, -np.pi)
    hi = np.minimum(q.max(0) + margin, np.pi)
    return list(zip(lo.tolist(), hi.tolist()))


def fig_6_12(rep: Any, s: Any, models_dir: Path, fast: bool) -> None:
    label = "Fig. 6.12: joint trajectory of the long run (c), first 14 s, on the leaf x = 0"
    thesis = "x_d = 0 held for 14 s while ξ jumps: the trajectory stays on one leaf (passing regions of high curvature)"
    coords = load_model(s, models_dir, "m5_3dof_x_inverse_mass", label, thesis)
    if coords is None:
        return
    import osmc

    chain = coords.chain()
    lengths = np.asarray(chain.lengths)
    model = str(model_dir(models_dir, "m5_3dof_x_inverse_mass") / "model.safetensors")
    dur_c = 2.0 if fast else 14.0
    sc_path = SCENARIOS / "c_long_3dof.toml"
    if not sc_path.is_file():
        missing_row(s, label, thesis, f"{rel_path(sc_path)} missing")
    else:
        run = osmc.simulate(str(sc_path), model=model, duration=dur_c)
        a = run["arrays"]
        t, q, x = a["t"][:, 0], a["q"], a["x"][:, 0]
        box = _traj_box(q)
        sheets = leaf_sheets(lengths, 0.0, box, 40 if fast else 110)
        p = plt()
        fig = p.figure(figsize=(8.5, 7))
        ax = fig.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
        centres = draw_sheets(ax, sheets, "tab:cyan", 0.3)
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
        face_on(ax, box, chain, q, 20.0, 10.0)
        ax.legend(fontsize=8, loc="upper left")
        ax.set_title(
            f"Fig. 6.12: scenario c_long_3dof (model 5, ζ = 0.7), first {dur_c:g} s on the leaf x = 0\n"
            "letters: configurations at the commanded jumps (time of the jump)",
            fontsize=10,
        )
        fig.tight_layout()
        fig.savefig(rep.fig_dir / "fig6_12_trajectory_on_leaf.png")
        p.close(fig)
        s.figures.append(
            (
                "fig6_12_trajectory_on_leaf.png",
                f"Fig. 6.12: joint trajectory of the long run (c) (first {dur_c:g} s, ξ jumps at x_d = "
                "0) drawn on the self-motion manifold x = 0 (exact leaf); labels at the commanded jumps",
            )
        )
        path_len = float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())
        table_row(
            s,
            label,
            thesis,
            f"max |x| = {fmt(float(np.abs(x).max()))} m over {dur_c:g} s while the joints travel {path_len:.2f} rad; "
            f"{100 * float(a['in_domain'][:, 0].mean()):.0f} % of the samples inside model 5's domain",
            f"yes: within {fmt(1000 * float(np.abs(x).max()))} mm of the leaf"
            if np.abs(x).max() < 0.01
            else f"partly: it leaves the leaf by up to {fmt(float(np.abs(x).max()))} m",
        )
    # Fig. A.7: the feed-forward long run on the three leaves it visits.
    label = "Fig. A.7: the feed-forward long run (d) on the three leaves it visits"
    thesis = "joint trajectory on three leaves of the task foliation"
    sc_path = SCENARIOS / "d_feedforward_long_3dof.toml"
    if not sc_path.is_file():
        missing_row(s, label, thesis, f"{rel_path(sc_path)} missing")
        return
    dur_d = 2.0 if fast else None
    run = osmc.simulate(str(sc_path), model=model, duration=dur_d)
    a = run["arrays"]
    t, q, x, xs = a["t"][:, 0], a["q"], a["x"][:, 0], a["x_set"][:, 0]
    leaves = sorted({round(float(v), 6) for v in np.unique(np.round(xs, 6))} | {0.0, 0.15, -0.1})
    box = _traj_box(q)
    p = plt()
    fig = p.figure(figsize=(15, 6.2))
    devs = []
    for k, c in enumerate(leaves[:3] if len(leaves) >= 3 else leaves):
        ax = fig.add_subplot(1, min(3, len(leaves)), k + 1, projection="3d", computed_zorder=False)
        centres = draw_sheets(ax, leaf_sheets(lengths, c, box, 30 if fast else 90), "tab:cyan", 0.28)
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
        face_on(ax, box, chain, q[on] if on.any() else centres, 20.0, 10.0)
        ax.set_title(f"leaf x = {c:+.2f}" + ("" if visited else " (not visited in this run)"), fontsize=10)
    fig.suptitle(
        f"Fig. A.7: scenario d_feedforward_long_3dof (model 5, feed-forward + prefilter), {t[-1]:.0f} s: black while x_set is the leaf's x, grey elsewhere",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(rep.fig_dir / "figA_7_trajectory_three_leaves.png")
    p.close(fig)
    s.figures.append(
        (
            "figA_7_trajectory_three_leaves.png",
            "Fig. A.7: joint trajectory of the feed-forward long run (d) on the three leaves x = −0.1, 0, 0.15 it visits (exact leaves)",
        )
    )
    table_row(
        s,
        label + " — max |x − leaf| while x_set is the leaf, from 1.5 s after arriving",
        thesis,
        "; ".join(f"x = {c:+.2f}: " + (f"{fmt(dv)} m" if dv is not None else "—") + ("" if vis else " (not visited)") for c, vis, _, dv in devs),
        "yes: on the leaves within 1 cm"
        if all(dv is not None and dv < 0.01 for _, vis, _, dv in devs if vis) and all(v for _, v, _, _ in devs)
        else "partly (see the values; fast mode visits one leaf only)"
        if fast
        else "partly: see the values",
    )
