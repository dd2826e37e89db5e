"""Closed-loop parts of the report beyond the main chapter-6 figures.

* which disturbing acceleration of eq. 6.5 dominates, phase by phase (the thesis reads Fig. 6.10/6.13
  as "dominated by J̇q̇");
* Fig. A.5 / A.6: the long run of Fig. 6.13 at ζ = 1.0 and ζ = 0.3;
* the feed-forward control experiment: eq. 6.12 with the naive ξ = (q₂, q₃) beside the learned ξ;
* Fig. 7.1: the joint configuration returning after the loop q₀ → q₁ → q₂ → q₃ → q₀;
* Fig. 7.3: the joint-space spring under the projector against the geodetic spring of OSMC;
* animations of the arm (GIF) for the demo and for square tracing.

Every number comes from the simulator's logs and metrics of this run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .base import ROOT, Section, fmt, guarded, plt
from .runs import coupling_per_rad, fig_panels, not_run, peak, plot_module

#: The three terms of eq. 6.5 as logged (docs/logs.md), with their names in the report.
TERMS = (("xdd_curv", "ẍ_curv = J̇q̇"), ("xdd_cc", "ẍ_CC = J M⁻¹ C q̇"), ("xdd_err", "ẍ_err = J M⁻¹ τ_self"))
#: A loop "returns" when ‖q(end) − q₀‖ is below this (rad), as in the square-tracing section.
RETURN_TOL = 1e-3
#: GIF settings: small frames, so that the animations stay a few hundred kB in the repository.
GIF_FPS, GIF_SPEED, GIF_DPI = 10, 2.0, 55



def phase_terms(run: Any) -> list[dict[str, Any]]:
    """Per phase of a run: the peak of each eq. 6.5 term, the one that dominates, and when each peaks.

    Peaks are of the norm over the task axes, within [start, end) of the simulator's phases."""
    lg = run.log
    out = []
    if lg is None:
        return out
    for p in run.metrics.get("phases", []):
        if p["kind"] not in ("self_only", "task_only"):
            continue
        k = (lg.t >= p["start"]) & (lg.t < p["end"])
        if not k.any():
            continue
        row = {"kind": p["kind"], "start": p["start"], "end": p["end"]}
        for key, _ in TERMS:
            v = np.linalg.norm(lg[key][k], axis=1)
            row[key] = float(v.max())
            row[key + "_t"] = float(lg.t[k][int(np.argmax(v))] - p["start"])
        row["dominant"] = max((key for key, _ in TERMS), key=lambda key: row[key])
        out.append(row)
    return out


def dominance_summary(rows: list[dict[str, Any]]) -> str:
    """"ξ-only phases: ẍ_err largest in 3/4, …; x-only phases: …" for a verdict cell."""
    names = dict(TERMS)
    parts = []
    for kind, label in (("self_only", "ξ-only phases"), ("task_only", "x-only phases")):
        ph = [r for r in rows if r["kind"] == kind]
        if not ph:
            continue
        counts = {key: sum(r["dominant"] == key for r in ph) for key, _ in TERMS}
        best = max(counts, key=lambda key: counts[key])
        parts.append(f"{label}: {names[best].split(' =')[0]} largest in {counts[best]}/{len(ph)}")
    return "; ".join(parts)


def section_control(rep: Any, runs: dict[str, Any], fast: bool) -> None:
    s = rep.add(Section(
        "Coupling terms per phase, the long runs at ζ = 1.0 / 0.3, feed-forward control, the loop, springs, animations "
        "(Fig. 6.10/6.13 reading, Fig. A.5, A.6, 7.1, 7.3, eq. 7.5)",
        "Per-phase peaks of the three disturbing task accelerations of eq. 6.5 in the feedback-only runs; the long run "
        "of Fig. 6.13 repeated at ζ = 1.0 and 0.3 (`c_long_3dof_zeta10`, `c_long_3dof_zeta03`); the feed-forward "
        "controller (eq. 6.12) with the naive ξ = (q₂, q₃) (`d_feedforward_joint_subset_3dof`) beside the learned ξ; "
        "the loop of Fig. 7.1; the joint-space spring of the projector against the geodetic spring; GIFs of the arm.",
    ))
    guarded("eq. 6.5 terms per phase", s, lambda: part_terms(s, runs))
    guarded("Fig. A.5 / A.6", s, lambda: part_long_zetas(rep, s, runs))
    guarded("feed-forward control experiment", s, lambda: part_ff_joint_subset(s, runs))
    guarded("Fig. 7.1", s, lambda: part_loop(rep, s, runs))
    guarded("Fig. 7.3", s, lambda: part_springs(rep, s))
    guarded("animations", s, lambda: part_gifs(rep, s, runs, fast))


def part_terms(s: Any, runs: dict[str, Any]) -> None:
    names = [n for n in ("b_interleaved_3dof_zeta07", "c_long_3dof", "c_long_3dof_zeta10", "c_long_3dof_zeta03") if n in runs and runs[n].ok]
    if not names:
        s.missing("eq. 6.5 terms per phase", "J̇q̇ dominates", "none of the feedback-only runs is available")
        return
    tab = ["| run | phase | kind | peak ‖ẍ_curv‖ (at s) | peak ‖ẍ_CC‖ (at s) | peak ‖ẍ_err‖ (at s) | largest |", "|---|---|---|---|---|---|---|"]
    every: list[dict[str, Any]] = []
    for n in names:
        rows = phase_terms(runs[n])
        every += rows
        for r in rows:
            cells = " | ".join(f"{fmt(r[k])} ({r[k + '_t']:.2f})" for k, _ in TERMS)
            tab.append(f"| {n} | {r['start']:.1f}–{r['end']:.1f} s | {r['kind'].replace('_', '-')} | {cells} | {dict(TERMS)[r['dominant']].split(' =')[0]} |")
    s.tables.append("Peak disturbing task accelerations (m/s²) per phase, and how long after the jump each peaks:\n\n" + "\n".join(tab))
    selfp = [r for r in every if r["kind"] == "self_only"]
    taskp = [r for r in every if r["kind"] == "task_only"]
    err_first = sum(r["xdd_err_t"] < r["xdd_curv_t"] for r in selfp)
    vel_wins = sum(max(r["xdd_curv"], r["xdd_cc"]) > r["xdd_err"] for r in selfp)
    curv_all = sum(r["dominant"] == "xdd_curv" for r in every)
    if curv_all == len(every):
        holds = "yes: J̇q̇ is the largest in every phase"
    else:
        holds = (f"partly: J̇q̇ is the largest in {curv_all}/{len(every)} phases ({sum(r['dominant'] == 'xdd_curv' for r in taskp)}/{len(taskp)} x-only). "
                 f"In ξ-only phases the two velocity terms J̇q̇ and J M⁻¹C q̇ (both quadratic in q̇, of opposite sign in ẍ) exceed the fit "
                 f"error in {vel_wins}/{len(selfp)}; the fit-error term peaks at the jump itself ({err_first}/{len(selfp)} before ẍ_curv), where "
                 "the ξ spring force η is largest and q̇ still zero, and the velocity terms later. In x-only phases η is small (ξ held)")
    s.row("which eq. 6.5 term dominates, per phase (feedback only, model 5)",
          "\"the major contribution … is the acceleration corresponding to the self-motion manifold curvature\" (Fig. 6.10, 6.13)",
          dominance_summary(every) + f" (over {', '.join(names)})", holds)


def part_long_zetas(rep: Any, s: Any, runs: dict[str, Any]) -> None:
    trio = [("c_long_3dof_zeta10", 1.0, "Fig. A.5"), ("c_long_3dof", 0.7, "Fig. 6.13"), ("c_long_3dof_zeta03", 0.3, "Fig. A.6")]
    ok = [(n, z, f) for n, z, f in trio if n in runs and runs[n].ok]
    for n, z, f in trio:
        if (n, z, f) not in ok:
            s.missing(f"{f}: long run at ζ = {z}", "—", runs[n].why if n in runs else "scenario file missing")
    if not ok:
        return
    pk = {z: peak(runs[n], "self_only", "peak_task_deviation") for n, z, _ in ok}
    speed = {}
    for n, z, _ in ok:
        lg = runs[n].log
        speed[z] = float(np.abs(lg["qd"]).max()) if lg is not None else None
    ours = ", ".join(f"ζ = {z}: {fmt(pk[z])} m (peak |q̇| {fmt(speed[z])} rad/s)" for _, z, _ in ok)
    trend = None
    if all(pk.get(z) is not None for z in (1.0, 0.7, 0.3)):
        trend = pk[1.0] <= pk[0.7] <= pk[0.3]
    s.row("Fig. A.5 / A.6: peak ‖x − x_set‖ in the ξ jumps of the long run", "lower ζ: faster, larger disturbances; ζ = 1.0 decouples better (sec. 6.3)",
          ours, "—" if trend is None else ("yes" if trend else "no: not monotone in ζ"))
    for n, z, f in ok:
        if f == "Fig. 6.13":
            continue
        guarded(f"{f} figure", s, lambda n=n, z=z, f=f: fig_panels(rep, s, runs[n], f"long_3dof_zeta{int(round(10 * z)):02d}_panels.png",
                                                                          f"{f}: feedback only, all coordinates, ζ = {z}"))


def part_ff_joint_subset(s: Any, runs: dict[str, Any]) -> None:
    pairs = [("d_feedforward_interleaved_3dof", "learned ξ (model 5)", "b_interleaved_3dof_zeta07"),
             ("d_feedforward_joint_subset_3dof", "naive ξ = (q₂, q₃)", "e_naive_joint_subset_3dof")]
    got = {}
    for ff, lab, fb in pairs:
        if not_run(s, runs, [ff, fb], f"feed-forward with {lab}", "—"):
            continue
        got[lab] = (coupling_per_rad(runs[ff]), coupling_per_rad(runs[fb]),
                    peak(runs[ff], "task_only", "peak_self_deviation"), peak(runs[fb], "task_only", "peak_self_deviation"))
    if len(got) < 2:
        return
    (lff, lfb, _, lxfb), (nff, nfb, _, nxfb) = got["learned ξ (model 5)"], got["naive ξ = (q₂, q₃)"]
    s.row("feed-forward (6.12): task coupling of ξ jumps per rad, learned vs naive ξ",
          "\"almost perfect decoupling\" with feed-forward (Fig. 6.16)",
          f"learned {fmt(lff)} m/rad, naive {fmt(nff)} m/rad (feedback only: learned {fmt(lfb)}, naive {fmt(nfb)})",
          "the feed-forward decouples any full-rank coordinates with an exact model: "
          + ("the naive ξ decouple at least as well under it" if (nff or 0) <= (lff or 0) else "here the learned ξ decouple better even under it"))
    s.row("what the learned coordinates add", "orthogonal coordinates decouple without a projector (ch. 7)",
          f"without feed-forward: learned/naive coupling {fmt((lfb or 0) / nfb if nfb else None)}; ξ disturbed by x jumps: learned {fmt(lxfb)}, "
          f"naive {fmt(nxfb)} (feedback only)",
          "decoupling from feedback alone (J, N and g; no M, C or Ṅq̇ in the loop) and a potential on the self-motion "
          "manifolds; under feed-forward their fit error is the only coupling left" if lff and nff is not None and lff > (nff or 0) else "decoupling "
                                                                                                                                         "from feedback alone")


def part_loop(rep: Any, s: Any, runs: dict[str, Any]) -> None:
    """Fig. 7.1b: the configurations at the ends of the four phases of (d) and the return to q₀."""
    import osmc

    chain = osmc.PlanarChain.from_urdf(str(ROOT / "models" / "urdf" / "planar3.urdf"))
    tab = ["| run | ‖q(end) − q₀‖ (rad) | returns? |", "|---|---|---|"]
    best = None
    for n in ("d_feedforward_interleaved_3dof", "b_interleaved_3dof_zeta07", "e_nullspace_interleaved_3dof"):
        if n not in runs or not runs[n].ok or runs[n].log is None:
            continue
        lg = runs[n].log
        ends = [p["start"] for p in runs[n].metrics["phases"][1:]] + [float(lg.t[-1])]
        qs = [lg["q"][min(int(np.searchsorted(lg.t, t - 1e-9)), len(lg.t) - 1)] for t in ends]
        d = float(np.linalg.norm(lg["q"][-1] - lg["q"][0]))
        tab.append(f"| {n} | {fmt(d)} | {'yes' if d < RETURN_TOL else 'no'} |")
        if best is None:
            best = (n, qs, d)
    if best is None:
        s.missing("Fig. 7.1: the loop returns", "q₀ → q₁ → q₂ → q₃ → q₀", "no run of the schedule of (b)/(d)")
        return
    s.tables.append("The loop of Fig. 7.1 (x jump, ξ₁ jump, x back, ξ₁ back):\n\n" + "\n".join(tab))
    n, qs, d = best
    s.row("Fig. 7.1: after the loop q₀ → q₁ → q₂ → q₃ → q₀ the start configuration is reached again", "yes (ξ is a potential)",
          f"{n}: ‖q(end) − q₀‖ = {fmt(d)} rad", "yes" if d < RETURN_TOL else f"no: {fmt(d)} rad off")
    p = plt()
    fig, ax = p.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [1, 1.5]})
    labels = ["q₀", "q₁ (after x jump)", "q₂ (after ξ₁ jump)", "q₃ (x back)", "end (ξ₁ back)"]
    colors = ["k", "tab:blue", "tab:orange", "tab:green", "tab:red"]
    for q, lab, c in zip(qs, labels, colors):
        pts = np.asarray(chain.joint_positions(q))
        ax[0].plot(pts[:, 0], pts[:, 1], marker="o", color=c, lw=2, ms=4, label=lab, alpha=0.8, ls="--" if lab.startswith("end") else "-")
    ax[0].set_aspect("equal")
    ax[0].set_title("Fig. 7.1b: arm at the phase ends")
    ax[0].legend(fontsize=7, loc="lower left")
    lg = runs[n].log
    ax[1].plot(lg["q"][:, 1], lg["q"][:, 2], color="tab:red", lw=1.2, label="joint path (q₂, q₃)")
    for q, lab, c in zip(qs, labels, colors):
        ax[1].plot(q[1], q[2], "o", color=c, ms=7, label=lab)
    ax[1].set_xlabel("q₂ (rad)")
    ax[1].set_ylabel("q₃ (rad)")
    ax[1].set_title(f"{n}: joint path; ‖q(end) − q₀‖ = {fmt(d)} rad", fontsize=10)
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "loop_fig71.png")
    p.close(fig)
    s.figures.append(("loop_fig71.png", "Fig. 7.1b: the configurations after each phase of the interleaved loop and the return to q₀"))


def part_gifs(rep: Any, s: Any, runs: dict[str, Any], fast: bool) -> None:
    """GIFs of the demo (d_feedforward_long_3dof) and of square tracing, from the /arm scene messages."""
    mod = plot_module()
    for n, what in (("d_feedforward_long_3dof", "the demo (`osmc demo`: feed-forward + prefilter, model 5, all coordinates)"),
                    ("f_square_augmented_inverse", "square tracing with the augmented inverse (eq. 7.4, model 4)")):
        if n not in runs or not runs[n].ok or runs[n].log is None:
            s.missing(f"animation of {n}", "animated GIFs of the experiments", runs[n].why if n in runs else "scenario file missing")
            continue
        fname = f"{n}.gif"
        import matplotlib

        with matplotlib.rc_context({"figure.dpi": GIF_DPI, "savefig.dpi": GIF_DPI}):
            mod.animate_arm(runs[n].log, rep.fig_dir / fname, fps=GIF_FPS, speed=GIF_SPEED * (4 if fast else 1))
        s.figures.append((fname, f"Animation of {what}, {GIF_SPEED:g}× real time"))


#: Fig. 7.3: the projector's joint spring on (q₁, q₂) pulls toward this (rad), which no configuration
#: on the leaf x = 0 of the 1 m arm reaches (cos q₁ + cos(q₁ + q₂) = 1.78 > 1 + |x|).
SPRING_TARGET = (0.3, 0.3)
SPRING_K, SPRING_T, SPRING_END = 5.0, 1.0, 8.0


def _spring_scenario(name: str, coords: str, kind: str, schedule: str) -> str:
    urdf = ROOT / "models" / "urdf" / "planar3.urdf"
    return "\n".join([
        f'name = "{name}"', 'description = "Fig. 7.3: joint-space spring vs geodetic spring"', f"duration = {SPRING_END}", "step = 0.001",
        "[robot]", f'urdf = "{urdf}"', 'task = "x"', "[coordinates]", coords, "[controller]", f'kind = "{kind}"',
        "stiffness_x = 50.0", f"stiffness_xi = {SPRING_K}", "damping_ratio = 0.7",
        "[initial]", "x0 = [0.0]", "q_guess = [0.85, 1.28, -0.42]", "[[schedule]]", f"t = {SPRING_T}", schedule,
    ]) + "\n"


def part_springs(rep: Any, s: Any) -> None:
    """Fig. 7.3: a joint spring projected into the null space can stay stretched with no torque left;
    the geodetic spring η = K_ξ(ξ_d − ξ) of OSMC relaxes at the same configuration.

    The projector (eq. 3.33) runs a joint impedance on (q₁, q₂) toward SPRING_TARGET while x = 0 is held;
    the target is not on the leaf, so the arm stops where the projected torque (I − JᵀJ^{M#ᵀ})τ₀ vanishes
    with τ₀ = K(q_d − q) ≠ 0 — the last link parallel to x (∂x/∂q₃ = 0). OSMC (model 5) is then commanded
    to ξ_d = φ(q_f) of that very configuration from the same start."""
    import tempfile

    import osmc

    model = ROOT / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"
    if not model.is_file():
        s.missing("Fig. 7.3: joint-space spring vs geodetic spring", "the projected spring stays stretched", f"{model} missing")
        return
    coords = osmc.Coordinates.load(str(model))
    chain = osmc.PlanarChain.from_urdf(str(ROOT / "models" / "urdf" / "planar3.urdf"))
    with tempfile.TemporaryDirectory(prefix="osmc-springs-") as tmp:
        p = Path(tmp) / "projector.toml"
        p.write_text(_spring_scenario("fig73_projector", 'analytic = "joint_subset"\njoints = [1, 2]', "nullspace", f"xi_d = {list(SPRING_TARGET)}"))
        a = osmc.simulate(str(p))
        if a["failure"] is not None:
            raise RuntimeError(f"projector run failed: {a['failure']}")
        qf = a["arrays"]["q"][-1]
        p = Path(tmp) / "osmc.toml"
        xi_f = [float(v) for v in coords.phi(qf)]
        p.write_text(_spring_scenario("fig73_osmc", f'model = "{model}"', "augmented_impedance", f"xi_d = {xi_f}"))
        b = osmc.simulate(str(p))
        if b["failure"] is not None:
            raise RuntimeError(f"OSMC run failed: {b['failure']}")
    # Projector: the joint spring torque before and after the projection along the run.
    ta, qa = a["arrays"]["t"][:, 0], a["arrays"]["q"]
    e = np.zeros_like(qa)
    e[:, :2] = np.asarray(SPRING_TARGET) - qa[:, :2]
    e[ta < SPRING_T] = 0.0
    tau0 = SPRING_K * e
    jac, minv = np.asarray(chain.jacobians(qa, "x")), np.asarray(chain.inverse_mass_matrices(qa))
    aj = jac @ minv  # (K, 1, n)
    lam = np.linalg.inv(aj @ np.transpose(jac, (0, 2, 1)))
    tau_n = tau0 - np.einsum("kmn,kml,kl->kn", jac, lam @ aj, tau0)
    # OSMC: the geodetic spring's joint torque Nᵀη.
    tb, qb = b["arrays"]["t"][:, 0], b["arrays"]["q"]
    eta = SPRING_K * (b["arrays"]["xi_d"] - b["arrays"]["xi"])
    n_jac = np.asarray(coords.jacobians(qb))
    tau_geo = np.einsum("krn,kr->kn", n_jac, eta)
    stretch = float(np.linalg.norm(e[-1]))
    s.row("Fig. 7.3: joint-space spring under the null-space projection", "stays in a stable equilibrium, no torque τ_N, the spring stays stretched",
          f"at rest (|q̇| ≤ {fmt(float(np.abs(a['arrays']['qd'][-1]).max()))} rad/s): stretch ‖q_d − q‖ = {fmt(stretch)} rad, "
          f"‖τ₀‖ = {fmt(float(np.linalg.norm(tau0[-1])))} N·m but ‖τ_N‖ = {fmt(float(np.linalg.norm(tau_n[-1])))} N·m; "
          f"stored ½K‖e‖² = {fmt(0.5 * SPRING_K * stretch ** 2)} J; q₁ + q₂ + q₃ = {float(qf.sum()):.4f} (π: last link along x)",
          "yes" if stretch > 0.05 and np.linalg.norm(tau_n[-1]) < 1e-3 * max(np.linalg.norm(tau0[-1]), 1e-12) else "no")
    s.row("Fig. 7.3: geodetic spring (OSMC, ξ_d = φ of that configuration)", "generates a joint torque and relaxes",
          f"‖ξ_d − ξ‖ = {fmt(float(np.linalg.norm(eta[-1])) / SPRING_K)}, ‖Nᵀη‖ = {fmt(float(np.linalg.norm(tau_geo[-1])))} N·m at the end; "
          f"‖q − q_f‖ = {fmt(float(np.linalg.norm(qb[-1] - qf)))} rad from the projector's resting configuration",
          "yes" if np.linalg.norm(eta[-1]) < 1e-6 else "no")
    s.row("eq. 7.5: OSMC's Nᵀη projected into the null space", "\"definitely results in a torque not interfering with the task\"",
          "the control run \"exact orthogonality\" of the across-domain section is eq. 7.5 (dynamically consistent projector)",
          "see that section: the coupling left is the path's, not the fit's")
    p = plt()
    fig, ax = p.subplots(1, 2, figsize=(11, 4.6))
    for q, lab, c in ((qa[0], "start q₀", "0.6"), (qf, "rest (both)", "tab:blue")):
        pts = np.asarray(chain.joint_positions(q))
        ax[0].plot(pts[:, 0], pts[:, 1], "-o", color=c, lw=2.5, ms=4, label=lab)
    ghost = np.asarray(chain.joint_positions(np.array([SPRING_TARGET[0], SPRING_TARGET[1], 0.0])))[:3]
    ax[0].plot(ghost[:, 0], ghost[:, 1], "--o", color="tab:red", lw=1.5, ms=3, label="spring target (q₁, q₂)")
    ax[0].axvline(0.0, color="k", lw=0.6, ls=":")
    ax[0].set_aspect("equal")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Fig. 7.3: arm at rest, x = 0 held")
    ax[1].semilogy(ta, np.maximum(np.linalg.norm(tau0, axis=1), 1e-12), label="projector: ‖τ₀‖ = K‖q_d − q‖ (spring)")
    ax[1].semilogy(ta, np.maximum(np.linalg.norm(tau_n, axis=1), 1e-12), label="projector: ‖τ_N‖ after projection")
    ax[1].semilogy(tb, np.maximum(np.linalg.norm(tau_geo, axis=1), 1e-12), label="OSMC: ‖Nᵀη‖ (geodetic spring)")
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("joint torque (N·m)")
    ax[1].set_title("the projected spring stays stretched; the geodetic one relaxes")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(rep.fig_dir / "springs_fig73.png")
    p.close(fig)
    s.figures.append(("springs_fig73.png", "Fig. 7.3: joint-space spring under the null-space projection vs the geodetic spring of OSMC at the same "
                                           "resting configuration"))
