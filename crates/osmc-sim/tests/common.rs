//! Shared fixtures of the integration tests.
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

/// Writes `text` as `scenario.toml` in `dir`.
pub fn write_scenario(dir: &Path, text: &str) -> PathBuf {
    let f = dir.join("scenario.toml");
    std::fs::write(&f, text).expect("write scenario");
    f
}

/// Opens a log the way the standard readers do: the summary and footer must be there
/// (a `.partial` of a killed process has neither), and every message must decode.
/// Returns the `/status` message.
pub fn status_of(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).expect("read log");
    let summary = mcap::Summary::read(&bytes)
        .expect("the log has a valid footer")
        .expect("the log has a summary");
    assert!(!summary.channels.is_empty());
    let mut status = None;
    for m in mcap::MessageStream::new(&bytes).expect("valid mcap") {
        let m = m.expect("valid message");
        if m.channel.topic == "/status" {
            status = Some(serde_json::from_slice(&m.data).expect("JSON status"));
        }
    }
    status.expect("a /status message")
}

/// Names of the files in `dir` (to find left-over temporaries).
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string()))
        .collect();
    v.sort();
    v
}

pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}
