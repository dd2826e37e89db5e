"""A sweep: one scenario from many starts, its table of per-run coupling and the figure of it.

    python examples/sweep.py [--samples N] [--out DIR]

Scenario (b) of the thesis (the 3-DoF arm, learned coordinates of model 5, augmented impedance)
from N starts: the scenario's own and N − 1 with every joint offset by up to 0.1 rad. The
coupling of a run is the peak task deviation per radian of joint travel in the phases where only
ξ was commanded (`osmc.coupling_per_rad`); `osmc sweep` does the same from the command line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import osmc
from osmc import plot

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--duration", type=float, default=5.5, help="seconds per run (ξ jumps at 4 s)")
    ap.add_argument("--out", type=Path, default=Path("."))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    t = osmc.simulate_many(SCENARIO, samples=args.samples, spread=0.1, duration=args.duration)
    s = plot.sweep_statistics(t)  # what `osmc sweep` prints for its table
    print(f"{s['runs']} runs: coupling per rad median {s['median']:.3e}, p95 {s['p95']:.3e}, max {s['max']:.3e}")

    # The figure of the sweep (`python -m osmc.plot sweep.csv` draws the same from `osmc sweep`'s table).
    plot.plot_sweep(t, args.out / "sweep.png")
    print(f"wrote {args.out / 'sweep.png'}")


if __name__ == "__main__":
    main()
