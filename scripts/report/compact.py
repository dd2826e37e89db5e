"""Compact coordinates: the accuracy–cost front of every shipped model (`python -m osmc_trainer front`,
written to trainer/results/front/<model>/) and which network each model ships with."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from .base import ROOT, Report, Section

#: The models with a measured front, in the order of the report (thesis Table 6.1, then the Panda's).
FRONT_MODELS = [
    "m1_2dof_x_identity",
    "m2_3dof_xy_identity",
    "m3_3dof_x_identity",
    "m4_4dof_xy_identity",
    "m5_3dof_x_inverse_mass",
    "panda_pose_inverse_mass",
    "panda_xyz_inverse_mass",
]
FRONTS = ROOT / "trainer" / "results" / "front"


def section_compact(rep: Report, fronts: Path = FRONTS, models_dir: Path = ROOT / "models") -> None:
    s = rep.add(Section(
        "Compact coordinates: accuracy against cost",
        "Each model's config trained again at several widths and depths (`python -m osmc_trainer front`), every network "
        "evaluated on the same 10⁴ fresh samples of the model's domain as the thesis-sized one (`models/thesis/<name>/`), "
        "with the multiply–adds of φ + N (the weights times the columns the runtime's sweep carries) and the measured φ + N "
        "through the runtime (one thread). A network is *no worse* when the metric angle's median and p95, the ξ-vs-ξ p95 "
        "(r ≥ 2) and the eq. 5.10 loss are each ≤ the thesis-sized network's. The shipped default (`models/<name>/`) is the "
        "cheapest network no worse than the thesis's where one exists; the thesis-sized ones stay for Table 6.1 and the "
        "training study.",
    ))
    from osmc_trainer.front import table

    for name in FRONT_MODELS:
        path = fronts / name / "front.json"
        if not path.is_file():
            s.missing(f"front of {name}", "—", f"{path.relative_to(ROOT)} missing (python -m osmc_trainer front …)")
            continue
        doc = json.loads(path.read_text())
        ref = doc["reference"]
        shipped = _shipped_widths(models_dir / name)
        chosen = next((p for p in doc["points"] if p["widths"] == shipped), None)
        if chosen is None:
            s.row(f"{name}: shipped network", "—", f"{'→'.join(map(str, shipped or []))} (not on the front)", "—")
        else:
            ratio = ref["macs_phi_n"] / chosen["macs_phi_n"]
            s.row(f"{name}: shipped network", "→".join(map(str, ref["widths"])),
                  f"{'→'.join(map(str, chosen['widths']))}: 1/{ratio:.1f} of the multiply–adds; median {chosen['median']:.3f}° "
                  f"(thesis-sized {ref['median']:.3f}°), p95 {chosen['p95']:.2f}° ({ref['p95']:.2f}°), loss {chosen['loss']:.2e} "
                  f"({ref['loss']:.2e})", "no worse" if chosen.get("no_worse") else "worse in a statistic: see the front")
        s.tables.append(f"**{name}**\n\n" + table(doc))
        fig = f"front_{name}.png"
        if (fronts / name / "front.png").is_file():
            shutil.copyfile(fronts / name / "front.png", rep.fig_dir / fig)
            s.figures.append((fig, f"{name}: metric angle and eq. 5.10 loss against multiply–adds per φ + N (★ thesis-sized, ● no worse)"))


def _shipped_widths(model_dir: Path) -> list[int] | None:
    try:
        from osmc_trainer.front import widths_of

        return widths_of(model_dir / "model.safetensors")
    except Exception:  # noqa: BLE001 - a missing model is reported by the row
        return None
