#!/usr/bin/env python3
"""Do exact orthogonal self-motion coordinates exist for this robot, task and metric? (Frobenius)

Coordinates ξ = φ(q) with J A Nᵀ = 0 (N = ∂φ/∂q) have level sets whose tangent spaces are
ker N = span(A Jᵀ): the m columns of A Jᵀ must be tangent to the level sets of φ. By Frobenius'
theorem (thesis Thm. 1) such level sets exist — locally — if and only if the distribution
Δ = span(A Jᵀ) is involutive: the Lie bracket of any two fields in Δ stays in Δ.

* m = 1: Δ is one-dimensional, always involutive; exact coordinates exist locally (they are
  constant along the flow of A Jᵀ). Model 5 (3-DoF, task x) and model 3 are of this kind.
* m ≥ 2: Δ is involutive only for special robots (a Cartesian gantry, say). The thesis's
  argument for existence (sec. 4.2.1, Observation 3) applies Frobenius to the tangent spaces of
  the self-motion manifolds, ker J — the distribution of f's level sets, which is always
  involutive — not to span(A Jᵀ), the distribution of φ's level sets. Where Δ is not
  involutive, no φ has J A Nᵀ = 0 on an open set, and a learned model's residual angle has a
  floor that no training removes.

The measure printed is the *twist* of Δ: with X₁ … X_m an orthonormal frame of Δ in the
metric A⁻¹ (the kinetic-energy metric M for A = M⁻¹; Cholesky of Gram(A Jᵀ), smooth in q), the
largest A⁻¹-norm of the part of [Xᵢ, Xⱼ] normal to Δ. It does not depend on the frame (the
normal part of a bracket is tensorial) and is 0 exactly when Δ is involutive. Physically: a
small loop of area S traced inside Δ ends a distance ≈ twist · S off the leaf it started on
(lengths in the metric A⁻¹: radians for A = I, √(kg·m²)·rad — kinetic energy — for A = M⁻¹, so
the two metrics' figures are not comparable with each other). For
m = 2 in three joints and A = I it is |n · (∇ × n)| of the unit normal n — the classical
condition for a field of planes to be integrable; the test checks the two against each other.

The library computes it: `osmc.integrability(chain, task, metric, samples, seed, bounds,
threshold)` (osmc-core's `integrability` module: B-orthonormal frame by Cholesky of the Gram
matrix, brackets by central differences of A Jᵀ with step 1e-6, ≲ 1e-7 meaning "involutive, up
to the difference quotient"), and `osmc integrability` is the same on the command line. This
script is a thin entry point over it (same arguments and output); a pure-NumPy reference of
the same definition, the independent second route of the tests, is tests/integrability_reference.py.

    python scripts/integrability.py models/urdf/panda.urdf --tip panda_hand_tcp --task pose
    python scripts/integrability.py models/m4_4dof_xy_identity/model.safetensors

Prints the median, p95 and largest twist over sampled configurations, the verdict and which
controller to use; `--json FILE` writes them. Exit 0 (2 for bad input).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import osmc

ROOT = Path(__file__).resolve().parent.parent


def survey(chain, task: str, inverse_mass: bool, qs: np.ndarray) -> dict:
    """The library's survey at the configurations `qs` (k × n)."""
    metric = "inverse_mass" if inverse_mass else "identity"
    return osmc.integrability(chain, task, metric, configurations=np.asarray(qs, dtype=float))


def verdict(res: dict) -> str:
    if res["involutive"]:
        return "involutive: exact orthogonal coordinates exist locally"
    return "not involutive: no exact orthogonal coordinates (a learned model's angle has a floor)"


def load_chain(path: Path, tip: str | None):
    """A `SpatialChain` with `tip` given, else a `PlanarChain` if the URDF is planar, else a `SpatialChain`."""
    if tip is not None:
        return osmc.SpatialChain.from_urdf(str(path), tip=tip)
    try:
        return osmc.PlanarChain.from_urdf(str(path))
    except osmc.OsmcValueError:
        return osmc.SpatialChain.from_urdf(str(path))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("source", type=Path, help="a URDF (planar or spatial) or a coordinate model (.safetensors)")
    ap.add_argument("--tip", default=None, help="tip link of a spatial URDF")
    ap.add_argument("--task", default=None, help='task string ("x", "xy", "pose", "xyz", ...); default: the model\'s')
    ap.add_argument("--metric", choices=["inverse_mass", "identity"], default=None, help="A (default: the model's, else inverse_mass)")
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    src = args.source
    if src.suffix == ".safetensors":
        coords = osmc.Coordinates.load(str(src))
        robot = coords.metadata.get("robot") or {}
        if robot.get("kind") == "spatial":
            chain = osmc.SpatialChain.from_urdf(str((src if src.is_dir() else src.parent) / robot["urdf"]), tip=robot.get("tip"))  # relative to the model
        else:
            chain = coords.chain()
        task = args.task or coords.task
        metric = args.metric or coords.metric
        dom = coords.metadata.get("domain") or {}
        bounds = list(zip(dom["q_min"], dom["q_max"])) if "q_min" in dom else None
        threshold = float(dom.get("min_sigma", 1e-3))
    else:
        chain = load_chain(src, args.tip)
        if args.task is None:
            print("error: --task is needed with a URDF", file=sys.stderr)
            return 2
        task, metric, bounds, threshold = args.task, args.metric or "inverse_mass", None, 1e-3
    kw = {"metric": metric, "samples": args.samples, "seed": args.seed, "threshold": threshold}
    if bounds is not None:
        kw["bounds"] = bounds
    try:
        res = osmc.integrability(chain, task, **kw) | {"source": str(src)}
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    name = src.parent.name if src.suffix == ".safetensors" else src.name
    print(f"{name}: task {task}, A = {'M⁻¹' if metric == 'inverse_mass' else 'I'}, {res['samples']} configurations: "
          f"twist of span(A Jᵀ) median {res['median']:.3g}, p95 {res['p95']:.3g}, max {res['max']:.3g} — {verdict(res)}; "
          f"{res['recommendation']}")
    if args.json:
        args.json.write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
