#!/usr/bin/env python3
"""OSMC against the null-space projector across a model's domain: random starts and schedules.

For each trial a start configuration q₀ is drawn from the model's domain (its joint box, σ_min
threshold and task region, stored in the model file), and an interleaved schedule like
`b_interleaved_3dof_zeta07` is built: hold, a task jump Δx, a jump of the self-motion coordinates
Δξ, the task back, ξ back. It is run twice with the same gains and ζ:

* **OSMC**: the augmented impedance controller on (x, ξ) with the learned coordinates, no projector;
* **null-space projector** (thesis eq. 3.33): task impedance plus a joint impedance on (q₂, …)
  projected with the dynamically consistent P = I − Jᵀ J^{M#ᵀ}, commanded to the *same joint
  configurations* the OSMC run reached at the end of each ξ phase — both controllers make the same
  reconfiguration.

The measure is the coupling per radian (`osmc.coupling_per_rad`: max over the ξ-only phases of
peak ‖x − x_set‖ / ‖q(end) − q(start)‖, phases moving at most `osmc.COUPLING_MIN_TRAVEL_RAD`
skipped), and the ratio OSMC / projector.

Per radian the coupling still grows with the joint speed (J̇q̇ and C q̇ are quadratic in q̇), and at
equal nominal stiffness (K = 5 on ξ and on the joints) the OSMC run moves several times faster: the
projector removes most of the joint spring's torque and the joint damping 2ζ√(K M_ii) is designed on
the diagonal of M only. So each trial is reported twice: at equal gains, and *speed-matched* — the
OSMC run repeated with K_ξ scaled by (v_projector / v_OSMC)², which gives both the same peak joint
speed in the ξ phases (the headline: the same reconfiguration at the same speed).

A third, control run separates the two sources of the OSMC coupling: the fit error (J M⁻¹ Nᵀη ≠ 0
because the learned N is not exactly orthogonal) and the path (J̇q̇ − J M⁻¹ C q̇ along the joint
motion the ξ controller makes, which no controller of the form Jᵀf + τ_self + g removes). It
repeats the speed-matched OSMC schedule with **exact orthogonality**: the library's projected
OSMC (`projected_osmc` with `projection = "on"`, eq. 7.5), whose ξ torque is the learned Nᵀη with
the part that reaches the task removed, P Nᵀη = Nᵀη − Jᵀ Λ J M⁻¹ Nᵀη (Λ = (J M⁻¹ Jᵀ)⁻¹), so that
J M⁻¹ τ_self = 0 exactly (its D_ξ is designed on the ξ inertia after projection). If its ratio
is close to the OSMC one, the coupling left is the path's, not the coordinates'.

    python scripts/decoupling.py models/m5_3dof_x_inverse_mass/model.safetensors --trials 20 --seed 1

Prints one line per trial and the median and worst ratio; `--json FILE` writes them. Exit 0.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import osmc

ROOT = Path(__file__).resolve().parent.parent
#: The gains and timing of `b_interleaved_3dof_zeta07` / `e_nullspace_interleaved_3dof`.
STIFFNESS_X, STIFFNESS_XI, ZETA = 50.0, 5.0, 0.7
PHASE_S = 3.0


@dataclass
class Trial:
    q0: list[float]
    dx: float
    dxi: list[float]
    osmc_per_rad: float  # speed-matched OSMC run
    nullspace_per_rad: float
    left_domain: bool
    equal_gain_per_rad: float  # OSMC at the projector's nominal stiffness K = 5
    stiffness_xi: float  # K_ξ of the speed-matched OSMC run
    exact_per_rad: float | None = None  # speed-matched OSMC with the fit error removed (control run)

    @property
    def ratio(self) -> float:
        return self.osmc_per_rad / self.nullspace_per_rad

    @property
    def equal_gain_ratio(self) -> float:
        return self.equal_gain_per_rad / self.nullspace_per_rad

    @property
    def exact_ratio(self) -> float | None:
        return None if self.exact_per_rad is None else self.exact_per_rad / self.nullspace_per_rad


#: The OSMC controller's damping design (`--damping-design`): "augmented" (eq. 4.28, the default) or
#: "independent" (eq. 4.20–4.24).
DAMPING_DESIGN = ["augmented"]


def scenario_text(name: str, urdf: Path, task: str, coordinates: str, controller: str, q0, schedule: list[str],
                  stiffness_xi: float = STIFFNESS_XI) -> str:
    design = [f'damping_design = "{DAMPING_DESIGN[0]}"'] if controller == "augmented_impedance" else []
    if controller == "projected_osmc":
        design = ['projection = "on"']
    return "\n".join([
        f'name = "{name}"', 'description = "decoupling check"', f"duration = {5 * PHASE_S + 1.0}", "step = 0.001",
        "[robot]", f'urdf = "{urdf}"', f'task = "{task}"',
        "[coordinates]", coordinates,
        "[controller]", f'kind = "{controller}"', f"stiffness_x = {STIFFNESS_X}", f"stiffness_xi = {stiffness_xi}",
        f"damping_ratio = {ZETA}", *design,
        "[initial]", f"q0 = {list(map(float, q0))}",
        *schedule,
    ]) + "\n"


def per_rad(run: dict) -> float | None:
    """The run's coupling per radian (`osmc.coupling_per_rad` of its metrics)."""
    return osmc.coupling_per_rad(run["metrics"])


def peak_speed(run: dict) -> float:
    """max |q̇_i| over the ξ-only phases."""
    t, qd = run["arrays"]["t"][:, 0], run["arrays"]["qd"]
    v = 0.0
    for p in run["metrics"]["phases"]:
        if p["kind"] == "self_only":
            k = (t >= p["start"]) & (t < p["end"])
            v = max(v, float(np.abs(qd[k]).max()))
    return v


def q_at(run: dict, time: float) -> np.ndarray:
    t = run["arrays"]["t"][:, 0]
    return run["arrays"]["q"][min(int(np.searchsorted(t, time)), len(t) - 1)]


def trial(model: Path, coords: osmc.Coordinates, chain: osmc.PlanarChain, q0: np.ndarray, dx: float, dxi: np.ndarray, work: Path, k: int,
          exact: bool = True) -> Trial | None:
    meta = coords.metadata
    urdf_path = (model if model.is_dir() else model.parent) / meta["training"]["config"]["urdf"]  # relative to the model
    task = coords.task
    n, r = coords.dof, coords.dim
    t1, t2, t3, t4 = 1.0, 1.0 + PHASE_S, 1.0 + 2 * PHASE_S, 1.0 + 3 * PHASE_S
    sched = [
        f"[[schedule]]\nt = {t1}\ndx = [{dx}]",
        f"[[schedule]]\nt = {t2}\ndxi = {list(map(float, dxi))}",
        f"[[schedule]]\nt = {t3}\ndx = [0.0]",
        f"[[schedule]]\nt = {t4}\ndxi = {[0.0] * r}",
    ]
    p = work / f"osmc_{k}.toml"
    p.write_text(scenario_text(f"osmc_{k}", urdf_path, task, f'model = "{model}"', "augmented_impedance", q0, sched))
    a = osmc.simulate(str(p))
    if a["failure"] is not None:
        return None
    # The projector run is commanded to the configurations the OSMC run reached (joints 2..n).
    qa, qb = q_at(a, t3 - 0.01), q_at(a, t4 + PHASE_S - 0.01)
    joints = list(range(n - r + 1, n + 1))
    sched_ns = [
        f"[[schedule]]\nt = {t1}\ndx = [{dx}]",
        f"[[schedule]]\nt = {t2}\nxi_d = {[float(qa[j - 1]) for j in joints]}",
        f"[[schedule]]\nt = {t3}\ndx = [0.0]",
        f"[[schedule]]\nt = {t4}\nxi_d = {[float(qb[j - 1]) for j in joints]}",
    ]
    p = work / f"nullspace_{k}.toml"
    p.write_text(scenario_text(f"nullspace_{k}", urdf_path, task, f'analytic = "joint_subset"\njoints = {joints}', "nullspace", q0, sched_ns))
    b = osmc.simulate(str(p))
    if b["failure"] is not None:
        return None
    # Speed-matched OSMC: same schedule, K_ξ scaled so its peak joint speed is the projector's.
    k_match = STIFFNESS_XI * (peak_speed(b) / max(peak_speed(a), 1e-9)) ** 2
    p = work / f"osmc_matched_{k}.toml"
    p.write_text(scenario_text(f"osmc_matched_{k}", urdf_path, task, f'model = "{model}"', "augmented_impedance", q0, sched, k_match))
    c = osmc.simulate(str(p))
    if c["failure"] is not None:
        return None
    pa, pb, pc = per_rad(a), per_rad(b), per_rad(c)
    if pa is None or pb is None or pc is None:
        return None
    left = any(not (r["metrics"].get("domain") or {}).get("stayed_inside", True) for r in (a, c))
    exact_per_rad = None
    if exact:
        # The control run: the speed-matched schedule under projected OSMC (exact orthogonality).
        p = work / f"osmc_exact_{k}.toml"
        p.write_text(scenario_text(f"osmc_exact_{k}", urdf_path, task, f'model = "{model}"', "projected_osmc", q0, sched, k_match))
        e = osmc.simulate(str(p))
        exact_per_rad = None if e["failure"] is not None else per_rad(e)
    return Trial([float(v) for v in q0], dx, [float(v) for v in dxi], pc, pb, left, pa, k_match, exact_per_rad)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", type=Path)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dx", type=float, default=0.1, help="task jump size (m); the sign is drawn")
    ap.add_argument("--dxi", type=float, default=0.4, help="norm of the ξ jump (ξ units ≈ rad for unit-scaled models)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--no-exact", action="store_true", help="skip the exact-orthogonality control run (projected OSMC)")
    ap.add_argument("--damping-design", choices=["augmented", "independent"], default="augmented",
                    help="the OSMC controller's damping design (eq. 4.28 or 4.20-4.24)")
    args = ap.parse_args(argv)
    DAMPING_DESIGN[0] = args.damping_design
    model = args.model.resolve()
    coords = osmc.Coordinates.load(str(model))
    chain = coords.chain()
    dom = coords.metadata.get("domain")
    if dom is None:
        print(f"error: {model} records no domain", file=sys.stderr)
        return 2
    region = None if dom.get("task_min") is None else list(zip(dom["task_min"], dom["task_max"]))
    rng = np.random.default_rng(args.seed)
    # Starts well inside the domain: the middle of the joint box and of the task band, so the
    # jumps do not leave it.
    lo, hi = np.array(dom["q_min"]), np.array(dom["q_max"])
    inner = list(zip(lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo)))
    inner_region = None if region is None else [(a + 0.3 * (b - a), b - 0.3 * (b - a)) for a, b in region]
    starts = np.asarray(chain.sample_configurations(4 * args.trials, coords.task, threshold=max(dom["min_sigma"], 0.2), bounds=inner,
                                                    region=inner_region, seed=args.seed))
    trials: list[Trial] = []
    with tempfile.TemporaryDirectory(prefix="osmc-decoupling-") as tmp:
        for k, q0 in enumerate(starts):
            if len(trials) >= args.trials:
                break
            x0 = float(chain.forward_kinematics(q0)[0])
            dx = float(args.dx * rng.choice([-1.0, 1.0]))
            if region is not None and not (region[0][0] < x0 + dx < region[0][1]):
                dx = -dx
            d = rng.normal(size=coords.dim)
            dxi = args.dxi * d / np.linalg.norm(d)
            tr = trial(model, coords, chain, q0, dx, dxi, Path(tmp), k, exact=not args.no_exact)
            if tr is None:
                continue
            trials.append(tr)
            print(f"trial {len(trials):3d}: q0 = {np.round(q0, 2).tolist()}, dx = {dx:+.2f}, dxi = {np.round(dxi, 2).tolist()}: "
                  f"projector {tr.nullspace_per_rad:.2e} m/rad; OSMC speed-matched (K_xi = {tr.stiffness_xi:.2f}) {tr.osmc_per_rad:.2e} m/rad, "
                  f"ratio {tr.ratio:.2f}; at K_xi = {STIFFNESS_XI:g} {tr.equal_gain_per_rad:.2e}, ratio {tr.equal_gain_ratio:.2f}"
                  + ("" if tr.exact_ratio is None else f"; exact orthogonality {tr.exact_per_rad:.2e}, ratio {tr.exact_ratio:.2f}")
                  + ("  (left the domain)" if tr.left_domain else ""), flush=True)
    if not trials:
        print("error: no trial completed", file=sys.stderr)
        return 1
    ratios = np.array([t.ratio for t in trials])
    equal = np.array([t.equal_gain_ratio for t in trials])
    exact = np.array([t.exact_ratio for t in trials if t.exact_ratio is not None])
    print(f"{len(trials)} trials: ratio OSMC/projector speed-matched median {np.median(ratios):.2f}, worst {ratios.max():.2f}, "
          f"{int((ratios <= 2.0).sum())}/{len(trials)} within 2x; at equal gains median {np.median(equal):.2f}, worst {equal.max():.2f}"
          + ("" if not len(exact) else f"; with exact orthogonality median {np.median(exact):.2f}, worst {exact.max():.2f}"))
    if args.json:
        summary = {"median_ratio": float(np.median(ratios)), "worst_ratio": float(ratios.max()),
                   "equal_gain_median_ratio": float(np.median(equal)), "equal_gain_worst_ratio": float(equal.max())}
        if len(exact):
            summary |= {"exact_median_ratio": float(np.median(exact)), "exact_worst_ratio": float(exact.max())}
        rows = [t.__dict__ | {"ratio": t.ratio, "equal_gain_ratio": t.equal_gain_ratio, "exact_ratio": t.exact_ratio} for t in trials]
        args.json.write_text(json.dumps({"model": str(args.model), "trials": rows} | summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
