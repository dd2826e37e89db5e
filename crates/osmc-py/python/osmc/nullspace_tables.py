"""The tables of the null-space benchmark (``osmc.nullspace_benchmark``): the medians over the
starts per (plant, experiment, controller), and their Markdown."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: The metrics each experiment reports.
SUMMARY_KEYS = {"swing": ["per_rad", "peak_speed", "motion"], "cycles": ["xi_drift", "posture_drift"],
                "goal": ["residual", "energy", "overshoot", "designed_overshoot", "settling"],
                "contact": ["force", "force_expected", "xi_motion_in_contact"]}


def summarise(rows: list[dict[str, Any]], experiments: Sequence[str], plants: Sequence[str], order: Sequence[str]) -> list[dict[str, Any]]:
    """Median over starts of every metric, per (plant, experiment, controller), sorted by
    experiment, plant and the controllers' ``order``."""
    out = []
    keys = sorted({(r["plant"], r["experiment"], r["controller"]) for r in rows},
                  key=lambda k: (experiments.index(k[1]), plants.index(k[0]), order.index(k[2]) if k[2] in order else len(order)))
    for plant, exp, ctl in keys:
        sel = [r for r in rows if (r["plant"], r["experiment"], r["controller"]) == (plant, exp, ctl)]
        s: dict[str, Any] = {"plant": plant, "experiment": exp, "controller": ctl, "runs": len(sel),
                             "failed": sum(r["failure"] is not None for r in sel)}
        for k in SUMMARY_KEYS[exp]:
            v = [r[k] for r in sel if r.get(k) is not None]
            s[k] = float(np.median(v)) if v else None
            if k in ("per_rad", "residual", "xi_drift") and v:
                s[k + "_max"] = float(np.max(v))
        out.append(s)
    return out


def table(summary: list[dict[str, Any]], experiments: Sequence[str]) -> str:
    """A Markdown table per experiment, in the order of ``experiments``."""
    lines = []
    for exp in experiments:
        sel = [s for s in summary if s["experiment"] == exp]
        if not sel:
            continue
        keys = SUMMARY_KEYS[exp]
        lines += [f"\n**{exp}** (median over starts)\n", "| plant | controller | " + " | ".join(keys) + " | failed |",
                  "|---" * (len(keys) + 3) + "|"]
        for s in sel:
            cells = ["—" if s[k] is None else f"{s[k]:.3g}" for k in keys]
            lines.append(f"| {s['plant']} | {s['controller']} | " + " | ".join(cells) + f" | {s['failed']}/{s['runs']} |")
    return "\n".join(lines) + "\n"
