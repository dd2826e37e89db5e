"""Null-space control on 7-DoF arms, compared: the benchmark a practitioner would run.

Every controller of the comparison (``CONTROLLERS``) runs the same four experiments on a spatial
arm (the Panda, the xArm7) from several seeded starts, in two plants:

* ``sim`` — this library's simulator (``osmc.simulate``: continuous RK4, the controller evaluated
  at every stage, the controller's model is the plant);
* ``mujoco`` — MuJoCo at 1 kHz (``osmc.mujoco_plant``), the torque computed from MuJoCo's state
  once per millisecond and held over it, as on a robot; with the plant's masses, centres of mass
  and inertias perturbed from the controller's model by a seeded ±10 % or ±20 %, joint friction
  and damping, measurement noise and the arm's torque and torque-rate limits.

The experiments (each a piecewise-constant set-point schedule, the same in both plants):

* ``swing`` — the hand held while the self-motion goal (ξ, or the posture joint for the joint
  posture controllers) jumps by ``SWING`` and back: the peak task deviation per radian of joint
  motion, at matched peak joint speed (each controller's self-motion stiffness scaled so that its
  peak joint speed equals the dynamically consistent projector's, as the velocity terms grow with
  q̇²);
* ``cycles`` — the hand along a circle for 10 cycles with the self-motion goal fixed: the drift of
  the elbow (ξ or the posture joint) and of the whole posture after the hand has come back;
* ``goal`` — a self-motion goal away from the start (the swing's jump, matched to the same joint
  motion): the residual error at rest, the energy left in the null-space spring, the overshoot and
  settling time against the designed ζ's;
* ``contact`` (MuJoCo) — the hand commanded 2 cm into a plane: the contact force against the
  stiffness's K·δ, and the self-motion during contact.

    python -m osmc.nullspace_benchmark --robot panda --starts 3 --json panda.json

prints a table (and a progress bar on stderr); ``--plants`` and ``--experiments`` select.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import osmc
from osmc import nullspace_tables
from osmc.nullspace_tables import SUMMARY_KEYS  # noqa: F401 (part of this module's interface)


def _find_root() -> Path:
    """The repository with the shipped robots: the working directory or one above it, else the
    source tree this module was installed from."""
    for d in [Path.cwd(), *Path.cwd().parents, *Path(__file__).resolve().parents]:
        if (d / "models" / "urdf" / "panda.urdf").is_file():
            return d
    return Path.cwd()


ROOT = _find_root()

#: The joint the posture controllers' set point drives (its number, 1-based as everywhere in osmc:
#: the elbow joint q₃), as in the shipped scenario g_panda_nullspace_elbow.
POSTURE_JOINT = 3
#: Speed and motion matching of the swing: relative tolerance and at most this many reruns.
MATCH_TOL, MATCH_ITERATIONS = 0.03, 4
#: Self-motion jump of the swing and goal experiments (rad of the chart: q₃, ψ or the learned ξ).
SWING = 0.4
#: The hand's circle in the cycles experiment: radius (m), period (s), waypoints per cycle.
CIRCLE_RADIUS, CIRCLE_PERIOD, CIRCLE_POINTS, CYCLES = 0.05, 2.0, 40, 10
#: Timing (s).
HOLD, PHASE, SETTLE = 0.5, 2.5, 3.0
#: The goal experiment's time after the jump (s): the matched (soft) self-motion springs settle to 2 %
#: in about 2.5 s, so at 10 s the residual is the rest point's, not the transient's.
GOAL_REST = 10.0
STEP = 1e-3
#: Task stiffness (N/m, N·m/rad) and self-motion stiffness (N·m/rad) of the shipped Panda scenarios.
STIFFNESS_X = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
STIFFNESS_XI, ZETA = 20.0, 0.7
#: robosuite's OSC gains: k_p (1/s²) for every axis, the posture's k₀ (1/s²), ζ = 1.
OSC_KP, OSC_K0 = 150.0, 10.0
#: franka_ros's defaults (compliance_param.cfg): 200 N/m, 10 N·m/rad, null space 0.5 N·m/rad. At
#: the library's 1500 N/m and 150 N·m/rad its unit-mass damping 2√K diverges at 1 kHz on the
#: URDF's wrist inertias (no motor armature in the model): |q̇₇| > 100 rad/s within 30 ms.
FRANKA_KX, FRANKA_KNS = [200.0, 200.0, 200.0, 10.0, 10.0, 10.0], 0.5
#: The published damping of franka_ros and robosuite: D = 2√K (ζ = 1).
PUBLISHED_ZETA = 1.0
#: Contact: the plane 1 cm beyond the hand, the set point 2 cm beyond it (m).
CONTACT_GAP, CONTACT_DEPTH, CONTACT_TIP_RADIUS = 0.01, 0.03, 0.005


@dataclass(frozen=True)
class Robot:
    """A shipped 7-DoF arm and its learned pose model, if one ships."""

    name: str
    urdf: Path
    tip: str
    q0: tuple[float, ...]
    model: Path | None
    rate_limit: float


ROBOTS = {
    "panda": Robot("panda", ROOT / "models/urdf/panda.urdf", "panda_hand_tcp",
                   (0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6), ROOT / "models/panda_pose_inverse_mass/model.safetensors", 1000.0),
    "xarm7": Robot("xarm7", ROOT / "models/urdf/xarm7.urdf", "link_eef",
                   (0.0, 0.3, 0.0, 1.2, 0.0, 0.9, 0.0), ROOT / "models/xarm7_pose_inverse_mass/model.safetensors", 1000.0),
}


@dataclass(frozen=True)
class ControllerCase:
    """One controller of the comparison: registry name, coordinates, options, gains style."""

    label: str
    name: str
    coords: str  # "posture" (ξ = q₃), "swivel" or "learned"
    options: dict[str, Any] = field(default_factory=dict)
    style: str = "osmc"  # "osmc", "franka", "osc", "nullspace"

    @property
    def posture(self) -> bool:
        return self.coords == "posture"


CONTROLLERS = [
    ControllerCase("franka_ros Cartesian impedance", "cartesian_impedance", "posture", style="franka"),
    ControllerCase("robosuite OSC", "operational_space", "posture", style="osc"),
    ControllerCase("robosuite OSC + mu", "operational_space", "posture", {"compensate_velocity": True}, style="osc"),
    ControllerCase("DC projector, joint posture", "nullspace", "posture", style="nullspace"),
    ControllerCase("DC projector, swivel angle", "projected_osmc", "swivel"),
    ControllerCase("DC projector, swivel angle + mu", "projected_osmc", "swivel", {"compensate_velocity": True}),
    ControllerCase("projected OSMC", "projected_osmc", "learned"),
    ControllerCase("projected OSMC + mu", "projected_osmc", "learned", {"compensate_velocity": True}),
    ControllerCase("OSMC augmented (D on M_x, M_xi)", "augmented_impedance", "learned", {"damping_design": "independent"}),
    ControllerCase("OSMC augmented (D on M_a)", "augmented_impedance", "learned", {"damping_design": "augmented"}),
    ControllerCase("OSMC feed-forward + prefilter", "augmented_feedforward", "learned", style="feedforward"),
]
#: The feed-forward controller's set-point prefilter (thesis §6.3.1): ω₀ (rad/s), ζ_p.
PREFILTER_OMEGA, PREFILTER_ZETA = 2 * math.pi, 0.7
#: The reference of the speed matching.
REFERENCE = "DC projector, joint posture"
#: The plants: name → MuJoCo options (None: the library's simulator).
PLANTS = ("sim", "mujoco", "mujoco_10", "mujoco_20")
EXPERIMENTS = ("swing", "cycles", "goal", "contact")


def _fail(msg: str) -> None:
    raise osmc.OsmcValueError(msg)


def check_arguments(robot: str, plants: Sequence[str], experiments: Sequence[str], starts: int,
                    controllers: Sequence[str] | None) -> None:
    """Refuses bad arguments by name (``OsmcValueError``, a ``ValueError``)."""
    if robot not in ROBOTS:
        _fail(f"robot: unknown {robot!r}; known: {', '.join(ROBOTS)}")
    for p in plants:
        if p not in PLANTS:
            _fail(f"plants: unknown {p!r}; known: {', '.join(PLANTS)}")
    for e in experiments:
        if e not in EXPERIMENTS:
            _fail(f"experiments: unknown {e!r}; known: {', '.join(EXPERIMENTS)}")
    if not isinstance(starts, int) or isinstance(starts, bool) or starts < 1 or starts > 100:
        _fail(f"starts: must be an integer in 1..100, got {starts!r}")
    labels = [c.label for c in CONTROLLERS]
    for c in controllers or []:
        if c not in labels:
            _fail(f"controllers: unknown {c!r}; known: {'; '.join(labels)}")
    if "contact" in experiments and plants == ["sim"]:
        _fail("experiments: contact needs a MuJoCo plant (the library's simulator has no contacts)")


# ---------------------------------------------------------------------------------------------
# Set-point schedules: (t, task offset dx (6), self-motion goal offset (1)) piecewise constant.

Schedule = list[tuple[float, list[float], float]]


def schedule(experiment: str, swing: float = SWING) -> tuple[Schedule, float]:
    """The set-point changes of an experiment and its duration; `swing` is the self-motion jump of
    the swing and goal experiments."""
    zero6 = [0.0] * 6
    if experiment == "swing":
        return [(HOLD, zero6, swing), (HOLD + PHASE, zero6, 0.0)], HOLD + 2 * PHASE
    if experiment == "goal":
        return [(HOLD, zero6, swing)], HOLD + GOAL_REST
    if experiment == "cycles":
        out: Schedule = []
        for k in range(1, CYCLES * CIRCLE_POINTS + 1):
            a = 2 * math.pi * k / CIRCLE_POINTS
            t = HOLD + k * CIRCLE_PERIOD / CIRCLE_POINTS
            out.append((t, [CIRCLE_RADIUS * math.sin(a), CIRCLE_RADIUS * (1 - math.cos(a)), 0, 0, 0, 0], 0.0))
        return out, HOLD + CYCLES * CIRCLE_PERIOD + SETTLE
    if experiment == "contact":
        return [(HOLD, [0, 0, -CONTACT_DEPTH, 0, 0, 0], 0.0), (HOLD + PHASE, [0, 0, -CONTACT_DEPTH, 0, 0, 0], SWING)], HOLD + 2 * PHASE
    raise ValueError(f"experiment: unknown {experiment!r}")


# ---------------------------------------------------------------------------------------------
# Gains and coordinates of one controller case.

def gains(case: ControllerCase, k_xi: float) -> tuple[list[float], float]:
    """(stiffness, ζ) of a case: n entries, task first."""
    if case.style == "osc":
        return [OSC_KP] * 6 + [OSC_K0 * k_xi / STIFFNESS_XI], PUBLISHED_ZETA
    if case.style == "feedforward":
        # Its speed is the prefilter's (prefilter_omega), its feedback keeps the nominal gains.
        return STIFFNESS_X + [STIFFNESS_XI], ZETA
    if case.style == "franka":
        return FRANKA_KX + [FRANKA_KNS * k_xi / STIFFNESS_XI], PUBLISHED_ZETA
    return STIFFNESS_X + [k_xi], ZETA


def prefilter_omega(k_xi: float) -> float:
    """The feed-forward controller's prefilter ω₀ for the speed matching's stiffness: a prefiltered
    step's peak speed grows with ω₀ as an impedance's with √K."""
    return PREFILTER_OMEGA * math.sqrt(k_xi / STIFFNESS_XI)


def coordinates(robot: Robot, arm: osmc.SpatialChain, case: ControllerCase) -> osmc.Coordinates | None:
    if case.coords == "posture":
        return osmc.Coordinates.analytic("joint_subset", arm, joints=[POSTURE_JOINT], task="pose")
    if case.coords == "swivel":
        return osmc.Coordinates.analytic("swivel", arm, task="pose")
    if robot.model is None:
        return None
    return osmc.Coordinates.load(str(robot.model))


def scenario_coordinates(robot: Robot, case: ControllerCase) -> str:
    if case.coords == "posture":
        return f'analytic = "joint_subset"\njoints = [{POSTURE_JOINT}]'
    if case.coords == "swivel":
        return 'analytic = "swivel"'
    return f'model = "{robot.model}"'


# ---------------------------------------------------------------------------------------------
# The two plants.

@dataclass
class Run:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    xi: np.ndarray
    xi_goal: np.ndarray
    contact: np.ndarray | None
    failure: str | None
    seconds: float


def run_sim(robot: Robot, case: ControllerCase, q0: np.ndarray, experiment: str, k_xi: float, work: Path,
            swing: float = SWING) -> Run:
    sched, duration = schedule(experiment, swing)
    k, zeta = gains(case, k_xi)
    opts = [f"{key} = {json.dumps(v)}" for key, v in case.options.items()]
    lines = [
        f'name = "bench_{case.name}"', 'description = "null-space benchmark"', f"duration = {duration}", f"step = {STEP}",
        "[robot]", 'kind = "spatial"', f'urdf = "{robot.urdf}"', f'tip = "{robot.tip}"', 'task = "pose"',
        "[coordinates]", scenario_coordinates(robot, case),
        "[controller]", f'kind = "{case.name}"', f"stiffness_x = {k[:6]}", f"stiffness_xi = {k[6]}",
        f"damping_ratio = {zeta}", *opts,
        *(["[prefilter]", f"omega = {prefilter_omega(k_xi)}", f"zeta = {PREFILTER_ZETA}"] if case.style == "feedforward" else []),
        "[initial]", f"q0 = {[float(v) for v in q0]}",
        # Every step (as the MuJoCo loop records): peaks of 1-ms events need it.
        "[log]", f"every = {STEP}", "scene = false",
    ]
    for t, dx, dxi in sched:
        lines += ["[[schedule]]", f"t = {t}", f"dx = {dx}", f"dxi = [{dxi}]"]
    path = work / "bench.toml"
    path.write_text("\n".join(lines) + "\n")
    t0 = time.perf_counter()
    r = osmc.simulate(str(path))
    a = r["arrays"]
    return Run(a["t"][:, 0], a["q"], a["qd"], a["xi"][:, 0], a["xi_set"][:, 0], None, r["failure"], time.perf_counter() - t0)


def plant_options(robot: Robot, plant: str, seed: int, contact_at: np.ndarray | None) -> Any:
    from osmc import mujoco_plant as mp

    error = {"mujoco": 0.0, "mujoco_10": 0.1, "mujoco_20": 0.2}[plant]
    contact = None
    if contact_at is not None:
        contact = mp.Contact(shape="plane", position=tuple(contact_at - [0, 0, CONTACT_GAP]), normal=(0, 0, 1),
                             tip_radius=CONTACT_TIP_RADIUS)
    if error == 0.0:
        return mp.PlantOptions(contact=contact, timestep=STEP)
    return mp.PlantOptions(mass_error=error, seed=seed, joint_friction=0.05, joint_damping=0.05, q_noise=1e-5, qd_noise=1e-3,
                           torque_limits="urdf", torque_rate_limit=robot.rate_limit, contact=contact, timestep=STEP)


def run_mujoco(robot: Robot, arm: osmc.SpatialChain, case: ControllerCase, q0: np.ndarray, experiment: str, k_xi: float,
               plant: str, seed: int, swing: float = SWING) -> Run:
    from osmc import mujoco_plant as mp

    sched, duration = schedule(experiment, swing)
    k, zeta = gains(case, k_xi)
    coords = coordinates(robot, arm, case)
    kwargs: dict[str, Any] = dict(case.options)
    if case.style == "nullspace":
        kwargs["joint_gains_at"] = q0
    ctl = osmc.Controller(case.name, arm, coords=coords, stiffness=k, damping_ratio=zeta, task="pose", **kwargs)
    # x₀ and ξ₀ from the controller's own log at q0 (a fresh controller then runs the loop: the
    # posture controllers capture their reference at their first step).
    probe = osmc.Controller(case.name, arm, coords=coords, stiffness=k, damping_ratio=zeta, task="pose", **kwargs)
    _, log = probe.step(q0, np.zeros(arm.dof), np.zeros(ctl.setpoint_dim))
    # The posture controllers' chart is the joint itself (their logs carry no "xi").
    x0 = np.asarray(log["x"])
    xi0 = float(q0[POSTURE_JOINT - 1]) if case.posture else float(np.asarray(log["xi"])[0])
    tip0 = np.asarray(arm.frame_pose(q0))[:3, 3]
    plant_ = mp.Plant(robot.urdf, robot.tip, plant_options(robot, plant, seed, tip0 if experiment == "contact" else None))
    times = np.array([s[0] for s in sched])
    setpoints = [np.concatenate([x0, [xi0]])] + [np.concatenate([x0 + np.asarray(dx), [xi0 + dxi]]) for _, dx, dxi in sched]
    zeros = np.zeros(ctl.setpoint_dim)
    # On the pose's rotation group (orientation in the chart log(R R0ᵀ)), as the simulator filters.
    prefilter = (
        osmc.Prefilter(setpoints[0], prefilter_omega(k_xi), PREFILTER_ZETA, chain=arm, task="pose")
        if case.style == "feedforward"
        else None
    )

    def policy(t: float, q: np.ndarray, qd: np.ndarray) -> Any:
        target = setpoints[int(np.searchsorted(times, t + 0.5 * STEP, side="right"))]
        if prefilter is not None:
            # The prefilter's output at the start of this millisecond, then one step toward the target.
            pos, vel, acc = prefilter.desired(target)
            prefilter.step(target, STEP)
            return ctl.step(q, qd, pos, vel, acc)
        return ctl.step(q, qd, target, zeros, zeros)

    t0 = time.perf_counter()
    out = mp.run(plant_, policy, q0, duration, record=() if case.posture else ("xi",))
    n = len(out["tau"])
    xi = out["q"][:n, POSTURE_JOINT - 1] if case.posture else np.asarray(out["xi"])[:, 0]
    goal = np.array([setpoints[int(np.searchsorted(times, t + 0.5 * STEP, side="right"))][-1] for t in out["t"][:n]])
    return Run(out["t"][:n], out["q"][:n], out["qd"][:n], xi, goal, out["contact_force"][:n],
               out["failure"], time.perf_counter() - t0)


# ---------------------------------------------------------------------------------------------
# Metrics.

def rotation_angle(r: np.ndarray) -> float:
    """The angle of a rotation matrix, accurate near 0 (atan2 of sin and cos, not acos of a
    cosine whose rounding alone reads as 1.5e-8 rad)."""
    s = 0.5 * math.sqrt((r[2, 1] - r[1, 2]) ** 2 + (r[0, 2] - r[2, 0]) ** 2 + (r[1, 0] - r[0, 1]) ** 2)
    return math.atan2(s, 0.5 * (np.trace(r) - 1.0))


def task_deviation(arm: osmc.SpatialChain, q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """‖Δp‖ (m) and the rotation angle (rad) together, per sample, against the pose at q_ref."""
    t0 = np.asarray(arm.frame_pose(q_ref))
    out = np.empty(len(q))
    for i, qi in enumerate(q):
        t = np.asarray(arm.frame_pose(qi))
        dp = np.linalg.norm(t[:3, 3] - t0[:3, 3])
        out[i] = math.hypot(dp, rotation_angle(t[:3, :3] @ t0[:3, :3].T))
    return out


def swing_metrics(arm: osmc.SpatialChain, r: Run) -> dict[str, float | None]:
    """The coupling per radian over the two swing phases (``osmc.coupling_per_rad``: peak task
    deviation over joint motion, phases that barely moved skipped); peak |q̇|; the joint motion of
    the first phase."""
    phases, speed, first = [], 0.0, None
    for a, b in ((HOLD, HOLD + PHASE), (HOLD + PHASE, HOLD + 2 * PHASE)):
        k = (r.t >= a) & (r.t < b)
        if not k.any():
            continue
        idx = np.flatnonzero(k)
        motion = float(np.linalg.norm(r.q[idx[-1]] - r.q[idx[0]]))
        first = motion if first is None else first
        speed = max(speed, float(np.abs(r.qd[idx]).max()))
        dev = float(task_deviation(arm, r.q[idx], r.q[idx[0]]).max())
        phases.append({"kind": "self_only", "peak_task_deviation": dev, "joint_travel": motion})
    return {"per_rad": osmc.coupling_per_rad(phases), "peak_speed": speed, "motion": first}


def cycles_metrics(r: Run, q0: np.ndarray) -> dict[str, float | None]:
    """Elbow (ξ or posture joint) and posture drift after the cycles, at rest."""
    return {"xi_drift": float(abs(r.xi[-1] - r.xi[0])), "posture_drift": float(np.linalg.norm(r.q[-1] - q0))}


def stored_energy(r: Run, case: ControllerCase, k_xi: float, q0: np.ndarray) -> float | None:
    """The energy left in the null-space spring at the end: ½ K_ξ e_ξ² for a ξ impedance and the
    library's joint-posture projector (its other joints follow q: no spring); franka_ros's posture
    PD springs every joint to its start but the driven one, ½ K₀ ‖q − q_d‖²; robosuite's posture
    torque M(q) k₀ (q_d − q) is no potential's gradient (none)."""
    e = r.xi[-1] - r.xi_goal[-1]
    if case.style == "osc":
        return None
    if case.style == "franka":
        q_d = np.array(q0, dtype=float)
        q_d[POSTURE_JOINT - 1] = r.xi_goal[-1]
        return 0.5 * gains(case, k_xi)[0][6] * float(np.sum((r.q[-1] - q_d) ** 2))
    return 0.5 * k_xi * float(e) ** 2


def goal_metrics(r: Run, case: ControllerCase, k_xi: float, zeta: float, q0: np.ndarray) -> dict[str, float | None]:
    """Residual |ξ − ξ_d| at rest, stored null-space spring energy, overshoot and settling (2 %)."""
    goal = r.xi_goal[-1]
    start = r.xi[np.searchsorted(r.t, HOLD) - 1]
    step = goal - start
    k = r.t >= HOLD
    e = (r.xi[k] - start) / step if abs(step) > 1e-12 else np.zeros(k.sum())
    overshoot = float(max(0.0, e.max() - 1.0))
    outside = np.flatnonzero(np.abs(e - 1.0) > 0.02)
    settling = float(r.t[k][outside[-1]] - HOLD) if outside.size else 0.0
    residual = float(abs(r.xi[-1] - goal))
    designed = math.exp(-math.pi * zeta / math.sqrt(1 - zeta * zeta)) if zeta < 1 else 0.0
    return {"residual": residual, "energy": stored_energy(r, case, k_xi, q0), "overshoot": overshoot, "designed_overshoot": designed,
            "settling": settling}


def contact_metrics(r: Run, case: ControllerCase) -> dict[str, float | None]:
    """Mean contact force in the second half of the push against the static K_z δ (δ: how far the
    set point lies beyond where the tip sphere touches the plane; K_z the controller's stiffness,
    none for the OSC, whose stiffness is an acceleration gain scaled by the varying Λ̂), and the
    self-motion made in contact when the goal jumps."""
    if r.contact is None:
        return {}
    k = (r.t > HOLD + 1.5) & (r.t < HOLD + PHASE)
    k_z = None if case.style == "osc" else gains(case, STIFFNESS_XI)[0][2]
    expected = None if k_z is None else k_z * (CONTACT_DEPTH - CONTACT_GAP + CONTACT_TIP_RADIUS)
    j = r.t >= HOLD + PHASE
    return {"force": float(np.mean(r.contact[k])) if k.any() else None, "force_expected": expected,
            "xi_motion_in_contact": float(abs(r.xi[j][-1] - r.xi[j][0])) if j.any() else None}


# ---------------------------------------------------------------------------------------------

def starts_for(robot: Robot, arm: osmc.SpatialChain, count: int, seed: int) -> list[np.ndarray]:
    """The shipped start, then seeded draws from the middle of the joint ranges (σ_min(J) ≥ 0.05)."""
    out = [np.asarray(robot.q0)]
    if count > 1:
        lo, hi = arm.limits[:, 0], arm.limits[:, 1]
        inner = list(zip(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo)))
        out += list(np.asarray(arm.sample_configurations(count - 1, "pose", threshold=0.05, bounds=inner, seed=seed)))
    return out


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.quiet, self.t0 = total, 0, quiet, time.perf_counter()

    def __call__(self, what: str) -> None:
        self.done += 1
        if self.quiet:
            return
        frac = self.done / max(self.total, 1)
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r[{bar:<30}] {self.done}/{self.total} {time.perf_counter() - self.t0:6.1f} s  {what[:60]:<60}")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def benchmark(robot: str = "panda", plants: Sequence[str] = ("sim", "mujoco"), experiments: Sequence[str] = ("swing", "cycles", "goal"),
              starts: int = 3, seed: int = 1, controllers: Sequence[str] | None = None, quiet: bool = False,
              on_row: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Runs the comparison; one row per (plant, experiment, start, controller) with its metrics."""
    plants, experiments = list(plants), list(experiments)
    check_arguments(robot, plants, experiments, starts, controllers)
    rb = ROBOTS[robot]
    arm = osmc.SpatialChain.from_urdf(str(rb.urdf), tip=rb.tip)
    cases = [c for c in CONTROLLERS if (controllers is None or c.label in controllers) and not (c.coords == "learned" and rb.model is None)]
    if REFERENCE not in [c.label for c in cases] and "swing" in experiments:
        cases = [c for c in CONTROLLERS if c.label == REFERENCE] + cases
    qs = starts_for(rb, arm, starts, seed)
    jobs = [(p, e) for p in plants for e in experiments if not (e == "contact" and p == "sim")]
    progress = Progress(len(cases) * len(qs) * len(jobs), quiet)
    rows: list[dict[str, Any]] = []
    # (controller, start) → the swing's matched (K_ξ, jump) on the exact model.
    tuned: dict[tuple[str, int], tuple[float, float]] = {}
    with tempfile.TemporaryDirectory(prefix="osmc-bench-") as tmp:
        for plant, exp in jobs:
            for s, q0 in enumerate(qs):
                ref_speed = ref_motion = None
                ordered = sorted(cases, key=lambda c: c.label != REFERENCE)
                for case in ordered:
                    def once(k_xi: float, swing: float = SWING) -> Run:
                        if plant == "sim":
                            return run_sim(rb, case, q0, exp, k_xi, Path(tmp), swing)
                        return run_mujoco(rb, arm, case, q0, exp, k_xi, plant, seed + s, swing)

                    k_xi, jump = STIFFNESS_XI, SWING
                    if exp == "goal" and (case.label, s) in tuned:
                        # The swing's matched jump and stiffness: the same reconfiguration at the
                        # same speed as the reference (a jump of SWING in a learned chart can lie
                        # beyond the chart's end, and K_ξ per unit of a flat chart is a weak spring
                        # that does not come to rest within the run).
                        k_xi, jump = tuned[(case.label, s)]
                    try:
                        r = once(k_xi, jump)
                    except (osmc.OsmcError, ValueError) as e:
                        # A controller that cannot run here (e.g. σ_min below its threshold
                        # at this start) is a row with its reason, not the end of the table.
                        rows.append({"robot": robot, "plant": plant, "experiment": exp, "start": s,
                                     "controller": case.label, "failure": f"{type(e).__name__}: {e}", "seconds": 0.0})
                        progress(f"{plant} {exp} {case.label}")
                        continue
                    row: dict[str, Any] = {"robot": robot, "plant": plant, "experiment": exp, "start": s, "controller": case.label,
                                           "failure": r.failure, "seconds": r.seconds}
                    if exp == "swing" and r.failure is None:
                        m = swing_metrics(arm, r)
                        if case.label == REFERENCE:
                            ref_speed, ref_motion = m["peak_speed"], m["motion"]
                        elif (case.label, s) in tuned and plant not in ("sim", "mujoco"):
                            # With model error: the gains tuned on the exact model, as a robot is
                            # tuned on its nominal model and then deployed.
                            k_xi, swing = tuned[(case.label, s)]
                            row["swing"] = swing
                            try:
                                r = once(k_xi, swing)
                                row["failure"] = r.failure
                                m = swing_metrics(arm, r) if r.failure is None else m
                            except (osmc.OsmcError, ValueError) as e:
                                row["failure"] = f"{type(e).__name__}: {e}"
                        elif ref_speed and m["peak_speed"] and m["motion"] and ref_motion:
                            # The same reconfiguration at the same speed: the jump scaled to the
                            # reference's joint motion, the stiffness to its peak speed (a linear
                            # response's peak speed grows with the jump and with √K), repeated
                            # until both agree to MATCH_TOL.
                            swing = SWING
                            for _ in range(MATCH_ITERATIONS):
                                if (abs(m["peak_speed"] / ref_speed - 1) < MATCH_TOL
                                        and abs(m["motion"] / ref_motion - 1) < MATCH_TOL):
                                    break
                                new_swing = swing * ref_motion / m["motion"]
                                k_xi *= (ref_speed / (m["peak_speed"] * new_swing / swing)) ** 2
                                swing = new_swing
                                try:
                                    r = once(k_xi, swing)
                                except (osmc.OsmcError, ValueError) as e:
                                    row["failure"] = f"speed-matched rerun: {type(e).__name__}: {e}"
                                    break
                                row["failure"] = r.failure
                                if r.failure is not None:
                                    break
                                m = swing_metrics(arm, r)
                                if not (m["peak_speed"] and m["motion"]):
                                    break
                            row["swing"] = swing
                            tuned[(case.label, s)] = (k_xi, swing)
                        row |= m | {"k_xi": k_xi}
                    elif r.failure is None:
                        _, zeta = gains(case, k_xi)
                        row |= {"cycles": lambda: cycles_metrics(r, q0), "goal": lambda: goal_metrics(r, case, k_xi, zeta, q0),
                                "contact": lambda: contact_metrics(r, case), "swing": lambda: {}}[exp]()
                    progress(f"{plant} {exp} {case.label}")
                    rows.append(row)
                    if on_row:
                        on_row(row)
    return rows


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Median over starts of every metric, per (plant, experiment, controller)."""
    return nullspace_tables.summarise(rows, EXPERIMENTS, PLANTS, [c.label for c in CONTROLLERS])


def table(summary: list[dict[str, Any]]) -> str:
    """A Markdown table per experiment."""
    return nullspace_tables.table(summary, EXPERIMENTS)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m osmc.nullspace_benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="panda", help=f"one of {', '.join(ROBOTS)}")
    ap.add_argument("--plants", default="sim,mujoco", help=f"comma-separated, of {', '.join(PLANTS)}")
    ap.add_argument("--experiments", default="swing,cycles,goal", help=f"comma-separated, of {', '.join(EXPERIMENTS)}")
    ap.add_argument("--starts", type=int, default=3, help="seeded starts (the shipped one first)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--controllers", default=None,
                    help="semicolon-separated labels of the controllers to run (default: all): " + "; ".join(c.label for c in CONTROLLERS))
    ap.add_argument("--json", type=Path, default=None, help="write the rows and the summary")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        chosen = None if a.controllers is None else [c.strip() for c in a.controllers.split(";") if c.strip()]
        rows = benchmark(a.robot, a.plants.split(","), a.experiments.split(","), a.starts, a.seed, chosen, quiet=a.quiet)
    except osmc.OsmcValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    summary = summarise(rows)
    print(table(summary))
    if a.json:
        a.json.write_text(json.dumps({"robot": a.robot, "rows": rows, "summary": summary}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
