//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped scenarios directory.
pub fn scenarios() -> PathBuf {
    repo().join("scenarios")
}

/// Runs the `osmc` binary with `args` in `cwd`.
pub fn osmc(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_osmc"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run osmc")
}

/// The standard error of a finished process as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A valid controller table for [`scenario_text`].
pub const GOOD_CONTROLLER: &str = r#"kind = "augmented_impedance"
stiffness_x = 50.0
stiffness_xi = 5.0
damping_ratio = 0.7"#;

/// A fresh temporary directory for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("osmc-sim-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A scenario on the 3-DoF thesis robot with naive coordinates (no model needed); `extra`
/// is appended, `controller` replaces the controller table.
pub fn scenario_text(controller: &str, extra: &str) -> String {
    format!(
        r#"
name = "test"
description = "test scenario"
duration = 0.5
[robot]
links = 3
task = "x"
[coordinates]
analytic = "joint_subset"
joints = [2, 3]
[controller]
{controller}
[initial]
q0 = [1.2, 0.6, 0.4]
{extra}
"#
    )
}

/// Decoded messages of an MCAP file: (topic, schema name, JSON value).
pub fn read_mcap(path: &Path) -> Vec<(String, String, serde_json::Value)> {
    let bytes = std::fs::read(path).expect("read mcap");
    let mut out = Vec::new();
    for msg in mcap::MessageStream::new(&bytes).expect("valid mcap") {
        let msg = msg.expect("valid message");
        let schema = msg
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .expect("every channel has a schema");
        let v: serde_json::Value = serde_json::from_slice(&msg.data).expect("JSON message");
        out.push((msg.channel.topic.clone(), schema, v));
    }
    out
}
