"""The sections of thesis chapter 7 and the run overview: OSMC against the null-space projector
and the naive augmentation (on the schedule of (b) and across model 5's domain), square tracing
(Fig. 7.2), the passive pendulum and the table of every run."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .base import DECOUPLING_RATIO, RETURN_TOL, ROOT, Report, Section, fmt, guarded, plt
from .runs import Run, coupling_per_rad, not_run, peak, phases, shade_phases


def section_baselines(rep: Report, runs: dict[str, Run]) -> None:
    s = rep.add(Section(
        "OSMC against the null-space projection baseline and the naive augmentation (ch. 7)",
        "The schedule of (b), ζ = 0.7: OSMC (`b_interleaved_3dof_zeta07`, model 5), the null-space projection "
        "τ = Jᵀf + (I − JᵀJ^{M#ᵀ})τ₀ + g with a joint impedance τ₀ on ξ = (q₂, q₃) (`e_nullspace_interleaved_3dof`, "
        "eq. 3.33/7.1), and the naive augmentation ξ = (q₂, q₃) without projection (`e_naive_joint_subset_3dof`). "
        "ξ has different units in the three (learned vs rad), so task coupling is also given per radian of joint motion.",
    ))
    names = [("b_interleaved_3dof_zeta07", "OSMC"), ("e_nullspace_interleaved_3dof", "null-space projection"), ("e_naive_joint_subset_3dof", "naive ξ = q_k")]
    tab = [
        "| controller | peak ‖x − x_set‖ in ξ jumps (m) | per rad of joint motion (m/rad) | peak ‖ξ − ξ_set‖ in x jumps | ξ settling (max, s) |",
        "|---|---|---|---|---|",
    ]
    vals = {}
    for n, lab in names:
        if n not in runs or not runs[n].ok:
            s.missing(lab, "—", runs[n].why if n in runs else "scenario file missing")
            continue
        r = runs[n]
        st = [p["settling_time"] for p in phases(r, "self_only")]
        stxt = "never (within phase)" if any(x is None for x in st) else fmt(max(st) if st else None)
        vals[lab] = (peak(r, "self_only", "peak_task_deviation"), coupling_per_rad(r))
        tab.append(f"| {lab} | {fmt(vals[lab][0])} | {fmt(vals[lab][1])} | {fmt(peak(r, 'task_only', 'peak_self_deviation'))} | {stxt} |")
    s.tables.append("\n".join(tab))
    if "OSMC" in vals and "naive ξ = q_k" in vals and vals["OSMC"][1] and vals["naive ξ = q_k"][1]:
        r = vals["OSMC"][1] / vals["naive ξ = q_k"][1]
        s.row(
            "task coupling of ξ jumps, OSMC vs naive (per rad)",
            'naive joint-subset coordinates "do not provide dynamical decoupling" (sec. 7.4)',
            f"OSMC/naive = {r:.2f}",
            "yes" if r <= DECOUPLING_RATIO else f"no: OSMC couples {r:.2f}× as much as naive",
        )
    if "OSMC" in vals and "null-space projection" in vals and vals["OSMC"][1] and vals["null-space projection"][1]:
        r = vals["OSMC"][1] / vals["null-space projection"][1]
        s.row(
            "task coupling of ξ jumps, OSMC vs null-space projection (per rad), schedule of (b)",
            'the two "work equally well" (ch. 7); goal: OSMC at most 2× the projector',
            f"OSMC/null-space = {r:.2f} (the projector commanded to the configuration OSMC reaches)",
            ("yes: within 2×" if r <= 2 else f"no: OSMC couples {r:.1f}× more")
            + "; across model 5's domain see \"OSMC against the null-space projector across model 5's domain\"",
        )
    guarded("baseline figure", s, lambda: fig_baselines(rep, s, runs, names))


def section_domain_decoupling(rep: Report, models_dir: Path, fast: bool) -> None:
    """OSMC against the projector on random starts and schedules across model 5's domain
    (scripts/decoupling.py: both controllers make the same reconfigurations)."""
    s = rep.add(
        Section(
            "OSMC against the null-space projector across model 5's domain",
            "`scripts/decoupling.py`: random start configurations drawn from model 5's domain (the middle half of its joint "
            "box and of its task band), each with an interleaved schedule like (b) — Δx = ±0.1, a random ξ jump of norm 0.4, "
            "x back, ξ back — run under OSMC (augmented impedance, no projector) and under the dynamically consistent "
            "null-space projector (eq. 3.33) commanded to the *same joint configurations* the OSMC run reached, same gains "
            "(K_x = 50, K = 5), ζ = 0.7. Measure: peak task deviation per radian of joint reconfiguration in the ξ-only phases. "
            "The headline is speed-matched (K_ξ of the OSMC run scaled so that both reach the same peak joint speed); a control run "
            "repeats it under projected OSMC (`projected_osmc`, the ξ torque through the dynamically consistent projector, eq. 7.5: "
            "τ_self = Nᵀη − Jᵀ Λ J M⁻¹ Nᵀη), i.e. with the fit error's task part removed, as with exactly orthogonal coordinates.",
        )
    )
    model = models_dir / "m5_3dof_x_inverse_mass" / "model.safetensors"
    if not model.is_file():
        s.missing("OSMC vs projector across the domain", "comparable", f"{model} missing")
        return
    trials = 1 if fast else 12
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
    tab = [
        "| trial | q₀ | Δx | Δξ | OSMC (m/rad) | projector (m/rad) | ratio | ratio, exact orthogonality | ratio at equal K_ξ |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i, t in enumerate(res["trials"], 1):
        ex = "—" if t.get("exact_ratio") is None else f"{t['exact_ratio']:.2f}"
        tab.append(
            f"| {i} | {[round(v, 2) for v in t['q0']]} | {t['dx']:+.2f} | {[round(v, 2) for v in t['dxi']]} | {fmt(t['osmc_per_rad'])} | "
            f"{fmt(t['nullspace_per_rad'])} | {t['ratio']:.2f} | {ex} | {t['equal_gain_ratio']:.2f} |"
        )
    s.tables.append("\n".join(tab))
    worst = max(ratios)
    within = sum(r <= 2.0 for r in ratios)
    s.row(
        "task coupling of ξ jumps per rad, OSMC / null-space projector, across the domain (speed-matched)",
        'the two "work equally well" (ch. 7); goal: OSMC at most 2× the projector',
        f"{len(ratios)} trials: median {float(np.median(ratios)):.2f}, worst {worst:.2f}, {within}/{len(ratios)} within 2×",
        "yes" if worst <= 2.0 else f"no: worst trial {worst:.2f}×",
    )
    eq = [t["equal_gain_ratio"] for t in res["trials"]]
    s.row(
        "the same at equal nominal stiffness (K_ξ = K₀ = 5)",
        "(same gains)",
        f"median {float(np.median(eq)):.2f}, worst {max(eq):.2f}: the OSMC run moves faster (its damping is designed on Λ_a, the "
        "projector's on diag M), and the coupling per rad grows with the speed",
        "—",
    )
    if exact:
        ex_within = sum(r <= 2.0 for r in exact)
        s.row(
            "control run: the speed-matched OSMC schedule with exact orthogonality (the fit error J M⁻¹ Nᵀη projected out)",
            "what is left when the coordinates are perfect",
            f"median {float(np.median(exact)):.2f}, worst {max(exact):.2f}, {ex_within}/{len(exact)} within 2×",
            (
                f"learned/exact {float(np.median(ratios)) / float(np.median(exact)):.2f} in median: the learned coordinates couple "
                "about as much as exact ones; the rest is the path (J̇q̇ − J M⁻¹ C q̇ along the joint motion the ξ controller makes, "
                "quadratic in q̇ and direction-dependent), which neither controller compensates"
            )
            if float(np.median(ratios)) <= 1.25 * float(np.median(exact))
            else f"learned/exact {float(np.median(ratios)) / float(np.median(exact)):.2f} in median: the fit error still adds to the coupling",
        )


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
    s = rep.add(
        Section(
            "Square tracing, 10 cycles (sec. 7.1, Fig. 7.2)",
            "`f_square_pseudoinverse` (q̇ = J⁺(ẋ_d + k(x_d − f)), eq. 7.3) and `f_square_augmented_inverse` "
            "(q̇ = J_a⁻¹[ẋ_d + k(x_d − f); 0], eq. 7.4, ξ open loop, model 4). Drift = ‖q(t_{k+1}) − q(t_k)‖ "
            "between the configurations at consecutive cycle starts.",
        )
    )
    res = {}
    for n, lab, claim in [
        ("f_square_pseudoinverse", "J⁺", "configuration drifts from cycle to cycle"),
        ("f_square_augmented_inverse", "J_a⁻¹", "returns to the same configuration every cycle"),
    ]:
        if not_run(s, runs, [n], f"drift per cycle, {lab}", claim):
            continue
        cyc = runs[n].metrics.get("cycles") or {}
        jd = cyc.get("joint_distance") or []
        if not jd:
            s.missing(f"drift per cycle, {lab}", claim, "no cycle metrics (run shorter than one cycle?)")
            continue
        res[lab] = (n, jd, cyc.get("distance_from_start") or [])
        mean = float(np.mean(jd))
        last = (cyc.get("distance_from_start") or [float("nan")])[-1]
        ours = f"mean {fmt(mean)} rad/cycle (max {fmt(max(jd))}, {len(jd)} cycles; after the last: {fmt(last)} rad from the start)"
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
    s.figures.append(
        ("square_tracing.png", "Square tracing (Fig. 7.2): configurations at the start of every cycle (colour: cycle number) and the drift per cycle")
    )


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
    s.row(
        "max abs(E − E(0)) over the run",
        "(RK4 [26], non-stiff)",
        f"{fmt(ed.get('max_abs'))} J (relative {fmt(rel)})",
        "yes" if rel < 1e-5 else "partly: above 10⁻⁵ relative",
    )


def section_runs_table(rep: Report, runs: dict[str, Run]) -> tuple[float, float]:
    s = rep.add(
        Section("All scenario runs", "Every scenario of `scenarios/` (plus the generated naive 4-DoF comparison), full length, as run by this command.")
    )
    tab = ["| scenario | status | simulated (s) | steps | wall (s) | × real time |", "|---|---|---|---|---|---|"]
    sim_t = wall = 0.0
    for n, r in runs.items():
        if r.ok:
            w = float(r.metrics.get("wall_time", r.wall)) or r.wall
            sim_t += r.duration
            wall += w
            tab.append(
                f"| `{n}` | ok{' (' + r.why + ')' if r.why else ''} | {fmt(r.duration)} | {r.steps} | {w:.2f} | {fmt(r.duration / w if w > 0 else None)} |"
            )
        else:
            tab.append(f"| `{n}` | not available: {r.why} | | | | |")
    s.tables.append("\n".join(tab))
    return sim_t, wall
