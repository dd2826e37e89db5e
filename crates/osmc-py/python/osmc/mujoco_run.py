"""The closed loop of ``osmc.mujoco_plant``: a policy's torque held over each time step of a
``Plant`` (``run``), recording the state, the applied and commanded torques, the contact force and
named entries of the policy's log."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from osmc.mujoco_options import _fail

if TYPE_CHECKING:
    from osmc.mujoco_plant import Plant

Policy = Callable[[float, NDArray[np.float64], NDArray[np.float64]], Any]

#: ``run`` calls ``progress`` every this many steps (0.1 s of simulated time at 1 kHz).
PROGRESS_EVERY = 100


def _steps(duration: float, timestep: float) -> int:
    if isinstance(duration, bool) or not isinstance(duration, (int, float, np.integer, np.floating)):
        raise _fail("duration", duration, "a number of seconds")
    if not math.isfinite(duration) or duration <= 0.0:
        raise _fail("duration", duration, "finite and > 0 (s)")
    steps = round(duration / timestep)
    if steps < 1:
        raise _fail("duration", duration, f"at least one time step ({timestep} s)")
    return int(steps)


def _split(out: Any) -> tuple[Any, Mapping[str, Any] | None]:
    """A policy's return value as (torque, log or None)."""
    if isinstance(out, tuple):
        if len(out) != 2 or not isinstance(out[1], Mapping):
            raise ValueError("a policy returns tau or a (tau, log dict) tuple")
        return out[0], out[1]
    return out, None


def _record(
    logs: dict[str, NDArray[np.float64]],
    log: Mapping[str, Any] | None,
    names: tuple[str, ...],
    k: int,
    steps: int,
) -> None:
    """Store step ``k``'s log entries ``names`` (arrays allocated at the first step)."""
    if log is None:
        raise ValueError(f"record={names} needs a policy that returns (tau, log dict)")
    for name in names:
        if name not in log:
            raise ValueError(f"record: the policy's log has no {name!r} (it has {sorted(log)})")
        value = log[name]
        if name not in logs:
            logs[name] = np.full((steps, *np.shape(value)), np.nan)
        logs[name][k] = value


def run(
    plant: Plant,
    policy: Policy,
    q0: ArrayLike,
    duration: float,
    record: Iterable[str] = (),
    *,
    qd0: ArrayLike | None = None,
    tau0: ArrayLike | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> dict[str, Any]:
    """Close the loop: ``plant.reset(q0, qd0, tau0)``, then ``round(duration / timestep)`` steps.

    At every step k, at time t_k = k·timestep, ``policy(t_k, q, qd)`` receives the state at
    the start of the step as measured (``plant.measure()``: with noise, if any) and returns
    the joint torque τ_k (N·m, n values) or a ``(τ_k, log dict)`` tuple, such as
    ``osmc.Controller.step`` does. The torque, saturated by the actuator limits, is held
    constant over [t_k, t_k + timestep) as on a real robot (one ``mj_step``).

    Args:
        plant: the ``Plant``.
        policy: ``policy(t, q_measured, qd_measured) -> tau`` or ``(tau, log)``.
        q0, qd0, tau0: the initial state and torque (see ``Plant.reset``).
        duration: simulated time (s).
        record: log entries of the policy to keep (e.g. ``("x", "sigma_min_j")``).
        progress: called as ``progress(t, duration)`` every ``PROGRESS_EVERY`` steps.

    Returns:
        dict of NumPy arrays: ``t`` (s), ``q`` (rad), ``qd`` (rad/s) — the true states at
        t_0 … t_K, K + 1 rows; ``tau`` (applied, after saturation), ``tau_cmd`` (the policy's
        command), ``contact_force`` (N, acting over the step) and one entry per ``record``
        name — per step, K rows; ``saturation``: per joint, the steps in which the ``"rate"``
        and ``"effort"`` limits clipped; ``failure``: None, or why the run stopped early (a
        non-finite torque from the policy or a non-finite state; the arrays then hold the
        steps before it), instead of raising. (MuJoCo itself also warns of a diverging
        acceleration, on stderr and in ``MUJOCO_LOG.TXT`` in the working directory.)

    Raises:
        ValueError: a bad duration or initial state, a torque of the wrong length, a
            ``record`` name the policy's log lacks.
    """
    steps = _steps(duration, plant.timestep)
    names = tuple(record)
    plant.reset(q0, qd0, tau0)
    n, d = plant.dof, plant.data
    t = np.arange(steps + 1) * plant.timestep
    q = np.empty((steps + 1, n))
    qd = np.empty((steps + 1, n))
    q[0], qd[0] = d.qpos, d.qvel
    tau = np.empty((steps, n))
    tau_cmd = np.empty((steps, n))
    force = np.zeros(steps)
    logs: dict[str, NDArray[np.float64]] = {}
    touching = plant.options.contact is not None
    failure = None
    done = 0
    for k in range(steps):
        tk = float(t[k])
        cmd, log = _split(policy(tk, *plant.measure()))
        if names:
            _record(logs, log, names, k, steps)
        cmd = np.asarray(cmd, dtype=float)
        if cmd.shape != (n,):
            raise ValueError(
                f"the policy returned a torque of shape {cmd.shape} at t = {tk} s, the arm has {n} joints"
            )
        if not np.isfinite(cmd).all():
            failure = f"the policy returned a non-finite torque at t = {tk:.6g} s: {cmd.tolist()}"
            break
        tau_cmd[k] = cmd
        tau[k] = plant._apply(cmd)
        if touching:
            force[k] = plant.contact_force()
        why = plant._state_failure()
        if why is not None:
            failure = f"{why} after the step at t = {tk:.6g} s"
            break
        q[k + 1], qd[k + 1] = d.qpos, d.qvel
        done = k + 1
        if progress is not None and done % PROGRESS_EVERY == 0:
            progress(float(t[done]), float(duration))
    if progress is not None and done % PROGRESS_EVERY != 0:
        progress(float(t[done]), float(duration))
    out: dict[str, Any] = {
        "t": t[: done + 1],
        "q": q[: done + 1],
        "qd": qd[: done + 1],
        "tau": tau[:done],
        "tau_cmd": tau_cmd[:done],
        "contact_force": force[:done],
    }
    for name, values in logs.items():
        out[name] = values[:done]
    out["saturation"] = plant.saturation
    out["failure"] = failure
    return out
