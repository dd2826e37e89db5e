"""Plots of osmc simulation logs (MCAP, docs/logs.md).

``python -m osmc.plot run.mcap -o run.png`` draws thesis Fig. 6.13-style panels: task
coordinates (desired dashed), self-motion coordinates (desired dashed), the disturbing task
accelerations of eq. 6.5, and the joint angles. ``--gif [run.gif]`` animates the arm from the
``/arm`` scene messages. ``python -m osmc.plot sweep.csv -o sweep.png`` draws the coupling
statistics of a sweep table (``osmc sweep``, ``osmc.simulate_many``).

Pure Python: reads the log with the ``mcap`` package, draws with matplotlib (Pillow for GIFs).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from osmc._osmc import LOG_FIELDS

STATE_TOPIC = "/state"
SCENE_TOPIC = "/arm"
STATUS_TOPIC = "/status"

#: Fields of ``osmc.State`` that are arrays (docs/logs.md): the simulator's one list
#: (``osmc.LOG_FIELDS``) without the scalars and the energy record.
ARRAY_FIELDS = tuple(f for f in LOG_FIELDS if f not in ("t", "energy", "sigma_min", "in_domain"))


@dataclass
class Log:
    """The content of one simulation log as NumPy arrays (samples along axis 0)."""

    t: np.ndarray
    arrays: dict[str, np.ndarray]
    energy: np.ndarray  # (samples, 3): kinetic, potential, total
    sigma_min: np.ndarray
    scenario: dict[str, str] = field(default_factory=dict)
    status: dict[str, Any] = field(default_factory=dict)
    arm_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: The ``/arm`` drawings: (points × 3) base → joints → tip (z = 0 for a planar arm).
    arm_points: list[np.ndarray] = field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    @property
    def kinematic(self) -> bool:
        """True for logs of the first-order kinematic loop (eq. 6.2): the controller commands
        joint velocities (metadata ``command``; older logs name the controller instead)."""
        if "command" in self.scenario:
            return self.scenario["command"] == "velocity"
        return self.scenario.get("controller", "") in ("Kinematic", "ResolvedRate")

    @property
    def task(self) -> str:
        return self.scenario.get("task", "")


def read_log(path: str | Path) -> Log:
    """Reads an osmc MCAP log; raises ``ValueError`` naming the file when it is not one."""
    from mcap.exceptions import McapError

    try:
        return _read_log(Path(path))
    except McapError as e:
        raise ValueError(f"{path}: not a readable MCAP file: {e}") from e


def _read_log(path: Path) -> Log:
    from mcap.reader import make_reader

    rows: list[dict[str, Any]] = []
    arm_t: list[float] = []
    arm_points: list[np.ndarray] = []
    status: dict[str, Any] = {}
    scenario: dict[str, str] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        for _schema, channel, message in reader.iter_messages():
            if channel.topic == STATE_TOPIC:
                rows.append(json.loads(message.data))
            elif channel.topic == SCENE_TOPIC:
                msg = json.loads(message.data)
                for ent in msg.get("entities", []):
                    for line in ent.get("lines", []):
                        pts = np.array(
                            [[p["x"], p["y"], p.get("z", 0.0)] for p in line["points"]], dtype=float
                        )
                        arm_points.append(pts)
                        arm_t.append(message.log_time * 1e-9)
            elif channel.topic == STATUS_TOPIC:
                status = json.loads(message.data)
        f.seek(0)
        try:
            for rec in make_reader(f).iter_metadata():
                if rec.name == "scenario":
                    scenario = dict(rec.metadata)
        except Exception:  # noqa: BLE001 - metadata is optional for plotting
            pass
    if not rows:
        raise ValueError(f"{path}: no {STATE_TOPIC} messages; is this an osmc log?")
    t = np.array([r["t"] for r in rows], dtype=float)
    arrays = {k: np.array([r[k] for r in rows], dtype=float) for k in ARRAY_FIELDS}
    energy = np.array(
        [[r["energy"]["kinetic"], r["energy"]["potential"], r["energy"]["total"]] for r in rows],
        dtype=float,
    )
    sigma = np.array([r["sigma_min"] for r in rows], dtype=float)
    if "metrics_json" in status and status["metrics_json"]:
        status["metrics"] = json.loads(status["metrics_json"])
    return Log(t, arrays, energy, sigma, scenario, status, np.array(arm_t), arm_points)


def _task_names(log: Log) -> list[str]:
    task = log.task
    names: list[str] = []
    i = 0
    while i < len(task):
        if task.startswith("phi", i):
            names.append("φ")
            i += 3
        else:
            names.append(task[i])
            i += 1
    m = log["x"].shape[1]
    return names if len(names) == m else [f"x{k + 1}" for k in range(m)]


def _task_unit(name: str) -> str:
    return "rad" if name == "φ" else "m"


def plot_panels(log: Log, out: str | Path | None = None, title: str | None = None):
    """Fig. 6.13-style panels; saves to ``out`` if given and returns the figure."""
    import matplotlib

    if out is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = log.t
    names = _task_names(log)
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    for k, name in enumerate(names):
        c = colors[k % len(colors)]
        ax[0].plot(t, log["x"][:, k], color=c, label=f"{name}")
        ax[0].plot(t, log["x_set"][:, k], "--", color=c, lw=1, label=f"{name} desired")
        if not np.allclose(log["x_d"][:, k], log["x_set"][:, k]):
            ax[0].plot(t, log["x_d"][:, k], ":", color=c, lw=1, label=f"{name} prefiltered")
    units = sorted({_task_unit(n) for n in names})
    ax[0].set_ylabel(f"task coordinates ({', '.join(units)})")
    ax[0].set_title("(a) task coordinates x = f(q)")

    # Relative to the start: a model's ξ can sit at offsets of tens, where a jump of 0.3 would
    # be a flat line on a shared axis; the legend keeps each start value.
    xi0 = log["xi"][0] if len(t) else np.zeros(log["xi"].shape[1])
    for k in range(log["xi"].shape[1]):
        c = colors[k % len(colors)]
        ax[1].plot(t, log["xi"][:, k] - xi0[k], color=c, label=f"ξ{k + 1} (ξ{k + 1}(0) = {xi0[k]:.4g})")
        ax[1].plot(t, log["xi_set"][:, k] - xi0[k], "--", color=c, lw=1, label=f"ξ{k + 1} desired")
    ax[1].set_ylabel("ξ − ξ(0) (1)")
    ax[1].set_title("(b) self-motion coordinates ξ = φ(q), relative to the start")

    if log.kinematic:
        for k, name in enumerate(names):
            ax[2].plot(t, log["xdd_err"][:, k], color="tab:orange", label=f"J u_self ({name})")
        ax[2].set_ylabel("task velocity (m/s)")
        ax[2].set_title("(c) task velocity caused by the self-motion command")
    else:
        for k, name in enumerate(names):
            ax[2].plot(t, log["xdd_curv"][:, k], color="tab:blue", label=f"ẍ_curv = J̇q̇ ({name})")
            ax[2].plot(t, log["xdd_cc"][:, k], "--", color="tab:blue", label=f"ẍ_CC = JM⁻¹Cq̇ ({name})")
            ax[2].plot(t, log["xdd_err"][:, k], color="tab:orange", label=f"ẍ_err = JM⁻¹Nᵀη ({name})")
        unit = "rad/s²" if units == ["rad"] else "m/s²"
        ax[2].set_ylabel(f"task acceleration ({unit})")
        ax[2].set_title("(c) disturbing task accelerations (eq. 6.5)")

    for k in range(log["q"].shape[1]):
        ax[3].plot(t, log["q"][:, k], label=f"q{k + 1}")
    ax[3].set_ylabel("joint angles (rad)")
    ax[3].set_xlabel("time (s)")
    ax[3].set_title("(d) joint angles")

    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=7, ncol=3)
    name = title or log.scenario.get("name", "")
    state = log.status.get("status")
    if state == "failed":
        name = f"{name} — FAILED: {log.status.get('reason', '')}"
    if name:
        fig.suptitle(name, fontsize=10)
    fig.tight_layout()
    if out is not None:
        fig.savefig(out, dpi=110)
    return fig


def animate_arm(log: Log, out: str | Path, fps: int = 25, speed: float = 1.0):
    """Writes a GIF of the arm from the ``/arm`` drawings (Pillow writer)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    if not log.arm_points:
        raise ValueError("the log has no /arm scene messages (log.scene = false?)")
    times = log.arm_t
    dt_frame = speed / fps
    frames: list[int] = []
    next_t = times[0]
    for i, ti in enumerate(times):
        if ti >= next_t - 1e-12:
            frames.append(i)
            next_t = ti + dt_frame
    reach = max(float(np.abs(p).max()) for p in log.arm_points) * 1.1
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    (line,) = ax.plot([], [], "-o", color="tab:blue", lw=3, ms=6, mfc="0.2")
    (trace,) = ax.plot([], [], "-", color="tab:orange", lw=1)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes)
    tips: list[np.ndarray] = []

    def draw(i: int):
        pts = log.arm_points[i]
        line.set_data(pts[:, 0], pts[:, 1])
        tips.append(pts[-1])
        tr = np.array(tips)
        trace.set_data(tr[:, 0], tr[:, 1])
        label.set_text(f"t = {times[i]:.2f} s")
        return line, trace, label

    anim = FuncAnimation(fig, draw, frames=frames, blit=True)
    anim.save(str(out), writer=PillowWriter(fps=fps))
    plt.close(fig)


def draw_arm_3d(log: Log, out: str | Path, poses: int = 6, title: str | None = None):
    """Draws ``poses`` snapshots of the arm from the ``/arm`` drawings, evenly spaced in
    time, in one 3-D axes (matplotlib), older ones lighter, with the tip's path; a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not log.arm_points:
        raise ValueError("the log has no /arm scene messages (log.scene = false?)")
    if poses < 1:
        raise ValueError(f"poses: must be >= 1, got {poses}")
    idx = np.unique(np.linspace(0, len(log.arm_points) - 1, poses).round().astype(int))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    tips = np.array([p[-1] for p in log.arm_points])
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(idx)))
    for k, i in enumerate(idx):
        pts = log.arm_points[i]
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=colours[k], lw=2.5, ms=4,
                mfc="0.2", label=f"t = {log.arm_t[i]:.1f} s")
    ax.plot(tips[:, 0], tips[:, 1], tips[:, 2], "-", color="tab:orange", lw=2, label="tip path")
    ax.view_init(elev=18, azim=-70)
    allp = np.concatenate(log.arm_points)
    centre = 0.5 * (allp.max(axis=0) + allp.min(axis=0))
    half = 0.55 * float((allp.max(axis=0) - allp.min(axis=0)).max())
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title or log.scenario.get("name", ""), fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    fig.savefig(str(out), dpi=110)
    plt.close(fig)


def read_sweep(path: str | Path) -> dict[str, np.ndarray]:
    """A sweep table (CSV of ``osmc sweep``) as columns: ``q0`` (runs × n), ``ok`` and the
    metric columns as float arrays (``left_domain`` NaN where the run had no domain)."""
    import csv

    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "coupling_per_rad" not in rows[0]:
        raise ValueError(f"{path}: not a sweep table (no rows, or no coupling_per_rad column)")
    qcols = sorted((k for k in rows[0] if k.startswith("q0_")), key=lambda k: int(k[3:]))

    def num(v: str) -> float:
        return float(v) if v not in ("", "NaN", "nan") else float("nan")

    out: dict[str, np.ndarray] = {"q0": np.array([[num(r[k]) for k in qcols] for r in rows]),
                                  "ok": np.array([r["status"] == "ok" for r in rows])}
    for k in ("coupling_per_rad", "peak_task_deviation", "peak_self_deviation", "max_settling_time", "left_domain", "wall_s"):
        out[k] = np.array([num(r[k]) for r in rows])
    return out


def sweep_statistics(table: dict[str, np.ndarray]) -> dict[str, float | int]:
    """The coupling statistics ``osmc sweep`` prints for its table: median, p95 and max of
    ``coupling_per_rad`` over the runs that finished with a finite value (NumPy's linear
    quantiles, the library's one definition), and their number."""
    c = table["coupling_per_rad"]
    c = c[table["ok"] & np.isfinite(c)]
    if c.size == 0:
        return {"runs": 0, "median": float("nan"), "p95": float("nan"), "max": float("nan")}
    return {"runs": int(c.size), "median": float(np.quantile(c, 0.5)),
            "p95": float(np.quantile(c, 0.95)), "max": float(c.max())}


def plot_sweep(table: dict[str, np.ndarray], out: str | Path, title: str = "") -> None:
    """Three panels of a sweep (a table of ``read_sweep`` or the result of ``osmc.simulate_many``,
    which has the same columns): the distribution of the task deviation per radian of
    reconfiguration (log scale), the same against the start's distance from the first run's
    start, and the starts in the plane of the first two joints coloured by it; runs that
    left the coordinates' domain are marked, failed runs drawn as crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c, ok = table["coupling_per_rad"], table["ok"]
    left = table["left_domain"] == 1.0
    good = ok & np.isfinite(c) & (c > 0)
    if not good.any():
        raise ValueError("no finished run reconfigured the arm in a xi-only phase: nothing to plot")
    q0 = table["q0"]
    dist = np.linalg.norm(q0 - q0[0], axis=1)
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    bins = np.logspace(np.log10(c[good].min()), np.log10(c[good].max()) + 1e-9, 30)
    ax[0].hist([c[good & ~left], c[good & left]], bins=bins, stacked=True, color=["tab:blue", "tab:orange"],
               label=["inside the domain", "left the domain"])
    ax[0].set_xscale("log")
    med = sweep_statistics(table)["median"]
    ax[0].axvline(med, color="k", ls="--", lw=1, label=f"median {med:.3e}")
    ax[0].set_xlabel("peak task deviation per rad of reconfiguration")
    ax[0].set_ylabel("runs")
    ax[0].legend(fontsize=7)
    ax[1].scatter(dist[good & ~left], c[good & ~left], s=10, color="tab:blue")
    ax[1].scatter(dist[good & left], c[good & left], s=10, color="tab:orange")
    ax[1].set_yscale("log")
    ax[1].set_xlabel("‖q₀ − q₀(run 0)‖ (rad)")
    ax[1].set_ylabel("per rad")
    if q0.shape[1] >= 2:
        sc = ax[2].scatter(q0[good, 0], q0[good, 1], c=np.log10(c[good]), s=12, cmap="viridis")
        ax[2].scatter(q0[~ok, 0], q0[~ok, 1], marker="x", color="tab:red", label="failed")
        fig.colorbar(sc, ax=ax[2], label="log₁₀ per rad")
        ax[2].set_xlabel("q₀₁ (rad)")
        ax[2].set_ylabel("q₀₂ (rad)")
        if (~ok).any():
            ax[2].legend(fontsize=7)
    fig.suptitle(title or f"sweep: {len(c)} runs, {int((~ok).sum())} failed, {int(left.sum())} left the domain", fontsize=10)
    fig.tight_layout()
    fig.savefig(str(out), dpi=110)
    plt.close(fig)


def _output_problem(log: str, out: str, suffix: str) -> str | None:
    """Why ``out`` may not be written for ``log``: it is the input itself (also through a
    symlink or another spelling), or its extension is not ``suffix`` (matplotlib picks the
    format from it, so ``-o x.mcap`` would write a PNG named like a log)."""
    if Path(out).suffix.lower() != suffix:
        return f"{out}: must end in {suffix} (the format is taken from the extension)"
    try:
        if Path(out).exists() and Path(out).samefile(log):
            return f"{out}: is the input {log}; refusing to replace it"
    except OSError:
        pass
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m osmc.plot", description=__doc__.splitlines()[0])
    p.add_argument("log", help="an osmc MCAP log, or a sweep table (.csv) of osmc sweep")
    p.add_argument("-o", "--out", help="PNG of the panels (default: <log>.png; with --gif or "
                   "--arm3d the panels are drawn only when -o is given)")
    p.add_argument("--gif", nargs="?", const="", default=None,
                   help="also animate the arm into this GIF (default name: <log>.gif)")
    p.add_argument("--arm3d", nargs="?", const="", default=None,
                   help="also draw a few poses of the arm in 3-D into this PNG (default: <log>.arm.png)")
    p.add_argument("--poses", type=int, default=6, help="poses drawn by --arm3d")
    p.add_argument("--fps", type=int, default=25, help="GIF frames per second")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per second of GIF")
    args = p.parse_args(argv)
    outs = [(args.out, ".png")]
    if args.gif:
        outs.append((args.gif, ".gif"))
    if args.arm3d:
        outs.append((args.arm3d, ".png"))
    for out, suffix in outs:
        problem = out and _output_problem(args.log, out, suffix)
        if problem:
            print(f"error: {problem}", file=sys.stderr)
            return 2
    if args.log.endswith(".csv"):
        out = args.out or str(Path(args.log).with_suffix(".png"))
        try:
            plot_sweep(read_sweep(args.log), out)
        except (OSError, ValueError, KeyError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(out)
        return 0
    try:
        log = read_log(args.log)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    # `--arm3d poses.png` alone draws the poses only: the panels too only when asked for (-o)
    # or when nothing else was, so no file appears that the command did not name.
    if args.out or (args.gif is None and args.arm3d is None):
        out = args.out or str(Path(args.log).with_suffix(".png"))
        plot_panels(log, out)
        print(out)
    if args.gif is not None:
        gif = args.gif or str(Path(args.log).with_suffix(".gif"))
        try:
            animate_arm(log, gif, fps=args.fps, speed=args.speed)
        except (ValueError, RuntimeError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(gif)
    if args.arm3d is not None:
        png = args.arm3d or str(Path(args.log).with_suffix(".arm.png"))
        try:
            draw_arm_3d(log, png, poses=args.poses)
        except (ValueError, RuntimeError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
