"""The accuracy–cost front of a model: one config trained at several widths and depths, each measured
against a reference (the shipped model) on the same fresh samples of the model's domain.

Per architecture: the |angle − 90°| in the metric (median, p95), the ξ-vs-ξ p95 (r ≥ 2), the eq. 5.10
loss (the "training" set of :mod:`.evaluate`: the model's domain, 10⁴ samples drawn from the config's
seed, so every architecture and the reference see the same configurations), the multiply–adds of one
evaluation and the measured time of φ + N per configuration through the runtime.

Multiply–adds count the weights times the columns a sweep carries (biases and tanh not counted), as the
runtime evaluates (``coords/mlp``): with V = Σ_l d_l·d_{l−1} the weights of one value pass,

* φ + N: forward accumulation of [a | A] (1 + n columns) when n ≤ r or n ≤ 4, else a value pass and r
  reverse columns: (1 + n)·V or (1 + r)·V;
* φ + N + Ṅ(q, q̇): one sweep of [a | A | Ȧ], (1 + 2n)·V.

An architecture is *no worse* than the reference when each of the four statistics is ≤ the reference's.
Training runs are separate processes (``python -m osmc_trainer train``, the same path a user takes), at
most ``jobs`` at once; a finished architecture (its ``evaluation.json`` written for the same config) is
reused, so an interrupted front resumes.

    python -m osmc_trainer front trainer/configs/m5_3dof_x_inverse_mass.toml \\
        --hidden 64,64,64 --hidden 48,48,48 --reference models/m5_3dof_x_inverse_mass --out trainer/results/front/m5
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from .config import ConfigError, TrainConfig
from .files import write_text

#: Up to this many joints the runtime accumulates N forwards even when r < n (osmc-core's
#: ``FORWARD_MAX_INPUTS``).
FORWARD_MAX_INPUTS = 4

#: Configurations per timed batch and the repeats whose best is kept.
TIMING_CONFIGURATIONS, TIMING_REPEATS = 2000, 7

#: The statistics an architecture must not lose against the reference (key, label).
STATISTICS = (("median", "metric angle median"), ("p95", "metric angle p95"), ("xi_p95", "ξ-vs-ξ p95"), ("loss", "eq. 5.10 loss"))


def value_macs(widths: list[int]) -> int:
    """V = Σ_l d_l·d_{l−1}: the multiply–adds of one value pass through layers of ``widths`` [n, …, r]."""
    return sum(a * b for a, b in zip(widths[:-1], widths[1:]))


def forward_accumulation(n: int, r: int) -> bool:
    """Whether the runtime computes N forwards ([a | A]) rather than by a reverse pass."""
    return n <= r or n <= FORWARD_MAX_INPUTS


def macs(widths: list[int]) -> dict[str, int]:
    """Multiply–adds of φ, φ + N and φ + N + Ṅ(q, q̇) for a network of layer ``widths`` [n, …, r]."""
    n, r, v = widths[0], widths[-1], value_macs(widths)
    return {"phi": v, "phi_n": (1 + n) * v if forward_accumulation(n, r) else (1 + r) * v, "phi_n_rate": (1 + 2 * n) * v}


def label(hidden: list[int]) -> str:
    """The directory name of an architecture: ``h64-64-64``."""
    return "h" + "-".join(str(h) for h in hidden)


def parse_hidden(text: str) -> list[int]:
    """``"64,64,64"`` → [64, 64, 64]; widths must be positive integers."""
    try:
        widths = [int(t) for t in text.replace(" ", "").split(",") if t]
    except ValueError:
        raise ConfigError(f"--hidden {text!r}: expected comma-separated positive integers such as 64,64,64") from None
    if not widths or min(widths) < 1:
        raise ConfigError(f"--hidden {text!r}: expected comma-separated positive integers such as 64,64,64")
    return widths


@dataclass
class Point:
    """One architecture on the front."""

    name: str
    widths: list[int]
    macs_phi_n: int
    macs_phi_n_rate: int
    median: float
    p95: float
    xi_p95: float | None
    loss: float
    us_phi_n_f64: float | None = None
    us_phi_n_f32: float | None = None
    training_s: float | None = None
    no_worse: bool | None = None
    model: str = ""


def point_of(model_dir: Path, name: str | None = None) -> Point:
    """The statistics of a trained model directory (its ``evaluation.json`` and weights)."""
    from .export import read_metadata

    ev = json.loads((model_dir / "evaluation.json").read_text())["sets"]["training"]
    widths = widths_of(model_dir / "model.safetensors")
    m = macs(widths)
    xi = ev.get("self_motion_vs_self_motion")
    return Point(
        name=name or label(widths[1:-1]),
        widths=widths,
        macs_phi_n=m["phi_n"],
        macs_phi_n_rate=m["phi_n_rate"],
        median=ev["task_vs_self_motion"]["median_abs_dev_deg"],
        p95=ev["task_vs_self_motion"]["p95_abs_dev_deg"],
        xi_p95=None if xi is None or widths[-1] < 2 else xi["p95_abs_dev_deg"],
        loss=ev["loss"],
        training_s=read_metadata(model_dir / "model.safetensors")["training"].get("wall_time_s"),
        model=str(model_dir / "model.safetensors"),
    )


def widths_of(path: Path) -> list[int]:
    """[n, hidden…, r] from the tensor shapes of a weight file."""
    from safetensors import safe_open

    with safe_open(str(path), framework="numpy") as f:
        shapes = {k: f.get_slice(k).get_shape() for k in f.keys() if k.startswith("layers.") and k.endswith(".weight")}
    layers = sorted(shapes, key=lambda k: int(k.split(".")[1]))
    if not layers:
        raise ConfigError(f"{path}: no layers.<l>.weight tensors")
    return [shapes[layers[0]][1]] + [shapes[k][0] for k in layers]


def no_worse(p: Point, ref: Point) -> bool:
    """Every statistic of ``p`` ≤ the reference's (ξ-vs-ξ only where both have it)."""
    ok = p.median <= ref.median and p.p95 <= ref.p95 and p.loss <= ref.loss
    if p.xi_p95 is not None and ref.xi_p95 is not None:
        ok = ok and p.xi_p95 <= ref.xi_p95
    return ok


_TIMING = """
import json, sys, time, numpy as np, osmc
out = []
for path in sys.argv[3:]:
    row = []
    for precision in ("f64", "f32"):
        c = osmc.Coordinates.load(path, precision=precision)
        rng = np.random.default_rng(0)
        q = rng.uniform(-1.0, 1.0, size=(int(sys.argv[1]), c.dof))
        c.jacobians(q)
        best = min((lambda t0: (c.jacobians(q), time.perf_counter() - t0)[1])(time.perf_counter()) for _ in range(int(sys.argv[2])))
        row.append(best / len(q) * 1e6)
    out.append(row)
print(json.dumps(out))
"""


def time_models(paths: list[str]) -> list[tuple[float, float]]:
    """µs of φ + N per configuration through ``osmc.Coordinates.jacobians`` (f64, f32), one thread
    (``RAYON_NUM_THREADS=1`` in a child process: the batch calls are otherwise parallel)."""
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-c", _TIMING, str(TIMING_CONFIGURATIONS), str(TIMING_REPEATS), *paths],
                         env=env, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"timing the models failed: {res.stderr.strip()[-400:]}")
    return [tuple(r) for r in json.loads(res.stdout.strip().splitlines()[-1])]


def _finished(out: Path, hidden: list[int]) -> bool:
    try:
        return (out / "evaluation.json").is_file() and widths_of(out / "model.safetensors")[1:-1] == hidden
    except Exception:  # noqa: BLE001 - anything unreadable is retrained
        return False


def train_one(config: Path, hidden: list[int], out: Path, overrides: list[str], log: Path) -> float:
    """Trains one architecture into ``out`` in a child process; returns its wall time (s)."""
    cmd = [sys.executable, "-m", "osmc_trainer", "train", str(config), "--set", f"hidden={hidden}", "--out", str(out), "--quiet", "--force", "--no-figures"]
    for o in overrides:
        cmd += ["--set", o]
    t0 = time.perf_counter()
    with open(log, "w") as f:
        res = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"training {label(hidden)} failed (exit {res.returncode}): see {log}")
    return time.perf_counter() - t0


def run_front(config: Path, hiddens: list[list[int]], out: Path, reference: Path | None = None, overrides: list[str] | None = None,
              jobs: int = 1, timing: bool = True, progress: bool = True) -> dict[str, Any]:
    """Trains every architecture of ``hiddens`` not yet in ``out`` and writes ``front.json`` and
    ``front.png`` there; returns the document."""
    cfg = TrainConfig.load(config, overrides or [])
    out.mkdir(parents=True, exist_ok=True)
    todo = [h for h in hiddens if not _finished(out / label(h), h)]
    if progress and todo:
        print(f"{cfg.name}: training {len(todo)} of {len(hiddens)} architectures, {jobs} at a time", file=sys.stderr)

    def job(h: list[int]) -> None:
        s = train_one(config, h, out / label(h), overrides or [], out / f"{label(h)}.log")
        if progress:
            print(f"  {label(h)}: trained in {s:.0f} s", file=sys.stderr)

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        list(pool.map(job, todo))
    points = [point_of(out / label(h)) for h in hiddens]
    ref = point_of(reference, name="reference " + label(widths_of(reference / "model.safetensors")[1:-1])) if reference is not None else None
    if timing:
        every = points + ([ref] if ref is not None else [])
        for p, (t64, t32) in zip(every, time_models([p.model for p in every])):
            p.us_phi_n_f64, p.us_phi_n_f32 = t64, t32
    if ref is not None:
        for p in points:
            p.no_worse = no_worse(p, ref)
    doc = {
        "config": cfg.name,
        "domain": "the training set of the evaluation: the model's joint box, threshold and task region, fresh samples from the config's seed",
        "macs": "weights × sweep columns: φ + N (1 + n)·V forward or (1 + r)·V reverse, φ + N + Ṅ(q, q̇) (1 + 2n)·V, V = Σ d_l d_(l−1)",
        "timing": "µs of φ + N per configuration, osmc.Coordinates.jacobians on 2000 configurations, one thread, best of 7",
        "reference": None if ref is None else _row(ref),
        "points": [_row(p) for p in points],
    }
    write_text(out / "front.json", json.dumps(doc, indent=2) + "\n")
    figure(doc, out / "front.png")
    return doc


def _row(p: Point) -> dict[str, Any]:
    d = asdict(p)
    d["model"] = Path(p.model).parent.name if p.model else ""
    return d


def figure(doc: dict[str, Any], path: Path) -> None:
    """Two panels against multiply–adds of φ + N (log): the metric angle (median and p95) and the loss;
    the reference as a star, the architectures no worse than it filled."""
    from .plots import front_figure

    front_figure(doc, path)


def table(doc: dict[str, Any]) -> str:
    """A markdown table of the front (the reference first)."""
    head = ("| network | MACs φ + N | MACs φ + N + Ṅ | vs reference | median [deg] | p95 [deg] | ξ-vs-ξ p95 [deg] | eq. 5.10 loss "
            "| φ + N f64 / f32 [µs] | no worse |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    rows = [head]
    ref = doc.get("reference")
    every = ([ref] if ref else []) + doc["points"]
    for p in every:
        ratio = f"1/{ref['macs_phi_n'] / p['macs_phi_n']:.1f}" if ref else "—"
        xi = "—" if p["xi_p95"] is None else f"{p['xi_p95']:.2f}"
        us = "—" if p["us_phi_n_f64"] is None else f"{p['us_phi_n_f64']:.2f} / {p['us_phi_n_f32']:.2f}"
        verdict = "reference" if p is ref else {True: "yes", False: "no", None: "—"}[p["no_worse"]]
        widths = "→".join(str(w) for w in p["widths"])
        rows.append(f"| {widths} | {p['macs_phi_n']:,} | {p['macs_phi_n_rate']:,} | {ratio} | {p['median']:.3f} | {p['p95']:.2f} | {xi} "
                    f"| {p['loss']:.2e} | {us} | {verdict} |")
    return "\n".join(rows)
