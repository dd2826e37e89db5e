//! The spatial chain checked twice: every derivative against central finite differences,
//! every dynamics quantity by a second route (RNEA = M q̈ + C q̇ + g, Ṁ = C + Cᵀ,
//! g = ∂V/∂q, M from the kinetic energy, energy conservation of the passive chain), on
//! seeded random chains with revolute and prismatic joints. Pinocchio's figures are the
//! third route (crates/osmc-py/tests/test_spatial_pinocchio.py).

use crate::common::{FD_STEP, rng};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3};
use osmc_core::spatial::{
    BodyInertia, JointKind, SpatialChain, SpatialJoint, SpatialWorkspace, dynamics as sd,
    kinematics as sk, urdf::EXAMPLE_URDF, urdf::parse_spatial_urdf,
};
use osmc_core::{RobotModel, Task, batch, sampling};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Central differences with h = 1e-5 on O(1) quantities: truncation ~1e-10, rounding ~1e-11.
const FD_TOL: f64 = 1e-7;
/// Identities between two exact routes hold to rounding.
const ROUTE_TOL: f64 = 1e-10;
/// RK4 at 0.1 ms for 1 s: relative energy drift.
const ENERGY_DRIFT_TOL: f64 = 1e-7;
/// The CRBA against the body-Jacobian M, relative to the largest entry: two exact routes
/// with different roundings (entries O(1) kg·m², ~50 operations each).
const CRBA_TOL: f64 = 1e-12;
/// The frame pose against the product of the joints' isometries (rounding only).
const POSE_TOL: f64 = 1e-13;

fn random_spatial_chain(r: &mut ChaCha8Rng, n: usize) -> SpatialChain {
    let unit = |r: &mut ChaCha8Rng| {
        Vector3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        )
        .normalize()
    };
    let joints = (0..n)
        .map(|i| {
            let a = DMatrix::from_fn(3, 3, |_, _| r.random_range(-0.3..0.3));
            let inertia = &a * a.transpose() + DMatrix::identity(3, 3) * 0.01;
            SpatialJoint {
                name: format!("j{i}"),
                kind: if r.random_range(0.0..1.0) < 0.2 {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                origin: Isometry3::new(
                    Vector3::new(
                        r.random_range(-0.3..0.3),
                        r.random_range(-0.3..0.3),
                        r.random_range(-0.3..0.3),
                    ),
                    unit(r) * r.random_range(0.0..3.0),
                ),
                axis: unit(r),
                body: BodyInertia {
                    mass: r.random_range(0.2..3.0),
                    com: Vector3::new(
                        r.random_range(-0.2..0.2),
                        r.random_range(-0.2..0.2),
                        r.random_range(-0.2..0.2),
                    ),
                    inertia: Matrix3::from_iterator(inertia.iter().copied()),
                },
                limits: None,
            }
        })
        .collect();
    let tip = Isometry3::new(Vector3::new(0.1, -0.05, 0.2), Vector3::new(0.3, 0.1, -0.2));
    SpatialChain::new(joints, tip, "tip", Vector3::new(0.0, 0.0, -9.81)).expect("valid")
}

/// The same chain with every axis replaced by a random ±x, ±y or ±z (the kinematics take a
/// shortcut for coordinate axes, as on the shipped arms).
fn with_coordinate_axes(r: &mut ChaCha8Rng, chain: &SpatialChain) -> SpatialChain {
    let joints = chain
        .joints()
        .iter()
        .map(|j| {
            let mut axis = Vector3::zeros();
            axis[r.random_range(0..3)] = if r.random_range(0.0..1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
            SpatialJoint { axis, ..j.clone() }
        })
        .collect();
    SpatialChain::new(joints, *chain.tip_offset(), "tip", chain.gravity()).expect("valid")
}

/// The shipped 7-DoF arms: (file, tip).
const SHIPPED_ARMS: [(&str, &str); 2] =
    [("panda.urdf", "panda_hand_tcp"), ("xarm7.urdf", "link_eef")];

fn shipped_arms() -> Vec<SpatialChain> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    SHIPPED_ARMS
        .iter()
        .map(|(file, tip)| {
            osmc_core::spatial::urdf::load_spatial_urdf(&root.join(file), Some(tip)).expect(file)
        })
        .collect()
}

/// 20 random chains with arbitrary axes, the example URDF, then 6 random chains with
/// coordinate axes and the two shipped arms.
fn chains() -> Vec<SpatialChain> {
    let mut r = rng(11);
    let mut out: Vec<SpatialChain> = (0..20)
        .map(|k| random_spatial_chain(&mut r, 1 + k % 8))
        .collect();
    out.push(parse_spatial_urdf(EXAMPLE_URDF, None).expect("example"));
    let mut r = rng(12);
    for k in 0..6 {
        let chain = random_spatial_chain(&mut r, 2 + k);
        out.push(with_coordinate_axes(&mut r, &chain));
    }
    out.extend(shipped_arms());
    out
}

fn state(r: &mut ChaCha8Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let v = |r: &mut ChaCha8Rng, s: f64| (0..n).map(|_| r.random_range(-s..s)).collect();
    (v(r, 1.5), v(r, 1.0), v(r, 2.0))
}

fn plus(q: &[f64], d: &[f64], h: f64) -> Vec<f64> {
    q.iter().zip(d).map(|(a, b)| a + h * b).collect()
}

fn assert_close(got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64, what: &str) {
    let scale = want.amax().max(1.0);
    let err = (got - want).amax();
    assert!(
        err <= tol * scale,
        "{what}: error {err:.3e} (scale {scale:.3e})\n{got}\n{want}"
    );
}

#[test]
fn jacobian_and_its_derivative_match_finite_differences() {
    let mut r = rng(3);
    for chain in chains() {
        let n = chain.dof();
        let mut ws = SpatialWorkspace::new(&chain);
        let (q, qd, _) = state(&mut r, n);
        let j = sk::jacobian(&chain, &mut ws, &q).expect("J").clone();
        let mut fd = DMatrix::zeros(6, n);
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            let tp = sk::frame_pose(&chain, &mut ws, &plus(&q, &e, FD_STEP)).expect("pose");
            let tm = sk::frame_pose(&chain, &mut ws, &plus(&q, &e, -FD_STEP)).expect("pose");
            let dp = (tp.fixed_view::<3, 1>(0, 3) - tm.fixed_view::<3, 1>(0, 3)) / (2.0 * FD_STEP);
            // Angular velocity: the skew part of R₊ R₋ᵀ = exp(2h [ω]×) + O(h³), divided by 2h
            // (sin θ ≈ θ to 1e-10 here; an acos-based log loses 1e-6 at θ = 2e-5).
            let d = tp.fixed_view::<3, 3>(0, 0) * tm.fixed_view::<3, 3>(0, 0).transpose();
            let w = Vector3::new(
                d[(2, 1)] - d[(1, 2)],
                d[(0, 2)] - d[(2, 0)],
                d[(1, 0)] - d[(0, 1)],
            ) / (4.0 * FD_STEP);
            for k in 0..3 {
                fd[(k, c)] = dp[k];
                fd[(3 + k, c)] = w[k];
            }
        }
        assert_close(&j, &fd, FD_TOL, "J vs finite differences");
        let jd = sk::jacobian_dot(&chain, &mut ws, &q, &qd)
            .expect("J̇")
            .clone();
        let jp = sk::jacobian(&chain, &mut ws, &plus(&q, &qd, FD_STEP))
            .expect("J")
            .clone();
        let jm = sk::jacobian(&chain, &mut ws, &plus(&q, &qd, -FD_STEP))
            .expect("J")
            .clone();
        assert_close(
            &jd,
            &((jp - jm) / (2.0 * FD_STEP)),
            FD_TOL,
            "J̇ vs finite differences",
        );
        let jdqd = sk::jacobian_dot_times_qdot(&chain, &mut ws, &q, &qd).expect("J̇q̇");
        let want = &jd * DVector::from_column_slice(&qd);
        for k in 0..6 {
            assert!((jdqd[k] - want[k]).abs() <= ROUTE_TOL * want.amax().max(1.0));
        }
    }
}

/// Tᵢ = Tᵢ₋₁ · originᵢ · motionᵢ(qᵢ) by nalgebra's isometries, the tip last.
fn frame_by_isometries(chain: &SpatialChain, q: &[f64]) -> nalgebra::Matrix4<f64> {
    let mut t = Isometry3::identity();
    for (j, &qi) in chain.joints().iter().zip(q) {
        let motion = match j.kind {
            JointKind::Revolute => Isometry3::from_parts(
                nalgebra::Translation3::identity(),
                nalgebra::UnitQuaternion::from_axis_angle(
                    &nalgebra::Unit::new_unchecked(j.axis),
                    qi,
                ),
            ),
            JointKind::Prismatic => {
                Isometry3::translation(j.axis.x * qi, j.axis.y * qi, j.axis.z * qi)
            }
        };
        t = t * j.origin * motion;
    }
    (t * chain.tip_offset()).to_homogeneous()
}

/// The frame pose is the product of the joints' isometries, for arbitrary and for
/// coordinate axes (where the kinematics rotate two columns instead of a Rodrigues product).
#[test]
fn the_frame_pose_is_the_product_of_the_joint_motions() {
    let mut r = rng(4);
    for chain in chains() {
        let n = chain.dof();
        let mut ws = SpatialWorkspace::new(&chain);
        for _ in 0..4 {
            let (q, _, _) = state(&mut r, n);
            let got = sk::frame_pose(&chain, &mut ws, &q).expect("pose");
            let want = frame_by_isometries(&chain, &q);
            let err = (got - want).amax();
            assert!(
                err <= POSE_TOL * want.amax(),
                "n = {n}: {err:.3e}\n{got}\n{want}"
            );
        }
    }
}

/// The composite-rigid-body M equals the body-Jacobian M (O(n³), the second route) on the
/// shipped arms and on random chains with arbitrary and coordinate axes and prismatic
/// joints.
#[test]
fn crba_equals_the_body_jacobian_mass_matrix() {
    let mut r = rng(13);
    let mut checked = 0;
    for chain in chains() {
        let n = chain.dof();
        let mut ws = SpatialWorkspace::new(&chain);
        for _ in 0..5 {
            let (q, _, _) = state(&mut r, n);
            let crba = sd::mass_matrix(&chain, &mut ws, &q).expect("M").clone();
            let bodies = sd::mass_matrix_body_jacobians(&chain, &mut ws, &q)
                .expect("M")
                .clone();
            assert_eq!(crba, crba.transpose(), "CRBA M exactly symmetric");
            let err = (&crba - &bodies).amax();
            assert!(
                err <= CRBA_TOL * bodies.amax(),
                "n = {n}: CRBA vs body Jacobians {err:.3e} (scale {:.3e})\n{crba}\n{bodies}",
                bodies.amax()
            );
        }
        checked += 1;
    }
    assert!(checked >= 20 + 2, "{checked} chains");
    // The RobotModel stage and forward dynamics use the same M.
    for arm in shipped_arms() {
        let mut ws = arm.workspace();
        let q = [0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5];
        arm.stage_positions(&mut ws, &q);
        arm.stage_mass(&mut ws);
        let staged = ws.mass.clone();
        let bodies = sd::mass_matrix_body_jacobians(&arm, &mut ws, &q)
            .expect("M")
            .clone();
        assert!((&staged - &bodies).amax() <= CRBA_TOL * bodies.amax());
    }
}

#[test]
fn newton_euler_agrees_with_mass_coriolis_and_gravity() {
    let mut r = rng(5);
    for chain in chains() {
        let n = chain.dof();
        let mut ws = SpatialWorkspace::new(&chain);
        let (q, qd, qdd) = state(&mut r, n);
        let m = sd::mass_matrix(&chain, &mut ws, &q).expect("M").clone();
        assert_close(&m, &m.transpose(), ROUTE_TOL, "M symmetric");
        assert!(m.clone().cholesky().is_some(), "M positive definite");
        let c = sd::coriolis_matrix(&chain, &mut ws, &q, &qd)
            .expect("C")
            .clone();
        let g = sd::gravity_torques(&chain, &mut ws, &q).expect("g").clone();
        let tau = sd::rnea(&chain, &mut ws, &q, &qd, &qdd)
            .expect("rnea")
            .clone();
        let want =
            &m * DVector::from_column_slice(&qdd) + &c * DVector::from_column_slice(&qd) + &g;
        let tau_m = DMatrix::from_column_slice(n, 1, tau.as_slice());
        let want_m = DMatrix::from_column_slice(n, 1, want.as_slice());
        assert_close(&tau_m, &want_m, ROUTE_TOL, "RNEA vs M q̈ + C q̇ + g");
        // Forward dynamics inverts RNEA.
        let acc = sd::forward_dynamics(&chain, &mut ws, &q, &qd, tau.as_slice())
            .expect("fd")
            .clone();
        let acc_m = DMatrix::from_column_slice(n, 1, acc.as_slice());
        assert_close(
            &acc_m,
            &DMatrix::from_column_slice(n, 1, &qdd),
            1e-8,
            "ABA∘RNEA = id",
        );
        // Ṁ = C + Cᵀ along q̇.
        let mp = sd::mass_matrix(&chain, &mut ws, &plus(&q, &qd, FD_STEP))
            .expect("M")
            .clone();
        let mm = sd::mass_matrix(&chain, &mut ws, &plus(&q, &qd, -FD_STEP))
            .expect("M")
            .clone();
        assert_close(
            &(&c + c.transpose()),
            &((mp - mm) / (2.0 * FD_STEP)),
            FD_TOL,
            "Ṁ = C + Cᵀ",
        );
        // C is the Christoffel matrix, Cᵢⱼ = Σₖ ½(∂ₖMᵢⱼ + ∂ⱼMᵢₖ − ∂ᵢMⱼₖ) q̇ₖ.
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let p = sd::mass_matrix(&chain, &mut ws, &plus(&q, &e, FD_STEP))
                    .expect("M")
                    .clone();
                let m = sd::mass_matrix(&chain, &mut ws, &plus(&q, &e, -FD_STEP))
                    .expect("M")
                    .clone();
                (p - m) / (2.0 * FD_STEP)
            })
            .collect();
        let christoffel = DMatrix::from_fn(n, n, |i, j| {
            (0..n)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        });
        assert_close(&c, &christoffel, FD_TOL, "C from the Christoffel symbols");
        // g = ∂V/∂q, and ½ q̇ᵀ M q̇ is the bodies' kinetic energy.
        let mut dv = DMatrix::zeros(n, 1);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let vp = sd::potential_energy(&chain, &mut ws, &plus(&q, &e, FD_STEP)).expect("V");
            let vm = sd::potential_energy(&chain, &mut ws, &plus(&q, &e, -FD_STEP)).expect("V");
            dv[(k, 0)] = (vp - vm) / (2.0 * FD_STEP);
        }
        assert_close(
            &DMatrix::from_column_slice(n, 1, g.as_slice()),
            &dv,
            FD_TOL,
            "g = ∂V/∂q",
        );
        let t = sd::kinetic_energy(&chain, &mut ws, &q, &qd).expect("T");
        let qv = DVector::from_column_slice(&qd);
        let tm = 0.5 * qv.dot(&(&m * &qv));
        assert!(
            (t - tm).abs() <= ROUTE_TOL * tm.max(1.0),
            "T {t} vs ½q̇ᵀMq̇ {tm}"
        );
    }
}

#[test]
fn the_passive_chain_conserves_energy() {
    let mut r = rng(9);
    for chain in chains().into_iter().take(6) {
        let n = chain.dof();
        let mut ws = SpatialWorkspace::new(&chain);
        let (mut q, mut qd, _) = state(&mut r, n);
        let zero = vec![0.0; n];
        let energy = |ws: &mut SpatialWorkspace, q: &[f64], qd: &[f64]| {
            sd::kinetic_energy(&chain, ws, q, qd).expect("T")
                + sd::potential_energy(&chain, ws, q).expect("V")
        };
        let e0 = energy(&mut ws, &q, &qd);
        let dt = 1e-4;
        let mut f = |q: &[f64], qd: &[f64]| -> Vec<f64> {
            sd::forward_dynamics(&chain, &mut ws, q, qd, &zero)
                .expect("fd")
                .as_slice()
                .to_vec()
        };
        for _ in 0..10_000 {
            let k1 = (qd.clone(), f(&q, &qd));
            let q2 = plus(&q, &k1.0, dt / 2.0);
            let qd2 = plus(&qd, &k1.1, dt / 2.0);
            let k2 = (qd2.clone(), f(&q2, &qd2));
            let q3 = plus(&q, &k2.0, dt / 2.0);
            let qd3 = plus(&qd, &k2.1, dt / 2.0);
            let k3 = (qd3.clone(), f(&q3, &qd3));
            let q4 = plus(&q, &k3.0, dt);
            let qd4 = plus(&qd, &k3.1, dt);
            let k4 = (qd4.clone(), f(&q4, &qd4));
            for i in 0..n {
                q[i] += dt / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]);
                qd[i] += dt / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i]);
            }
        }
        let e1 = energy(&mut SpatialWorkspace::new(&chain), &q, &qd);
        assert!(
            (e1 - e0).abs() <= ENERGY_DRIFT_TOL * e0.abs().max(1.0),
            "energy {e0} → {e1} (n = {n})"
        );
    }
}

#[test]
fn the_robot_model_seam_serves_spatial_chains() {
    let chain = parse_spatial_urdf(EXAMPLE_URDF, None).expect("example");
    let task = Task::parse("xyz").expect("task");
    let rows = chain.task_rows(&task).expect("rows");
    assert_eq!(rows.rows(), &[0, 1, 2]);
    assert!(
        chain
            .task_rows(&Task::parse("xyphi").expect("task"))
            .is_err()
    );
    // The sampler and the batch calls are generic.
    let mut opts = sampling::SamplingOptions::new(50);
    opts.threshold = 0.05;
    let qs = sampling::sample_configurations(&chain, &task, &opts).expect("samples");
    assert_eq!(qs.len(), 50 * 3);
    let mut minv = vec![0.0; 50 * 9];
    batch::inverse_mass_matrices(&chain, &qs, &mut minv).expect("batch");
    let mut ws = SpatialWorkspace::new(&chain);
    let m = sd::mass_matrix(&chain, &mut ws, &qs[..3])
        .expect("M")
        .clone();
    let prod = &m * DMatrix::from_row_slice(3, 3, &minv[..9]);
    assert_close(&prod, &DMatrix::identity(3, 3), 1e-10, "M · M⁻¹");
    // Bad input is refused with the culprit named.
    let e = sk::jacobian(&chain, &mut ws, &[0.0, f64::NAN, 0.0]).expect_err("NaN");
    assert!(e.to_string().contains("q"), "{e}");
    let e = sd::mass_matrix(&chain, &mut ws, &[0.0; 2]).expect_err("length");
    assert!(e.to_string().contains('3'), "{e}");
    let other = random_spatial_chain(&mut rng(1), 5);
    assert!(
        sd::mass_matrix(&other, &mut ws, &[0.0; 5]).is_err(),
        "foreign workspace"
    );
}

/// The shipped 7-DoF arms load with their joints, limits and tips.
#[test]
fn the_shipped_seven_dof_arms_load() {
    use osmc_core::spatial::urdf::load_spatial_urdf;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    for (file, tip, first, mass) in [
        ("panda.urdf", "panda_hand_tcp", "panda_joint1", 15.0),
        ("xarm7.urdf", "link_eef", "joint1", 9.0),
    ] {
        let arm = load_spatial_urdf(&root.join(file), Some(tip)).expect(file);
        assert_eq!(arm.dof(), 7, "{file}");
        assert_eq!(arm.joint_names()[0], first, "{file}");
        assert!(
            arm.limits().iter().all(Option::is_some),
            "{file}: every joint has limits"
        );
        let total: f64 = arm.joints().iter().map(|j| j.body.mass).sum();
        assert!(total > mass, "{file}: moving mass {total}");
        let mut ws = SpatialWorkspace::new(&arm);
        let m = sd::mass_matrix(&arm, &mut ws, &[0.1; 7])
            .expect("M")
            .clone();
        assert!(m.cholesky().is_some(), "{file}: M positive definite");
    }
    // The Panda's hand branches into two fingers: without a tip the chain is ambiguous.
    let e = load_spatial_urdf(&root.join("panda.urdf"), None).expect_err("ambiguous tip");
    assert!(
        e.to_string().contains("leaf") && e.to_string().contains("panda_hand_tcp"),
        "{e}"
    );
    let xarm = load_spatial_urdf(&root.join("xarm7.urdf"), None).expect("one leaf");
    assert_eq!(xarm.tip_name(), "link_eef");
}

/// The pose task's error lives on SO(3): e = x ⊖ x_d has ė = J q̇ at x = x_d (the rows of the
/// frame Jacobian), pose IK on the Panda converges through it, and a partial orientation
/// task is refused.
#[test]
fn pose_tasks_use_the_rotation_error() {
    let mut r = rng(21);
    let chain = random_spatial_chain(&mut r, 7);
    let pose = Task::parse("pose").expect("task");
    let rows = chain.task_rows(&pose).expect("rows");
    let mut ws = SpatialWorkspace::new(&chain);
    for _ in 0..5 {
        let (q, qd, _) = state(&mut r, 7);
        let mut x0 = [0.0; 6];
        chain.tip_pose(&mut ws, &q, &mut x0).expect("pose");
        let at = |ws: &mut SpatialWorkspace, h: f64| {
            let mut x = [0.0; 6];
            chain.tip_pose(ws, &plus(&q, &qd, h), &mut x).expect("pose");
            let mut e = [0.0; 6];
            chain.task_error(&rows, &x, &x0, &mut e);
            DMatrix::from_column_slice(6, 1, &e)
        };
        let rate = (at(&mut ws, FD_STEP) - at(&mut ws, -FD_STEP)) / (2.0 * FD_STEP);
        let j = sk::jacobian(&chain, &mut ws, &q).expect("J").clone();
        let want = &j * DMatrix::from_column_slice(7, 1, &qd);
        assert_close(&rate, &want, FD_TOL, "d/dt (x ⊖ x_d) = J q̇");
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    let panda = osmc_core::spatial::urdf::load_spatial_urdf(
        &root.join("panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    let target_q = [0.4, -0.3, 0.2, -2.0, 0.3, 1.8, 0.6];
    let mut target = [0.0; 6];
    let mut pws = SpatialWorkspace::new(&panda);
    panda
        .tip_pose(&mut pws, &target_q, &mut target)
        .expect("pose");
    let start: Vec<f64> = target_q.iter().map(|v| v + 0.25).collect();
    let q = osmc_core::control::solve_task_ik(&panda, &pose, &start, &target, &Default::default())
        .expect("pose IK converges");
    let want = sk::frame_pose(&panda, &mut pws, &target_q).expect("pose");
    let got = sk::frame_pose(&panda, &mut pws, &q).expect("pose");
    assert!((got - want).amax() < 1e-8, "{got}\n{want}");
    let e = panda
        .task_rows(&Task::parse("xyzrx").expect("task"))
        .expect_err("partial");
    assert!(e.to_string().contains("orientation"), "{e}");
}

/// A pose offset composes on SO(3) and inverts the task error: x₀ ⊕ δ ⊖ x₀ = δ (so a
/// scenario's `dx` is the error the controller sees right after the jump), the position
/// rows add, and a pure position task is plain addition.
#[test]
fn pose_offsets_invert_the_task_error() {
    let mut r = rng(22);
    let chain = random_spatial_chain(&mut r, 7);
    let pose = Task::parse("pose").expect("task");
    let rows = chain.task_rows(&pose).expect("rows");
    let mut ws = SpatialWorkspace::new(&chain);
    for _ in 0..8 {
        let (q, _, _) = state(&mut r, 7);
        let mut x0 = [0.0; 6];
        chain.tip_pose(&mut ws, &q, &mut x0).expect("pose");
        let delta: Vec<f64> = (0..6).map(|_| r.random_range(-0.6..0.6)).collect();
        let mut xd = [0.0; 6];
        chain.task_offset(&rows, &x0, &delta, &mut xd);
        let mut e = [0.0; 6];
        chain.task_error(&rows, &xd, &x0, &mut e);
        for k in 0..6 {
            assert!(
                (e[k] - delta[k]).abs() < ROUTE_TOL,
                "row {k}: {e:?} vs {delta:?}"
            );
        }
        // The rotation is exp(δ) R₀ in the world frame.
        let rot = |v: &[f64]| nalgebra::Rotation3::new(Vector3::new(v[0], v[1], v[2]));
        let want = rot(&delta[3..]) * rot(&x0[3..]);
        assert!((rot(&xd[3..]).matrix() - want.matrix()).amax() < ROUTE_TOL);
    }
    let xyz = chain
        .task_rows(&Task::parse("xz").expect("task"))
        .expect("rows");
    let mut out = [0.0; 2];
    chain.task_offset(&xyz, &[1.0, 2.0], &[0.5, -0.25], &mut out);
    assert_eq!(out, [1.5, 1.75]);
}
