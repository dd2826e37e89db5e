"""osmc's spatial dynamics against MuJoCo, an independent physics engine.

The same URDF is loaded into MuJoCo by ``osmc.mujoco_plant.mujoco_model``: its meshes stripped
(no geometry, so no contacts), fixed joints fused into their parents, the Panda's finger slides
made fixed (osmc merges the off-path fingers into the hand), inertias from the URDF (not from
geometry: checked by the total mass), and joint limits, damping, armature and friction switched
off. Then

(a) the mass matrix (``mj_fullM``) and the bias forces (``qfrc_bias`` = C q̇ + g) agree with
    ``osmc.SpatialChain`` at seeded random states on the Panda and the xArm7;
(b) osmc's controller closes the loop around MuJoCo's RK4 integrator on the shipped Panda
    scenario (1 kHz, 5 s): the torque is computed at every RK4 stage from MuJoCo's state by
    ``osmc.Controller`` (the control callback), as osmc-sim does inside its own RK4, and the
    joint trajectory stays within ``TRAJECTORY_TOL`` of ``osmc.simulate``'s.
"""

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import osmc

mujoco = pytest.importorskip("mujoco")

from osmc.mujoco_plant import dense_mass_matrix, mujoco_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
URDF = ROOT / "models" / "urdf"
SHIPPED = [("panda.urdf", "panda_hand_tcp"), ("xarm7.urdf", "link_eef")]
PANDA_SCENARIO = ROOT / "scenarios" / "g_panda_nullspace_elbow.toml"
# Two float64 implementations of the same rigid-body quantities (MuJoCo's CRB and RNE vs
# osmc's body Jacobians): they agree to rounding of O(1–10) numbers (measured ≤ 4e-14).
DYNAMICS_TOL = 1e-12
# Total mass: MuJoCo's sum of body masses vs the URDF's <mass> values, to rounding.
MASS_TOL = 1e-9
# The required agreement of the closed loop in MuJoCo vs osmc-sim (rad).
TRAJECTORY_TOL = 1e-3
# What two classical RK4s of the same dynamics and controller actually reach over 5 s
# (measured ≤ 1e-15 rad): rounding, amplified little by the stable closed loop.
TRAJECTORY_ROUNDING_TOL = 1e-9
STATES = 20


def urdf_moving_mass(path: Path) -> float:
    """The URDF's masses of the links that move: those behind at least one non-fixed joint
    (links welded to the root, such as the root itself, belong to MuJoCo's world body)."""
    robot = ET.parse(path).getroot()
    parent = {j.find("child").get("link"): j for j in robot.findall("joint")}

    def moves(link: str) -> bool:
        while link in parent:
            j = parent[link]
            if j.get("type") != "fixed":
                return True
            link = j.find("parent").get("link")
        return False

    total = 0.0
    for link in robot.findall("link"):
        mass = link.find("inertial/mass")
        if mass is not None and moves(link.get("name")):
            total += float(mass.get("value"))
    return total


@pytest.mark.parametrize("file,tip", SHIPPED)
def test_mass_matrix_and_bias_forces_match_mujoco(file, tip):
    arm = osmc.SpatialChain.from_urdf(URDF / file, tip=tip)
    m = mujoco_model(URDF / file)
    d = mujoco.MjData(m)
    n = arm.dof
    assert m.nv == n
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)]
    assert names == arm.joint_names
    # Inertias come from the URDF (not from geometry): the moving bodies' total mass agrees.
    assert abs(m.body_mass.sum() - urdf_moving_mass(URDF / file)) < MASS_TOL
    rng = np.random.default_rng(13)
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    worst_m = worst_b = 0.0
    for _ in range(STATES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-1.5, 1.5, n)
        d.qpos[:] = q
        d.qvel[:] = qd
        mujoco.mj_forward(m, d)
        full = dense_mass_matrix(m, d)
        bias = arm.coriolis_matrix(q, qd) @ qd + arm.gravity_torques(q)
        rnea = arm.inverse_dynamics(q, qd, np.zeros(n))
        worst_m = max(worst_m, np.abs(arm.mass_matrix(q) - full).max())
        worst_b = max(worst_b, np.abs(bias - d.qfrc_bias).max(), np.abs(rnea - d.qfrc_bias).max())
    print(f"{file}: |M - M_mujoco| <= {worst_m:.2e}, |C qd + g - qfrc_bias| <= {worst_b:.2e}")
    assert worst_m < DYNAMICS_TOL
    assert worst_b < DYNAMICS_TOL


def unfiltered_scenario(tmp_path: Path) -> Path:
    """The Panda scenario without its prefilter: its set points then hold over each step, so
    the MuJoCo loop below can replay them from the log (the prefilter's set points move within
    a step, at every RK4 stage)."""
    text = PANDA_SCENARIO.read_text()
    start = text.index("[prefilter]")
    text = text[:start] + text[text.index("[initial]", start):]
    text = text.replace('urdf = "../models/', f'urdf = "{ROOT}/models/')
    path = tmp_path / "unfiltered.toml"
    path.write_text(text)
    return path


def test_panda_closed_loop_in_mujoco_follows_osmc_sim(tmp_path):
    scenario = unfiltered_scenario(tmp_path)
    spec = tomllib.loads(scenario.read_text())
    assert "prefilter" not in spec
    run = osmc.simulate(scenario)
    assert run["failure"] is None
    t_log, q_log = run["arrays"]["t"][:, 0], run["arrays"]["q"]
    x_set, xi_set = run["arrays"]["x_set"], run["arrays"]["xi_set"]
    h, duration = spec["step"], spec["duration"]
    assert h == 1e-3 and duration == 5.0

    ctrl = spec["controller"]
    arm = osmc.SpatialChain.from_urdf(spec["robot"]["urdf"], tip=spec["robot"]["tip"])
    coords = osmc.Coordinates.analytic("joint_subset", arm, joints=spec["coordinates"]["joints"], task="pose")
    q0 = np.array(spec["initial"]["q0"])
    controller = osmc.Controller(
        ctrl["kind"],
        arm,
        coords=coords,
        stiffness=list(ctrl["stiffness_x"]) + [ctrl["stiffness_xi"]],
        damping_ratio=ctrl["damping_ratio"],
        task="pose",
        joint_gains_at=q0,
    )

    m = mujoco_model(URDF / "panda.urdf")
    m.opt.timestep = h
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    d.qvel[:] = 0.0
    setpoint = np.concatenate([x_set[0], xi_set[0]])

    def control(model, data):
        # Called at every RK4 stage from MuJoCo's stage state: a continuous-time controller.
        tau, _ = controller.step(data.qpos.copy(), data.qvel.copy(), setpoint)
        data.qfrc_applied[:] = tau

    steps = round(duration / h)
    q_mj = np.zeros((steps + 1, arm.dof))
    q_mj[0] = d.qpos
    mujoco.set_mjcb_control(control)
    try:
        sample = 0
        for k in range(steps):
            t = k * h
            # The set point osmc-sim held over this step: the logged one at the last sample
            # on or before t (set points change on the log grid).
            while sample + 1 < len(t_log) and t_log[sample + 1] <= t + 0.5 * h:
                sample += 1
            setpoint = np.concatenate([x_set[sample], xi_set[sample]])
            mujoco.mj_step(m, d)
            q_mj[k + 1] = d.qpos
    finally:
        mujoco.set_mjcb_control(None)
    idx = np.rint(t_log / h).astype(int)
    diff = np.abs(q_mj[idx] - q_log).max()
    print(f"Panda closed loop, MuJoCo RK4 vs osmc-sim over {duration} s: max |dq| = {diff:.2e} rad")
    # The arm moved (the comparison is not of two resting arms).
    assert np.abs(q_log - q0).max() > 0.3
    assert diff < TRAJECTORY_TOL
    assert diff < TRAJECTORY_ROUNDING_TOL
