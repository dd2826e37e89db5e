"""The practitioners' null-space controllers and projected OSMC on the Panda against
independent NumPy transcriptions of their published laws, the swivel-angle coordinates
through Python, and the refusal of bad arguments.

* ``cartesian_impedance``: franka_ros, ``franka_example_controllers``
  ``cartesian_impedance_example_controller.cpp`` (the error quaternion's vector part) with
  the damped pseudo-inverse of ``pseudo_inversion.h`` (λ = 0.2);
* ``operational_space``: robosuite, ``controllers/osc.py`` with ``utils/control_utils.py``
  (``opspace_matrices``, ``nullspace_torques``, ``orientation_error``);
* ``projected_osmc``: the augmented impedance with the ξ torque through the dynamically
  consistent projector, on the swivel angle;
* ``nullspace`` with the operational-space velocity compensation Jᵀ μ.

The transcriptions use only osmc's primitive quantities (the tip pose, J, J̇, M, C, g; φ
and N of the coordinates); the rotation maps are written out here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import osmc

URDF = Path(__file__).resolve().parents[3] / "models" / "urdf"
PANDA = (URDF / "panda.urdf", "panda_hand_tcp")
XARM7 = (URDF / "xarm7.urdf", "link_eef")

#: Torques against their transcription, as ‖Δτ‖∞ / max(1, ‖τ‖∞): the same laws through
#: different linear algebra (SVD vs a Cholesky solve for the damped pseudo-inverse,
#: explicit inverses vs factorisations, eigh vs Jacobi square roots, quaternions vs
#: rotation vectors for the orientation error).
LAW_TOL = 1e-9
#: J M⁻¹ τ_ξ of projected OSMC (task acceleration, m/s² and rad/s²): zero up to rounding.
DECOUPLING_TOL = 1e-10
#: φ(q) and its exact Jacobian against central differences (step FD_STEP): truncation
#: O(h²) plus rounding O(ε/h), both far below this.
FD_STEP = 1e-5
FD_TOL = 1e-7
#: Random states per comparison.
STATES = 10
#: Keep states away from singular J and J_a, and from the joint limits (rad).
SIGMA_FLOOR = 0.05
LIMIT_MARGIN = 0.1
#: franka_ros's damping of its pseudo-inverse, σ / (σ² + λ²).
FRANKA_LAMBDA = 0.2
#: robosuite's singular-value cut in opspace_matrices (the states stay far above it).
ROBOSUITE_SINGULAR = 0.00025


def load(urdf_tip) -> osmc.SpatialChain:
    return osmc.SpatialChain.from_urdf(urdf_tip[0], tip=urdf_tip[1])


@pytest.fixture(scope="module")
def panda() -> osmc.SpatialChain:
    return load(PANDA)


# --- rotations, by hand --------------------------------------------------------------


def hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def so3_exp(v):
    """Rodrigues: exp of the rotation vector v."""
    theta = np.linalg.norm(v)
    K = hat(v)
    if theta < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(theta) / theta * K + (1 - np.cos(theta)) / theta**2 * K @ K


def quat_from_matrix(R):
    """Unit quaternion (w, x, y, z), w ≥ 0 (Shepperd's method: the largest of the four
    squared components first, so it is accurate at every angle)."""
    tr = np.trace(R)
    d = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    i = int(np.argmax(d))
    if i == 0:
        w = 0.5 * np.sqrt(1 + tr)
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w)]
    else:
        a, b, c = [(0, 1, 2), (1, 2, 0), (2, 0, 1)][i - 1]
        s = 0.5 * np.sqrt(1 + R[a, a] - R[b, b] - R[c, c])
        v = np.zeros(3)
        v[a] = s
        v[b] = (R[b, a] + R[a, b]) / (4 * s)
        v[c] = (R[c, a] + R[a, c]) / (4 * s)
        q = [(R[c, b] - R[b, c]) / (4 * s), *v]
    q = np.array(q)
    return q if q[0] >= 0 else -q


def quat_mul(a, b):
    w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def quat_inv(q):
    return np.concatenate([[q[0]], -q[1:]])


def so3_log(R):
    """The rotation vector of R (angle in [0, π]), through its quaternion."""
    q = quat_from_matrix(R)
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return 2.0 * q[1:] / q[0]
    return 2.0 * np.arctan2(s, q[0]) / s * q[1:]


def franka_orientation_error(R, R_d):
    """franka_ros: flip the current quaternion into the hemisphere of the desired one,
    error quaternion orientation⁻¹ · orientation_d, its vector part, −R times it (the
    x − x_d sense, sin(θ/2) u)."""
    q, q_d = quat_from_matrix(R), quat_from_matrix(R_d)
    if q_d @ q < 0:
        q = -q
    e = quat_mul(quat_inv(q), q_d)
    return -R @ e[1:]


def robosuite_orientation_error(desired, current):
    """robosuite's orientation_error: ½ Σᵢ r_c,i × r_d,i of the matrices' columns (the
    x_d − x sense)."""
    return 0.5 * sum(np.cross(current[:, i], desired[:, i]) for i in range(3))


# --- shared quantities ---------------------------------------------------------------


def sigma_min(A):
    return np.linalg.svd(A, compute_uv=False)[-1]


def sqrtm_spd(A):
    w, V = np.linalg.eigh(A)
    return V @ np.diag(np.sqrt(w)) @ V.T


def damping_design(M, k, zeta):
    """D = M^½ D_ζ K^½ + K^½ D_ζ M^½ (thesis eq. 3.29)."""
    L, Ks, Dz = sqrtm_spd(M), np.diag(np.sqrt(k)), np.diag(zeta)
    return L @ Dz @ Ks + Ks @ Dz @ L


def damped_pinv(A, lam):
    """franka_ros's pseudoInverse(A, damped=true): V diag(σ/(σ² + λ²)) Uᵀ."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ np.diag(s / (s**2 + lam**2)) @ U.T


def relative_diff(got, want):
    got, want = np.asarray(got), np.asarray(want)
    return float(np.max(np.abs(got - want)) / max(1.0, np.max(np.abs(want))))


def assert_law(got, want, tol=LAW_TOL):
    d = relative_diff(got, want)
    assert d <= tol, f"relative difference {d:.3e} > {tol:.1e}\n got  {got}\n want {want}"
    return d


def dynamics(arm, q, qd, task="pose"):
    """J, J̇ q̇, M⁻¹, M, M_x = (J M⁻¹ Jᵀ)⁻¹, C q̇, g."""
    J = arm.jacobian(q, task)
    M = arm.mass_matrix(q)
    Minv = np.linalg.inv(M)
    return {
        "J": J,
        "Jdqd": arm.jacobian_dot(q, qd, task) @ qd,
        "M": M,
        "Minv": Minv,
        "Mx": np.linalg.inv(J @ Minv @ J.T),
        "Cqd": arm.coriolis_matrix(q, qd) @ qd,
        "g": arm.gravity_torques(q),
    }


def random_states(arm, rng, coords=None, count=STATES, task="pose"):
    """(q, q̇): q inside the joint limits, J (and J_a with the coordinates) well conditioned."""
    lo, hi = arm.limits.T
    out = []
    while len(out) < count:
        q = rng.uniform(lo + LIMIT_MARGIN, hi - LIMIT_MARGIN)
        J = arm.jacobian(q, task)
        if sigma_min(J) < SIGMA_FLOOR:
            continue
        if coords is not None:
            try:
                N = coords.jacobian(q)
            except osmc.OsmcError:
                continue
            if sigma_min(np.vstack([J, N])) < SIGMA_FLOOR:
                continue
        out.append((q, rng.uniform(-1.0, 1.0, arm.dof)))
    return out


def pose_setpoint(arm, q, rng):
    """A pose set point near the tip pose: [p_d; log(R_d)] (a world-frame rotation vector),
    R_d = exp(δ) R with |δ| up to 1 rad, and a task velocity set point."""
    T = arm.frame_pose(q)
    axis = rng.normal(size=3)
    delta = axis / np.linalg.norm(axis) * rng.uniform(0.1, 1.0)
    x_d = np.concatenate([T[:3, 3] + rng.normal(0.0, 0.05, 3), so3_log(so3_exp(delta) @ T[:3, :3])])
    return x_d, rng.normal(0.0, 0.1, 6)


def check_pose_log(arm, q, x):
    """The log's x is [p; log(R)] of the tip pose (the set points' convention)."""
    T = arm.frame_pose(q)
    np.testing.assert_allclose(x[:3], T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(so3_exp(x[3:]), T[:3, :3], atol=1e-12)


# --- franka_ros's Cartesian impedance ------------------------------------------------


def franka_cartesian_impedance(arm, q, qd, x_d, xd_d, q_null, k, zeta, k0, d0, compensate):
    """τ = Jᵀ(−K ẽ − D (J q̇ − ẋ_d)) + (I − Jᵀ J^{T+}) (K₀ (q_d − q) − D₀ q̇) + C q̇ + g,
    D = 2ζ√K; with compensation also −Jᵀ M_x J̇ q̇."""
    d = dynamics(arm, q, qd)
    J, n = d["J"], arm.dof
    T = arm.frame_pose(q)
    R_d = so3_exp(x_d[3:])
    err = np.concatenate([T[:3, 3] - x_d[:3], franka_orientation_error(T[:3, :3], R_d)])
    D = 2.0 * zeta * np.sqrt(k)
    tau_task = J.T @ (-k * err - D * (J @ qd - xd_d))
    jt_pinv = damped_pinv(J.T, FRANKA_LAMBDA)
    tau_null = (np.eye(n) - J.T @ jt_pinv) @ (k0 * (q_null - q) - d0 * qd)
    tau = tau_task + tau_null + d["Cqd"] + d["g"]
    if compensate:
        tau -= J.T @ d["Mx"] @ d["Jdqd"]
    return tau, err, tau_null


@pytest.mark.parametrize("compensate", [False, True], ids=["plain", "compensated"])
def test_cartesian_impedance_matches_franka_ros(panda, compensate):
    """On joint-subset coordinates (posture joint 3, gains from the 7th stiffness/ratio,
    D₀ = 2ζ₀√K₀) the other joints are held at the first step's q; without coordinates
    every joint is driven with explicit K₀, D₀ (set point [x_d; q_d])."""
    rng = np.random.default_rng(11)
    k = np.array([900.0, 700.0, 800.0, 60.0, 40.0, 50.0, 12.0])
    zeta = np.array([1.0, 0.8, 0.9, 1.0, 0.7, 0.6, 0.9])
    subset = osmc.Coordinates.analytic("joint_subset", panda, joints=[3], task="pose")
    k0_all, d0_all = rng.uniform(5.0, 20.0, 7), rng.uniform(1.0, 6.0, 7)
    states = random_states(panda, rng)
    worst = 0.0
    for (q0, qd0), (q, qd) in zip(states, states[1:] + states[:1]):
        ctl = osmc.Controller(
            "cartesian_impedance", panda, saturate="off", coords=subset, stiffness=k, damping_ratio=zeta,
            compensate_velocity=compensate,
        )
        assert ctl.setpoint_dim == 7
        k0, d0 = np.full(7, k[6]), np.full(7, 2.0 * zeta[6] * np.sqrt(k[6]))
        for qs, qds, held in ((q0, qd0, q0), (q, qd, q0)):
            x_d, xd_d = pose_setpoint(panda, qs, rng)
            q_d2 = qs[2] + rng.normal(0.0, 0.2)
            tau, log = ctl.step(qs, qds, np.append(x_d, q_d2), vel=np.append(xd_d, 0.0))
            q_null = held.copy()
            q_null[2] = q_d2
            want, err, tau_null = franka_cartesian_impedance(
                panda, qs, qds, x_d, xd_d, q_null, k[:6], zeta[:6], k0, d0, compensate
            )
            worst = max(worst, assert_law(tau, want))
            assert_law(log["x_error"], err)
            assert_law(log["tau_null"], tau_null)
            np.testing.assert_array_equal(log["q_posture"], q_null)
            check_pose_log(panda, qs, log["x"])
        # Every joint driven, explicit joint gains.
        ctl = osmc.Controller(
            "cartesian_impedance", panda, saturate="off", task="pose", stiffness=k, damping_ratio=zeta,
            joint_stiffness=k0_all, joint_damping=d0_all, compensate_velocity=compensate,
        )
        assert ctl.setpoint_dim == 13
        x_d, xd_d = pose_setpoint(panda, q, rng)
        q_d = q + rng.normal(0.0, 0.2, 7)
        tau, _ = ctl.step(q, qd, np.concatenate([x_d, q_d]), vel=np.concatenate([xd_d, np.zeros(7)]))
        want, _, _ = franka_cartesian_impedance(
            panda, q, qd, x_d, xd_d, q_d, k[:6], zeta[:6], k0_all, d0_all, compensate
        )
        worst = max(worst, assert_law(tau, want))
    assert worst <= LAW_TOL


# --- robosuite's OSC -----------------------------------------------------------------


def robosuite_opspace_matrices(M, J_full, J_pos, J_ori):
    """opspace_matrices: Λ_full = (J M⁻¹ Jᵀ)⁻¹, Λ_pos and Λ_ori by SVD with robosuite's cut,
    the null-space matrix I − J̄ J, J̄ = M⁻¹ Jᵀ Λ_full."""
    Minv = np.linalg.inv(M)
    lambda_full = np.linalg.inv(J_full @ Minv @ J_full.T)

    def cut_inverse(A):
        u, s, vt = np.linalg.svd(A)
        assert s.min() > ROBOSUITE_SINGULAR  # the cut would change the law
        return vt.T @ np.diag(1.0 / s) @ u.T

    lambda_pos = cut_inverse(J_pos @ Minv @ J_pos.T)
    lambda_ori = cut_inverse(J_ori @ Minv @ J_ori.T) if J_ori is not None else None
    jbar = Minv @ J_full.T @ lambda_full
    return lambda_full, lambda_pos, lambda_ori, np.eye(J_full.shape[1]) - jbar @ J_full


def robosuite_osc(arm, q, qd, x_d, xd_d, q_init, kp, zeta, k0, d0, task, compensate):
    """τ = Jᵀ Λ̂ (k_p e + k_v (ẋ_d − J q̇)) + C q̇ + g + N_dynᵀ M (k₀ (q_init − q) − d₀ q̇),
    e = x_d − x (robosuite's sense), k_v = 2ζ√k_p; Λ̂ = diag(Λ_pos, Λ_ori) for the pose
    (uncouple_pos_ori), Λ_full for a position task; with compensation −Jᵀ Λ_full J̇ q̇."""
    d = dynamics(arm, q, qd, task)
    J, M = d["J"], d["M"]
    T = arm.frame_pose(q)
    kv = 2.0 * zeta * np.sqrt(kp)
    vel_error = xd_d - J @ qd
    if task == "pose":
        position_error = x_d[:3] - T[:3, 3]
        ori_error = robosuite_orientation_error(so3_exp(x_d[3:]), T[:3, :3])
        desired_force = kp[:3] * position_error + kv[:3] * vel_error[:3]
        desired_torque = kp[3:] * ori_error + kv[3:] * vel_error[3:]
        lam, lam_pos, lam_ori, nullspace = robosuite_opspace_matrices(M, J, J[:3], J[3:])
        wrench = np.concatenate([lam_pos @ desired_force, lam_ori @ desired_torque])
        err = -np.concatenate([position_error, ori_error])
    else:
        assert task == "xyz"
        position_error = x_d - T[:3, 3]
        lam, _, _, nullspace = robosuite_opspace_matrices(M, J, J, None)
        wrench = lam @ (kp * position_error + kv * vel_error)
        err = -position_error
    tau = J.T @ wrench + d["Cqd"] + d["g"]
    tau_null = nullspace.T @ (M @ (k0 * (q_init - q) - d0 * qd))
    tau += tau_null
    if compensate:
        tau -= J.T @ lam @ d["Jdqd"]
    return tau, err, tau_null


@pytest.mark.parametrize("compensate", [False, True], ids=["plain", "compensated"])
def test_operational_space_matches_robosuite(panda, compensate):
    """The pose task (uncoupled Λ̂, posture joint 3) and the position task "xyz" (full Λ,
    posture joints 2, 4, 6, 7; the others get the smallest of their gains, as documented),
    the undriven joints held at the first step's q (robosuite's initial_joint)."""
    rng = np.random.default_rng(12)
    cases = {
        "pose": ([3], np.array([300.0, 200.0, 250.0, 40.0, 30.0, 50.0, 10.0]),
                 np.array([1.0, 0.9, 0.8, 1.0, 0.7, 1.1, 1.0])),
        "xyz": ([2, 4, 6, 7], np.array([300.0, 200.0, 250.0, 10.0, 6.0, 14.0, 8.0]),
                np.array([1.0, 0.9, 0.8, 1.0, 0.5, 1.2, 0.8])),
    }
    worst = 0.0
    for task, (numbers, k, zeta) in cases.items():
        m = 6 if task == "pose" else 3
        coords = osmc.Coordinates.analytic("joint_subset", panda, joints=numbers, task=task)
        joints = [j - 1 for j in numbers]  # numpy indices of the joint numbers
        k0, z0 = np.full(7, k[m:].min()), np.full(7, zeta[m:].min())
        k0[joints], z0[joints] = k[m:], zeta[m:]
        d0 = 2.0 * z0 * np.sqrt(k0)
        states = random_states(panda, rng, task=task)
        for (q0, qd0), (q, qd) in zip(states, states[1:] + states[:1]):
            ctl = osmc.Controller(
                "operational_space", panda, saturate="off", coords=coords, stiffness=k, damping_ratio=zeta,
                compensate_velocity=compensate,
            )
            assert ctl.setpoint_dim == 7
            for qs, qds in ((q0, qd0), (q, qd)):
                x_d, xd_d = pose_setpoint(panda, qs, rng)
                if task == "xyz":
                    x_d, xd_d = x_d[:3], xd_d[:3]
                q_dj = qs[joints] + rng.normal(0.0, 0.2, len(joints))
                tau, log = ctl.step(
                    qs, qds, np.concatenate([x_d, q_dj]),
                    vel=np.concatenate([xd_d, np.zeros(len(joints))]),
                )
                q_init = q0.copy()
                q_init[joints] = q_dj
                want, err, tau_null = robosuite_osc(
                    panda, qs, qds, x_d, xd_d, q_init, k[:m], zeta[:m], k0, d0, task, compensate
                )
                worst = max(worst, assert_law(tau, want))
                assert_law(log["x_error"], err)
                assert_law(log["tau_null"], tau_null)
                np.testing.assert_array_equal(log["q_posture"], q_init)
    assert worst <= LAW_TOL


# --- projected OSMC on the swivel angle ----------------------------------------------


def projected_osmc(arm, coords, q, qd, pos, vel, k, zeta, project, compensate):
    """τ = Jᵀ (f + μ) + P Nᵀ η + g, P = I − Jᵀ M_x J M⁻¹ (or I without the projection),
    f = −K_x (x ⊖ x_d) − D_x (J q̇ − ẋ_d), D_x by damping design on M_x,
    η = −K_ξ (ξ − ξ_d) − D_ξ (N q̇ − ξ̇_d), D_ξ = 2ζ√(K_ξ m_ξ),
    m_ξ = 1/(N M⁻¹ P Nᵀ) (1/(N M⁻¹ Nᵀ) without), μ = M_x (J M⁻¹ C q̇ − J̇ q̇)."""
    d = dynamics(arm, q, qd)
    J, Minv, Mx = d["J"], d["Minv"], d["Mx"]
    N = coords.jacobian(q)
    T = arm.frame_pose(q)
    e = np.concatenate([T[:3, 3] - pos[:3], so3_log(T[:3, :3] @ so3_exp(pos[3:6]).T)])
    f = -k[:6] * e - damping_design(Mx, k[:6], zeta[:6]) @ (J @ qd - vel[:6])
    P = np.eye(arm.dof) - J.T @ Mx @ J @ Minv if project else np.eye(arm.dof)
    m_xi = 1.0 / (N @ Minv @ P @ N.T)[0, 0]
    xi_error = coords.phi(q) - pos[6:]
    d_xi = 2.0 * zeta[6] * np.sqrt(k[6] * m_xi)
    eta = -k[6] * xi_error - d_xi * (N @ qd - vel[6:])
    mu = Mx @ (J @ Minv @ d["Cqd"] - d["Jdqd"]) if compensate else np.zeros(6)
    tau_xi = P @ N.T @ eta
    return J.T @ (f + mu) + tau_xi + d["g"], {
        "x_error": e, "xi_error": xi_error, "mu": mu, "tau_xi": tau_xi, "m_xi": m_xi,
    }


@pytest.mark.parametrize("compensate", [False, True], ids=["plain", "compensated"])
@pytest.mark.parametrize("projection", ["auto", "on", "off"])
def test_projected_osmc_on_the_swivel_angle(panda, projection, compensate):
    """The law on the Panda with ξ = ψ; with the projection the ξ torque makes no task
    acceleration (J M⁻¹ τ_ξ = 0) and D_ξ sits on the projected ξ inertia; "off" is the
    plain augmented impedance with D_ξ on 1/(N M⁻¹ Nᵀ). For m = 6 "auto" means on."""
    rng = np.random.default_rng(13)
    swivel = osmc.Coordinates.analytic("swivel", panda, task="pose")
    assert (swivel.kind, swivel.dof, swivel.dim, swivel.task) == ("swivel", 7, 1, "pose")
    k = np.array([800.0, 600.0, 700.0, 50.0, 40.0, 60.0, 15.0])
    zeta = np.array([0.7, 0.8, 1.0, 0.9, 0.7, 0.6, 0.8])
    project = projection != "off"
    ctl = osmc.Controller(
        "projected_osmc", panda, saturate="off", coords=swivel, stiffness=k, damping_ratio=zeta,
        projection=projection, compensate_velocity=compensate,
    )
    assert ctl.setpoint_dim == 7
    worst = 0.0
    for q, qd in random_states(panda, rng, coords=swivel):
        x_d, xd_d = pose_setpoint(panda, q, rng)
        pos = np.append(x_d, swivel.phi(q)[0] + rng.normal(0.0, 0.2))
        vel = np.append(xd_d, rng.normal(0.0, 0.2))
        tau, log = ctl.step(q, qd, pos, vel=vel)
        want, parts = projected_osmc(panda, swivel, q, qd, pos, vel, k, zeta, project, compensate)
        worst = max(worst, assert_law(tau, want))
        assert log["projected"] == (1.0 if project else 0.0)
        assert_law(log["x_error"], parts["x_error"])
        assert_law(log["xi_error"], parts["xi_error"])
        assert_law(log["mu"], parts["mu"])
        assert_law(log["tau_xi"], parts["tau_xi"])
        assert log["xi_inertia"][0] == pytest.approx(parts["m_xi"], rel=LAW_TOL)
        check_pose_log(panda, q, log["x"])
        np.testing.assert_allclose(log["xi"], swivel.phi(q), atol=1e-14)
        if project:
            J, Minv = panda.jacobian(q, "pose"), np.linalg.inv(panda.mass_matrix(q))
            assert np.max(np.abs(J @ Minv @ log["tau_xi"])) <= DECOUPLING_TOL
    assert worst <= LAW_TOL


# --- the null-space baseline's velocity compensation ---------------------------------


def test_nullspace_velocity_compensation_adds_jt_mu(panda):
    """compensate_velocity=True adds exactly Jᵀ μ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇), to the
    baseline's torque (and logs μ; zeros without it)."""
    rng = np.random.default_rng(14)
    subset = osmc.Coordinates.analytic("joint_subset", panda, joints=[3], task="pose")
    kwargs = dict(
        coords=subset, stiffness=[700.0] * 3 + [50.0] * 3 + [10.0], damping_ratio=0.8,
        joint_stiffness=rng.uniform(5.0, 20.0, 7), joint_damping=rng.uniform(1.0, 6.0, 7),
    )
    plain = osmc.Controller("nullspace", panda, saturate="off", **kwargs)
    compensated = osmc.Controller("nullspace", panda, saturate="off", compensate_velocity=True, **kwargs)
    worst = 0.0
    for q, qd in random_states(panda, rng):
        x_d, xd_d = pose_setpoint(panda, q, rng)
        pos, vel = np.append(x_d, q[2] + 0.1), np.append(xd_d, 0.0)
        tau0, log0 = plain.step(q, qd, pos, vel=vel)
        tau1, log1 = compensated.step(q, qd, pos, vel=vel)
        d = dynamics(panda, q, qd)
        mu = d["Mx"] @ (d["J"] @ d["Minv"] @ d["Cqd"] - d["Jdqd"])
        worst = max(worst, assert_law(tau1, tau0 + d["J"].T @ mu))
        assert_law(log1["mu"], mu)
        np.testing.assert_array_equal(log0["mu"], 0.0)
    assert worst <= LAW_TOL


# --- the swivel-angle coordinates ----------------------------------------------------


def swivel_from_points(S, E, W, a=np.array([0.0, 0.0, 1.0])):
    """ψ as the signed angle, about u = (W − S)/‖W − S‖, from the plane through u and a to
    the plane through u and the elbow."""
    u = (W - S) / np.linalg.norm(W - S)
    r = a - (a @ u) * u
    e = (E - S) - ((E - S) @ u) * u
    return np.arctan2(u @ np.cross(r, e), r @ e)


@pytest.mark.parametrize("urdf_tip", [PANDA, XARM7], ids=["panda", "xarm7"])
def test_swivel_jacobian_and_geometry(urdf_tip):
    """N = ∂ψ/∂q against central differences of φ; ψ against the angle between the two
    planes built from the shoulder, elbow and wrist origins (joints 2, 4, 6); ψ unchanged
    by the first joint (a rotation of the whole arm about the vertical axis through the
    shoulder, which keeps the reference plane), so N₀ = 0."""
    arm = load(urdf_tip)
    rng = np.random.default_rng(15)
    swivel = osmc.Coordinates.analytic("swivel", arm, task="pose")
    same = osmc.Coordinates.analytic("swivel", arm, joints=[2, 4, 6], task="pose")
    worst = 0.0
    for q, _ in random_states(arm, rng, coords=swivel):
        N = swivel.jacobian(q)
        assert N.shape == (1, arm.dof)
        fd = np.array([
            (swivel.phi(q + FD_STEP * e)[0] - swivel.phi(q - FD_STEP * e)[0]) / (2 * FD_STEP)
            for e in np.eye(arm.dof)
        ])
        worst = max(worst, float(np.max(np.abs(N[0] - fd))))
        S, E, W = arm.joint_origins(q)[[1, 3, 5]]
        assert swivel.phi(q)[0] == pytest.approx(swivel_from_points(S, E, W), abs=1e-12)
        np.testing.assert_array_equal(same.phi(q), swivel.phi(q))
        spun = q.copy()
        spun[0] += rng.uniform(-1.0, 1.0)
        assert swivel.phi(spun)[0] == pytest.approx(swivel.phi(q)[0], abs=1e-12)
        assert abs(N[0, 0]) <= 1e-12
    assert worst <= FD_TOL


# --- refusals ------------------------------------------------------------------------


def test_bad_arguments_are_refused_by_name(panda):
    swivel = osmc.Coordinates.analytic("swivel", panda, task="pose")
    subset = osmc.Coordinates.analytic("joint_subset", panda, joints=[3], task="pose")
    with pytest.raises(ValueError, match=r'projection: unknown projection "sideways"'):
        osmc.Controller("projected_osmc", panda, saturate="off", coords=swivel, stiffness=100.0, projection="sideways")
    with pytest.raises(ValueError, match=r"projection: nullspace does not take projection.*projected_osmc"):
        osmc.Controller(
            "nullspace", panda, saturate="off", coords=subset, stiffness=100.0, joint_stiffness=10.0,
            joint_damping=2.0, projection="on",
        )
    with pytest.raises(ValueError, match=r"compensate_velocity: augmented_feedforward does not take compensate_velocity"):
        osmc.Controller(
            "augmented_feedforward", panda, saturate="off", coords=swivel, stiffness=100.0, compensate_velocity=True
        )
    ctl = osmc.Controller("projected_osmc", panda, saturate="off", coords=swivel, stiffness=100.0)
    q = np.array([0.3, -0.3, 0.2, -2.2, 0.1, 2.0, 0.8])
    with pytest.raises(ValueError, match=r"pos: expected shape \(7,\), got \(6,\)"):
        ctl.step(q, np.zeros(7), np.zeros(6))
    with pytest.raises(ValueError, match=r"swivel joints \(shoulder, elbow, wrist\): expected 3, got 2"):
        osmc.Coordinates.analytic("swivel", panda, joints=[2, 4])
    with pytest.raises(ValueError, match=r"swivel joints.*strictly increasing joint numbers in 1..=7, got \[4, 2, 6\]"):
        osmc.Coordinates.analytic("swivel", panda, joints=[4, 2, 6])
    with pytest.raises(ValueError, match=r"swivel needs a 7-DoF spatial arm"):
        osmc.Coordinates.analytic("swivel", osmc.PlanarChain([1.0, 1.0, 1.0]))
