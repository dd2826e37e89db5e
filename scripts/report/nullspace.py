"""Report section: null-space control on 7-DoF arms.

Runs `osmc.nullspace_benchmark` (the library's entry point; `python -m osmc.nullspace_benchmark`)
on the Panda and the xArm7 — every controller of the comparison, the four experiments, the library's
simulator and MuJoCo with the exact model and ±10 % / ±20 % model error — and writes its tables,
the figures of the swing and the goal experiments, and the per-step compute cost measured by the
Rust bench (`benches/BASELINES.md`, group `spatial/panda_nullspace_step`).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from .base import ROOT, Section, guarded, plt, say


def section_nullspace(rep: Any, fast: bool, results: dict[str, list[dict[str, Any]]] | None = None) -> None:
    """The section; `results` (robot → benchmark rows) skips running the benchmark."""
    s = rep.add(Section(
        "Null-space control on 7-DoF arms",
        "Projected OSMC (the ξ torque through the dynamically consistent projector, D_ξ on the projected ξ inertia, "
        "optionally the operational-space velocity compensation μ) against the controllers 7-DoF users run today: "
        "franka_ros's Cartesian impedance (Moore–Penrose null space on a joint-posture PD), robosuite's OSC, the "
        "dynamically consistent projector with joint posture and with the swivel angle as ξ, and feedback-only OSMC. "
        "`python -m osmc.nullspace_benchmark`; the laws, the rest-point and stability arguments in docs/nullspace.md. "
        "Medians over the starts; `sim` is this library's RK4 with the exact model, `mujoco` MuJoCo at 1 kHz with "
        "the torque held over each millisecond, `mujoco_10`/`mujoco_20` with ±10 %/±20 % inertial model error plus "
        "friction, noise and torque limits.",
    ))
    from osmc import nullspace_benchmark as nb

    starts = 1 if fast else 3
    # Fast mode (the report generator's own test): one cheap experiment on the Panda, two
    # controllers, the library's simulator only — the section's machinery, not its numbers.
    robots = ("panda",) if fast else ("panda", "xarm7")
    plants, experiments = (["sim"], ["goal"]) if fast else (list(nb.PLANTS), list(nb.EXPERIMENTS))
    controllers = [nb.REFERENCE, "DC projector, swivel angle + mu"] if fast else None
    for robot in robots:
        if results is not None and robot in results:
            rows = results[robot]
        else:
            say(f"null-space benchmark: {robot}, {starts} starts")
            rows = nb.benchmark(robot, plants, experiments, starts, controllers=controllers, quiet=True)
        summary = nb.summarise(rows)
        criteria(s, robot, rows, summary)
        s.tables.append(best_table(robot, summary))
        (rep.out_dir / "report").mkdir(exist_ok=True)
        (rep.fig_dir / f"nullspace_{robot}.json").write_text(json.dumps({"rows": rows, "summary": summary}, indent=1) + "\n")
        s.tables.append(f"### {robot}\n" + nb.table(summary))
        guarded(f"{robot} figure", s, lambda: figure(rep, s, robot, summary))
    s.tables.append(bench_rows())


def _get(summary: list[dict[str, Any]], plant: str, exp: str, ctl: str, key: str) -> float | None:
    return next((x.get(key) for x in summary if (x["plant"], x["experiment"], x["controller"]) == (plant, exp, ctl)), None)


def _f(v: float | None) -> str:
    return "—" if v is None else f"{v:.2g}"


def criteria(s: Any, robot: str, rows: list[dict[str, Any]], summary: list[dict[str, Any]]) -> None:
    """The rows of the section's table: each measured figure against what it should be."""
    ref = "DC projector, joint posture"
    for plant in ("sim", "mujoco"):
        where = "library's RK4, exact model" if plant == "sim" else "MuJoCo 1 kHz, torque held, exact model"
        for ctl in ("projected OSMC + mu", "DC projector, swivel angle + mu"):
            v = _get(summary, plant, "swing", ctl, "per_rad")
            if v is not None or plant == "sim":
                s.row(f"{robot}, {where}: {ctl}, task deviation per rad of swing (median)", "≤ 1e-8 m/rad (integration error)"
                      if plant == "sim" else "reported", f"{_f(v)} (worst {_f(_get(summary, plant, 'swing', ctl, 'per_rad_max'))})",
                      ("yes" if v is not None and v <= 1e-8 else "no") if plant == "sim" else "—")
        d = _get(summary, plant, "swing", ref, "per_rad")
        for ctl in ("projected OSMC", "DC projector, swivel angle"):
            v = _get(summary, plant, "swing", ctl, "per_rad")
            ratio = None if v is None or not d else v / d
            s.row(f"{robot}, {where}: {ctl} without mu, per rad / the joint-posture projector's ({_f(d)}), medians",
                  "≤ 1.5" if plant == "sim" else "reported", _f(ratio),
                  ("yes" if ratio is not None and ratio <= 1.5 else "no") if plant == "sim" else "—")
        for ctl in ("projected OSMC", "DC projector, swivel angle"):
            v = _get(summary, plant, "goal", ctl, "residual")
            if v is None:
                continue
            s.row(f"{robot}, {where}: {ctl}, ‖ξ − ξ_d‖ at rest (worst over starts)", "≤ 1e-4",
                  f"{_f(_get(summary, plant, 'goal', ctl, 'residual_max'))}; joint-posture projector's residual "
                  f"{_f(_get(summary, plant, 'goal', ref, 'residual'))} rad with {_f(_get(summary, plant, 'goal', ref, 'energy'))} J "
                  f"left in its spring; franka_ros {_f(_get(summary, plant, 'goal', 'franka_ros Cartesian impedance', 'residual'))} rad, "
                  f"{_f(_get(summary, plant, 'goal', 'franka_ros Cartesian impedance', 'energy'))} J",
                  "yes" if (_get(summary, plant, "goal", ctl, "residual_max") or 1) <= 1e-4 else "no")
            over = [r["overshoot"] for r in rows if (r["plant"], r["experiment"], r["controller"]) == (plant, "goal", ctl) and r.get("overshoot") is not None]
            des = _get(summary, plant, "goal", ctl, "designed_overshoot")
            if over and des is not None:
                worst = max(abs(o - des) for o in over)
                s.row(f"{robot}, {where}: {ctl}, ξ overshoot against the designed ζ = 0.7's {100 * des:.1f} % (every start)",
                      "within ±5 percentage points", ", ".join(f"{100 * o:.1f} %" for o in over),
                      "yes" if worst <= 0.05 else "no")
        for ctl in ("projected OSMC", "DC projector, swivel angle"):
            v = _get(summary, plant, "cycles", ctl, "xi_drift_max")
            if v is None:
                continue
            s.row(f"{robot}, {where}: {ctl}, elbow drift after 10 hand cycles (worst)", "≤ 1e-3 rad",
                  f"{_f(v)}; franka_ros {_f(_get(summary, plant, 'cycles', 'franka_ros Cartesian impedance', 'xi_drift'))}, "
                  f"robosuite {_f(_get(summary, plant, 'cycles', 'robosuite OSC', 'xi_drift'))}, joint-posture projector "
                  f"{_f(_get(summary, plant, 'cycles', ref, 'xi_drift'))} rad (medians)", "yes" if v <= 1e-3 else "no")


#: Per experiment: the metric ranked, lower is better.
RANKED = [("swing", "per_rad", "task deviation per rad (m/rad)"), ("cycles", "xi_drift", "elbow drift after 10 cycles (rad)"),
          ("goal", "residual", "self-motion residual at rest"), ("contact", "force_error", "contact force against K_z δ, relative error")]


def best_table(robot: str, summary: list[dict[str, Any]]) -> str:
    """The best controller per metric and plant (medians over starts; runs that failed on any start
    are not ranked)."""
    plants = ["sim", "mujoco", "mujoco_10", "mujoco_20"]
    lines = [f"\n**{robot}: the best controller per metric** (median over starts; controllers with a failed start not ranked)\n",
             "| metric | " + " | ".join(plants) + " |", "|---" * (len(plants) + 1) + "|"]
    for exp, key, label in RANKED:
        cells = []
        for p in plants:
            cand = []
            for x in summary:
                if (x["plant"], x["experiment"]) != (p, exp) or x["failed"]:
                    continue
                v = x.get(key)
                if key == "force_error" and x.get("force") is not None and x.get("force_expected") is not None:
                    v = abs(x["force"] / x["force_expected"] - 1)
                if v is not None:
                    cand.append((v, x["controller"]))
            cells.append("—" if not cand else f"{min(cand)[1]} ({min(cand)[0]:.2g})")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(rep: Any, s: Any, robot: str, summary: list[dict[str, Any]]) -> None:
    pyplot = plt()
    fig, axes = pyplot.subplots(1, 2, figsize=(11, 4.2))
    plants = ["sim", "mujoco", "mujoco_10", "mujoco_20"]
    for ax, (exp, key, label) in zip(axes, [("swing", "per_rad", "task deviation per rad of self-motion"),
                                            ("goal", "residual", "self-motion residual at rest")]):
        ctls = sorted({x["controller"] for x in summary if x["experiment"] == exp})
        width = 0.8 / len(plants)
        for i, p in enumerate(plants):
            vals = []
            for c in ctls:
                v = next((x.get(key) for x in summary if (x["experiment"], x["plant"], x["controller"]) == (exp, p, c)), None)
                vals.append(np.nan if v is None else max(v, 1e-14))
            ax.bar(np.arange(len(ctls)) + i * width, vals, width, label=p)
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(ctls)) + 0.4)
        ax.set_xticklabels(ctls, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"{robot}: {label}", fontsize=9)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    name = f"nullspace_{robot}.png"
    fig.savefig(rep.fig_dir / name, dpi=110)
    pyplot.close(fig)
    s.figures.append((name, f"{robot}: median per-radian task deviation in the swing (left) and residual ξ (or posture joint) "
                            "error at rest after the goal step (right), per controller and plant (log scale)."))


def bench_rows() -> str:
    """The compute cost per step from benches/BASELINES.md (the Rust bench), if recorded there."""
    text = (ROOT / "benches" / "BASELINES.md").read_text()
    start = text.find("### Null-space controllers")
    if start < 0:
        return "*Compute per step: not recorded in benches/BASELINES.md yet.*"
    end = text.find("\n## ", start + 1)
    return "Compute per step (Rust bench, `cargo bench -p osmc-benches --bench spatial -- panda_nullspace_step`):\n" + \
        text[start:end if end > 0 else None].split("\n", 1)[1]
