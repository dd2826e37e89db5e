"""The training section: the five shipped models of thesis Table 6.1."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

from .base import ANGLE_GOAL_DEG, MODELS, ROOT, THESIS_M1_LOSS, Report, Section, fmt, model_dir


def read_log_csv(path: Path) -> list[dict[str, float]]:
    with path.open() as f:
        return [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]


def section_training(rep: Report, models_dir: Path) -> float | None:
    s = rep.add(Section(
        "Training: the five models of thesis Table 6.1 (sec. 6.1, Fig. 6.3–6.6)",
        "Read from the thesis-sized models (`models/thesis/<name>/`, the networks of Table 6.1; the compact defaults are in "
        "the next section): `config.toml`, `log.csv`, `evaluation.json` and the "
        "trainer's figures, copied here). Final loss = training loss (eq. 5.10) at the last logged step; "
        "angles = |angle(v_i, n_j) − 90°| *in the model's metric A* (cos = vᵀAn / √(vᵀAv · nᵀAn), the angle that "
        "sets the dynamic coupling J M⁻¹ Nᵀ), beside it the thesis's normalisation vᵀAn / (|Av|·|n|) (equal for A = I), "
        "on 10⁴ fresh samples of the model's domain (its joint box, σ_min threshold and task region; `evaluation.json`, "
        "set `training`). A model whose N has a vanishing row in its domain is reported as degenerate.",
    ))
    total_wall = 0.0
    have_wall = False
    for name, num, desc in MODELS:
        d = model_dir(models_dir, name)
        if not (d / "model.safetensors").is_file():
            s.missing(f"model {num} ({desc})", "trained (Table 6.1)", f"{d.relative_to(ROOT) if d.is_relative_to(ROOT) else d}/model.safetensors is "
                                                                      "missing (not trained yet?)")
            continue
        loss_txt, holds = "—", "—"
        if (d / "log.csv").is_file():
            rows = read_log_csv(d / "log.csv")
            last = rows[-1]
            tl, vl = last.get("train_loss"), last.get("val_loss")
            steps = int(last.get("step", 0))
            if "elapsed_s" in last:
                total_wall += last["elapsed_s"]
                have_wall = True
            loss_txt = f"{fmt(tl)} train / {fmt(vl)} validation after {steps} steps ({int(last.get('epoch', 0))} epochs)"
            if num == "1":
                fresh = None
                if (d / "evaluation.json").is_file():
                    fresh = json.loads((d / "evaluation.json").read_text()).get("sets", {}).get("training", {}).get("loss")
                if fresh is not None:
                    loss_txt += f"; eq. 5.10 on 10⁴ fresh samples: {fmt(fresh)}"
                judged = fresh if fresh is not None else tl
                ok = judged is not None and judged <= THESIS_M1_LOSS
                holds = "yes" if ok else f"no: {judged / THESIS_M1_LOSS:.1f}× the thesis's loss on fresh samples"
                if not ok:
                    holds += (" — on the whole joint square no coordinate exists (closed level sets around q = 0); the least-squares loss "
                              "is bounded by the cuts the network must make (trainer/README.md)")
                s.row(f"model {num} final loss ({desc})", "5.4·10⁻³ after 5000 steps / 100 epochs", loss_txt, holds)
            else:
                s.row(f"model {num} final loss ({desc})", "trained, loss not given", loss_txt, "n/a (no thesis value)")
        else:
            s.missing(f"model {num} final loss", "—", "log.csv missing")
        ev_path = d / "evaluation.json"
        if ev_path.is_file():
            ev = json.loads(ev_path.read_text())
            st = ev.get("sets", {}).get("training", {})
            tv = st.get("task_vs_self_motion", {})
            med, p95 = tv.get("median_abs_dev_deg"), tv.get("p95_abs_dev_deg")
            ours = f"in the metric: median {fmt(med)}°, 95th percentile {fmt(p95)}°, within 1°: {fmt(100 * tv.get('fraction_within_1deg', float('nan')))} %"
            th = st.get("task_vs_self_motion_thesis")
            if th:
                ours += f"; thesis normalisation: median {fmt(th.get('median_abs_dev_deg'))}°, 95th {fmt(th.get('p95_abs_dev_deg'))}°"
            ss = st.get("self_motion_vs_self_motion")
            if ss:
                ours += f"; ξ_i vs ξ_j (metric): median {fmt(ss.get('median_abs_dev_deg'))}°"
            if ev.get("degenerate"):
                ours += "; DEGENERATE (a row of N vanishes in the domain)"
            allset = ev.get("sets", {}).get("all", {}).get("task_vs_self_motion", {})
            if allset:
                ours += f"; all samples incl. near-singular: median {fmt(allset.get('median_abs_dev_deg'))}°"
            ok = med is not None and med <= ANGLE_GOAL_DEG and not ev.get("degenerate")
            s.row(
                f"model {num} angle J vs N",
                "histogram peaked at 90° (Fig. 6.3); goal median ≤ 1°",
                ours,
                "yes" if ok else f"no: median {fmt(med)}° > 1° — the network does not fit orthogonality to within 1° (loss {fmt(st.get('loss'))})",
            )
        else:
            s.missing(f"model {num} angles", "peak at 90° (Fig. 6.3)", "evaluation.json missing")
        for png, cap in [
            ("loss.png", "loss curves"),
            ("angles.png", "angle histogram (cf. Fig. 6.3)"),
            ("isolines.png", "isolines of f and φ over the joint square, angle as background (cf. Fig. 6.4)"),
            (
                "selfmotion.png",
                "points on a few self-motion manifolds coloured by ξ₁ (the trainer's evaluation figure; the thesis's "
                'Fig. 6.5 and Fig. 6.6 are drawn in "Thesis figures of chapters 5 and 6" below)',
            ),
        ]:
            if (d / png).is_file():
                dst = f"{name}_{png}"
                shutil.copyfile(d / png, rep.fig_dir / dst)
                s.figures.append((dst, f"Model {num} ({desc}): {cap}"))
    if not any(f[0].endswith("isolines.png") for f in s.figures):
        s.missing("2-DoF isolines (Fig. 6.4)", "isolines of f and φ cross orthogonally", "models/thesis/m1_2dof_x_identity/isolines.png missing")
    return total_wall if have_wall else None
