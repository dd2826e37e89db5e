"""The MuJoCo plant (``osmc.mujoco_plant``): the ideal plant is osmc's model, every error is
bounded and seeded, the actuator limits hold, and contact forces balance what the arm pushes.

Each test builds its plants in milliseconds and simulates at most 0.5 s (about 10 ms of wall
time per 0.3 s of a 7-joint arm), so the file runs in a few seconds.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

import osmc

mujoco = pytest.importorskip("mujoco")

from osmc.mujoco_plant import Contact, Plant, PlantOptions, run  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
URDF = ROOT / "models" / "urdf"
PANDA = (URDF / "panda.urdf", "panda_hand_tcp")
XARM7 = (URDF / "xarm7.urdf", "link_eef")
SHIPPED = [PANDA, XARM7]
#: A Panda configuration inside its limits with the hand pointing down, away from singularities.
PANDA_Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])

# Two float64 implementations of the same rigid-body quantities (MuJoCo's CRB and RNE vs
# osmc's): they agree to rounding of O(1–10) numbers (measured ≤ 4e-15).
DYNAMICS_TOL = 1e-12
# Rounding of products (1 + u)·x when a ratio is formed again (relative).
RATIO_TOL = 1e-12
# A perturbed body mass counts as changed beyond this relative difference.
CHANGED = 1e-6
# The rate limit's window prev ± rate·dt is computed in float64: at most rounding beyond it (N·m).
RATE_ROUNDING_TOL = 1e-9
# The required agreement of the measured normal force with the pushed one (relative).
CONTACT_FORCE_TOL = 0.2
# A PD with gravity compensation that the tests close the loop with.
PD_STIFFNESS = 50.0  # N·m/rad
PD_DAMPING = 5.0  # N·m·s/rad
STATES = 5


def pd_policy(arm: osmc.SpatialChain, q_target: np.ndarray, k: float = PD_STIFFNESS, d: float = PD_DAMPING):
    """Joint PD toward ``q_target`` plus osmc's gravity compensation."""

    def policy(t, q, qd):
        return arm.gravity_torques(q) + k * (q_target - q) - d * qd

    return policy


def random_states(arm: osmc.SpatialChain, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield rng.uniform(arm.limits[:, 0], arm.limits[:, 1]), rng.uniform(-1.5, 1.5, arm.dof)


@pytest.mark.parametrize("urdf,tip", SHIPPED, ids=["panda", "xarm7"])
def test_ideal_plant_is_osmc_model(urdf, tip):
    """The unperturbed plant's M(q), bias forces C q̇ + g and tip position are osmc's."""
    arm = osmc.SpatialChain.from_urdf(urdf, tip=tip)
    plant = Plant(urdf, tip)
    assert plant.dof == arm.dof and plant.joint_names == arm.joint_names
    for q, qd in random_states(arm, seed=7):
        plant.reset(q, qd)  # runs mj_forward: qfrc_bias is that of (q, qd)
        assert np.abs(plant.mass_matrix() - arm.mass_matrix(q)).max() < DYNAMICS_TOL
        bias = arm.coriolis_matrix(q, qd) @ qd + arm.gravity_torques(q)
        assert np.abs(plant.data.qfrc_bias - bias).max() < DYNAMICS_TOL
        assert np.abs(plant.tip_position() - arm.frame_pose(q)[:3, 3]).max() < DYNAMICS_TOL


def inertial_arrays(plant: Plant) -> np.ndarray:
    m = plant.model
    return np.concatenate([m.body_mass, m.body_ipos.ravel(), m.body_inertia.ravel()])


def test_mass_error_is_bounded_and_seeded():
    ideal = Plant(*PANDA)
    plant = Plant(*PANDA, PlantOptions(mass_error=0.1, seed=1))
    ratios = np.array(list(plant.body_masses().values())) / np.array(list(ideal.body_masses().values()))
    assert np.all(ratios >= 0.9 - RATIO_TOL) and np.all(ratios <= 1.1 + RATIO_TOL), ratios
    assert np.any(np.abs(ratios - 1.0) > CHANGED)
    com = plant.model.body_ipos[1:] / ideal.model.body_ipos[1:]
    assert np.all(np.abs(com - 1.0) <= 0.1 + RATIO_TOL)
    # Principal inertias only grow by 10 % at most (clipping can only lower them).
    assert np.all(plant.model.body_inertia[1:] <= 1.1 * ideal.model.body_inertia[1:] * (1 + RATIO_TOL))
    same = Plant(*PANDA, PlantOptions(mass_error=0.1, seed=1))
    other = Plant(*PANDA, PlantOptions(mass_error=0.1, seed=2))
    assert np.array_equal(inertial_arrays(same), inertial_arrays(plant))
    assert not np.array_equal(inertial_arrays(other), inertial_arrays(plant))
    # The perturbed plant is no longer osmc's model.
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    plant.reset(PANDA_Q0)
    assert np.abs(plant.mass_matrix() - arm.mass_matrix(PANDA_Q0)).max() > 1e-3


@pytest.mark.parametrize("seed", range(4))
def test_perturbed_inertias_stay_physical(seed):
    """Even with ±50 % errors every body's principal moments satisfy the triangle inequality
    and M(q) is positive definite. The Panda's bodies are nearly flat (link 2's two smaller
    moments exceed the largest by 0.006 %), so the clipping to the sum is exercised."""
    plant = Plant(*PANDA, PlantOptions(mass_error=0.5, seed=seed))
    inertia = plant.model.body_inertia[1:]
    assert np.all(inertia > 0.0)
    for i in inertia:
        assert 2.0 * i.max() <= i.sum() * (1 + RATIO_TOL), i
    assert any(2.0 * i.max() == pytest.approx(i.sum(), rel=RATIO_TOL) for i in inertia)
    plant.reset(PANDA_Q0)
    np.linalg.cholesky(plant.mass_matrix())


def closed_loop(seed: int, **options) -> dict:
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    noisy = PlantOptions(mass_error=0.05, q_noise=1e-4, qd_noise=1e-3, seed=seed, **options)
    return run(Plant(*PANDA, noisy), pd_policy(arm, PANDA_Q0), PANDA_Q0 + 0.1, 0.3)


def test_closed_loop_is_deterministic_for_a_seed():
    first, again, other = closed_loop(3), closed_loop(3), closed_loop(4)
    assert first["failure"] is None
    assert first["q"].shape == (301, 7) and first["tau"].shape == (300, 7)
    for key in ("q", "qd", "tau", "tau_cmd"):
        assert np.array_equal(first[key], again[key]), key
    assert not np.array_equal(first["q"], other["q"])
    # The PD pulled the arm toward its target (the run is not of a resting arm).
    assert np.abs(first["q"][-1] - PANDA_Q0).max() < 0.5 * np.abs(first["q"][0] - PANDA_Q0).max()


def test_rerun_on_one_plant_repeats_the_noise():
    """``reset`` restarts the noise generator: two runs on one plant are identical."""
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    plant = Plant(*PANDA, PlantOptions(q_noise=1e-3, seed=9))
    a = run(plant, pd_policy(arm, PANDA_Q0), PANDA_Q0, 0.05)
    b = run(plant, pd_policy(arm, PANDA_Q0), PANDA_Q0, 0.05)
    assert np.array_equal(a["tau"], b["tau"])
    measured, _ = plant.measure()
    true, _ = plant.state()
    assert 0.0 < np.abs(measured - true).max() < 1e-2


@pytest.mark.parametrize("limits", ["urdf", [20.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0]])
def test_torque_limits_hold_and_are_counted(limits):
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    rate = 1000.0  # N·m/s, the Panda's
    plant = Plant(*PANDA, PlantOptions(torque_limits=limits, torque_rate_limit=rate))
    effort = np.array([87.0] * 4 + [12.0] * 3) if limits == "urdf" else np.array(limits)
    # Stiff gains toward a far target: commands beyond both limits.
    out = run(plant, pd_policy(arm, PANDA_Q0 + 0.5, k=400.0, d=20.0), PANDA_Q0, 0.2)
    assert out["failure"] is None
    tau, cmd = out["tau"], out["tau_cmd"]
    assert np.all(np.abs(tau) <= effort)
    assert np.all(np.abs(np.diff(tau, axis=0)) <= rate * plant.timestep + RATE_ROUNDING_TOL)
    sat = out["saturation"]
    assert sat["rate"].sum() > 0 and sat["effort"].sum() > 0
    assert np.any(np.abs(cmd) > effort)
    # A joint whose torque differs from its command in a step was clipped by a limit then.
    changed = (tau != cmd).sum(axis=0)
    assert np.all(changed <= sat["rate"] + sat["effort"]) and np.all(changed > 0)


def test_rate_limit_starts_from_tau0():
    plant = Plant(*PANDA, PlantOptions(torque_rate_limit=1000.0))
    plant.reset(PANDA_Q0, tau0=np.zeros(7))
    applied = plant.step(np.full(7, 50.0))
    assert np.allclose(applied, 1000.0 * plant.timestep)
    assert plant.saturation["rate"].tolist() == [1] * 7
    # Without tau0 the first command is the first torque: applied as it is.
    plant.reset(PANDA_Q0)
    assert np.array_equal(plant.step(np.full(7, 50.0)), np.full(7, 50.0))


@pytest.mark.parametrize("shape", ["plane", "box"])
def test_pushing_hand_feels_the_pushed_force(shape):
    """The hand, pushed down by J_posᵀ f with f = −20 N along z (gravity compensated, joints
    damped), rests on an obstacle 5 mm below its sphere: the normal force is 20 N."""
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    radius, gap, push = 0.01, 0.005, 20.0
    tip = arm.frame_pose(PANDA_Q0)[:3, 3]
    top = tip[2] - radius - gap
    if shape == "plane":
        contact = Contact("plane", position=(0.0, 0.0, top), tip_radius=radius)
    else:
        half = (0.2, 0.2, 0.05)
        contact = Contact("box", position=(tip[0], tip[1], top - half[2]), size=half, tip_radius=radius)
    plant = Plant(*PANDA, PlantOptions(contact=contact))
    f = np.array([0.0, 0.0, -push])

    def policy(t, q, qd):
        return arm.jacobian(q, "xyz").T @ f + arm.gravity_torques(q) - 2.0 * qd

    out = run(plant, policy, PANDA_Q0, 0.5)
    assert out["failure"] is None
    force = out["contact_force"]
    assert force[0] == 0.0  # 5 mm apart at the start
    assert abs(force[-1] - push) < CONTACT_FORCE_TOL * push, force[-1]
    # At rest on the obstacle's surface: the sphere barely sinks in.
    assert abs(plant.tip_position()[2] - radius - top) < gap


def test_no_contact_without_an_obstacle():
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    plant = Plant(*PANDA)
    out = run(plant, pd_policy(arm, PANDA_Q0), PANDA_Q0, 0.05)
    assert np.all(out["contact_force"] == 0.0) and plant.contact_force() == 0.0
    assert plant.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


def test_joint_friction_holds_a_small_torque():
    """Coulomb friction of 5 N·m holds the gravity-compensated arm against 2 N·m per joint
    (MuJoCo's soft friction creeps: 7e-5 rad in 0.2 s); without friction the same torque moves it."""
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])

    def policy(t, q, qd):
        return arm.gravity_torques(q) + 2.0

    held = run(Plant(*PANDA, PlantOptions(joint_friction=5.0)), policy, PANDA_Q0, 0.2)
    free = run(Plant(*PANDA), policy, PANDA_Q0, 0.2)
    assert np.abs(held["q"][-1] - PANDA_Q0).max() < 1e-3
    assert np.abs(free["q"][-1] - PANDA_Q0).max() > 1e-2


def test_run_records_the_policy_log_and_reports_failures(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning of the blown-up run to MUJOCO_LOG.TXT
    arm = osmc.SpatialChain.from_urdf(PANDA[0], tip=PANDA[1])
    pd = pd_policy(arm, PANDA_Q0)
    calls = []
    out = run(
        Plant(*PANDA),
        lambda t, q, qd: (pd(t, q, qd), {"t_seen": t, "q_seen": q}),
        PANDA_Q0,
        0.25,
        record=("t_seen", "q_seen"),
        progress=lambda t, total: calls.append((t, total)),
    )
    # The policy sees the state at the start of each step.
    assert np.array_equal(out["t_seen"], out["t"][:-1])
    assert np.array_equal(out["q_seen"], out["q"][:-1])
    assert calls[-1] == pytest.approx((0.25, 0.25)) and len(calls) == 3
    blown = run(Plant(*PANDA), lambda t, q, qd: np.full(7, 1e12), PANDA_Q0, 0.1)
    assert blown["failure"] is not None and len(blown["t"]) < 100
    assert np.all(np.isfinite(blown["q"]))
    nan = run(Plant(*PANDA), lambda t, q, qd: np.full(7, np.nan), PANDA_Q0, 0.1)
    assert "non-finite torque" in nan["failure"] and len(nan["tau"]) == 0
    with pytest.raises(ValueError, match="no 'missing'"):
        run(Plant(*PANDA), lambda t, q, qd: (pd(t, q, qd), {}), PANDA_Q0, 0.01, record=("missing",))


BAD_OPTIONS = [
    ("mass_error", -0.1),
    ("mass_error", float("nan")),
    ("mass_error", 1.0),
    ("seed", -1),
    ("seed", 1.5),
    ("joint_friction", -1.0),
    ("joint_damping", float("nan")),
    ("q_noise", [[1e-3]]),
    ("qd_noise", "much"),
    ("torque_limits", "max"),
    ("torque_limits", 0.0),
    ("torque_limits", [10.0, -1.0]),
    ("torque_rate_limit", 0.0),
    ("torque_rate_limit", float("inf")),
    ("contact", "plane"),
    ("timestep", 0.0),
    ("timestep", float("nan")),
    ("integrator", "rk4"),
]


@pytest.mark.parametrize("field,value", BAD_OPTIONS, ids=[f"{f}={v!r}" for f, v in BAD_OPTIONS])
def test_bad_options_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=re.escape(f"PlantOptions.{field}")) as err:
        PlantOptions(**{field: value})
    assert repr(value) in str(err.value)


BAD_CONTACTS = [
    ("shape", "sphere"),
    ("normal", (0.0, 0.0, 0.0)),
    ("position", (0.0, float("nan"), 0.0)),
    ("tip_radius", 0.0),
    ("friction", -1.0),
    ("size", (0.1, 0.1)),
]


@pytest.mark.parametrize("field,value", BAD_CONTACTS, ids=[f"{f}={v!r}" for f, v in BAD_CONTACTS])
def test_bad_contacts_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=re.escape(f"Contact.{field}")):
        Contact(**{field: value})


def test_flat_box_is_refused():
    with pytest.raises(ValueError, match=re.escape("Contact.size")):
        Contact("box", size=(0.1, 0.1, 0.0))


@pytest.mark.parametrize(
    "options,field",
    [
        (PlantOptions(joint_friction=[0.1, 0.2, 0.3]), "joint_friction has 3 values, the arm has 7 joints"),
        (PlantOptions(torque_limits=[10.0] * 6), "torque_limits has 6 values"),
        (PlantOptions(q_noise=[0.0] * 8), "q_noise has 8 values"),
    ],
)
def test_per_joint_options_of_the_wrong_length_are_refused(options, field):
    with pytest.raises(ValueError, match=re.escape(field)):
        Plant(*PANDA, options)


def test_unknown_tip_and_bad_states_are_refused():
    with pytest.raises(ValueError, match="'no_such_link'"):
        Plant(PANDA[0], "no_such_link")
    plant = Plant(*PANDA)
    with pytest.raises(ValueError, match="q0"):
        plant.reset(np.zeros(6))
    with pytest.raises(ValueError, match="tau"):
        plant.step([np.nan] * 7)
    with pytest.raises(ValueError, match="duration"):
        run(plant, lambda t, q, qd: np.zeros(7), PANDA_Q0, -1.0)


def test_missing_mujoco_is_reported_with_the_install_command(monkeypatch):
    """The module imports without MuJoCo; building a plant says how to install it."""
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` fail
    with pytest.raises(ImportError, match="pip install mujoco"):
        Plant(*PANDA)
