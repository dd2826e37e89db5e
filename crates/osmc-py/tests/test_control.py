"""The controller classes against NumPy references of the thesis's control laws, and the
closed-loop property of the feed-forward controller."""

from __future__ import annotations

import numpy as np
import pytest

import osmc

import osmc_reference as ref

#: Same formulas, different linear algebra (eigh square roots vs Jacobi, solve vs LU).
LAW_TOL = 1e-9
#: Configurations per controller.
SAMPLES = 6
#: Keep test states away from singular J_a (a random MLP has singular spots).
SIGMA_FLOOR = 0.05


@pytest.fixture(scope="module", params=["mlp", "joint_subset"])
def setup(request, tmp_path_factory):
    """Every controller test runs on learned coordinates (a model file) and on analytic ones
    (ξ = q₃, the naive augmentation), which the classes accept alike."""
    rng = np.random.default_rng(42)
    ch = ref.random_chain(rng, 3)
    arm = osmc.PlanarChain(ch.lengths, ch.masses, ch.com, ch.inertia, gravity=ch.gravity)
    if request.param == "mlp":
        path = tmp_path_factory.mktemp("coords") / "xi.safetensors"
        ref.write_weights(path, ref.random_mlp(rng, [3, 16, 16, 1]), ch, "xy")
        return arm, osmc.Coordinates.load(path), rng
    return arm, osmc.Coordinates.analytic("joint_subset", arm, joints=[3], task="xy"), rng


def sqrtm_spd(A):
    w, V = np.linalg.eigh(A)
    return V @ np.diag(np.sqrt(w)) @ V.T


def damping_design(Minv_x, k, zeta):
    """D = Λ^{1/2} D_ζ K^{1/2} + K^{1/2} D_ζ Λ^{1/2}, Λ = (J M⁻¹ Jᵀ)⁻¹ (thesis eq. 3.29)."""
    L = sqrtm_spd(np.linalg.inv(Minv_x))
    Ks, Dz = np.diag(np.sqrt(k)), np.diag(zeta)
    return L @ Dz @ Ks + Ks @ Dz @ L


def augmented(arm, xi, q):
    return np.vstack([arm.jacobian(q, "xy"), xi.jacobian(q)])


def states(arm, xi, rng):
    got = 0
    while got < SAMPLES:
        q = rng.uniform(-np.pi, np.pi, 3)
        if np.linalg.svd(augmented(arm, xi, q), compute_uv=False)[-1] < SIGMA_FLOOR:
            continue
        got += 1
        yield q, rng.uniform(-1, 1, 3)


def test_augmented_impedance(setup):
    arm, xi, rng = setup
    k, zeta = np.array([80.0, 60.0, 20.0]), np.array([0.7, 0.5, 1.0])
    ctrl = osmc.AugmentedImpedance(arm, xi, stiffness=k, damping_ratio=zeta)
    for q, qd in states(arm, xi, rng):
        x_d, xi_d = arm.forward_kinematics(q)[:2] + rng.normal(0, 0.05, 2), xi.phi(q) + 0.1
        tau, log = ctrl.torque(q, qd, x_d, xi_d)
        Ja = augmented(arm, xi, q)
        Minv = np.linalg.inv(arm.mass_matrix(q))
        e = np.concatenate([arm.forward_kinematics(q)[:2] - x_d, xi.phi(q) - xi_d])
        D = damping_design(Ja @ Minv @ Ja.T, k, zeta)
        f = -k * e - D @ (Ja @ qd)
        np.testing.assert_allclose(tau, Ja.T @ f + arm.gravity_torques(q), atol=LAW_TOL, rtol=0)
        np.testing.assert_allclose(log["f_a"], f, atol=LAW_TOL, rtol=0)
        np.testing.assert_allclose(log["xi_error"], e[2:], atol=1e-14, rtol=0)
        assert log["sigma_min_ja"] == pytest.approx(np.linalg.svd(Ja, compute_uv=False)[-1], abs=1e-9)
        np.testing.assert_array_equal(ctrl.step(q, qd, x_d, xi_d)[0], tau)
    # Scalar gains broadcast; the default ζ is 0.7.
    a = osmc.AugmentedImpedance(arm, xi, 50.0)
    b = osmc.AugmentedImpedance(arm, xi, [50.0] * 3, [0.7] * 3)
    np.testing.assert_array_equal(a.torque(q, qd, x_d, xi_d)[0], b.torque(q, qd, x_d, xi_d)[0])


def test_independent_damping_design(setup):
    """damping_design="independent" (eq. 4.20–4.24): D = diag(D_x on M_x, D_ξ on M_ξ)."""
    arm, xi, rng = setup
    k, zeta = np.array([80.0, 60.0, 20.0]), np.array([0.7, 0.5, 1.0])
    ctrl = osmc.AugmentedImpedance(arm, xi, stiffness=k, damping_ratio=zeta, damping_design="independent")
    generic = osmc.Controller("augmented_impedance", arm, coords=xi, stiffness=k, damping_ratio=zeta, damping_design="independent")
    for q, qd in states(arm, xi, rng):
        x_d, xi_d = arm.forward_kinematics(q)[:2], xi.phi(q) + 0.1
        tau, _ = ctrl.torque(q, qd, x_d, xi_d)
        Ja = augmented(arm, xi, q)
        lam = Ja @ np.linalg.inv(arm.mass_matrix(q)) @ Ja.T
        D = np.zeros((3, 3))
        D[:2, :2] = damping_design(lam[:2, :2], k[:2], zeta[:2])
        D[2:, 2:] = damping_design(lam[2:, 2:], k[2:], zeta[2:])
        e = np.concatenate([arm.forward_kinematics(q)[:2] - x_d, xi.phi(q) - xi_d])
        f = -k * e - D @ (Ja @ qd)
        np.testing.assert_allclose(tau, Ja.T @ f + arm.gravity_torques(q), atol=LAW_TOL, rtol=0)
        np.testing.assert_array_equal(generic.step(q, qd, np.concatenate([x_d, xi_d]))[0], tau)
    with pytest.raises(osmc.OsmcValueError, match=r"damping_design: unknown damping_design \"block\"; known: augmented, independent"):
        osmc.AugmentedImpedance(arm, xi, 1.0, damping_design="block")
    with pytest.raises(osmc.OsmcValueError, match="does not take damping_design.*augmented_impedance"):
        osmc.Controller("augmented_feedforward", arm, coords=xi, stiffness=1.0, damping_design="independent")


def test_feedforward_tracks_the_desired_acceleration(setup):
    """On the desired trajectory the closed loop has ẍ_a = ẍ_d (thesis §6.3.1)."""
    arm, xi, rng = setup
    ctrl = osmc.FeedforwardController(arm, xi, stiffness=[100.0, 100.0, 30.0], damping_ratio=0.7)
    for q, qd in states(arm, xi, rng):
        Ja = augmented(arm, xi, q)
        xa = np.concatenate([arm.forward_kinematics(q)[:2], xi.phi(q)])
        a_d = rng.normal(0, 1, 3)
        tau, log = ctrl.torque(q, qd, xa, Ja @ qd, a_d)
        qdd = arm.forward_dynamics(q, qd, tau)
        jdot_qd = np.concatenate([arm.jacobian_dot(q, qd, "xy") @ qd, xi.jacobian_dot_times(q, qd)])
        np.testing.assert_allclose(Ja @ qdd + jdot_qd, a_d, atol=1e-8, rtol=0)
        np.testing.assert_allclose(log["f_fb"], 0.0, atol=1e-10)
        np.testing.assert_allclose(tau, Ja.T @ (log["f_ff"] + log["f_fb"]) + arm.gravity_torques(q), atol=LAW_TOL)


def test_prefilter_matches_numpy_rk4():
    w, z, dt = 2 * np.pi, 0.7, 0.01
    pf = osmc.Prefilter([0.0, 1.0])
    target = np.array([1.0, -1.0])

    def f(s):
        x, v = s[:2], s[2:]
        return np.concatenate([v, w * w * (target - x) - 2 * z * w * v])

    s = np.array([0.0, 1.0, 0.0, 0.0])
    for _ in range(50):
        k1 = f(s)
        k2 = f(s + dt / 2 * k1)
        k3 = f(s + dt / 2 * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x, v, a = pf.step(target, dt)
    np.testing.assert_allclose(x, s[:2], atol=1e-13)
    np.testing.assert_allclose(v, s[2:], atol=1e-13)
    np.testing.assert_allclose(a, f(s)[2:], atol=1e-12)
    np.testing.assert_array_equal(pf.position, x)
    with pytest.raises(osmc.OsmcValueError, match=r"target: expected shape \(2,\)"):
        pf.step([1.0], dt)
    with pytest.raises(osmc.OsmcValueError, match="dt must be > 0"):
        pf.step(target, 0.0)


def test_kinematic_controller(setup):
    arm, xi, rng = setup
    k = np.array([5.0, 4.0, 1.0])
    ctrl = osmc.KinematicController(arm, xi, stiffness=k)
    for q, _ in states(arm, xi, rng):
        x_d, xi_d = np.array([0.3, 0.2]), np.array([0.1])
        qd, log = ctrl.velocity(q, x_d, xi_d)
        Ja = augmented(arm, xi, q)
        e = np.concatenate([arm.forward_kinematics(q)[:2] - x_d, xi.phi(q) - xi_d])
        np.testing.assert_allclose(qd, Ja.T @ (-k * e), atol=1e-12, rtol=0)
        np.testing.assert_allclose(ctrl.linearisation(q), -Ja.T @ np.diag(k) @ Ja, atol=1e-12, rtol=0)


def test_task_and_nullspace_impedance(setup):
    arm, _, rng = setup
    k, zeta = np.array([100.0, 50.0]), np.array([0.7, 0.9])
    kq, dq = np.array([3.0, 2.0, 1.0]), np.array([0.5, 0.4, 0.3])
    task = osmc.TaskImpedance(arm, "xy", stiffness=k, damping_ratio=zeta)
    null = osmc.NullspaceImpedance(arm, "xy", k, kq, dq, damping_ratio=zeta)
    for _ in range(SAMPLES):
        q, qd = rng.uniform(-2.5, 2.5, 3), rng.uniform(-1, 1, 3)
        J = arm.jacobian(q, "xy")
        if np.linalg.svd(J, compute_uv=False)[-1] < SIGMA_FLOOR:
            continue
        x_d, x_d_dot, q_d = arm.forward_kinematics(q)[:2] + 0.05, np.array([0.1, -0.2]), q + 0.2
        M = arm.mass_matrix(q)
        Minv = np.linalg.inv(M)
        D = damping_design(J @ Minv @ J.T, k, zeta)
        f = -k * (arm.forward_kinematics(q)[:2] - x_d) - D @ (J @ qd - x_d_dot)
        g = arm.gravity_torques(q)
        tau, log = task.torque(q, qd, x_d, x_d_dot)
        np.testing.assert_allclose(tau, J.T @ f + g, atol=LAW_TOL, rtol=0)
        np.testing.assert_allclose(log["f"], f, atol=LAW_TOL, rtol=0)
        # Baseline (3.33): + P τ₀ with the dynamically consistent projector P = 1 − Jᵀ J̄ᵀ.
        Lam = np.linalg.inv(J @ Minv @ J.T)
        Jbar = Minv @ J.T @ Lam
        P = np.eye(3) - J.T @ Jbar.T
        tau0 = -kq * (q - q_d) - dq * qd
        tau_n, log_n = null.torque(q, qd, x_d, x_d_dot, q_d)
        np.testing.assert_allclose(log_n["tau0"], tau0, atol=1e-12)
        np.testing.assert_allclose(tau_n, J.T @ f + P @ tau0 + g, atol=LAW_TOL, rtol=0)
        # The null-space torque does not accelerate the task: J M⁻¹ P τ₀ = 0.
        np.testing.assert_allclose(J @ Minv @ log_n["tau_null"], 0.0, atol=1e-10)


def test_resolvers(setup):
    arm, xi, rng = setup
    pinv = osmc.PseudoInverseResolver(arm, "xy")
    aug = osmc.AugmentedResolver(arm, xi, xi_gain=0.5)
    for q, _ in states(arm, xi, rng):
        dx, x_t, xi_ref = np.array([0.01, -0.02]), np.array([0.3, 0.4]), np.array([0.2])
        J, Ja = arm.jacobian(q, "xy"), augmented(arm, xi, q)
        dq, log = pinv.delta(q, dx)
        np.testing.assert_allclose(dq, np.linalg.pinv(J) @ dx, atol=1e-11)
        np.testing.assert_allclose(pinv.toward(q, x_t)[0], np.linalg.pinv(J) @ (x_t - arm.forward_kinematics(q)[:2]), atol=1e-11)
        rhs = np.concatenate([dx, 0.5 * (xi_ref - xi.phi(q))])
        np.testing.assert_allclose(aug.delta(q, dx, xi_ref)[0], np.linalg.solve(Ja, rhs), atol=1e-10)
        rhs = np.concatenate([x_t - arm.forward_kinematics(q)[:2], 0.5 * (xi_ref - xi.phi(q))])
        dq, log = aug.toward(q, x_t, xi_ref)
        np.testing.assert_allclose(dq, np.linalg.solve(Ja, rhs), atol=1e-10)
        np.testing.assert_allclose(log["xi"], xi.phi(q), atol=1e-14)


def test_a_python_loop_drives_a_controller(setup):
    """A user's own simulator: explicit Euler on forward_dynamics with the augmented impedance
    converges to the set point (the set point is reachable: it is f_a of a configuration)."""
    arm, xi, rng = setup
    for q_goal, _ in states(arm, xi, rng):
        break
    x_d, xi_d = arm.forward_kinematics(q_goal)[:2], xi.phi(q_goal)
    ctrl = osmc.AugmentedImpedance(arm, xi, stiffness=[200.0, 200.0, 50.0], damping_ratio=1.0)
    q, qd, dt = q_goal + 0.05, np.zeros(3), 1e-3
    for _ in range(3000):
        tau, log = ctrl.torque(q, qd, x_d, xi_d)
        qdd = arm.forward_dynamics(q, qd, tau)
        qd = qd + dt * qdd
        q = q + dt * qd
    assert np.abs(log["x_error"]).max() < 1e-3 and np.abs(log["xi_error"]).max() < 1e-3


def test_controller_errors(setup, tmp_path):
    arm, xi, _ = setup
    with pytest.raises(osmc.OsmcValueError, match=r"stiffness: expected 3 values \(or one number\), got a list of 2"):
        osmc.AugmentedImpedance(arm, xi, [1.0, 2.0])
    with pytest.raises(osmc.OsmcValueError, match=r"stiffness\[1\]"):
        osmc.AugmentedImpedance(arm, xi, [1.0, -2.0, 1.0])
    with pytest.raises(osmc.OsmcValueError, match=r"coordinates: .*for task \"xy\", the controller's task is \"x\""):
        osmc.AugmentedImpedance(arm, xi, 1.0, task="x")
    with pytest.raises(osmc.OsmcValueError, match=r"coordinates: .*(for a 3-joint robot, this robot has 2|made for 3 joints, this chain has 2)"):
        osmc.KinematicController(osmc.PlanarChain([0.5, 0.5]), xi, 1.0)
    ctrl = osmc.AugmentedImpedance(arm, xi, 10.0)
    with pytest.raises(osmc.OsmcValueError, match=r"xi_d: expected shape \(1,\), got \(2,\)"):
        ctrl.torque([0, 0, 0], [0, 0, 0], [0, 0], [0, 0])
    with pytest.raises(osmc.OsmcValueError, match=r"qd\[2\] is not finite"):
        ctrl.torque([0, 0, 0], [0, 0, np.nan], [0, 0], [0])
    # Stretched straight arm: J loses rank, the controller refuses instead of exploding.
    with pytest.raises(osmc.OsmcNumericalError, match="singular"):
        osmc.TaskImpedance(arm, "xy", 10.0, singular_threshold=1e-3).torque([0, 0, 0], [0, 0, 0], [0, 0], [0, 0])


def test_analytic_coordinates_are_exact_where_the_thesis_says():
    """J M⁻¹ Nᵀ = 0 for the closed-form two-link coordinate (eq. 4.14): the augmented
    impedance's disturbing task acceleration vanishes; J Nᵀ = 0 for joint differences and
    the task "phi" (eq. 4.8)."""
    arm = osmc.PlanarChain([0.6, 0.4], masses=[1.0, 0.5])
    xi = osmc.Coordinates.analytic("two_link_inverse_mass_phi", arm, task="phi")
    assert (xi.kind, xi.task, xi.metric, xi.metadata) == ("two_link_inverse_mass_phi", "phi", None, None)
    ctrl = osmc.AugmentedImpedance(arm, xi, stiffness=[50.0, 20.0])
    tau, log = ctrl.torque([0.3, 0.8], [0.1, -0.2], [1.1], [0.2])
    assert tau.shape == (2,) and abs(log["xdd_err"][0]) < 1e-12
    arm3 = osmc.PlanarChain([1 / 3] * 3)
    jd = osmc.Coordinates.analytic("joint_differences", arm3, task="phi")
    q = np.array([0.2, -0.4, 0.9])
    np.testing.assert_allclose(arm3.jacobian(q, "phi") @ jd.jacobian(q).T, 0.0, atol=1e-15)
    qd, log = osmc.KinematicController(arm3, jd, stiffness=[1.0, 2.0, 3.0]).velocity(q, [1.0], [0.0, 0.0])
    assert qd.shape == (3,)
    with pytest.raises(osmc.OsmcValueError, match="unknown analytic coordinate"):
        osmc.Coordinates.analytic("nope", arm3)
    with pytest.raises(osmc.OsmcValueError, match="completes a task of 1"):
        osmc.Coordinates.analytic("joint_differences", arm3, task="xy")
    with pytest.raises(osmc.OsmcValueError, match="give task="):
        osmc.AugmentedImpedance(arm3, osmc.Coordinates.analytic("joint_differences", arm3), 1.0)
    with pytest.raises(osmc.OsmcValueError, match="record no robot"):
        jd.chain()


def test_generic_controller_reaches_the_registry(setup):
    """osmc.Controller builds any registered controller by name and steps it like the
    dedicated classes."""
    arm, xi, rng = setup
    names = osmc.controllers()
    assert {"passive", "kinematic", "augmented_impedance", "augmented_feedforward", "nullspace"} <= set(names)
    for q, qd in states(arm, xi, rng):
        x_d, xi_d = arm.forward_kinematics(q)[:2] + 0.01, xi.phi(q) - 0.02
        ctrl = osmc.Controller("augmented_impedance", arm, xi, stiffness=[80.0, 60.0, 20.0])
        assert (ctrl.name, ctrl.command_kind, ctrl.setpoint_dim) == ("augmented_impedance", "torque", 3)
        tau, log = ctrl.step(q, qd, np.concatenate([x_d, xi_d]))
        want, _ = osmc.AugmentedImpedance(arm, xi, [80.0, 60.0, 20.0]).torque(q, qd, x_d, xi_d)
        np.testing.assert_array_equal(tau, want)
        kin = osmc.Controller("kinematic", arm, xi, stiffness=2.0)
        assert kin.command_kind == "velocity"
        qd_cmd, _ = kin.step(q, np.zeros(3), np.concatenate([x_d, xi_d]))
        np.testing.assert_array_equal(qd_cmd, osmc.KinematicController(arm, xi, 2.0).velocity(q, x_d, xi_d)[0])
        rr = osmc.Controller("resolved_rate_augmented_inverse", arm, xi, correction_gain=1.0)
        np.testing.assert_allclose(
            rr.step(q, qd, np.concatenate([x_d, xi_d]))[0], osmc.AugmentedResolver(arm, xi).toward(q, x_d, xi_d)[0], atol=1e-14
        )
        tau0, _ = osmc.Controller("passive", arm, task="xy").step(q, qd, np.zeros(2))
        np.testing.assert_array_equal(tau0, 0.0)
        break
    # A controller added to the core registry only (no Python code of its own).
    jt = osmc.Controller("jacobian_transpose", arm, task="xy", stiffness=100.0, damping_ratio=1.0)
    q, qd = np.array([0.3, 0.8, -0.5]), np.array([0.1, -0.2, 0.3])
    x_d, x_d_dot = arm.forward_kinematics(q)[:2] + 0.05, np.zeros(2)
    tau, log = jt.step(q, qd, x_d, x_d_dot)
    J = arm.jacobian(q, "xy")
    f = -100.0 * (arm.forward_kinematics(q)[:2] - x_d) - 2 * 1.0 * 10.0 * (J @ qd)
    np.testing.assert_allclose(tau, J.T @ f + arm.gravity_torques(q), atol=1e-12)
    np.testing.assert_allclose(log["f"], f, atol=1e-12)
    with pytest.raises(osmc.OsmcValueError, match="unknown controller"):
        osmc.Controller("nope", arm, xi)
    with pytest.raises(osmc.OsmcValueError, match="needs self-motion coordinates"):
        osmc.Controller("augmented_impedance", arm, task="xy", stiffness=1.0)


def test_diagnostics_are_reachable(setup):
    """The eq. 6.5 decomposition, σ_min and the null-space joint-impedance design of the
    simulator's log, from Python, against NumPy."""
    arm, xi, rng = setup
    q, qd, tau = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    J, M = arm.jacobian(q, "xy"), arm.mass_matrix(q)
    err, curv, cc = osmc.task_accelerations(arm, q, qd, tau, "xy")
    np.testing.assert_allclose(err, J @ np.linalg.solve(M, tau), atol=1e-12)
    np.testing.assert_allclose(curv, arm.jacobian_dot(q, qd, "xy") @ qd, atol=1e-12)
    np.testing.assert_allclose(cc, J @ np.linalg.solve(M, arm.coriolis_matrix(q, qd) @ qd), atol=1e-12)
    err_k, curv_k, _ = osmc.task_accelerations(arm, q, qd, tau, "xy", kinematic=True)
    np.testing.assert_allclose(err_k, J @ tau, atol=1e-12)
    np.testing.assert_array_equal(curv_k, 0.0)
    Ja = augmented(arm, xi, q)
    assert osmc.sigma_min(Ja) == pytest.approx(np.linalg.svd(Ja, compute_uv=False)[-1], abs=1e-9)
    k0, d0 = osmc.nullspace_joint_impedance(arm, q, [3], [4.0], [0.5])
    assert k0[2] == 4.0 and d0[2] == pytest.approx(2 * 0.5 * np.sqrt(4.0 * M[2, 2]))
    np.testing.assert_allclose(k0[:2], 4.0)


PANDA_URDF = __import__("pathlib").Path(__file__).resolve().parents[3] / "models" / "urdf" / "panda.urdf"


def test_registry_controllers_take_a_spatial_chain():
    """osmc.Controller builds registered controllers for a SpatialChain too: the null-space
    baseline on joint-subset coordinates with its joint gains from ratios at q0 holds the pose
    task at rest as τ = g (zero error, zero velocity), and bad combinations are refused."""
    arm = osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    coords = osmc.Coordinates.analytic("joint_subset", arm, joints=[3], task="pose")
    assert (coords.dof, coords.dim) == (7, 1)
    np.testing.assert_array_equal(coords.phi(q0), [q0[2]])
    ctl = osmc.Controller(
        "nullspace", arm, coords=coords, stiffness=[1500.0] * 3 + [150.0] * 3 + [20.0],
        damping_ratio=0.7, joint_gains_at=q0,
    )
    assert ctl.setpoint_dim == 7
    T = arm.frame_pose(q0)
    import pinocchio as pin  # noqa: PLC0415 (the log map of SO(3), independently)

    x0 = np.concatenate([T[:3, 3], pin.log3(T[:3, :3]), [q0[2]]])
    tau, _ = ctl.step(q0, np.zeros(7), x0)
    np.testing.assert_allclose(tau, arm.gravity_torques(q0), atol=LAW_TOL)
    aug = osmc.Controller("augmented_impedance", arm, coords=coords, stiffness=100.0)
    assert aug.setpoint_dim == 7
    with pytest.raises(ValueError, match="joint_gains_at"):
        osmc.Controller(
            "nullspace", arm, coords=coords, stiffness=20.0, joint_gains_at=q0,
            joint_stiffness=1.0, joint_damping=1.0,
        )
    with pytest.raises(ValueError, match="joint_gains_at"):
        osmc.Controller("nullspace", arm, coords=coords, stiffness=20.0, joint_gains_at=q0[:3])
    with pytest.raises(ValueError, match="PlanarChain or a SpatialChain"):
        osmc.Controller("passive", "not a chain")
    with pytest.raises(ValueError, match="planar"):
        osmc.Coordinates.analytic("two_link_inverse_mass_phi", arm)
    with pytest.raises(ValueError, match="PlanarChain or a SpatialChain"):
        osmc.Coordinates.analytic("joint_subset", 3, joints=[1])



def test_dedicated_classes_take_a_spatial_chain():
    """Every dedicated class — AugmentedImpedance, FeedforwardController, TaskImpedance,
    NullspaceImpedance, KinematicController and the two resolvers — builds on a SpatialChain
    and commands what osmc.Controller commands for the same law."""
    arm = osmc.SpatialChain.from_urdf(PANDA_URDF, tip="panda_hand_tcp")
    coords = osmc.Coordinates.analytic("swivel", arm, task="pose")
    rng = np.random.default_rng(3)
    q = np.array([0.1, -0.4, 0.2, -2.1, 0.1, 1.9, 0.7]) + 0.05 * rng.standard_normal(7)
    qd = 0.2 * rng.standard_normal(7)
    T = arm.frame_pose(q)
    x_d = np.concatenate([T[:3, 3] + [0.02, -0.01, 0.0], [0.0, 0.0, 0.0]])
    xi_d = coords.phi(q) + 0.1

    aug = osmc.AugmentedImpedance(arm, coords, stiffness=100.0)
    ref = osmc.Controller("augmented_impedance", arm, coords=coords, stiffness=100.0)
    np.testing.assert_allclose(aug.torque(q, qd, x_d, xi_d)[0], ref.step(q, qd, np.r_[x_d, xi_d])[0], atol=LAW_TOL)

    ff = osmc.FeedforwardController(arm, coords, stiffness=100.0)
    ref = osmc.Controller("augmented_feedforward", arm, coords=coords, stiffness=100.0)
    xa, zero = np.r_[x_d, xi_d], np.zeros(7)
    np.testing.assert_allclose(
        ff.torque(q, qd, xa, zero, zero)[0], ref.step(q, qd, xa, zero, zero)[0], atol=LAW_TOL
    )

    task = osmc.TaskImpedance(arm, "xyz", stiffness=200.0)
    ref = osmc.Controller("task_impedance", arm, task="xyz", stiffness=200.0)
    np.testing.assert_allclose(
        task.torque(q, qd, x_d[:3], np.zeros(3))[0], ref.step(q, qd, x_d[:3], np.zeros(3))[0], atol=LAW_TOL
    )

    ns = osmc.NullspaceImpedance(arm, "pose", stiffness=300.0, joint_stiffness=5.0, joint_damping=1.0)
    q_d = q + 0.1
    ref = osmc.Controller(
        "nullspace", arm, task="pose", stiffness_x=300.0, stiffness_xi=0.0, joint_stiffness=5.0,
        joint_damping=1.0, joints=list(range(1, 8)),
    )
    np.testing.assert_allclose(
        ns.torque(q, qd, x_d, np.zeros(6), q_d)[0], ref.step(q, qd, np.r_[x_d, q_d], np.zeros(13))[0],
        atol=LAW_TOL,
    )

    # The velocity-level ones: the kinematic loop and the resolved-rate loops, whose step is
    # k·toward(q, x_d) (the correction gain k, ẋ_d = 0).
    kin = osmc.KinematicController(arm, coords, stiffness=2.0)
    ref = osmc.Controller("kinematic", arm, coords=coords, stiffness=2.0)
    np.testing.assert_allclose(kin.velocity(q, x_d, xi_d)[0], ref.step(q, qd, np.r_[x_d, xi_d])[0], atol=LAW_TOL)
    lin = kin.linearisation(q)
    assert lin.shape == (7, 7) and np.allclose(lin, lin.T, atol=LAW_TOL)
    k = 10.0
    pinv = osmc.PseudoInverseResolver(arm, "pose")
    ref = osmc.Controller("resolved_rate_pseudoinverse", arm, task="pose", correction_gain=k)
    np.testing.assert_allclose(k * pinv.toward(q, x_d)[0], ref.step(q, qd, x_d)[0], atol=LAW_TOL)
    aug_res = osmc.AugmentedResolver(arm, coords, xi_gain=0.5)
    ref = osmc.Controller("resolved_rate_augmented_inverse", arm, coords=coords, xi_gain=0.5, correction_gain=k)
    np.testing.assert_allclose(
        k * aug_res.toward(q, x_d, xi_d)[0], ref.step(q, qd, np.r_[x_d, xi_d])[0], atol=LAW_TOL
    )
    with pytest.raises(ValueError, match="PlanarChain or a SpatialChain"):
        osmc.TaskImpedance("not a chain", "xyz", stiffness=1.0)


# --- declared parameters -------------------------------------------------------------------


def test_controller_keywords_are_the_declared_parameters():
    """Each keyword of osmc.Controller is a declared parameter; undeclared ones are refused
    naming the controllers that take them; the stub lists exactly the declared names."""
    import ast
    import pathlib

    import osmc

    decl = osmc.controller_parameters()
    names = {d["name"] for d in decl}
    assert {"stiffness", "damping_ratio", "projection", "damping_design"} <= names
    for d in decl:
        assert d["doc"] and d["controllers"], d
    per = {c: {d["name"] for d in osmc.controller_parameters(c)} for c in osmc.controllers()}
    assert per["passive"] == set()
    assert "projection" in per["projected_osmc"] and "projection" not in per["augmented_impedance"]
    # The stub's keyword-only arguments: the declared names and the parts of n-sized ones.
    stub = pathlib.Path(osmc.__file__).with_name("_osmc.pyi").read_text()
    tree = ast.parse(stub)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Controller")
    new = next(f for f in cls.body if isinstance(f, ast.FunctionDef) and f.name == "__new__")
    stub_kw = {a.arg for a in new.args.kwonlyargs}
    parts = {f"{d['name']}{s}" for d in decl if d["shape"].startswith("number or n = m + r") for s in ("_x", "_xi")}
    assert stub_kw == names | parts, (stub_kw ^ (names | parts))


def test_controller_refuses_an_undeclared_keyword():
    import numpy as np
    import pytest

    import osmc

    arm = osmc.PlanarChain([1 / 3, 1 / 3, 1 / 3])
    xi = osmc.Coordinates.analytic("joint_subset", arm, joints=[2, 3])
    with pytest.raises(osmc.OsmcValueError, match=r"projection.*projected_osmc"):
        osmc.Controller("augmented_impedance", arm, xi, task="x", stiffness=10.0, projection="on")
    with pytest.raises(osmc.OsmcValueError, match=r"correction_gain"):
        osmc.Controller("kinematic", arm, xi, task="x", stiffness=1.0, correction_gain=3.0)
    with pytest.raises(osmc.OsmcValueError, match=r"stiffness\[1\].*>= 0"):
        osmc.Controller("augmented_impedance", arm, xi, task="x", stiffness=[1.0, -1.0, 1.0])
    with pytest.raises(osmc.OsmcValueError, match=r"joints\[0\]"):
        osmc.Controller("nullspace", arm, xi, task="x", stiffness=1.0, joints=[-1], joint_gains_at=[0.3, 0.6, 0.4])
    # Parts and a None value ("not given").
    a = osmc.Controller("augmented_impedance", arm, xi, task="x", stiffness_x=50.0, stiffness_xi=[5.0, 5.0], damping_ratio=None)
    b = osmc.Controller("augmented_impedance", arm, xi, task="x", stiffness=[50.0, 5.0, 5.0])
    q, qd = np.array([0.3, 0.8, -0.5]), np.array([0.1, -0.2, 0.3])
    pos = np.array([0.5, 0.7, -0.4])
    np.testing.assert_array_equal(a.step(q, qd, pos)[0], b.step(q, qd, pos)[0])
