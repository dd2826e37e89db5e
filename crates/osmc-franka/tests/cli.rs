//! The binary: a dry run without a robot, and its refusals.

use crate::repo;
use std::process::Command;

fn osmc_franka(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_osmc-franka"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("runs")
}

#[test]
fn dry_run_without_a_robot_prints_model_controller_schedule_and_first_torques() {
    let o = osmc_franka(&["run", "scenarios/h_franka_swivel_hold.toml", "--dry-run"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for want in [
        "robot model: URDF",
        "panda.urdf",
        "tip panda_hand_tcp",
        "gravity: left to the robot",
        "controller: projected_osmc",
        "t = 0.300 s",
        "t = 2.300 s",
        "first step on the scenario's initial.q0 at rest",
        "commanded (limited)",
    ] {
        assert!(out.contains(want), "{want:?} missing:\n{out}");
    }
}

#[test]
fn a_run_needs_a_robot_and_bad_input_exits_2() {
    let o = osmc_franka(&["run", "scenarios/h_franka_swivel_hold.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--robot"));
    let o = osmc_franka(&["run", "scenarios/nope.toml", "--dry-run"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
