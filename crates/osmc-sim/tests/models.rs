//! Scenarios that reference trained models, run with a random MLP saved by the core's
//! `save_weights` (so the tests do not depend on the trained files), and the refusal of a
//! model for another robot or task.

mod common;

use common::{read_mcap, repo, scenarios, temp_dir};
use osmc_core::coords::{Metric, Mlp, ModelMetadata, save_weights};
use osmc_core::{Task, urdf::load_urdf};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Seeded random network n → 16 → 8 → r saved for the robot of `urdf` and `task`.
fn random_model(dir: &Path, urdf: &str, task: &str, metric: Metric, seed: u64) -> PathBuf {
    let chain = load_urdf(&repo().join(urdf), None).expect("shipped URDF");
    let task = Task::parse(task).expect("task");
    let n = chain.dof();
    let r = n - task.dim();
    let mlp = Mlp::random(&[n, 16, 8, r], seed).expect("mlp");
    let meta = ModelMetadata::new(
        &chain,
        &task,
        metric,
        serde_json::json!({"note": "random test model"}),
    );
    let path = dir.join(format!("random_{n}dof_{task}_{seed}.safetensors"));
    save_weights(&path, &mlp, &meta).expect("save");
    path
}

fn osmc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_osmc"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("run osmc")
}

/// Every shipped scenario that references a model runs briefly with a random model of the
/// right robot and task in its place.
#[test]
fn model_scenarios_run_with_a_random_model() {
    let dir = temp_dir("models");
    let m3 = random_model(
        &dir,
        "models/urdf/planar3.urdf",
        "x",
        Metric::InverseMass,
        5,
    );
    let m4 = random_model(&dir, "models/urdf/planar4.urdf", "xy", Metric::Identity, 4);
    let mut ran = 0;
    for entry in std::fs::read_dir(scenarios()).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("read");
        let model = if text.contains("m5_3dof_x_inverse_mass") {
            &m3
        } else if text.contains("m4_4dof_xy_identity") {
            &m4
        } else {
            continue;
        };
        let out = dir.join(format!(
            "{}.mcap",
            path.file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default()
        ));
        let o = osmc(&[
            "simulate",
            &path.display().to_string(),
            "--model",
            &model.display().to_string(),
            "--out",
            &out.display().to_string(),
            "--duration",
            "0.3",
        ]);
        assert!(
            o.status.success(),
            "{}: {}{}",
            path.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        let msgs = read_mcap(&out);
        let state = msgs
            .iter()
            .find(|(t, _, _)| t == "/state")
            .expect("state messages");
        let n_xi = state.2["xi"].as_array().map(|a| a.len()).unwrap_or(0);
        assert!(n_xi >= 1, "{}: xi logged", path.display());
        ran += 1;
    }
    assert!(ran >= 8, "expected the (a)-(f) model scenarios, ran {ran}");
}

#[test]
fn model_for_another_robot_or_task_exits_two() {
    let dir = temp_dir("wrong-model");
    let wrong_task = random_model(
        &dir,
        "models/urdf/planar3.urdf",
        "y",
        Metric::InverseMass,
        1,
    );
    let wrong_robot = random_model(
        &dir,
        "models/urdf/planar4.urdf",
        "x",
        Metric::InverseMass,
        2,
    );
    let sc = scenarios().join("b_interleaved_3dof_zeta07.toml");
    for (model, needle) in [(&wrong_task, "task"), (&wrong_robot, "4-joint")] {
        let o = osmc(&[
            "simulate",
            &sc.display().to_string(),
            "--model",
            &model.display().to_string(),
            "--no-log",
        ]);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("coordinates.model") && err.contains(needle),
            "{err}"
        );
        assert!(
            err.contains(&model.display().to_string()),
            "names the file: {err}"
        );
    }
}

#[test]
fn inspect_prints_the_metadata() {
    let dir = temp_dir("inspect");
    let m = random_model(
        &dir,
        "models/urdf/planar3.urdf",
        "x",
        Metric::InverseMass,
        3,
    );
    let o = osmc(&["inspect", &m.display().to_string()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "3 joints",
        "task         x",
        "inverse_mass",
        "[3, 16, 8, 2]",
        "random test model",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let o = osmc(&["inspect", "no/such/model.safetensors"]);
    assert_eq!(o.status.code(), Some(2));
}
