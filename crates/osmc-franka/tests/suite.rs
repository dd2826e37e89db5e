//! Every integration test of osmc-franka in one binary (`cargo test -p osmc-franka --test
//! suite`). The torque loop against franka-sim is end-to-end, in tests/test_franka_sim.py; these
//! need no robot. A file under tests/ that is not declared here fails
//! `every_test_file_is_declared`.

#[path = "../../osmc-core/tests/counting_alloc/mod.rs"]
mod counting_alloc;

mod callback;
mod cli;
mod robot_model;

use std::path::{Path, PathBuf};

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The scenario the torque loop ships for.
pub fn swivel_scenario() -> osmc_sim::Scenario {
    osmc_sim::Scenario::from_file(&repo().join("scenarios/h_franka_swivel_hold.toml"))
        .expect("the shipped scenario parses")
}

/// The shipped Panda URDF, whose kinematics are the FR3's.
pub fn panda_urdf() -> osmc_franka::robot_model::RobotUrdf {
    osmc_franka::robot_model::RobotUrdf::file(&repo().join("models/urdf/panda.urdf"))
        .expect("models/urdf/panda.urdf")
}

/// The scenario's initial configuration.
pub const Q0: [f64; 7] = [0.0, -0.3, 0.0, -2.0, 0.0, 1.2, 0.785];

#[test]
fn every_test_file_is_declared() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let suite = include_str!("suite.rs");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("tests/").flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".rs") else {
            continue;
        };
        if stem != "suite" && !suite.contains(&format!("mod {stem};")) {
            missing.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "tests/ files not declared in tests/suite.rs (they would never run): {missing:?}"
    );
}
