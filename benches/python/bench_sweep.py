#!/usr/bin/env python3
"""Per-run throughput of a sweep (``osmc.simulate_many``) against the same runs one after another.

The runs are a shipped scenario from starts around its own (the sweep's own draw). Timed, in one
process on the same configurations:

* ``sequential, osmc.simulate``: the runs one after another, as a user loops today (each run keeps
  its logged samples and returns them as NumPy arrays; no MCAP file);
* ``sweep, jobs = 1``: ``osmc.simulate_many`` on one thread (no samples kept: the metrics only);
* ``sweep, jobs = J``: the same on J threads (default: one per core).

The sequential figure is measured on the first ``--sequential`` runs (their per-run time does not
depend on how many there are); the sweeps run all ``--samples``. Measure on an idle machine (load
average < 1): the sweep uses every core.

Usage: python benches/python/bench_sweep.py [--scenario scenarios/b_interleaved_3dof_zeta07.toml]
       [--samples 1000] [--sequential 40] [--duration 6.5] [--jobs 0]
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
import time
from pathlib import Path

import numpy as np
from release_wheel import require_release_wheel

import osmc

ROOT = Path(__file__).resolve().parents[2]


def with_start(text: str, q0: np.ndarray) -> str:
    """The scenario text with `[initial]` replaced by q0 and its relative paths made absolute."""
    text = text.replace('"../', f'"{ROOT}/')
    return re.sub(r"^\[initial\].*?(?=^\[)", f"[initial]\nq0 = {q0.tolist()}\n\n", text, count=1, flags=re.S | re.M)


def main() -> int:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"))
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--sequential", type=int, default=40)
    ap.add_argument("--duration", type=float, default=6.5, help="simulated seconds per run")
    ap.add_argument("--spread", type=float, default=0.2)
    ap.add_argument("--jobs", type=int, default=0)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; {args.scenario}, {args.duration} s per run")
    # The scenario's start (a one-run sweep of 0.1 s), then uniform offsets of ±spread per joint.
    start = osmc.simulate_many(args.scenario, samples=1, duration=0.1)["q0"][0]
    rng = np.random.default_rng(0)
    q0 = start + rng.uniform(-args.spread, args.spread, (args.samples, len(start)))
    q0[0] = start
    text = Path(args.scenario).read_text()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        for k in range(min(args.sequential, len(q0))):
            p = Path(tmp) / f"run{k}.toml"
            p.write_text(with_start(text, q0[k]))
            osmc.simulate(p, duration=args.duration)
        seq = (time.perf_counter() - t0) / min(args.sequential, len(q0))
    t0 = time.perf_counter()
    osmc.simulate_many(args.scenario, q0=q0[: args.sequential], duration=args.duration, jobs=1)
    one = (time.perf_counter() - t0) / min(args.sequential, len(q0))
    t0 = time.perf_counter()
    many = osmc.simulate_many(args.scenario, q0=q0, duration=args.duration, jobs=args.jobs)
    par = (time.perf_counter() - t0) / len(q0)
    print(f"sequential osmc.simulate: {seq * 1e3:.1f} ms per run ({args.duration / seq:.1f}x real time)")
    print(f"sweep, jobs = 1:          {one * 1e3:.1f} ms per run ({seq / one:.2f}x the sequential per-run throughput)")
    print(f"sweep, jobs = {many['jobs']}, {len(q0)} runs: {par * 1e3:.1f} ms per run ({seq / par:.2f}x the sequential per-run throughput)")
    c = many["coupling_per_rad"][many["ok"] & np.isfinite(many["coupling_per_rad"])]
    if not len(c):
        print("no run reconfigured the arm in a xi-only phase (is the duration past the first xi jump?)")
        return 0
    print(f"coupling per rad over the sweep: median {np.median(c):.3e}, p95 {np.percentile(c, 95):.3e}, max {c.max():.3e}; "
          f"{int(np.nansum(many['left_domain']))} runs left the domain, {int((~many['ok']).sum())} failed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
