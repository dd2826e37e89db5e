//! Scenarios that reference trained models, run with a random MLP saved by the core's
//! `save_weights` (so the tests do not depend on the trained files), and the refusal of a
//! model for another robot or task.

use crate::common::{read_mcap, repo, scenarios, temp_dir};
use osmc_core::coords::{Domain, Metric, Mlp, ModelMetadata, save_weights};
use osmc_core::{Task, planar::urdf::load_urdf};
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

/// A random 3-DoF model for task x whose metadata records `domain`.
fn model_with_domain(dir: &Path, domain: Domain) -> PathBuf {
    let chain = load_urdf(&repo().join("models/urdf/planar3.urdf"), None).expect("shipped URDF");
    let task = Task::parse("x").expect("task");
    let mlp = Mlp::random(&[3, 16, 8, 2], 9).expect("mlp");
    let mut meta = ModelMetadata::new(&chain, &task, Metric::InverseMass, serde_json::json!({}));
    meta.domain = Some(domain);
    let path = dir.join("with_domain.safetensors");
    save_weights(&path, &mlp, &meta).expect("save");
    path
}

fn domain_box(q_min: [f64; 3], q_max: [f64; 3]) -> Domain {
    Domain {
        q_min: q_min.to_vec(),
        q_max: q_max.to_vec(),
        min_sigma: 0.1,
        task_min: Some(vec![-0.3]),
        task_max: Some(vec![0.3]),
    }
}

/// The simulator flags states outside the model's domain: per `/state` sample, in the
/// metrics (first exit, the bound crossed, time outside) and as a warning in the summary;
/// the run goes on unless `limits.stop_outside_domain` asks to stop.
#[test]
fn leaving_the_domain_is_flagged_and_optionally_stops() {
    let dir = temp_dir("domain");
    let scenario = repo().join("scenarios/b_interleaved_3dof_zeta07.toml");
    let sc = scenario.display().to_string();
    // A box the initial configuration (q0 near (1.2, 0.6, 0.4)) lies in, but q2 ≤ 0.7 is left
    // as soon as the arm moves a little: the random ξ drive it around.
    let wide = model_with_domain(&dir, domain_box([-3.0, -3.0, -3.0], [3.0, 3.0, 3.0]));
    let res = osmc_sim::run_scenario_file(
        &scenario,
        &osmc_sim::RunOptions {
            model: Some(wide.clone()),
            duration: Some(0.2),
            ..Default::default()
        },
    )
    .expect("run");
    let d = res
        .metrics
        .domain
        .as_ref()
        .expect("a model with a domain is watched");
    assert!(
        d.stayed_inside && d.first_exit.is_none() && d.time_outside == 0.0,
        "{d:?}"
    );
    assert!(res.samples.iter().all(|s| s.in_domain));

    // q1 ≤ 0.5 excludes the initial configuration (q1 ≈ 1.2): flagged from t = 0 on.
    let narrow = model_with_domain(&dir, domain_box([-3.0, -3.0, -3.0], [0.5, 3.0, 3.0]));
    let out = dir.join("outside.mcap");
    let o = osmc(&[
        "simulate",
        &sc,
        "--model",
        &narrow.display().to_string(),
        "--duration",
        "0.2",
        "--out",
        &out.display().to_string(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "the run goes on by default: {stdout}");
    assert!(
        stdout.contains("warning: the state left the coordinates' domain at t = 0.000 s")
            && stdout.contains("q1 = "),
        "{stdout}"
    );
    let flags: Vec<bool> = read_mcap(&out)
        .iter()
        .filter(|(t, _, _)| t == "/state")
        .map(|(_, _, v)| v["in_domain"].as_bool().expect("in_domain logged"))
        .collect();
    assert!(!flags.is_empty() && flags.iter().all(|f| !f), "{flags:?}");
    let res = osmc_sim::run_scenario_file(
        &scenario,
        &osmc_sim::RunOptions {
            model: Some(narrow.clone()),
            duration: Some(0.2),
            ..Default::default()
        },
    )
    .expect("run");
    let d = res.metrics.domain.expect("watched");
    assert_eq!(d.first_exit, Some(0.0));
    assert!(
        d.first_reason
            .as_deref()
            .is_some_and(|r| r.contains("q1") && r.contains("0.5"))
    );
    assert!((d.time_outside - 0.2).abs() < 1e-9, "{}", d.time_outside);

    // With limits.stop_outside_domain the same start is refused as bad input (exit 2).
    let text = std::fs::read_to_string(&scenario).expect("read").replace(
        "[initial]",
        "[limits]\nstop_outside_domain = true\n\n[initial]",
    );
    let stop = dir.join("stop.toml");
    std::fs::write(
        &stop,
        text.replace("../models/", &format!("{}/models/", repo().display())),
    )
    .expect("write");
    let o = osmc(&[
        "simulate",
        &stop.display().to_string(),
        "--model",
        &narrow.display().to_string(),
        "--duration",
        "0.2",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside the coordinates' domain"));
}
