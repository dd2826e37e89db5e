"""A MuJoCo plant for osmc's controllers: a spatial arm integrated by MuJoCo at 1 kHz.

The closed loop is that of a real torque-controlled robot: once per time step (1 ms by
default) a control policy reads MuJoCo's state (optionally with measurement noise) and returns
joint torques, which are held constant over the step (zero-order hold: ``qfrc_applied`` is set
once, then one ``mj_step``; no control callback, so the integrator's inner stages see the same
torque). Between the policy and the arm sit the actuator limits (a torque rate limit, then
the effort limit); the arm itself can carry the errors of a real one: perturbed masses,
centres of mass and inertias, Coulomb friction and viscous damping in the joints, and a tip
sphere touching an obstacle.

With the default ``PlantOptions`` the plant is ideal: its rigid-body dynamics are those of
``osmc.SpatialChain.from_urdf`` (the same URDF inertias, the same gravity), so a controller
meets exactly the model it was designed on, and every option then adds one known error.

MuJoCo is an optional dependency (``pip install mujoco``); it is imported when a function
here needs it, so ``import osmc.mujoco_plant`` works without it.

Example:
    >>> from osmc.mujoco_plant import Plant, PlantOptions, run  # doctest: +SKIP
    >>> import osmc, numpy as np  # doctest: +SKIP
    >>> arm = osmc.SpatialChain.from_urdf("models/urdf/panda.urdf", tip="panda_hand_tcp")  # doctest: +SKIP
    >>> plant = Plant("models/urdf/panda.urdf", "panda_hand_tcp",
    ...               PlantOptions(mass_error=0.1, q_noise=1e-4, torque_limits="urdf"))  # doctest: +SKIP
    >>> q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])  # doctest: +SKIP
    >>> policy = lambda t, q, qd: arm.gravity_torques(q) + 50.0 * (q0 - q) - 5.0 * qd  # doctest: +SKIP
    >>> out = run(plant, policy, q0, duration=1.0)  # doctest: +SKIP
    >>> out["q"].shape, out["failure"]  # doctest: +SKIP
    ((1001, 7), None)
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from os import PathLike, fspath
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from osmc.mujoco_options import INTEGRATORS, MIN_NORMAL_NORM, Contact, PlantOptions, _fail  # noqa: F401 (re-exported)

__all__ = [
    "Contact",
    "INTEGRATORS",
    "Plant",
    "PlantOptions",
    "dense_mass_matrix",
    "mujoco_model",
    "run",
]

#: Gravity of the plant (m/s², along −z of the world), that of ``osmc.SpatialChain.from_urdf``.
GRAVITY = 9.81
#: Names of what the plant adds to the URDF's model.
TIP_SITE = "osmc_tip"
TIP_GEOM = "osmc_tip_sphere"
OBSTACLE_GEOM = "osmc_obstacle"
#: Collision bitmasks: MuJoCo lets geoms a, b collide iff (contype_a & conaffinity_b) or
#: (contype_b & conaffinity_a). The sphere only "hits" and the obstacle is only "hit", so the
#: one colliding pair is sphere–obstacle (the arm's links carry no geometry at all).
TIP_CONTYPE, TIP_CONAFFINITY = 1, 0
OBSTACLE_CONTYPE, OBSTACLE_CONAFFINITY = 0, 1
#: Torsional and rolling friction of the contact (MuJoCo's defaults): only sliding is an option.
TORSIONAL_FRICTION, ROLLING_FRICTION = 0.005, 0.0001
#: Impedance of the joint friction constraints (MuJoCo's ``solimpfriction`` d, both ends):
#: MuJoCo's friction is soft, so an arm under a torque below the friction creeps at a speed
#: proportional to 1 − d (its default 0.9 lets the Panda's wrist creep 0.07 rad in 0.2 s
#: under 2 N·m against 5 N·m; with 0.9999 it creeps 7e-5 rad): close to Coulomb's stiction.
FRICTION_IMPEDANCE = 0.9999
#: A state (q, q̇) longer than this (rad, rad/s) has diverged: MuJoCo's bound of a sane value
#: (``mjMAXVAL``), beyond which it calls a position, velocity or acceleration bad.
MAX_STATE_NORM = 1e10


def _mujoco() -> Any:
    """The ``mujoco`` module, or an ``ImportError`` that says how to install it."""
    try:
        import mujoco  # type: ignore[import-untyped, import-not-found, unused-ignore]
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "osmc.mujoco_plant needs MuJoCo, an optional dependency: pip install mujoco"
        ) from err
    return mujoco


# ---------------------------------------------------------------------------------------------
# The URDF as a MuJoCo model of the dynamics


def _dynamics_xml(urdf_path: str | PathLike[str]) -> str:
    """The URDF's text prepared for MuJoCo's URDF parser: no geometry, dynamics only."""
    xml = Path(urdf_path).read_text()
    xml = re.sub(r"<!--.*?-->", "", xml, flags=re.S)
    # No meshes: the model needs no asset files and has no geometry (so no contacts).
    xml = re.sub(r"<(visual|collision)\b.*?</\1>", "", xml, flags=re.S)
    xml = re.sub(r"<transmission\b.*?</transmission>", "", xml, flags=re.S)
    # osmc merges the joints off the root→tip path (the Panda's fingers) into their body.
    xml = xml.replace('type="prismatic"', 'type="fixed"')
    # Fixed joints fused into their parents; inertias as written (not from geometry, not
    # "balanced" into the triangle inequality).
    compiler = (
        '<mujoco><compiler fusestatic="true" discardvisual="true" '
        'balanceinertia="false" inertiafromgeom="false"/></mujoco>'
    )
    return re.sub(r"(<robot\b[^>]*>)", r"\1" + compiler, xml, count=1)


def _switch_off_extras(m: Any) -> None:
    """Only rigid-body dynamics: no joint limits, damping, armature, friction or contacts, and
    osmc's gravity (−9.81 m/s² along z)."""
    mujoco = _mujoco()
    m.dof_damping[:] = 0.0
    m.dof_armature[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.opt.disableflags |= (
        mujoco.mjtDisableBit.mjDSBL_LIMIT
        | mujoco.mjtDisableBit.mjDSBL_CONTACT
        | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    )
    m.opt.gravity[:] = (0.0, 0.0, -GRAVITY)


def mujoco_model(urdf_path: str | PathLike[str]) -> Any:
    """MuJoCo's model (``mujoco.MjModel``) of a URDF for its rigid-body dynamics only.

    The URDF's meshes are stripped (no geometry: no contacts and no asset files), fixed joints
    are fused into their parents (MuJoCo's ``fusestatic``), prismatic joints are made fixed
    (osmc merges the joints off the root→tip path, such as the Panda's finger slides, into
    their body: only arms whose root→tip path is revolute are modelled alike), the inertias
    are the URDF's (not from geometry), joint limits, damping, armature and friction are off,
    and gravity is −9.81 m/s² along the world's z. Its joints are osmc's, in osmc's order.
    """
    mujoco = _mujoco()
    m = mujoco.MjModel.from_xml_string(_dynamics_xml(urdf_path))
    _switch_off_extras(m)
    return m


def dense_mass_matrix(m: Any, d: Any) -> NDArray[np.float64]:
    """The joint-space mass matrix (kg·m², n × n) of ``d``'s last ``mj_forward``: MuJoCo ≥ 3.5
    takes the data in ``mj_fullM``, older ones its ``qM``."""
    mujoco = _mujoco()
    full = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):
        mujoco.mj_fullM(m, full, d.qM)
    else:
        mujoco.mj_fullM(m, d, full)
    return full


def _per_joint(field: str, value: ArrayLike, joints: int) -> NDArray[np.float64]:
    """A per-joint option as n values, or a ValueError naming the field and both lengths."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(joints, float(arr))
    if arr.shape != (joints,):
        raise ValueError(f"PlantOptions.{field} has {arr.size} values, the arm has {joints} joints")
    return arr.copy()


def _urdf_efforts(urdf_path: str | PathLike[str], joint_names: list[str]) -> NDArray[np.float64]:
    """Each joint's ``<limit effort>`` (N·m) from the URDF, in ``joint_names``' order."""
    robot = ET.parse(fspath(urdf_path)).getroot()
    efforts = {}
    for joint in robot.findall("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            efforts[joint.get("name")] = float(limit.get("effort", "nan"))
    missing = [j for j in joint_names if j not in efforts]
    if missing:
        raise ValueError(f'PlantOptions.torque_limits = "urdf": no <limit effort> for joints {missing}')
    out = np.array([efforts[j] for j in joint_names])
    if not np.all(out > 0.0):
        raise ValueError(f'PlantOptions.torque_limits = "urdf": efforts must be > 0, got {out.tolist()}')
    return out


# ---------------------------------------------------------------------------------------------
# Building the plant's model


def _quat_z_to(normal: tuple[float, float, float]) -> NDArray[np.float64]:
    """The unit quaternion (w, x, y, z) of the shortest rotation taking +z to ``normal``."""
    n = np.asarray(normal, dtype=float)
    # (1 + z·n, z × n), normalised: the half-angle formula; for n = −z any axis ⟂ z will do.
    q: NDArray[np.float64] = np.array([1.0 + n[2], -n[1], n[0], 0.0])
    norm = float(np.linalg.norm(q))
    if norm < MIN_NORMAL_NORM:
        return np.array([0.0, 1.0, 0.0, 0.0])
    return q / norm


def _add_contact(mujoco: Any, spec: Any, tip_body: Any, contact: Contact) -> None:
    """The tip sphere on ``tip_body`` and the obstacle in the world, colliding only together."""
    friction = [contact.friction, TORSIONAL_FRICTION, ROLLING_FRICTION]
    tip_body.add_geom(
        name=TIP_GEOM,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[contact.tip_radius, 0.0, 0.0],
        contype=TIP_CONTYPE,
        conaffinity=TIP_CONAFFINITY,
        friction=friction,
    )
    if contact.shape == "plane":
        # A plane's size only draws it (x, y half sizes, grid spacing): it collides everywhere.
        kind, size = mujoco.mjtGeom.mjGEOM_PLANE, [1.0, 1.0, 0.1]
    else:
        kind, size = mujoco.mjtGeom.mjGEOM_BOX, list(contact.size)
    spec.worldbody.add_geom(
        name=OBSTACLE_GEOM,
        type=kind,
        size=size,
        pos=list(contact.position),
        quat=_quat_z_to(contact.normal).tolist(),
        contype=OBSTACLE_CONTYPE,
        conaffinity=OBSTACLE_CONAFFINITY,
        friction=friction,
    )


def _compile(urdf_path: str | PathLike[str], tip: str, contact: Contact | None) -> Any:
    """The URDF's dynamics model with a site at the tip and, given ``contact``, its geoms.

    The site and sphere are added to the tip link's body before compiling; when MuJoCo fuses
    that (jointless) body into its parent, they move with it to the tip's offset there.
    """
    mujoco = _mujoco()
    spec = mujoco.MjSpec.from_string(_dynamics_xml(urdf_path))
    body = spec.body(tip)
    if body is None:
        links = [b.name for b in spec.bodies if b.name != "world"]
        raise ValueError(f"tip {tip!r} is not a link of {fspath(urdf_path)} (links: {links})")
    body.add_site(name=TIP_SITE)
    if contact is not None:
        _add_contact(mujoco, spec, body, contact)
    return spec.compile()


def _configure(mujoco: Any, m: Any, options: PlantOptions) -> None:
    """Solver flags, time step, integrator, joint friction and damping of the compiled model."""
    _switch_off_extras(m)
    flags = mujoco.mjtDisableBit
    # Joint friction is a constraint and contacts need the constraint solver: switch on what
    # the options use. The URDF's joint limits stay off: a controller that leaves them is
    # not stopped (and osmc's model has no limit stops either).
    if options.contact is not None:
        m.opt.disableflags &= ~int(flags.mjDSBL_CONTACT)
    if options.contact is not None or np.any(np.asarray(options.joint_friction) > 0.0):
        m.opt.disableflags &= ~int(flags.mjDSBL_CONSTRAINT)
    # A non-finite state must reach ``run`` (which reports it), not be reset silently.
    m.opt.disableflags |= flags.mjDSBL_AUTORESET
    m.opt.timestep = options.timestep
    m.opt.integrator = {
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[options.integrator]
    m.dof_frictionloss[:] = _per_joint("joint_friction", options.joint_friction, m.nv)
    m.dof_solimp[:, :2] = FRICTION_IMPEDANCE
    m.dof_damping[:] = _per_joint("joint_damping", options.joint_damping, m.nv)


def _moving_bodies(m: Any) -> list[int]:
    """MuJoCo's bodies that move (not welded to the world), by id."""
    return [b for b in range(1, m.nbody) if m.body_weldid[b] != 0]


def _perturb_inertia(m: Any, error: float, rng: np.random.Generator) -> None:
    """Scale every moving body's mass, centre of mass and principal inertias by their own
    (1 + u), u ~ U(−error, error) (see ``PlantOptions.mass_error``), in place."""
    for b in _moving_bodies(m):
        u = rng.uniform(-error, error, size=7)
        m.body_mass[b] *= 1.0 + u[0]
        m.body_ipos[b] *= 1.0 + u[1:4]
        inertia = m.body_inertia[b] * (1.0 + u[4:7])
        largest = int(np.argmax(inertia))
        others = float(inertia.sum() - inertia[largest])
        # The triangle inequality of principal moments: clip the largest to the sum of the others.
        inertia[largest] = min(float(inertia[largest]), others)
        m.body_inertia[b] = inertia


# ---------------------------------------------------------------------------------------------
# The plant


class Plant:
    """A spatial arm from a URDF in MuJoCo, stepped with a torque held over each time step.

    Args:
        urdf: the URDF file (e.g. ``models/urdf/panda.urdf``).
        tip: the URDF link whose frame is the tip (e.g. ``"panda_hand_tcp"``): a MuJoCo site
            there gives ``tip_position``, and ``options.contact``'s sphere is centred there.
        options: the plant's errors and limits (default: ideal).

    The URDF's joint position and velocity limits are not modelled; its effort limits only
    with ``options.torque_limits="urdf"``.

    Attributes:
        model, data: MuJoCo's ``MjModel`` and ``MjData`` (perturbed model; for inspection).
        options: the ``PlantOptions``.
        dof: number of joints n.
        joint_names: the joints in MuJoCo's (= the URDF's = osmc's) order.
        timestep: the step (s).

    Raises:
        ValueError: a per-joint option of the wrong length, an unknown tip, URDF efforts
            missing for ``torque_limits="urdf"``.
        ImportError: MuJoCo is not installed.
    """

    def __init__(self, urdf: str | PathLike[str], tip: str, options: PlantOptions = PlantOptions()) -> None:
        if not isinstance(options, PlantOptions):
            raise TypeError(f"options must be a PlantOptions, got {type(options).__name__}")
        mujoco = _mujoco()
        self._mj = mujoco
        self.options = options
        self.model = _compile(urdf, tip, options.contact)
        _configure(mujoco, self.model, options)
        m = self.model
        self.dof: int = int(m.nv)
        self.joint_names: list[str] = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)
        ]
        self.timestep: float = options.timestep
        inertia_seed, noise_seed = np.random.SeedSequence(options.seed).spawn(2)
        self._noise_seed = noise_seed
        self.data = mujoco.MjData(m)
        if options.mass_error > 0.0:
            _perturb_inertia(m, options.mass_error, np.random.default_rng(inertia_seed))
            # Derived constants (subtree masses, inverse weights for the solver) from the new inertias.
            mujoco.mj_setConst(m, self.data)
        self._scratch = mujoco.MjData(m)  # for mass_matrix(), leaving the simulation's data alone
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        self._tip_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TIP_GEOM)
        self._obstacle_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, OBSTACLE_GEOM)
        self._force6 = np.zeros(6)
        self._q_sigma = _per_joint("q_noise", options.q_noise, self.dof)
        self._qd_sigma = _per_joint("qd_noise", options.qd_noise, self.dof)
        self._noisy = bool(np.any(self._q_sigma > 0.0) or np.any(self._qd_sigma > 0.0))
        self._effort = self._effort_limits(urdf, options)
        self._rate_step = None
        if options.torque_rate_limit is not None:
            rate = _per_joint("torque_rate_limit", options.torque_rate_limit, self.dof)
            self._rate_step = rate * self.timestep  # N·m per step
        self.reset(np.zeros(self.dof))

    def _effort_limits(self, urdf: str | PathLike[str], options: PlantOptions) -> NDArray[np.float64] | None:
        limits = options.torque_limits
        if limits is None:
            return None
        if isinstance(limits, str):
            return _urdf_efforts(urdf, self.joint_names)
        return _per_joint("torque_limits", limits, self.dof)

    # -- state ------------------------------------------------------------------------------

    def _vector(self, name: str, value: ArrayLike) -> NDArray[np.float64]:
        arr = np.array(value, dtype=float)
        if arr.shape != (self.dof,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be {self.dof} finite numbers, got {value!r}")
        return arr

    def reset(self, q0: ArrayLike, qd0: ArrayLike | None = None, tau0: ArrayLike | None = None) -> None:
        """Start again at joint angles ``q0`` (rad) and velocities ``qd0`` (rad/s, default 0).

        ``tau0`` (N·m) is the torque applied before t = 0, which the rate limit starts from;
        without it the first command is not rate limited (it is the first torque). The
        saturation counts restart at zero and the noise generator from its seed, so every
        run from ``reset`` is reproducible.
        """
        mujoco = self._mj
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self._vector("q0", q0)
        d.qvel[:] = 0.0 if qd0 is None else self._vector("qd0", qd0)
        self._tau_prev = None if tau0 is None else self._vector("tau0", tau0)
        self._rng = np.random.default_rng(self._noise_seed)
        self._counts = {name: np.zeros(self.dof, dtype=np.int64) for name in ("rate", "effort")}
        # Positions, contacts and forces of the initial state (tip_position, contact_force).
        mujoco.mj_forward(m, d)

    def state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The true joint angles (rad) and velocities (rad/s), copies."""
        return self.data.qpos.copy(), self.data.qvel.copy()

    def measure(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The measured joint angles (rad) and velocities (rad/s): the true ones plus Gaussian
        noise of ``q_noise`` and ``qd_noise`` standard deviations, drawn from the plant's
        seeded generator (angles first). Without noise: copies of the true state."""
        q, qd = self.state()
        if self._noisy:
            q += self._rng.normal(0.0, 1.0, self.dof) * self._q_sigma
            qd += self._rng.normal(0.0, 1.0, self.dof) * self._qd_sigma
        return q, qd

    def tip_position(self) -> NDArray[np.float64]:
        """The tip frame's origin in the world frame (m) at the current state (MuJoCo's site)."""
        self._mj.mj_kinematics(self.model, self.data)
        position: NDArray[np.float64] = self.data.site_xpos[self._site].copy()
        return position

    def mass_matrix(self) -> NDArray[np.float64]:
        """The plant's joint-space mass matrix M(q) (kg·m², n × n) at the current state."""
        self._scratch.qpos[:] = self.data.qpos
        self._mj.mj_forward(self.model, self._scratch)
        return dense_mass_matrix(self.model, self._scratch)

    def body_masses(self) -> dict[str, float]:
        """The moving bodies' masses (kg) by MuJoCo body name (fused bodies carry the links
        fused into them), in body order."""
        m, mujoco = self.model, self._mj
        body = mujoco.mjtObj.mjOBJ_BODY
        return {mujoco.mj_id2name(m, body, b): float(m.body_mass[b]) for b in _moving_bodies(m)}

    def contact_force(self) -> float:
        """The normal force (N, >= 0) between the tip sphere and the obstacle in MuJoCo's last
        dynamics evaluation: after ``step``, the force that acted over that step (computed at
        its start state); 0 without ``options.contact`` or without touching."""
        if self._obstacle_geom < 0:
            return 0.0
        d, total = self.data, 0.0
        pair = {self._tip_geom, self._obstacle_geom}
        for i in range(d.ncon):
            contact = d.contact[i]
            if {int(contact.geom1), int(contact.geom2)} == pair and contact.efc_address >= 0:
                self._mj.mj_contactForce(self.model, d, i, self._force6)
                total += float(self._force6[0])  # the contact frame's x axis is the normal
        return total

    @property
    def saturation(self) -> dict[str, NDArray[np.int64]]:
        """Per joint, in how many steps since ``reset`` the rate limit (``"rate"``) and the
        effort limit (``"effort"``) changed the torque."""
        return {k: v.copy() for k, v in self._counts.items()}

    # -- stepping ---------------------------------------------------------------------------

    def _saturate(self, cmd: NDArray[np.float64]) -> NDArray[np.float64]:
        """The torque the actuators apply for command ``cmd``: rate limited toward it from the
        last applied torque, then clipped to the effort limits; counts what clipped."""
        tau = cmd
        if self._rate_step is not None and self._tau_prev is not None:
            tau = np.clip(tau, self._tau_prev - self._rate_step, self._tau_prev + self._rate_step)
            self._counts["rate"] += tau != cmd
        if self._effort is not None:
            clipped = np.clip(tau, -self._effort, self._effort)
            self._counts["effort"] += clipped != tau
            tau = clipped
        # Within both limits: the rate window contains the last torque, which lies within the
        # effort limits, so clipping to them keeps the rate limit.
        return tau

    def _apply(self, cmd: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = self._saturate(cmd)
        self.data.qfrc_applied[:] = tau
        self._mj.mj_step(self.model, self.data)
        if self._rate_step is not None:
            # A copy: the policy may reuse the array it returned.
            self._tau_prev = tau.copy()
        return tau

    def step(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Apply the commanded joint torques ``tau`` (N·m) through the actuator limits and
        hold them over one ``mj_step`` (zero-order hold); returns the applied torque.

        Raises:
            ValueError: ``tau`` is not n finite numbers.
        """
        return self._apply(self._vector("tau", tau)).copy()

    def _state_failure(self) -> str | None:
        """Why the state is unusable (not finite, or beyond MuJoCo's bound of a sane value),
        or None. One dot product: this runs every step."""
        d = self.data
        size = float(d.qpos @ d.qpos + d.qvel @ d.qvel)
        if size < MAX_STATE_NORM**2:  # False for NaN too
            return None
        return "non-finite state" if not math.isfinite(size) else f"|(q, qd)| beyond {MAX_STATE_NORM:g}"


# ---------------------------------------------------------------------------------------------
# The closed loop



from osmc.mujoco_run import run  # noqa: E402  (the loop lives beside, re-exported here)
