//! The robot's own limits in a run: the shipped Panda scenarios stay within the Panda's
//! position, velocity, effort and effort-rate limits; a run beyond them says which limit,
//! where and by how much (and stops there when asked); saturation clamps the command.

use crate::common::scenarios;
use osmc_sim::{RunOptions, Scenario, run_scenario, run_scenario_file};

/// The Panda scenarios shipped in scenarios/.
const SHIPPED_PANDA: [&str; 5] = [
    "g_panda_feedforward_elbow",
    "g_panda_nullspace_elbow",
    "g_panda_osmc_elbow",
    "g_panda_projected_elbow",
    "g_panda_swivel_elbow",
];

#[test]
fn the_shipped_panda_scenarios_stay_within_the_pandas_limits() {
    for name in SHIPPED_PANDA {
        let path = scenarios().join(format!("{name}.toml"));
        let res = run_scenario_file(&path, &RunOptions::default()).expect("runs");
        assert!(res.failure.is_none(), "{name}: {:?}", res.failure);
        let report = res
            .metrics
            .robot_limits
            .as_ref()
            .expect("the Panda declares limits");
        assert!(!report.crossed(), "{name}: {:?}", report.lines());
        assert_eq!(report.saturated.steps, 0, "{name}: {:?}", report.lines());
        let (_, width, flags) = res.array("limits").expect("limits field");
        assert_eq!(width, 5);
        assert!(flags.iter().all(|&f| f == 0.0), "{name}");
    }
}

/// The null-space projector's elbow scenario as it was before its prefilter: the set points
/// jump, and the pose jump at 3 s drives joint 7 beyond 2.61 rad/s and joint 5's torque
/// beyond 12 N·m.
fn unfiltered(extra: &str) -> Scenario {
    let path = scenarios().join("g_panda_nullspace_elbow.toml");
    let text = std::fs::read_to_string(&path).expect("scenario");
    let start = text.find("[prefilter]").expect("prefilter");
    let end = text[start..].find("[initial]").expect("initial") + start;
    let text = format!("{}{}\n{extra}", &text[..start], &text[end..]);
    Scenario::from_str_in(&text, "unfiltered.toml", &scenarios()).expect("scenario")
}

#[test]
fn a_run_beyond_the_limits_names_the_limit_the_joint_the_time_and_the_excess() {
    let res =
        run_scenario(&unfiltered("[log]\nscene = false"), &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let r = res.metrics.robot_limits.as_ref().expect("report");
    let v = r.velocity.worst.expect("a velocity crossing");
    assert_eq!(v.joint, 7, "{:?}", r.lines());
    assert!(v.t >= 3.0 && v.t < 3.1, "{v:?}");
    assert!(
        (v.excess - (v.value.abs() - 2.61)).abs() < 1e-12 && v.excess > 1.0,
        "{v:?}"
    );
    assert!(r.effort_rate.steps > 0, "{:?}", r.lines());
    // Saturation (on by default on the Panda) kept every torque within its limit.
    assert_eq!(r.effort.steps, 0);
    let s = r.saturated.worst.expect("saturated");
    assert_eq!((s.joint, s.bound.abs()), (5, 12.0), "{s:?}");
    assert!(s.value.abs() > 12.0);
    let (rows, n, tau) = res.array("tau").expect("tau");
    let limit = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    for k in 0..rows {
        for i in 0..n {
            assert!(
                tau[k * n + i].abs() <= limit[i],
                "tau[{k}][{i}] = {}",
                tau[k * n + i]
            );
        }
    }
    let table = res.metrics.table();
    assert!(
        table.contains("warning: the velocity limit was crossed")
            && table.contains("worst joint 7"),
        "{table}"
    );
    // Without saturation the effort limit is crossed instead, and said so.
    let mut text_off = std::fs::read_to_string(scenarios().join("g_panda_nullspace_elbow.toml"))
        .expect("scenario");
    text_off = text_off.replace(
        "damping_ratio = 0.7",
        "damping_ratio = 0.7\nsaturate = \"off\"",
    );
    let start = text_off.find("[prefilter]").expect("prefilter");
    let end = text_off[start..].find("[initial]").expect("initial") + start;
    let text_off = format!("{}{}", &text_off[..start], &text_off[end..]);
    let sc = Scenario::from_str_in(&text_off, "off.toml", &scenarios()).expect("scenario");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    let r = res.metrics.robot_limits.as_ref().expect("report");
    let e = r.effort.worst.expect("an effort crossing");
    assert_eq!(e.joint, 5, "{:?}", r.lines());
    assert_eq!(r.saturated.steps, 0);
}

#[test]
fn a_run_asked_to_stop_at_the_limits_stops_at_the_first_crossing() {
    let res = run_scenario(
        &unfiltered("[limits]\nstop_at_robot_limits = true\n[log]\nscene = false"),
        &RunOptions::default(),
    )
    .expect("runs");
    let f = res.failure.expect("stopped").to_string();
    assert!(
        f.contains("stop_at_robot_limits") && f.contains("beyond its limit"),
        "{f}"
    );
    assert!(res.metrics.t_end < 3.1, "{}", res.metrics.t_end);
}

/// The Panda holding its hand's position (task "xyz") while the null-space controller turns
/// joint 1 by 3.2 rad: the self-motion that follows drives joint 2 beyond its lower limit
/// (−1.7628 rad) within 3 s, unless the joint-limit potential holds it back.
fn base_turn(extra: &str) -> osmc_sim::RunResult {
    let text = format!(
        r#"
name = "base_turn"
duration = 3.0
[robot]
kind = "spatial"
urdf = "../models/urdf/panda.urdf"
tip = "panda_hand_tcp"
task = "xyz"
[coordinates]
analytic = "joint_subset"
joints = [1, 3, 6, 7]
[controller]
kind = "nullspace"
stiffness_x = [1500.0, 1500.0, 1500.0]
stiffness_xi = 20.0
damping_ratio = 1.0
{extra}
[prefilter]
omega = 3.141592653589793
zeta = 1.0
[initial]
q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6]
[[schedule]]
t = 0.2
dxi = [3.2, 0.0, 0.0, 0.0]
[log]
scene = false
"#
    );
    let sc = Scenario::from_str_in(&text, "base_turn.toml", &scenarios()).expect("scenario");
    let res = run_scenario(&sc, &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    res
}

#[test]
fn the_joint_limit_potential_keeps_a_joint_within_its_limit_through_the_null_space() {
    let free = base_turn("");
    let r = free.metrics.robot_limits.as_ref().expect("report");
    let w = r
        .position
        .worst
        .expect("joint 2 crosses its limit without the potential");
    assert_eq!((w.joint, w.bound), (2, -1.7628), "{:?}", r.lines());
    let held = base_turn("joint_limit_stiffness = 200.0\njoint_limit_margin = 0.2");
    let r = held.metrics.robot_limits.as_ref().expect("report");
    assert_eq!(r.position.steps, 0, "{:?}", r.lines());
    let (rows, n, q) = held.array("q").expect("q");
    let lowest = (0..rows)
        .map(|k| q[k * n + 1])
        .fold(f64::INFINITY, f64::min);
    assert!(lowest > -1.7628, "joint 2 reached {lowest}");
    // The potential's torque is projected: the hand holds its position as well as without it.
    let peak = |res: &osmc_sim::RunResult| {
        res.metrics
            .phases
            .iter()
            .map(|p| p.peak_task_deviation)
            .fold(0.0, f64::max)
    };
    assert!(
        peak(&held) <= 1.01 * peak(&free),
        "{} vs {}",
        peak(&held),
        peak(&free)
    );
}
