//! The prefilter on the rotation group: an orientation set point is shaped in the chart
//! s = log(R R₀ᵀ) around the initial one, and handed to the controllers as R_d = exp(s) R₀ with
//! the angular velocity ω_d = J_l(s) ṡ and ω̇_d. Componentwise filtering of rotation vectors
//! went wrong where they wrap: at the Panda's ready pose the hand points straight down (a
//! rotation angle of π), and a 0.3 rad turn about z under feed-forward + prefilter diverged.

use crate::common::scenarios;
use nalgebra::{UnitQuaternion, Vector3};
use osmc_core::RobotModel;
use osmc_sim::{RunOptions, Scenario, run_scenario};

/// The Panda's ready configuration: its tip frame is a half turn from the base frame.
const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
/// Orientation error (rad) left 2.5 s after the step (the prefilter at ω₀ = 2π has settled).
const SETTLED_RAD: f64 = 1e-3;
/// Hand position deviation (m) allowed during the turn about the tool axis.
const HAND_HELD_M: f64 = 1e-3;
/// Agreement of ω_d with finite differences of R_d(t).
const RATE_TOL: f64 = 1e-6;

fn rotation(x: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::new(x[3], x[4], x[5]))
}

#[test]
fn a_turn_at_the_ready_pose_settles_under_feedforward_with_the_prefilter() {
    let q0: Vec<String> = READY.iter().map(|v| format!("{v:?}")).collect();
    let text = format!(
        r#"
name = "ready_rz"
duration = 3.0
[robot]
kind = "spatial"
urdf = "../models/urdf/panda.urdf"
tip = "panda_hand_tcp"
task = "pose"
[coordinates]
analytic = "swivel"
[controller]
kind = "augmented_feedforward"
stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
stiffness_xi = 20.0
[prefilter]
omega0 = 6.283185307179586
[initial]
q0 = [{}]
[[schedule]]
t = 0.5
dx = [0.0, 0.0, 0.0, 0.0, 0.0, 0.3]
[log]
scene = false
"#,
        q0.join(", ")
    );
    let sc = Scenario::from_str_in(&text, "ready.toml", &scenarios()).expect("scenario");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let (rows, m, x) = res.array("x").expect("x");
    let (_, _, x_set) = res.array("x_set").expect("x_set");
    let last = &x[(rows - 1) * m..rows * m];
    let goal = &x_set[(rows - 1) * m..rows * m];
    let err = (rotation(last) * rotation(goal).inverse()).angle();
    assert!(err < SETTLED_RAD, "orientation error {err} rad at the end");
    let turned = (rotation(goal) * rotation(&x[..m]).inverse()).angle();
    assert!(
        (turned - 0.3).abs() < 1e-9,
        "the set point turned by {turned} rad"
    );
    let held = (0..rows)
        .map(|k| {
            (0..3)
                .map(|i| (x[k * m + i] - x[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(held < HAND_HELD_M, "the hand moved {held} m");
}

/// ω_d = J_l(s) ṡ is the angular velocity of R_d(t) = exp(s + t ṡ) R₀, also where R_d
/// crosses the half turn and its rotation vector jumps.
#[test]
fn the_chart_trajectory_gives_the_angular_velocity_of_the_desired_rotation() {
    let arm = osmc_core::spatial::urdf::load_spatial_urdf(
        &scenarios().join("../models/urdf/panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    let rows = arm
        .task_rows(&osmc_core::Task::parse("pose").expect("task"))
        .expect("rows");
    let mut x0 = [0.0; 6];
    let mut ws = arm.workspace();
    arm.tip_pose(&mut ws, &READY, &mut x0).expect("pose");
    let sd = [0.0, 0.0, 0.0, 0.2, -0.1, 0.7];
    let h = 1e-6;
    for s_z in [0.0, 0.3, -0.3] {
        let s = [0.0, 0.0, 0.0, 0.01, 0.02, s_z];
        let at = |t: f64| {
            let st: Vec<f64> = (0..6).map(|i| s[i] + t * sd[i]).collect();
            let (mut p, mut v, mut a) = ([0.0; 6], [0.0; 6], [0.0; 6]);
            arm.trajectory_from_chart(&rows, &x0, &st, &sd, &[0.0; 6], (&mut p, &mut v, &mut a));
            (p, v)
        };
        let (plus, _) = at(h);
        let (minus, _) = at(-h);
        let (_, w) = at(0.0);
        let fd = (rotation(&plus) * rotation(&minus).inverse()).scaled_axis() / (2.0 * h);
        let exact = Vector3::new(w[3], w[4], w[5]);
        assert!(
            (fd - exact).norm() < RATE_TOL,
            "s_z = {s_z}: {fd} vs {exact}"
        );
        // The chart of the desired pose is s again.
        let mut back = [0.0; 6];
        arm.trajectory_chart(&rows, &x0, &at(0.0).0, &mut back);
        for i in 0..6 {
            assert!(
                (back[i] - s[i]).abs() < 1e-12,
                "s_z = {s_z}: row {i}: {} vs {}",
                back[i],
                s[i]
            );
        }
    }
}

/// The torque controllers that take a 6-D pose task on the Panda, each with the scenario keys
/// of its gains (the task gains of the runs above; ξ or the posture on joint 3 at 20 N·m/rad).
const POSE_CONTROLLERS: [(&str, &str, f64); 8] = [
    ("augmented_impedance", COORDINATE_GAINS, SETTLED_EVERY_RAD),
    ("augmented_feedforward", COORDINATE_GAINS, SETTLED_EVERY_RAD),
    ("projected_osmc", COORDINATE_GAINS, SETTLED_EVERY_RAD),
    ("nullspace", POSTURE_GAINS, SETTLED_EVERY_RAD),
    (
        "cartesian_impedance",
        POSTURE_GAINS,
        KINEMATIC_PROJECTOR_OFFSET_RAD,
    ),
    ("operational_space", POSTURE_GAINS, SETTLED_EVERY_RAD),
    ("task_impedance", TASK_GAINS, SETTLED_EVERY_RAD),
    ("jacobian_transpose", TASK_GAINS, SETTLED_EVERY_RAD),
];
const COORDINATE_GAINS: &str =
    "stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]\nstiffness_xi = 20.0";
const POSTURE_GAINS: &str = "stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]\nstiffness_xi = 20.0\njoints = [3]";
const TASK_GAINS: &str = "stiffness = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]";
/// Orientation error (rad) left 2.5 s after the step (a wrapped rotation vector would leave
/// ≈ 2π − 0.3, a turn the long way round would not have settled).
const SETTLED_EVERY_RAD: f64 = 5e-3;
/// franka_ros's Cartesian impedance settles with an offset: its kinematic (not dynamically
/// consistent) null-space projector lets the posture torque reach the task, and its
/// orientation error sin(θ/2) u halves the rotational stiffness (measured: 8.3e-3 rad at the
/// ready pose, 6.6e-3 across the half turn).
const KINEMATIC_PROJECTOR_OFFSET_RAD: f64 = 2e-2;

/// A 3 s run from `q0` with an orientation step `turn` (a rotation vector, world frame) at
/// 0.5 s under `controller`; returns the orientation error at the end, the angle the set
/// point turned by, and the start's rotation angle.
fn turn_under(controller: (&str, &str, f64), q0: &[f64], turn: [f64; 3]) -> (f64, f64, f64) {
    let q0: Vec<String> = q0.iter().map(|v| format!("{v:?}")).collect();
    let text = format!(
        r#"
name = "turn"
duration = 3.0
[robot]
kind = "spatial"
urdf = "../models/urdf/panda.urdf"
tip = "panda_hand_tcp"
task = "pose"
[coordinates]
analytic = "swivel"
[controller]
kind = "{}"
{}
[prefilter]
omega0 = 6.283185307179586
zeta = 1.0
[initial]
q0 = [{}]
[[schedule]]
t = 0.5
dx = [0.0, 0.0, 0.0, {:?}, {:?}, {:?}]
[log]
scene = false
"#,
        controller.0,
        controller.1,
        q0.join(", "),
        turn[0],
        turn[1],
        turn[2]
    );
    let sc = Scenario::from_str_in(&text, "turn.toml", &scenarios()).expect("scenario");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{}: {:?}", controller.0, res.failure);
    let (rows, m, x) = res.array("x").expect("x");
    let (_, _, x_set) = res.array("x_set").expect("x_set");
    let last = &x[(rows - 1) * m..rows * m];
    let goal = &x_set[(rows - 1) * m..rows * m];
    let err = (rotation(last) * rotation(goal).inverse()).angle();
    let turned = (rotation(goal) * rotation(&x[..m]).inverse()).angle();
    (err, turned, rotation(&x[..m]).angle())
}

#[test]
fn a_turn_at_the_ready_pose_settles_under_every_pose_controller() {
    for c in POSE_CONTROLLERS {
        let (err, turned, start) = turn_under(c, &READY, [0.0, 0.0, 0.3]);
        assert!(
            (start - std::f64::consts::PI).abs() < 1e-9,
            "ready: {start}"
        );
        assert!((turned - 0.3).abs() < 1e-9, "{}: turned {turned}", c.0);
        assert!(err < c.2, "{}: orientation error {err} rad", c.0);
    }
}

/// From a hand turned by joint 5 so that its rotation angle is π − 0.12, a turn of 0.3 rad about its
/// own rotation axis ends at π + 0.18: the rotation vector of the goal wraps to the other
/// side (angle π − 0.18 about −u), and every controller still turns the short way to it.
#[test]
fn a_turn_across_the_half_turn_settles_under_every_pose_controller() {
    let mut q0 = READY;
    q0[4] += 0.12;
    let arm = osmc_core::spatial::urdf::load_spatial_urdf(
        &scenarios().join("../models/urdf/panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    let mut x0 = [0.0; 6];
    arm.tip_pose(&mut arm.workspace(), &q0, &mut x0)
        .expect("pose");
    let r0 = rotation(&x0);
    let axis = r0.axis().expect("a rotation");
    assert!(
        (r0.angle() - (std::f64::consts::PI - 0.12)).abs() < 1e-6,
        "the start is {} rad from the base frame",
        r0.angle()
    );
    let turn = axis.into_inner() * 0.3;
    let goal = UnitQuaternion::from_scaled_axis(turn) * r0;
    assert!(
        goal.axis().expect("axis").dot(&axis) < 0.0,
        "the goal's rotation vector wraps"
    );
    for c in POSE_CONTROLLERS {
        let (err, turned, _) = turn_under(c, &q0, [turn.x, turn.y, turn.z]);
        assert!((turned - 0.3).abs() < 1e-9, "{}: turned {turned}", c.0);
        assert!(err < c.2, "{}: orientation error {err} rad", c.0);
    }
}
