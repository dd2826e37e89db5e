//! Scenarios on spatial arms (`robot.kind = "spatial"`): the shipped Panda scenario under the
//! null-space projector holds the end-effector pose while the redundant joint moves, stays in
//! the URDF's joint limits, a pose offset lands where the SO(3) composition says; the
//! augmented controllers run on any 7-joint coordinates; bad input is refused with the field
//! named; one closed-loop step on the Panda allocates nothing.

use crate::counting_alloc;

use crate::common::{repo, scenarios};
use osmc_core::AnyRobot;
use osmc_core::RobotModel;
use osmc_core::spatial::urdf::load_spatial_urdf;
use osmc_sim::build::{build_robot, prepare};
use osmc_sim::{RunOptions, RunResult, Scenario, run_scenario};

/// The Panda scenario shipped for the null-space baseline.
const PANDA: &str = "g_panda_nullspace_elbow.toml";
/// Peak end-effector position deviation (m) per radian of joint reconfiguration accepted
/// while the projector moves ξ = q₃ (the planar null-space baseline reaches ~1e-2 m/rad).
const MAX_DEVIATION_PER_RAD: f64 = 0.02;
/// The fraction of each ξ jump the projector must have covered by the next one (its
/// projected joint spring converges slowly: the null-space inertia of q₃ is large).
const XI_PROGRESS: f64 = 0.6;
/// Peak end-effector orientation deviation (rad) per radian of joint reconfiguration.
const MAX_ROTATION_PER_RAD: f64 = 0.02;
/// How close the end effector must settle to a pose jump's target (m, rad).
const POSE_SETTLED: f64 = 2e-3;

fn parse(text: &str) -> Scenario {
    Scenario::from_str_in(text, "test.toml", &scenarios()).expect("valid scenario")
}

fn panda_text(extra_robot: &str, controller: &str, initial: &str, schedule: &str) -> String {
    format!(
        r#"
name = "panda_test"
description = "test"
duration = 0.3
step = 0.001
[robot]
kind = "spatial"
urdf = "../models/urdf/panda.urdf"
task = "pose"
{extra_robot}
[coordinates]
analytic = "joint_subset"
joints = [3]
[controller]
{controller}
[initial]
{initial}
{schedule}
"#
    )
}

const NULLSPACE: &str = r#"kind = "nullspace"
stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
stiffness_xi = 20.0
damping_ratio = 0.7"#;
const TIP: &str = r#"tip = "panda_hand_tcp""#;
const Q0: &str = "q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6]";

fn column(res: &RunResult, field: &str) -> (usize, usize, Vec<f64>) {
    res.array(field).unwrap_or_else(|| panic!("field {field}"))
}

/// The shipped Panda scenario: every joint inside the URDF's limits, ξ reaches its set
/// points, the end effector's peak position deviation per radian of reconfiguration is
/// small during the ξ jumps, and the pose jump settles on x₀ ⊕ dx.
#[test]
fn panda_nullspace_scenario_holds_the_pose_while_the_elbow_moves() {
    let path = scenarios().join(PANDA);
    let sc = Scenario::from_file(&path).expect("scenario");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    assert_eq!(res.dims, (7, 6, 1));
    let (rows, _, t) = column(&res, "t");
    let (_, n, q) = column(&res, "q");
    let (_, m, x) = column(&res, "x");
    let (_, _, xi) = column(&res, "xi");
    let (_, _, xi_set) = column(&res, "xi_set");
    let arm = load_spatial_urdf(
        &repo().join("models/urdf/panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    for (j, lim) in arm.limits().iter().enumerate() {
        let (lo, hi) = lim.expect("limited joint");
        for k in 0..rows {
            let v = q[k * n + j];
            assert!(
                lo < v && v < hi,
                "q{} = {v} outside [{lo}, {hi}] at t = {}",
                j + 1,
                t[k]
            );
        }
    }
    let rows6 = arm
        .task_rows(&osmc_core::Task::parse("pose").expect("task"))
        .expect("rows");
    // The two ξ phases: [0.5, 1.75) and [1.75, 3.0).
    for (start, end) in [(0.5, 1.75), (1.75, 3.0)] {
        let ks: Vec<usize> = (0..rows).filter(|&k| t[k] >= start && t[k] < end).collect();
        let k0 = ks[0].saturating_sub(1);
        let mut dev: f64 = 0.0;
        let mut rot: f64 = 0.0;
        let mut reconf: f64 = 0.0;
        for &k in &ks {
            // The orientation error on SO(3) from the start of the phase.
            let mut e = [0.0; 6];
            arm.task_error(
                &rows6,
                &x[k * m..(k + 1) * m],
                &x[k0 * m..(k0 + 1) * m],
                &mut e,
            );
            rot = rot.max((e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt());
            let d: f64 = (0..3)
                .map(|i| (x[k * m + i] - x[k0 * m + i]).powi(2))
                .sum::<f64>()
                .sqrt();
            dev = dev.max(d);
            let dq: f64 = (0..n)
                .map(|j| (q[k * n + j] - q[k0 * n + j]).powi(2))
                .sum::<f64>()
                .sqrt();
            reconf = reconf.max(dq);
        }
        let last = *ks.last().expect("samples");
        let ratio = dev / reconf;
        println!(
            "xi phase [{start}, {end}): peak EE deviation {dev:.3e} m and {rot:.3e} rad over {reconf:.3} rad of joint motion = {ratio:.3e} m/rad, {:.3e} rad/rad",
            rot / reconf
        );
        assert!(
            rot / reconf < MAX_ROTATION_PER_RAD,
            "{} rad/rad",
            rot / reconf
        );
        assert!(reconf > 0.25, "the arm reconfigures: {reconf} rad");
        assert!(ratio < MAX_DEVIATION_PER_RAD, "{ratio} m/rad");
        let jump = xi_set[last] - xi[k0];
        let covered = (xi[last] - xi[k0]) / jump;
        println!("  xi covered {covered:.2} of its jump {jump:.2} rad");
        assert!(
            covered > XI_PROGRESS,
            "ξ moves: {} towards {}",
            xi[last],
            xi_set[last]
        );
    }
    // The pose jump settles on its target x₀ ⊕ dx (the logged set point).
    let (_, _, x_set) = column(&res, "x_set");
    let last = rows - 1;
    for i in 0..m {
        let e = (x[last * m + i] - x_set[last * m + i]).abs();
        assert!(
            e < POSE_SETTLED,
            "x[{i}] = {} vs {}",
            x[last * m + i],
            x_set[last * m + i]
        );
    }
    let x0 = &x[..m];
    let target = &x_set[last * m..];
    let mut want = [0.0; 6];
    arm.task_offset(&rows6, x0, &[0.05, -0.04, 0.03, 0.0, 0.0, 0.15], &mut want);
    for i in 0..6 {
        assert!((target[i] - want[i]).abs() < 1e-12, "x_set[{i}]");
    }
    // The metrics' size of that jump is |dx| (the task error on SO(3)).
    let jump = res.metrics.phases[3].task_jump;
    let want = [0.05f64, -0.04, 0.03, 0.0, 0.0, 0.15]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    assert!((jump - want).abs() < 1e-9, "{jump} vs {want}");
}

/// The metrics measure pose deviations with the robot's task error: a pose jump's size is
/// |dx| (the SO(3) offset), also for a hand pointing straight down, whose rotation vector
/// sits at the wrap-around angle π (a plain difference of rotation vectors would read ≈ 2π).
#[test]
fn pose_metrics_use_the_rotation_error() {
    let down = "q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]"; // |log R| = 3.1409 rad
    let dx = [0.02, 0.0, -0.01, 0.0, 0.05, 0.1];
    let sched = format!("[[schedule]]\nt = 0.05\ndx = {dx:?}");
    let res = run_scenario(
        &parse(&panda_text(TIP, NULLSPACE, down, &sched)),
        &RunOptions::default(),
    )
    .expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let jump = res.metrics.phases[1].task_jump;
    let want = dx.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(
        (jump - want).abs() < 1e-9,
        "task jump {jump} vs |dx| = {want}"
    );
    for p in &res.metrics.phases {
        assert!(p.peak_task_deviation <= want * (1.0 + 1e-6), "{p:?}");
    }
}

/// The augmented impedance and the feed-forward controller run on the Panda with any
/// 7-joint coordinates (here the analytic joint subset: no trained Panda model needed).
#[test]
fn augmented_controllers_run_on_the_panda_with_seven_joint_coordinates() {
    let aug = r#"kind = "augmented_impedance"
stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
stiffness_xi = 20.0
damping_ratio = 0.7"#;
    let sched = "[[schedule]]\nt = 0.05\ndxi = [0.1]";
    let res = run_scenario(
        &parse(&panda_text(TIP, aug, Q0, sched)),
        &RunOptions::default(),
    )
    .expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let (rows, _, xi) = column(&res, "xi");
    assert!(xi[rows - 1] > xi[0] + 0.02, "ξ moves towards its set point");
    let ff = r#"kind = "feedforward"
stiffness_x = [1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0]
stiffness_xi = 20.0
damping_ratio = 0.7
[prefilter]
omega0 = 6.283185307179586
zeta = 1.0"#;
    let res = run_scenario(
        &parse(&panda_text(TIP, ff, Q0, sched)),
        &RunOptions::default(),
    )
    .expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
}

/// Bad spatial input is refused with the field named, never a panic.
#[test]
fn bad_spatial_scenarios_are_refused_naming_the_field() {
    let err = |text: String| -> String {
        match Scenario::from_str_in(&text, "test.toml", &scenarios()) {
            Err(e) => e.to_string(),
            Ok(sc) => run_scenario(&sc, &RunOptions::default())
                .expect_err("refused")
                .to_string(),
        }
    };
    // No tip: the Panda's hand branches into two fingers.
    let e = err(panda_text("", NULLSPACE, Q0, ""));
    assert!(
        e.contains("robot.urdf") && e.contains("panda_hand_tcp"),
        "{e}"
    );
    // A q0 of the wrong length.
    let e = err(panda_text(TIP, NULLSPACE, "q0 = [0.0, 0.1]", ""));
    assert!(e.contains("initial.q0") && e.contains("expected 7"), "{e}");
    // A planar task axis.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace("task = \"pose\"", "task = \"xyphi\""));
    assert!(e.contains("robot.task") && e.contains("phi"), "{e}");
    // A partial orientation.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace("task = \"pose\"", "task = \"xyzrx\""));
    assert!(e.contains("robot.task") && e.contains("orientation"), "{e}");
    // An unknown kind.
    let e =
        err(panda_text(TIP, NULLSPACE, Q0, "").replace("kind = \"spatial\"", "kind = \"cable\""));
    assert!(e.contains("kind") && e.contains("spatial"), "{e}");
    // A spatial robot from links.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "")
        .replace("urdf = \"../models/urdf/panda.urdf\"", "links = 3"));
    assert!(e.contains("robot.urdf") && e.contains("spatial"), "{e}");
    // The Panda read as a planar chain: the hint names robot.kind.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace("kind = \"spatial\"\n", ""));
    assert!(e.contains("robot.urdf") && e.contains("robot.kind"), "{e}");
    // A planar-only analytic coordinate.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace(
        "analytic = \"joint_subset\"\njoints = [3]",
        "analytic = \"two_link_inverse_mass_phi\"",
    ));
    assert!(
        e.contains("coordinates.analytic") && e.contains("planar"),
        "{e}"
    );
    // A joint that does not exist.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace("joints = [3]", "joints = [8]"));
    assert!(
        e.contains("coordinates.joints[0]") && e.contains("1..=7"),
        "{e}"
    );
    // A pose offset of the wrong length.
    let e = err(panda_text(
        TIP,
        NULLSPACE,
        Q0,
        "[[schedule]]\nt = 0.1\ndx = [0.1, 0.0, 0.0]",
    ));
    assert!(
        e.contains("schedule[0].dx") && e.contains("expected 6"),
        "{e}"
    );
    // A missing model file.
    let e = err(panda_text(TIP, NULLSPACE, Q0, "").replace(
        "analytic = \"joint_subset\"\njoints = [3]",
        "model = \"no_such_model.safetensors\"",
    ));
    assert!(
        e.contains("coordinates.model") && e.contains("not found"),
        "{e}"
    );
}

/// One closed-loop RK4 step on the Panda (controller, forward dynamics, four stages)
/// allocates nothing once the run is prepared.
#[test]
fn a_spatial_closed_loop_step_allocates_nothing() {
    let sc = Scenario::from_file(&scenarios().join(PANDA)).expect("scenario");
    let AnyRobot::Spatial(arm) = build_robot(&sc).expect("robot") else {
        panic!("a spatial robot");
    };
    let mut p = prepare(&sc, &RunOptions::default(), arm).expect("prepared");
    let mut y = p.initial_state();
    let mut rk = p.integrator();
    p.step(&mut rk, 0.0, 1e-3, &mut y).expect("warm-up step");
    let before = counting_alloc::allocations();
    for k in 1..20 {
        p.step(&mut rk, k as f64 * 1e-3, 1e-3, &mut y)
            .expect("step");
    }
    let allocs = counting_alloc::allocations() - before;
    assert_eq!(allocs, 0, "allocations in 19 spatial closed-loop steps");
    assert!(y.iter().all(|v| v.is_finite()));
}

/// The planar scenarios keep their robot: `robot.kind` defaults to "planar".
#[test]
fn planar_scenarios_stay_planar() {
    let sc = Scenario::from_file(&scenarios().join("e_nullspace_interleaved_3dof.toml"))
        .expect("scenario");
    assert!(matches!(
        build_robot(&sc).expect("robot"),
        AnyRobot::Planar(_)
    ));
    let sc = Scenario::from_file(&scenarios().join(PANDA)).expect("scenario");
    assert!(matches!(
        build_robot(&sc).expect("robot"),
        AnyRobot::Spatial(_)
    ));
}

/// A spatial initial state may be a 6-D pose `x0` (+ `xi0`), reached by the core's IK from
/// `q_guess`: the run starts at that pose.
#[test]
fn a_pose_initial_state_is_reached_by_inverse_kinematics() {
    let arm = load_spatial_urdf(
        &repo().join("models/urdf/panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    let q_ref = [0.1, -0.2, 0.1, -2.1, 0.1, 0.9, -1.5];
    let mut x0 = [0.0; 6];
    let mut ws = arm.workspace();
    arm.tip_pose(&mut ws, &q_ref, &mut x0).expect("pose");
    let initial =
        format!("x0 = {x0:?}\nxi0 = [0.15]\nq_guess = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6]");
    let res = run_scenario(
        &parse(&panda_text(TIP, NULLSPACE, &initial, "")),
        &RunOptions {
            duration: Some(0.01),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let (_, m, x) = column(&res, "x");
    let (_, _, xi) = column(&res, "xi");
    for i in 0..m {
        assert!(
            (x[i] - x0[i]).abs() < 1e-8,
            "x[{i}] = {} vs {}",
            x[i],
            x0[i]
        );
    }
    assert!((xi[0] - 0.15).abs() < 1e-8, "ξ₀ = {}", xi[0]);
}

/// A controller option the controller does not take is refused naming the field and the
/// controllers that take it; a bad value naming the accepted ones.
#[test]
fn controller_options_are_checked_against_the_registration() {
    // A key the controller does not declare is refused when the file is read, a bad value
    // when the run is built.
    let err = |controller: &str| -> String {
        match Scenario::from_str_in(
            &panda_text(TIP, controller, Q0, ""),
            "test.toml",
            &scenarios(),
        ) {
            Err(e) => e.to_string(),
            Ok(sc) => run_scenario(&sc, &RunOptions::default())
                .expect_err("refused")
                .to_string(),
        }
    };
    let e = err(&format!("{NULLSPACE}\nprojection = \"on\""));
    assert!(
        e.contains("controller.projection") && e.contains("projected_osmc"),
        "{e}"
    );
    let e = err(&format!("{NULLSPACE}\ndamping_design = \"independent\""));
    assert!(
        e.contains("controller.damping_design") && e.contains("augmented_impedance"),
        "{e}"
    );
    let projected = NULLSPACE.replace("\"nullspace\"", "\"projected_osmc\"");
    let e = err(&format!("{projected}\nprojection = \"sideways\""));
    assert!(
        e.contains("controller.projection") && e.contains("auto"),
        "{e}"
    );
    // The option a controller does take is accepted.
    let sc = Scenario::from_str_in(
        &panda_text(
            TIP,
            &format!("{NULLSPACE}\ncompensate_velocity = true"),
            Q0,
            "",
        ),
        "test.toml",
        &scenarios(),
    )
    .expect("parses");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
}
