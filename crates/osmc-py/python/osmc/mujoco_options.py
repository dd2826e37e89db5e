"""The options of ``osmc.mujoco_plant``: how the plant differs from the ideal arm (``PlantOptions``)
and the obstacle of a contact (``Contact``), each field validated with a ``ValueError`` that names
it and the bad value. Pure Python: importing this needs no MuJoCo."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: MuJoCo's integrators by the names ``PlantOptions.integrator`` accepts.
INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
#: A contact normal shorter than this is refused (it has no direction to normalise).
MIN_NORMAL_NORM = 1e-9


def _fail(field: str, value: Any, must: str) -> ValueError:
    return ValueError(f"{field} must be {must}, got {value!r}")


def _floats(field: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a float array of at most one dimension, or a ValueError naming ``field``."""
    if isinstance(value, str):
        raise _fail(field, value, "a number or an array of numbers")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _fail(field, value, "a number or an array of numbers") from None
    if arr.ndim > 1 or arr.size == 0:
        raise _fail(field, value, "a number or a 1-D array (one value per joint)")
    return arr


def _frozen(arr: NDArray[np.float64]) -> float | tuple[float, ...]:
    """A scalar as float, a vector as a tuple: hashable, immutable option values."""
    return float(arr) if arr.ndim == 0 else tuple(float(v) for v in arr)


def _nonnegative(field: str, value: Any) -> float | tuple[float, ...]:
    arr = _floats(field, value)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise _fail(field, value, "finite and >= 0")
    return _frozen(arr)


def _positive(field: str, value: Any, allow_inf: bool) -> float | tuple[float, ...]:
    arr = _floats(field, value)
    finite = np.isfinite(arr) | (allow_inf & (arr == np.inf))
    if not np.all(finite) or np.any(arr <= 0.0):
        raise _fail(field, value, "> 0" + ("" if allow_inf else " and finite"))
    return _frozen(arr)


def _vector3(field: str, value: Any) -> tuple[float, float, float]:
    arr = _floats(field, value)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise _fail(field, value, "3 finite numbers")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _scalar(field: str, value: Any, low: float, high: float = math.inf, *, open_high: bool = False) -> float:
    """A real number in [low, high] (or [low, high)), else a ValueError naming ``field``."""
    if isinstance(value, (bool, str)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _fail(field, value, "a number")
    v = float(value)
    above = v >= high if open_high else v > high
    if not math.isfinite(v) or v < low or above:
        bound = f"[{low}, {high})" if open_high else f"[{low}, {high}]"
        raise _fail(field, value, f"finite and in {bound}")
    return v


@dataclass(frozen=True)
class Contact:
    """An obstacle in the world and a collision sphere at the arm's tip; only this pair collides.

    Attributes:
        shape: ``"plane"`` (an infinite plane, one-sided: the half-space behind it is solid)
            or ``"box"``.
        position: world frame (m): a point of the plane, or the box's centre.
        normal: world frame: the plane's outward normal, or the direction of the box's local
            z axis (its x, y axes complete a right-handed frame); normalised here.
        size: the box's half sizes along its local x, y, z (m, all > 0); unused by a plane.
        tip_radius: radius of the sphere (m), centred at the tip frame's origin (the URDF
            link named as the tip; when that link is fused into its parent body, the sphere
            is attached to the body that carries it, at the tip's offset).
        friction: sliding friction coefficient of the contact (MuJoCo takes the larger of the
            two geoms'; both get this one).
    """

    shape: str = "plane"
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tip_radius: float = 0.01
    friction: float = 1.0

    def __post_init__(self) -> None:
        if self.shape not in ("plane", "box"):
            raise _fail("Contact.shape", self.shape, '"plane" or "box"')
        position = _vector3("Contact.position", self.position)
        normal = np.array(_vector3("Contact.normal", self.normal))
        norm = float(np.linalg.norm(normal))
        if norm < MIN_NORMAL_NORM:
            raise _fail("Contact.normal", self.normal, "a non-zero vector")
        unit = normal / norm
        size = _vector3("Contact.size", self.size)
        if self.shape == "box" and min(size) <= 0.0:
            raise _fail("Contact.size", self.size, "three half sizes > 0 for a box")
        tip_radius = _scalar("Contact.tip_radius", self.tip_radius, 0.0)
        if tip_radius == 0.0:
            raise _fail("Contact.tip_radius", self.tip_radius, "> 0")
        friction = _scalar("Contact.friction", self.friction, 0.0)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "normal", (float(unit[0]), float(unit[1]), float(unit[2])))
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "tip_radius", tip_radius)
        object.__setattr__(self, "friction", friction)


@dataclass(frozen=True)
class PlantOptions:
    """How the plant differs from the ideal arm of the URDF (every default is ideal).

    A value "per joint" is a scalar (every joint) or one value per joint, in the URDF's joint
    order (``Plant.joint_names``); its length is checked when the ``Plant`` is built.

    Attributes:
        mass_error: relative half-width e, 0 <= e < 1, of the inertial errors. For every
            moving MuJoCo body (after fusing: the Panda's link 7 carries the hand and
            fingers) the mass m, each of the 3 coordinates of the centre of mass c (in the
            body frame, m) and each of the 3 principal moments of inertia I (about the centre
            of mass, in the URDF's principal axes, which are kept) are multiplied by their own
            (1 + u), u ~ U(−e, e) independently, drawn body by body in the order m, c, I from
            a generator seeded by ``seed``. A centre of mass coordinate of 0 stays 0. If the
            scaled moments break the triangle inequality (the largest above the sum of the two
            others: no rigid body has them), the largest is clipped to that sum (a flat body,
            on the boundary of the valid ones); the draws are not repeated, so every
            quantity's u stays one fixed function of the seed. The Panda's bodies are nearly
            flat (link 2's smaller moments exceed the largest by 0.006 %), so this clipping is
            common there: its largest moments err more often low than high.
        seed: seeds the inertial errors and, independently, the measurement noise (int >= 0).
        joint_friction: Coulomb friction of each joint (N·m, MuJoCo's ``frictionloss``), per
            joint. It is a constraint, so it also holds an arm at rest; MuJoCo's constraints
            are soft, and under a torque below the friction the joint creeps slowly (see
            ``FRICTION_IMPEDANCE``).
        joint_damping: viscous damping of each joint (N·m·s/rad), per joint.
        q_noise: standard deviation of the Gaussian noise on measured joint angles (rad),
            per joint; independent every step.
        qd_noise: standard deviation of the Gaussian noise on measured joint velocities
            (rad/s), per joint.
        torque_limits: the effort limit |τ_i| <= L_i (N·m): ``None`` (none), ``"urdf"`` (each
            joint's ``<limit effort>``), or positive values per joint.
        torque_rate_limit: ``None`` or the largest rate of change of the applied torque
            (N·m/s, per joint; e.g. 1000 for the Panda): from one step to the next the torque
            moves by at most rate·timestep toward the command.
        contact: ``None`` (no contacts at all) or the ``Contact`` of a tip sphere and an
            obstacle.
        timestep: MuJoCo's time step (s), also the control period.
        integrator: one of ``INTEGRATORS`` (MuJoCo's ``mjINT_*``); ``"implicitfast"``
            integrates joint damping implicitly (stable for any damping).
    """

    mass_error: float = 0.0
    seed: int = 0
    # Per-joint values are stored as a float or a tuple of floats (hashable, immutable).
    joint_friction: ArrayLike = 0.0
    joint_damping: ArrayLike = 0.0
    q_noise: ArrayLike = 0.0
    qd_noise: ArrayLike = 0.0
    torque_limits: None | str | ArrayLike = None
    torque_rate_limit: None | ArrayLike = None
    contact: Contact | None = None
    timestep: float = 1e-3
    integrator: str = "implicitfast"

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise the values once, here
        mass_error = _scalar("PlantOptions.mass_error", self.mass_error, 0.0, 1.0, open_high=True)
        set_(self, "mass_error", mass_error)
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise _fail("PlantOptions.seed", seed, "an int >= 0")
        set_(self, "seed", int(seed))
        for name in ("joint_friction", "joint_damping", "q_noise", "qd_noise"):
            set_(self, name, _nonnegative(f"PlantOptions.{name}", getattr(self, name)))
        limits = self.torque_limits
        if isinstance(limits, str):
            if limits != "urdf":
                raise _fail("PlantOptions.torque_limits", limits, 'None, "urdf" or values > 0')
        elif limits is not None:
            set_(self, "torque_limits", _positive("PlantOptions.torque_limits", limits, allow_inf=True))
        if self.torque_rate_limit is not None:
            rate = _positive("PlantOptions.torque_rate_limit", self.torque_rate_limit, allow_inf=False)
            set_(self, "torque_rate_limit", rate)
        if self.contact is not None and not isinstance(self.contact, Contact):
            raise _fail("PlantOptions.contact", self.contact, "None or an osmc.mujoco_plant.Contact")
        set_(self, "timestep", _scalar("PlantOptions.timestep", self.timestep, 0.0))
        if self.timestep == 0.0:
            raise _fail("PlantOptions.timestep", self.timestep, "> 0")
        if self.integrator not in INTEGRATORS:
            raise _fail("PlantOptions.integrator", self.integrator, f"one of {INTEGRATORS}")
