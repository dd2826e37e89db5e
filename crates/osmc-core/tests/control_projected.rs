//! Projected OSMC and the swivel-angle coordinates: the swivel Jacobian and Ṅq̇ against
//! finite differences; the projected ξ torque causes no task acceleration (J M⁻¹ τ_ξ = 0);
//! the closed loop comes to rest at ξ = ξ_d exactly, with coordinates that are not
//! orthogonal at all; with the velocity compensation the task does not move while ξ does.

use crate::counting_alloc;

use crate::common::{FD_STEP, rng};
use nalgebra::DMatrix;
use osmc_core::control::{self, Controller, ControllerSpec, Projection, Setpoint, State};
use osmc_core::coords::{Coordinates, SelfMotionCoordinates};
use osmc_core::robot::RobotModel;
use osmc_core::spatial::{SpatialChain, SwivelAngle};
use osmc_core::{PlanarChain, Task};
use rand::RngExt;

/// The swivel Jacobian against central differences of ψ (relative, O(h²) ≈ 1e-10).
const SWIVEL_FD_TOL: f64 = 1e-7;
/// The criterion: J M⁻¹ τ_ξ = 0 to 1e-10 (measured ≈ 1e-14).
const PROJECTION_TOL: f64 = 1e-10;
/// The rest point ξ = ξ_d after the transient (RK4 at 1 ms, rounding-level residual).
const EQUILIBRIUM_TOL: f64 = 1e-8;

fn arms() -> Vec<SpatialChain> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    [("panda.urdf", "panda_hand_tcp"), ("xarm7.urdf", "link_eef")]
        .iter()
        .map(|(f, t)| {
            osmc_core::spatial::urdf::load_spatial_urdf(&root.join(f), Some(t)).expect("urdf")
        })
        .collect()
}

fn random_q(arm: &SpatialChain, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|l| {
            let (lo, hi) = l.unwrap_or((-2.0, 2.0));
            let mid = 0.5 * (lo + hi);
            mid + 0.35 * (hi - lo) * r.random_range(-1.0..1.0)
        })
        .collect()
}

#[test]
fn swivel_jacobian_and_rate_match_finite_differences() {
    let mut r = rng(23);
    for arm in arms() {
        let sw = SwivelAngle::seven_dof(&arm).expect("swivel");
        let mut ws = SelfMotionCoordinates::<f64>::workspace(&sw);
        let n = arm.dof();
        let mut checked = 0;
        for _ in 0..20 {
            let q = random_q(&arm, &mut r);
            let (mut phi, mut jac) = ([0.0], DMatrix::zeros(1, n));
            if sw
                .value_and_jacobian(&mut ws, &q, &mut phi, &mut jac)
                .is_err()
            {
                continue; // a stretched elbow: the chart's edge
            }
            let mut vws = SelfMotionCoordinates::<f64>::workspace(&sw);
            let mut value = |q: &[f64]| {
                let mut p = [0.0];
                sw.value(&mut vws, q, &mut p).expect("value");
                p[0]
            };
            for k in 0..n {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += FD_STEP;
                b[k] -= FD_STEP;
                let mut d = value(&a) - value(&b);
                // ψ wraps at ±π.
                d = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                let fd = d / (2.0 * FD_STEP);
                assert!(
                    (fd - jac[(0, k)]).abs() < SWIVEL_FD_TOL * jac.amax().max(1.0),
                    "{}: dpsi/dq{k} = {} vs fd {fd}",
                    arm.tip_name(),
                    jac[(0, k)]
                );
            }
            // Ṅq̇ against the second difference of ψ along q̇.
            let qd: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
            let mut out = [0.0];
            sw.jacobian_dot_times(&mut ws, &q, &qd, &mut out)
                .expect("rate");
            let h = 1e-4;
            let at = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, v)| a + s * v).collect() };
            let second = (value(&at(h)) - 2.0 * phi[0] + value(&at(-h))) / (h * h);
            assert!(
                (second - out[0]).abs() < 1e-5 * out[0].abs().max(1.0),
                "Ndot qd {} vs {second}",
                out[0]
            );
            checked += 1;
        }
        assert!(
            checked >= 15,
            "{} of 20 configurations inside the chart",
            checked
        );
    }
}

/// K (task part, then ξ), ζ = 0.7, the projection and the velocity compensation, and the
/// joint-impedance design point `q0`, cut to what `name` declares.
fn spec(
    name: &str,
    task: Task,
    k: &[f64],
    projection: Projection,
    compensate: bool,
    q0: &[f64],
) -> ControllerSpec {
    let m = task.dim();
    ControllerSpec::new(task)
        .with("stiffness_x", &k[..m])
        .with("stiffness_xi", &k[m..])
        .with("damping_ratio", 0.7)
        .with("projection", projection.name())
        .with("compensate_velocity", compensate)
        .with("joint_gains_at", q0)
        .for_controller(control::registration(name).expect("registered"))
}

#[test]
fn projected_self_motion_torque_causes_no_task_acceleration() {
    let mut r = rng(5);
    let pose = Task::parse("pose").expect("task");
    for arm in arms() {
        let n = arm.dof();
        let mut ws = arm.workspace();
        // Coordinates that are far from orthogonal (ξ = q₃) and the swivel angle.
        let coords = [
            Coordinates::from(osmc_core::coords::JointSubset::new(n, &[2]).expect("subset")),
            Coordinates::from(SwivelAngle::seven_dof(&arm).expect("swivel")),
        ];
        for c in &coords {
            let k = [800.0, 800.0, 800.0, 80.0, 80.0, 80.0, 15.0];
            let mut ctl = control::build(
                "projected_osmc",
                &arm,
                Some(c),
                &spec("projected_osmc", pose, &k, Projection::Auto, true, &[]),
            )
            .expect("build");
            for _ in 0..10 {
                let q = random_q(&arm, &mut r);
                let qd: Vec<f64> = (0..n).map(|_| r.random_range(-0.5..0.5)).collect();
                let pos: Vec<f64> = (0..n).map(|_| r.random_range(-0.3..0.3)).collect();
                let z = vec![0.0; n];
                if ctl
                    .step(
                        State { q: &q, qd: &qd },
                        Setpoint {
                            pos: &pos,
                            vel: &z,
                            acc: &z,
                        },
                    )
                    .is_err()
                {
                    continue;
                }
                let tau_xi = ctl.output().self_motion_command.expect("tau_xi").to_vec();
                let jac = DMatrix::from_fn(6, n, |i, j| {
                    arm.pose_jacobian(&mut ws, &q).expect("J")[(i, j)]
                });
                let mass = arm.mass_matrix(&mut ws, &q).expect("M").clone();
                let minv_tau = mass
                    .clone()
                    .cholesky()
                    .expect("spd")
                    .solve(&nalgebra::DVector::from_vec(tau_xi.clone()));
                let acc = &jac * minv_tau;
                let scale = tau_xi.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1.0);
                assert!(
                    acc.amax() < PROJECTION_TOL * scale,
                    "{} on {}: |J M^-1 tau_xi| = {:.2e} (|tau_xi| {scale:.2e})",
                    c.kind(),
                    arm.tip_name(),
                    acc.amax()
                );
                let xdd_err = ctl.output().accelerations.expect("terms").xdd_err;
                assert!(xdd_err.iter().all(|v| v.abs() < PROJECTION_TOL * scale));
            }
        }
    }
}

/// RK4 of the closed loop M q̈ + C q̇ + g = τ(q, q̇) for `steps` steps of `h`.
fn simulate<R: RobotModel>(
    arm: &R,
    ctl: &mut dyn Controller,
    q: &mut [f64],
    qd: &mut [f64],
    pos: &[f64],
    (h, steps): (f64, usize),
) {
    let n = arm.dof();
    let mut ws = arm.workspace();
    let z = vec![0.0; pos.len()];
    let mut deriv = |q: &[f64], qd: &[f64]| -> Vec<f64> {
        ctl.step(
            State { q, qd },
            Setpoint {
                pos,
                vel: &z,
                acc: &z,
            },
        )
        .expect("step");
        let tau = ctl.output().command.to_vec();
        let m = arm.mass_matrix(&mut ws, q).expect("M").clone();
        let c = arm.coriolis_matrix(&mut ws, q, qd).expect("C").clone();
        let g = arm.gravity_torques(&mut ws, q).expect("g").clone();
        let rhs =
            nalgebra::DVector::from_vec(tau) - c * nalgebra::DVector::from_column_slice(qd) - g;
        m.cholesky().expect("spd").solve(&rhs).as_slice().to_vec()
    };
    for _ in 0..steps {
        let (q0, v0) = (q.to_vec(), qd.to_vec());
        let a1 = deriv(&q0, &v0);
        let mid = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(a, b)| a + s * b).collect()
        };
        let (q2, v2) = (mid(&q0, &v0, h / 2.0), mid(&v0, &a1, h / 2.0));
        let a2 = deriv(&q2, &v2);
        let (q3, v3) = (mid(&q0, &v2, h / 2.0), mid(&v0, &a2, h / 2.0));
        let a3 = deriv(&q3, &v3);
        let (q4, v4) = (mid(&q0, &v3, h), mid(&v0, &a3, h));
        let a4 = deriv(&q4, &v4);
        for i in 0..n {
            q[i] = q0[i] + h / 6.0 * (v0[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] = v0[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
}

#[test]
fn projected_osmc_rests_at_the_commanded_xi_with_non_orthogonal_coordinates() {
    // The planar 3-link arm, task xy (m = 2: projected by default), ξ = q₃: not orthogonal
    // to the task in any metric, yet the only rest point has η = 0, so ξ = ξ_d exactly.
    let chain = PlanarChain::thesis(3).expect("chain");
    let xy = Task::parse("xy").expect("task");
    let coords = Coordinates::analytic("joint_subset", &chain, Some(&[2])).expect("subset");
    let mut ctl = control::build(
        "projected_osmc",
        &chain,
        Some(&coords),
        &spec(
            "projected_osmc",
            xy,
            &[60.0, 60.0, 5.0],
            Projection::Auto,
            false,
            &[],
        ),
    )
    .expect("build");
    let (mut q, mut qd) = (vec![0.4, 0.9, -0.6], vec![0.0; 3]);
    let mut ws = chain.workspace();
    let mut x0 = [0.0; 3];
    chain.tip_pose(&mut ws, &q, &mut x0).expect("pose");
    let pos = [x0[0], x0[1], -0.1];
    simulate(&chain, ctl.as_mut(), &mut q, &mut qd, &pos, (2e-3, 6000));
    let mut x = [0.0; 3];
    chain.tip_pose(&mut ws, &q, &mut x).expect("pose");
    assert!(
        (q[2] - pos[2]).abs() < EQUILIBRIUM_TOL,
        "xi = {} vs {}",
        q[2],
        pos[2]
    );
    assert!((x[0] - x0[0]).abs() < EQUILIBRIUM_TOL && (x[1] - x0[1]).abs() < EQUILIBRIUM_TOL);
    assert!(qd.iter().all(|v| v.abs() < 1e-6), "at rest: {qd:?}");
}

#[test]
fn with_velocity_compensation_the_task_holds_while_xi_moves() {
    // Planar 3 links, task xy held, ξ = q₃ jumps by 0.5 rad: with μ the task force stays
    // zero along the whole swing (the tip does not move to integration error); without μ
    // the velocity terms push the tip.
    let chain = PlanarChain::thesis(3)
        .expect("chain")
        .with_gravity(0.0)
        .expect("g");
    let xy = Task::parse("xy").expect("task");
    let coords = Coordinates::analytic("joint_subset", &chain, Some(&[2])).expect("subset");
    let mut ws = chain.workspace();
    let q_start = vec![0.4, 0.9, -0.6];
    let mut x0 = [0.0; 3];
    chain.tip_pose(&mut ws, &q_start, &mut x0).expect("pose");
    let pos = [x0[0], x0[1], q_start[2] + 0.5];
    let mut deviation = [0.0; 2];
    for (i, compensate) in [true, false].into_iter().enumerate() {
        let mut ctl = control::build(
            "projected_osmc",
            &chain,
            Some(&coords),
            &spec(
                "projected_osmc",
                xy,
                &[60.0, 60.0, 20.0],
                Projection::On,
                compensate,
                &[],
            ),
        )
        .expect("build");
        let (mut q, mut qd) = (q_start.clone(), vec![0.0; 3]);
        for _ in 0..100 {
            simulate(&chain, ctl.as_mut(), &mut q, &mut qd, &pos, (1e-3, 10));
            let mut x = [0.0; 3];
            chain.tip_pose(&mut ws, &q, &mut x).expect("pose");
            deviation[i] = f64::max(deviation[i], (x[0] - x0[0]).hypot(x[1] - x0[1]));
        }
        assert!((q[2] - q_start[2]).abs() > 0.2, "xi moved");
    }
    assert!(deviation[0] < 1e-9, "compensated: {:.2e} m", deviation[0]);
    assert!(
        deviation[1] > 1e3 * deviation[0],
        "uncompensated: {:.2e} m",
        deviation[1]
    );
}

/// Every controller of the 7-DoF comparison steps without allocating on the Panda, with the
/// coordinates it is used with (the registry test covers the planar arm and the example chain).
#[test]
fn the_seven_dof_controllers_step_on_the_panda_without_allocating() {
    let arm = arms().remove(0);
    let n = arm.dof();
    let pose = Task::parse("pose").expect("task");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let (mlp, _) =
        osmc_core::coords::load_weights(root.join("panda_pose_inverse_mass/model.safetensors"))
            .expect("shipped Panda model");
    let learned = Coordinates::from(mlp);
    let swivel = Coordinates::from(SwivelAngle::seven_dof(&arm).expect("swivel"));
    let posture = Coordinates::from(osmc_core::coords::JointSubset::new(n, &[2]).expect("subset"));
    let q = [0.1, -0.3, 0.1, -2.0, 0.05, 1.8, 0.7];
    let qd = [0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2];
    let mut pos = vec![0.0; n];
    arm.tip_pose(&mut arm.workspace(), &q, &mut pos[..6])
        .expect("pose");
    let z = vec![0.0; n];
    let k = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0, 20.0];
    for (name, coords) in [
        ("cartesian_impedance", &posture),
        ("operational_space", &posture),
        ("nullspace", &posture),
        ("projected_osmc", &swivel),
        ("projected_osmc", &learned),
        ("augmented_impedance", &learned),
        ("task_impedance", &posture),
        ("jacobian_transpose", &posture),
    ] {
        for compensate in [false, true] {
            let sp = spec(name, pose, &k, Projection::Auto, compensate, &q);
            let mut ctl = control::build(name, &arm, Some(coords), &sp).expect("build");
            let d = ctl.setpoint_dim();
            let mut step = || {
                ctl.step(
                    State { q: &q, qd: &qd },
                    Setpoint {
                        pos: &pos[..d],
                        vel: &z[..d],
                        acc: &z[..d],
                    },
                )
                .expect("regular state")
            };
            step();
            let allocations = counting_alloc::allocations_in(|| {
                for _ in 0..20 {
                    step();
                }
            });
            assert_eq!(allocations, 0, "{name} on {} allocated", coords.kind());
        }
    }
}

/// With `compensate_velocity` every task controller adds exactly Jᵀ μ, μ = M_x (J M⁻¹ C q̇ −
/// J̇ q̇), computed here from the robot's checked calls with nalgebra; the two
/// practitioners' controllers, which compensate C q̇ in joint space already, add −Jᵀ M_x J̇ q̇.
#[test]
fn velocity_compensation_adds_the_operational_space_term() {
    let arm = arms().remove(0);
    let n = arm.dof();
    let pose = Task::parse("pose").expect("task");
    let mut ws = arm.workspace();
    let q = [0.1, -0.3, 0.1, -2.0, 0.05, 1.8, 0.7];
    let qd = [0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2];
    let j = arm.pose_jacobian(&mut ws, &q).expect("J").clone();
    let m = arm.mass_matrix(&mut ws, &q).expect("M").clone();
    let c = arm.coriolis_matrix(&mut ws, &q, &qd).expect("C").clone();
    let mut jdot_qd = vec![0.0; 6];
    arm.pose_jacobian_dot_times(&mut ws, &q, &qd, &mut jdot_qd)
        .expect("Jdot qd");
    let (qdv, jd) = (
        nalgebra::DVector::from_column_slice(&qd),
        nalgebra::DVector::from_vec(jdot_qd),
    );
    let minv = m.clone().try_inverse().expect("M invertible");
    let mx = (&j * &minv * j.transpose())
        .try_inverse()
        .expect("J M^-1 J^T invertible");
    let full = j.transpose() * &mx * (&j * &minv * &c * &qdv - &jd);
    let jdot_only = -(j.transpose() * &mx * &jd);
    let swivel = Coordinates::from(SwivelAngle::seven_dof(&arm).expect("swivel"));
    let posture = Coordinates::from(osmc_core::coords::JointSubset::new(n, &[2]).expect("subset"));
    let mut pos = vec![0.0; n];
    arm.tip_pose(&mut ws, &q, &mut pos[..6]).expect("pose");
    pos[0] += 0.01;
    let z = vec![0.0; n];
    let k = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0, 20.0];
    for (name, coords, expected) in [
        ("task_impedance", &posture, &full),
        ("jacobian_transpose", &posture, &full),
        ("nullspace", &posture, &full),
        ("augmented_impedance", &swivel, &full),
        ("projected_osmc", &swivel, &full),
        ("cartesian_impedance", &posture, &jdot_only),
        ("operational_space", &posture, &jdot_only),
    ] {
        let mut tau = [Vec::new(), Vec::new()];
        for (i, on) in [false, true].into_iter().enumerate() {
            let sp = spec(name, pose, &k, Projection::Auto, on, &q);
            let mut ctl = control::build(name, &arm, Some(coords), &sp).expect("build");
            let spt = Setpoint {
                pos: &pos[..ctl.setpoint_dim()],
                vel: &z[..ctl.setpoint_dim()],
                acc: &z[..ctl.setpoint_dim()],
            };
            ctl.step(State { q: &q, qd: &qd }, spt).expect("step");
            tau[i] = ctl.output().command.to_vec();
        }
        let scale = expected.amax().max(1.0);
        for r in 0..n {
            let added = tau[1][r] - tau[0][r];
            assert!(
                (added - expected[r]).abs() < 1e-9 * scale,
                "{name}: joint {r} adds {added}, expected {}",
                expected[r]
            );
        }
    }
}
