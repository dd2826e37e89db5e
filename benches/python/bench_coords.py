#!/usr/bin/env python3
"""One N(q) of the shipped 3-DoF model 5 (3→512→256→2) through Python: osmc in f64 and in
f32 (``Coordinates.load(..., precision="f32")``) against a NumPy transcription of the same
network (φ and N by the chain rule) in float32 and float64, in the same process. The ratio
NumPy float32 / osmc is the figure with a real-time goal (≥ 5×).

Each figure is the median over ``--repeats`` rounds of ``--calls`` calls (µs per call).

Usage: python benches/python/bench_coords.py [--calls 5000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
from release_wheel import require_release_wheel
from safetensors.numpy import load_file

import osmc

MODEL = Path(__file__).resolve().parents[2] / "models" / "m5_3dof_x_inverse_mass" / "model.safetensors"


def per_call_us(fn, calls: int, repeats: int) -> float:
    rounds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        rounds.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(rounds)


def numpy_jacobian(dtype):
    """N(q) of the stored network in NumPy `dtype` (the input normalisation included)."""
    t = load_file(str(MODEL))
    layers = [(t[f"layers.{i}.weight"].astype(dtype), t[f"layers.{i}.bias"].astype(dtype)) for i in range(3)]
    from safetensors import safe_open

    with safe_open(str(MODEL), "np") as f:
        meta = f.metadata() or {}
    norm = json.loads(meta.get("normalisation", "null") or "null")
    offset = np.asarray(norm["offset"], dtype) if norm else np.zeros(3, dtype)
    scale = np.asarray(norm["scale"], dtype) if norm else np.ones(3, dtype)

    def jac(q):
        a = (np.asarray(q, dtype) - offset) * scale
        d = np.diag(scale)
        for i, (w, b) in enumerate(layers):
            z, d = w @ a + b, w @ d
            if i < len(layers) - 1:
                a = np.tanh(z)
                d = (1 - a * a)[:, None] * d
        return d

    return jac


def main() -> None:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    q = np.array([0.4, 0.9, -0.6])
    x64 = osmc.Coordinates.load(MODEL)
    x32 = osmc.Coordinates.load(MODEL, precision="f32")
    np32, np64 = numpy_jacobian(np.float32), numpy_jacobian(np.float64)
    assert np.abs(np64(q) - x64.jacobian(q)).max() < 1e-9, "the transcription is the same network"
    rows = [
        ("osmc f64", per_call_us(lambda: x64.jacobian(q), a.calls, a.repeats)),
        ("osmc f32", per_call_us(lambda: x32.jacobian(q), a.calls, a.repeats)),
        ("NumPy float64", per_call_us(lambda: np64(q), a.calls, a.repeats)),
        ("NumPy float32", per_call_us(lambda: np32(q), a.calls, a.repeats)),
    ]
    ref = rows[3][1]
    print(f"{'N(q), model 5':16} {'µs/call':>9} {'NumPy f32 / this':>17}")
    for name, t in rows:
        print(f"{name:16} {t:9.2f} {ref / t:17.2f}")


if __name__ == "__main__":
    main()
