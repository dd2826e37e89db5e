//! The robot limits in the controllers: the URDF's limits in the model (and Franka's torque
//! rate), torque saturation through the registry (on by default where the robot declares
//! effort limits, off on the thesis's planar chains), and the joint-limit potential: its
//! torque is −∂U/∂q (central differences), projected it causes no task acceleration, and it
//! leaves the command alone away from the limits.

use crate::common::FD_STEP;
use osmc_core::control::joint_limit_potential::JointLimitPotential;
use osmc_core::control::{self, ControllerSpec, Setpoint, State};
use osmc_core::coords::{Coordinates, SelfMotionCoordinates};
use osmc_core::limits::{FRANKA_TORQUE_RATE_LIMIT, LimitKind};
use osmc_core::robot::RobotModel;
use osmc_core::spatial::SpatialChain;
use osmc_core::{PlanarChain, Task};

/// −∂U/∂q against central differences (U is piecewise quadratic: O(h²) exact but rounding).
const GRADIENT_TOL: f64 = 1e-6;
/// J M⁻¹ P τ_lim = 0 (measured ≈ 1e-13).
const PROJECTION_TOL: f64 = 1e-9;

fn panda() -> SpatialChain {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    osmc_core::spatial::urdf::load_spatial_urdf(&root.join("panda.urdf"), Some("panda_hand_tcp"))
        .expect("panda")
}

/// Joint 4 of the Panda (upper limit −0.0698 rad) 0.05 rad short of it: inside the margin.
const NEAR_LIMIT: [f64; 7] = [0.1, -0.3, 0.2, -0.1198, 0.1, 1.2, 0.3];

#[test]
fn the_urdf_limits_and_the_franka_torque_rate_are_in_the_model() {
    let arm = panda();
    let l = arm.joint_limits();
    assert_eq!(l.range(LimitKind::Position, 3), Some((-3.0718, -0.0698)));
    assert_eq!(l.range(LimitKind::Velocity, 6), Some((-2.61, 2.61)));
    assert_eq!(l.effort(4), Some(12.0));
    assert_eq!(
        l.range(LimitKind::EffortRate, 0),
        Some((-FRANKA_TORQUE_RATE_LIMIT, FRANKA_TORQUE_RATE_LIMIT))
    );
    let planar = PlanarChain::thesis(3).expect("chain");
    assert!(!RobotModel::joint_limits(&planar).has(LimitKind::Effort));
}

fn step(c: &mut dyn control::Controller, q: &[f64], x_d: &[f64], rest: &[f64]) -> Vec<f64> {
    let mut pos = x_d.to_vec();
    pos.extend_from_slice(rest);
    let z = vec![0.0; pos.len()];
    c.step(
        State { q, qd: &[0.0; 7] },
        Setpoint {
            pos: &pos,
            vel: &z,
            acc: &z,
        },
    )
    .expect("step");
    c.output().command.to_vec()
}

#[test]
fn saturation_clamps_the_command_to_the_effort_limits_by_default_on_the_panda() {
    let arm = panda();
    let task = Task::parse("pose").expect("task");
    let mut x = [0.0; 6];
    arm.tip_pose(&mut arm.workspace(), &NEAR_LIMIT, &mut x)
        .expect("pose");
    // A set point 0.3 m away at 1500 N/m asks for far more than 12 N·m of the wrist.
    let mut x_d = x;
    x_d[0] += 0.3;
    let spec = |s: &str| {
        ControllerSpec::new(task)
            .with(
                "stiffness_x",
                vec![1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0],
            )
            .with("stiffness_xi", 20.0)
            .with("joints", vec![2usize])
            .with("saturate", s)
    };
    let mut auto = control::build("cartesian_impedance", &arm, None, &spec("auto")).expect("auto");
    let mut off = control::build("cartesian_impedance", &arm, None, &spec("off")).expect("off");
    let q_d = [NEAR_LIMIT[2]];
    let clamped = step(auto.as_mut(), &NEAR_LIMIT, &x_d, &q_d);
    let raw = step(off.as_mut(), &NEAR_LIMIT, &x_d, &q_d);
    let limits = arm.joint_limits();
    let mut any = false;
    for i in 0..7 {
        let l = limits.effort(i).expect("effort");
        assert!(clamped[i].abs() <= l, "joint {i}: {}", clamped[i]);
        if raw[i].abs() > l {
            any = true;
            assert_eq!(clamped[i], raw[i].signum() * l);
        } else {
            assert_eq!(clamped[i], raw[i]);
        }
    }
    assert!(any, "the set point should exceed an effort limit: {raw:?}");
    let mut names = Vec::new();
    auto.diagnostics(&mut |k, _| names.push(k));
    assert!(names.contains(&"tau_unsaturated") && names.contains(&"saturated_joints"));
    // The planar chains declare no effort limits: "auto" leaves the law alone.
    let chain = PlanarChain::thesis(3).expect("chain");
    let spec = ControllerSpec::new(Task::parse("x").expect("x")).with("stiffness", 100.0);
    let c = control::build("task_impedance", &chain, None, &spec).expect("planar");
    let mut names = Vec::new();
    c.diagnostics(&mut |k, _| names.push(k));
    assert!(!names.contains(&"tau_unsaturated"), "{names:?}");
}

#[test]
fn the_joint_limit_torque_is_the_negative_gradient_of_its_potential() {
    let arm = panda();
    let p = JointLimitPotential::new(&arm, 50.0, 0.2)
        .expect("ok")
        .expect("on");
    let mut q = NEAR_LIMIT;
    q[5] = 3.7525 - 0.05; // joint 6 near its upper limit too
    q[1] = -1.7628 + 0.1; // joint 2 near its lower limit
    let mut tau = [0.0; 7];
    p.torque(&q, &mut tau);
    assert!(tau[3] < 0.0 && tau[5] < 0.0 && tau[1] > 0.0, "{tau:?}");
    assert_eq!(tau[0], 0.0);
    for i in 0..7 {
        let (mut a, mut b) = (q, q);
        a[i] += FD_STEP;
        b[i] -= FD_STEP;
        let fd = -(p.energy(&a) - p.energy(&b)) / (2.0 * FD_STEP);
        assert!(
            (fd - tau[i]).abs() < GRADIENT_TOL,
            "joint {i}: {fd} vs {}",
            tau[i]
        );
    }
    assert!(
        JointLimitPotential::new(&arm, 0.0, 0.2)
            .expect("ok")
            .is_none()
    );
    let e = JointLimitPotential::new(&arm, 50.0, 1.8).expect_err("margin");
    assert!(
        e.to_string().contains("joint_limit_margin") && e.to_string().contains("joint 2"),
        "{e}"
    );
}

#[test]
fn the_projected_joint_limit_torque_does_not_accelerate_the_task() {
    let arm = panda();
    let task = Task::parse("pose").expect("task");
    let coords = Coordinates::analytic("swivel", &arm, None).expect("swivel");
    let mut x = [0.0; 6];
    arm.tip_pose(&mut arm.workspace(), &NEAR_LIMIT, &mut x)
        .expect("pose");
    let mut xi = [0.0];
    coords
        .value(&mut coords.workspace(), &NEAR_LIMIT, &mut xi)
        .expect("xi");
    let subset = Coordinates::analytic("joint_subset", &arm, Some(&[2])).expect("q3");
    let spec = |k: f64| {
        ControllerSpec::new(task)
            .with(
                "stiffness_x",
                vec![1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0],
            )
            .with("stiffness_xi", 20.0)
            .with("joints", vec![2usize])
            .with("joint_limit_stiffness", k)
            .with("joint_gains_at", NEAR_LIMIT.to_vec())
    };
    for name in [
        "projected_osmc",
        "nullspace",
        "cartesian_impedance",
        "operational_space",
    ] {
        let coords = match name {
            "projected_osmc" => Some(&coords),
            "nullspace" => Some(&subset),
            _ => None,
        };
        let reg = control::registration(name).expect("registered");
        let (on, off) = (
            spec(50.0).for_controller(reg),
            spec(0.0).for_controller(reg),
        );
        let mut with = control::build(name, &arm, coords, &on).expect("with");
        let mut without = control::build(name, &arm, coords, &off).expect("without");
        let rest: Vec<f64> = match name {
            "projected_osmc" => xi.to_vec(),
            _ => vec![NEAR_LIMIT[2]],
        };
        let a = step(with.as_mut(), &NEAR_LIMIT, &x, &rest);
        let b = step(without.as_mut(), &NEAR_LIMIT, &x, &rest);
        let d: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a - b).collect();
        assert!(
            d.iter().map(|v| v.abs()).fold(0.0, f64::max) > 1e-3,
            "{name}: {d:?}"
        );
        // J M⁻¹ Δτ = 0.
        let mut ws = arm.workspace();
        let m = arm.mass_matrix(&mut ws, &NEAR_LIMIT).expect("M").clone();
        let minv_d = m
            .lu()
            .solve(&nalgebra::DVector::from_vec(d.clone()))
            .expect("solve");
        let j = arm.pose_jacobian(&mut ws, &NEAR_LIMIT).expect("J").clone();
        let acc = &j * minv_d;
        assert!(
            acc.amax() < PROJECTION_TOL,
            "{name}: task acceleration {acc}"
        );
        // Away from the limits the potential adds nothing.
        let mid = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6];
        let mut xm = [0.0; 6];
        arm.tip_pose(&mut arm.workspace(), &mid, &mut xm)
            .expect("pose");
        let mut xim = [0.0];
        if let Some(c) = coords {
            c.value(&mut c.workspace(), &mid, &mut xim).expect("xi");
        }
        let rest = [if name == "projected_osmc" {
            xim[0]
        } else {
            mid[2]
        }];
        assert_eq!(
            step(with.as_mut(), &mid, &xm, &rest),
            step(without.as_mut(), &mid, &xm, &rest)
        );
    }
}
