#!/usr/bin/env python3
"""OSMC against the null-space projector on the Panda: the end effector holds its pose while ξ
moves the elbow (the 7-DoF counterpart of scripts/decoupling.py).

Each trial starts at a configuration q₀ (the shipped scenario's, then random draws from the middle
of the pose model's joint box), holds the pose for 1 s, jumps ξ by ±Δξ, and jumps it back after
`PHASE_S`. Runs, with the shipped scenario's gains (K_x = 1500 N/m, 150 N·m/rad, K_ξ = 20, ζ = 0.7):

* **OSMC**: the augmented impedance controller on (pose, ξ) with the learned pose model, no projector;
* **projector** (thesis eq. 3.33): pose impedance plus a joint impedance on q₃ projected with the
  dynamically consistent P, commanded to the q₃ the OSMC run reached — with r = 1 and the pose
  held, that is the same configuration;
* **OSMC, speed-matched**: K_ξ scaled by (v_projector / v_OSMC)² so that both reach the same peak
  joint speed (the coupling of the velocity terms grows with q̇²);
* **exact orthogonality** (control run): the speed-matched schedule under the library's projected
  OSMC (`projected_osmc`, `projection = "on"`, no velocity compensation): the learned Nᵀη with the
  part that reaches the task removed, Nᵀη − Jᵀ Λ J M⁻¹ Nᵀη.

Measure: the coupling per radian (`osmc.coupling_per_rad`: peak pose deviation, ‖Δp‖ in m and ‖Δθ‖
in rad together as the simulator's metrics, per radian of joint reconfiguration in the ξ phases);
the ratio OSMC / projector. Beside it, the eq. 6.5
terms of the speed-matched run (peak J M⁻¹ Nᵀη — the fit error — against J̇q̇ and J M⁻¹ C q̇) and
the twist of span(M⁻¹ Jᵀ) at q₀ (`osmc.integrability`): where that distribution is not
involutive, exact coordinates do not exist and the fit error has a floor.

    python scripts/panda_decoupling.py --trials 4 --json panda.json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

import osmc

from decoupling import peak_speed, per_rad, q_at

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "models" / "panda_pose_inverse_mass" / "model.safetensors"
URDF, TIP, TASK = ROOT / "models" / "urdf" / "panda.urdf", "panda_hand_tcp", "pose"
#: The gains of g_panda_osmc_elbow / g_panda_nullspace_elbow.
STIFFNESS_X = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
STIFFNESS_XI, ZETA = 20.0, 0.7
#: The projector's self-motion coordinate: ξ = q₃ (1-based), as in g_panda_nullspace_elbow.
PROJECTOR_JOINT = 3
Q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6]
PHASE_S, HOLD_S, STEP = 3.0, 1.0, 0.001


#: The augmented impedance's damping design ("independent": eq. 4.20–4.24, the default; "augmented": 4.27–4.28).
DAMPING_DESIGN = ["independent"]


def scenario(name: str, coords: str, controller: str, q0, schedule: list[str], stiffness_xi: float) -> str:
    design = [f'damping_design = "{DAMPING_DESIGN[0]}"'] if controller == "augmented_impedance" else []
    if controller == "projected_osmc":
        design = ['projection = "on"']
    return "\n".join([
        f'name = "{name}"', 'description = "Panda decoupling check"', f"duration = {HOLD_S + 2 * PHASE_S}", f"step = {STEP}",
        "[robot]", 'kind = "spatial"', f'urdf = "{URDF}"', f'tip = "{TIP}"', f'task = "{TASK}"',
        "[coordinates]", coords,
        "[controller]", f'kind = "{controller}"', f"stiffness_x = {STIFFNESS_X}", f"stiffness_xi = {stiffness_xi}",
        f"damping_ratio = {ZETA}", *design,
        "[initial]", f"q0 = {list(map(float, q0))}", *schedule,
    ]) + "\n"


def run(work: Path, name: str, text: str) -> dict:
    p = work / f"{name}.toml"
    p.write_text(text)
    r = osmc.simulate(str(p))
    if r["failure"] is not None:
        raise RuntimeError(f"{name}: {r['failure']}")
    return r


def term_peaks(r: dict) -> dict[str, float]:
    """Peak ‖·‖ of the eq. 6.5 terms over the ξ phases (task rows, m and rad together)."""
    a = r["arrays"]
    t = a["t"][:, 0]
    k = t >= HOLD_S
    return {f: float(np.linalg.norm(a[f][k], axis=1).max()) for f in ("xdd_err", "xdd_curv", "xdd_cc")}


def trial(arm, coords, work: Path, k: int, q0, dxi: float, exact: bool) -> dict:
    model = f'model = "{MODEL}"'
    sched = [f"[[schedule]]\nt = {HOLD_S}\ndxi = [{dxi}]", f"[[schedule]]\nt = {HOLD_S + PHASE_S}\ndxi = [0.0]"]
    a = run(work, f"osmc_{k}", scenario(f"osmc_{k}", model, "augmented_impedance", q0, sched, STIFFNESS_XI))
    qa, qb = q_at(a, HOLD_S + PHASE_S - 0.01), q_at(a, HOLD_S + 2 * PHASE_S - 0.01)
    j = PROJECTOR_JOINT - 1
    sched_ns = [f"[[schedule]]\nt = {HOLD_S}\nxi_d = [{float(qa[j])}]", f"[[schedule]]\nt = {HOLD_S + PHASE_S}\nxi_d = [{float(qb[j])}]"]
    joint = f'analytic = "joint_subset"\njoints = [{PROJECTOR_JOINT}]'
    b = run(work, f"projector_{k}", scenario(f"projector_{k}", joint, "nullspace", q0, sched_ns, STIFFNESS_XI))
    k_match = STIFFNESS_XI * (peak_speed(b) / max(peak_speed(a), 1e-9)) ** 2
    c = run(work, f"matched_{k}", scenario(f"matched_{k}", model, "augmented_impedance", q0, sched, k_match))
    pa, pb, pc = per_rad(a), per_rad(b), per_rad(c)
    if pa is None or pb is None or pc is None:
        raise RuntimeError(f"trial {k}: a ξ phase moved the joints less than {osmc.COUPLING_MIN_TRAVEL_RAD} rad")
    out = {"q0": [float(v) for v in q0], "dxi": dxi, "osmc_per_rad": pa, "projector_per_rad": pb,
           "matched_per_rad": pc, "stiffness_xi_matched": k_match, "ratio_matched": pc / pb, "ratio_equal_gains": pa / pb,
           "terms_matched": term_peaks(c), "twist_q0": osmc.integrability(arm, TASK, configurations=[q0])["max"]}
    if exact:
        e = run(work, f"exact_{k}", scenario(f"exact_{k}", model, "projected_osmc", q0, sched, k_match))
        pe = per_rad(e)
        out |= {"exact_per_rad": pe, "ratio_exact": None if pe is None else pe / pb}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--dxi", type=float, default=0.5, help="ξ jump (≈ rad of elbow swing; the sign alternates)")
    ap.add_argument("--no-exact", action="store_true", help="skip the exact-orthogonality control run (projected OSMC)")
    ap.add_argument("--damping-design", choices=["independent", "augmented"], default="independent",
                    help="the OSMC controller's damping design (eq. 4.20-4.24 or 4.27-4.28)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    DAMPING_DESIGN[0] = args.damping_design
    arm = osmc.SpatialChain.from_urdf(str(URDF), tip=TIP)
    coords = osmc.Coordinates.load(str(MODEL))
    dom = coords.metadata["domain"]
    lo, hi = np.array(dom["q_min"]), np.array(dom["q_max"])
    inner = list(zip(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo)))
    starts = [np.array(Q0)]
    if args.trials > 1:
        starts += list(np.asarray(arm.sample_configurations(args.trials - 1, TASK, threshold=max(dom["min_sigma"], 0.05), bounds=inner, seed=args.seed)))
    rows = []
    with tempfile.TemporaryDirectory(prefix="osmc-panda-") as tmp:
        for k, q0 in enumerate(starts):
            dxi = args.dxi if k % 2 == 0 else -args.dxi
            try:
                r = trial(arm, coords, Path(tmp), k, q0, dxi, not args.no_exact)
            except RuntimeError as e:
                print(f"trial {k + 1}: skipped ({e})", flush=True)
                continue
            rows.append(r)
            t = r["terms_matched"]
            print(f"trial {k + 1}: q0 = {np.round(q0, 2).tolist()}, dxi = {dxi:+.2f}: projector {r['projector_per_rad']:.2e}/rad; "
                  f"OSMC {r['osmc_per_rad']:.2e} (ratio {r['ratio_equal_gains']:.1f}), speed-matched (K_xi = {r['stiffness_xi_matched']:.2f}) "
                  f"{r['matched_per_rad']:.2e} (ratio {r['ratio_matched']:.1f})"
                  + ("" if r.get("ratio_exact") is None else f", exact orthogonality {r['exact_per_rad']:.2e} (ratio {r['ratio_exact']:.2f})")
                  + f"; peaks J M^-1 N^T eta {t['xdd_err']:.2e}, Jdot qdot {t['xdd_curv']:.2e}, J M^-1 C qdot {t['xdd_cc']:.2e}; twist {r['twist_q0']:.2f}",
                  flush=True)
    if not rows:
        print("error: no trial completed", file=sys.stderr)
        return 1
    summary = {k: float(np.median([r[k] for r in rows])) for k in ("ratio_matched", "ratio_equal_gains")}
    ex = [r["ratio_exact"] for r in rows if r.get("ratio_exact") is not None]
    if ex:
        summary["ratio_exact"] = float(np.median(ex))
    summary["worst_ratio_matched"] = float(max(r["ratio_matched"] for r in rows))
    print(f"{len(rows)} trials: OSMC/projector speed-matched median {summary['ratio_matched']:.1f}, worst {summary['worst_ratio_matched']:.1f}; "
          f"equal gains median {summary['ratio_equal_gains']:.1f}" + (f"; exact orthogonality median {summary['ratio_exact']:.2f}" if ex else ""))
    if args.json:
        record = {"model": str(MODEL.relative_to(ROOT)), "damping_design": args.damping_design, "trials": rows} | summary
        args.json.write_text(json.dumps(record, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
