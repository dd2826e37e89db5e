//! The `osmc` binary end to end: exit codes, messages, logs.

use crate::common;

use crate::common::{
    GOOD_CONTROLLER, files_in, osmc, read_mcap, scenario_text, scenarios, stderr, temp_dir,
};
use std::process::Output;

/// Writes `text` as a scenario and runs `osmc simulate` on it.
fn simulate_text(tag: &str, text: &str, extra_args: &[&str]) -> (Output, std::path::PathBuf) {
    let dir = temp_dir(tag);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).expect("write scenario");
    let out = dir.join("run.mcap");
    let file_s = file.display().to_string();
    let out_s = out.display().to_string();
    let mut args = vec!["simulate", file_s.as_str(), "--out", out_s.as_str()];
    args.extend_from_slice(extra_args);
    (osmc(&args, &dir), out)
}

#[test]
fn scenarios_lists_every_shipped_file() {
    let o = osmc(&["scenarios"], &common::repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let n_files = std::fs::read_dir(scenarios())
        .expect("scenarios/")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "toml"))
        })
        .count();
    assert!(
        n_files >= 12,
        "expected the shipped scenarios, found {n_files}"
    );
    assert_eq!(text.lines().count(), n_files, "{text}");
    assert!(!text.contains("invalid"), "{text}");
}

#[test]
fn good_run_exits_zero_and_writes_log() {
    let (o, out) = simulate_text("good", &scenario_text(GOOD_CONTROLLER, ""), &["--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json prints JSON");
    assert_eq!(v["status"], "ok");
    assert!(v["metrics"]["phases"].is_array());
    let msgs = read_mcap(&out);
    assert!(
        msgs.iter()
            .any(|(t, s, _)| t == "/state" && s == "osmc.State")
    );
    assert!(
        msgs.iter()
            .any(|(t, s, _)| t == "/arm" && s == "foxglove.SceneUpdate")
    );
    assert!(!out.with_extension("mcap.partial").exists());
}

/// Each bad input: exit code 2 and one line naming the file, the field and the problem.
#[test]
fn bad_inputs_exit_two_with_the_field() {
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown-key",
            scenario_text(&format!("{GOOD_CONTROLLER}\nzeta = 0.5"), ""),
            "controller.zeta",
        ),
        (
            "wrong-type",
            scenario_text(GOOD_CONTROLLER, "").replace("duration = 0.5", "duration = \"long\""),
            "duration",
        ),
        (
            "missing-urdf",
            scenario_text(GOOD_CONTROLLER, "")
                .replace("links = 3", "urdf = \"nowhere/robot.urdf\""),
            "robot.urdf",
        ),
        (
            "missing-model",
            scenario_text(GOOD_CONTROLLER, "").replace(
                "analytic = \"joint_subset\"\njoints = [2, 3]",
                "model = \"nowhere/model.safetensors\"",
            ),
            "coordinates.model",
        ),
        (
            "coords-for-another-robot",
            scenario_text(GOOD_CONTROLLER, "").replace("joints = [2, 3]", "joints = [2]"),
            "coordinates.joints",
        ),
        (
            "bad-task",
            scenario_text(GOOD_CONTROLLER, "").replace("task = \"x\"", "task = \"xz\""),
            "robot.task",
        ),
        (
            "wrong-q0-length",
            scenario_text(GOOD_CONTROLLER, "").replace("q0 = [1.2, 0.6, 0.4]", "q0 = [1.2, 0.6]"),
            "initial.q0",
        ),
        (
            "feedforward-without-prefilter",
            scenario_text(
                &GOOD_CONTROLLER.replace("augmented_impedance", "augmented_feedforward"),
                "",
            ),
            "prefilter",
        ),
    ];
    for (tag, text, field) in cases {
        let (o, out) = simulate_text(tag, &text, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
        assert_eq!(
            err.trim().lines().count(),
            1,
            "{tag}: one line expected: {err}"
        );
        assert!(err.contains(field), "{tag}: {err} should name {field}");
        assert!(!out.exists(), "{tag}: no log for bad input");
    }
}

#[test]
fn missing_scenario_file_exits_two() {
    let dir = temp_dir("nofile");
    let o = osmc(&["simulate", "does-not-exist.toml"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("does-not-exist.toml"));
}

/// A run that diverges (stiffness far beyond what RK4 at 1 ms can integrate, no damping):
/// exit 1 with the time and the reason, and a finished, readable log up to the failure.
#[test]
fn divergent_run_exits_one_and_keeps_a_readable_log() {
    let ctrl = r#"kind = "augmented_impedance"
stiffness_x = 1.0e8
stiffness_xi = 1.0e8
damping_ratio = 0.0"#;
    let text = scenario_text(ctrl, "[[schedule]]\nt = 0.01\ndx = [0.05]\n");
    let (o, out) = simulate_text("diverge", &text, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("run failed at t ="), "{err}");
    let msgs = read_mcap(&out);
    let states: Vec<_> = msgs.iter().filter(|(t, _, _)| t == "/state").collect();
    assert!(!states.is_empty(), "the log keeps what was simulated");
    let status = msgs
        .iter()
        .find(|(t, _, _)| t == "/status")
        .expect("a /status message");
    assert_eq!(status.2["status"], "failed");
    let last_t = states
        .last()
        .map(|(_, _, v)| v["t"].as_f64().unwrap_or(f64::NAN))
        .unwrap_or(f64::NAN);
    assert!(
        last_t < 0.5,
        "failed before the end, last sample at {last_t}"
    );
}

#[test]
fn sweep_writes_its_table_and_refuses_a_bad_target_before_running() {
    let dir = temp_dir("sweep");
    let table = dir.join("t.csv");
    let scen = scenarios().join("b_interleaved_3dof_zeta07.toml");
    let (scen_s, table_s) = (scen.display().to_string(), table.display().to_string());
    let args = [
        "sweep",
        &scen_s,
        "--samples",
        "3",
        "--spread",
        "0.1",
        "--duration",
        "6.5",
        "--out",
        &table_s,
    ];
    let o = osmc(&args, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&table).expect("table written");
    assert_eq!(text.lines().count(), 4, "{text}");
    assert!(text.starts_with("run,q0_1,q0_2,q0_3,status,coupling_per_rad"));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("3 runs (0 failed") && out.contains("runs/s"),
        "{out}"
    );
    // A directory as the table: refused at once (exit 2, naming --out), nothing simulated.
    let d = dir.display().to_string();
    let o = osmc(&["sweep", &scen_s, "--samples", "1000", "--out", &d], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    let o = osmc(&["sweep", &scen_s, "--samples", "0"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--samples"), "{}", stderr(&o));
    // A count past the limit (once an out-of-memory abort), a NaN duration and a model that
    // does not load (once tables of failed rows): exit 2 naming the culprit, no table.
    let junk = dir.join("junk.safetensors");
    std::fs::write(&junk, "not a model").expect("write");
    let junk_s = junk.display().to_string();
    for (extra, culprit) in [
        (&["--samples", "99999999999"][..], "MAX_SWEEP_RUNS"),
        (&["--duration", "nan"][..], "--duration"),
        (&["--model", &junk_s][..], "junk.safetensors"),
    ] {
        let bad = dir.join("bad.csv");
        let bad_s = bad.display().to_string();
        let mut a = vec!["sweep", &scen_s, "--out", &bad_s];
        a.extend_from_slice(extra);
        let o = osmc(&a, &dir);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(culprit), "{extra:?}: {}", stderr(&o));
        assert!(!bad.exists(), "{extra:?} wrote a table");
    }
    assert!(files_in(&dir).iter().all(|f| !f.ends_with(".partial")));
}

/// `osmc integrability`: one task coordinate is involutive (exit 0, one line, the JSON
/// figures), the Panda's pose task is not, and bad input exits 2 naming the argument.
#[test]
fn integrability_reports_the_verdict_and_refuses_bad_input() {
    let dir = temp_dir("integrability");
    let urdf = common::repo().join("models/urdf");
    let planar = urdf.join("planar3.urdf").display().to_string();
    let json = dir.join("r.json");
    let json_s = json.display().to_string();
    let o = osmc(
        &[
            "integrability",
            &planar,
            "--task",
            "x",
            "--samples",
            "10",
            "--json",
            &json_s,
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(
        text.contains("involutive: exact orthogonal coordinates exist locally")
            && text.contains("augmented_impedance"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("--json written"))
            .expect("JSON");
    assert_eq!(v["involutive"], true);
    assert_eq!(v["max"], 0.0);
    assert_eq!(v["samples"], 10);
    assert_eq!(
        (v["task"].as_str(), v["metric"].as_str()),
        (Some("x"), Some("inverse_mass"))
    );

    let panda = urdf.join("panda.urdf").display().to_string();
    let o = osmc(
        &[
            "integrability",
            &panda,
            "--tip",
            "panda_hand_tcp",
            "--task",
            "pose",
            "--metric",
            "identity",
            "--samples",
            "5",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("A = I") && text.contains("not involutive") && text.contains("nullspace"),
        "{text}"
    );

    for (args, culprit) in [
        (&["--task", "xq"][..], "\"xq\""),
        (&["--task", "xyz"][..], "\"xyz\""),
        (&[][..], "--task"),
        (&["--task", "xy", "--samples", "0"][..], "--samples"),
        (&["--task", "xy", "--metric", "mass"][..], "mass"),
    ] {
        let mut a = vec!["integrability", planar.as_str()];
        a.extend_from_slice(args);
        let o = osmc(&a, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(culprit), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    let o = osmc(&["integrability", "no/such.urdf", "--task", "x"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no/such.urdf"), "{}", stderr(&o));
}

/// Runs `osmc` with `args` in `cwd`, killed after 20 s: a hang is a failure, not a stuck
/// suite.
#[cfg(unix)]
fn osmc_bounded(args: &[&str], cwd: &std::path::Path) -> Output {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_osmc"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(std::time::Duration::from_secs(20)) {
        Ok(o) => o.expect("output"),
        Err(_) => {
            let _ = std::process::Command::new("kill")
                .args(["-KILL", &id.to_string()])
                .status();
            panic!("osmc {args:?} did not finish within 20 s");
        }
    }
}

/// A FIFO given as scenario, URDF or model (or lying in a scenario directory) is refused
/// up front as not a regular file; opening it would block for ever.
#[cfg(unix)]
#[test]
fn fifo_inputs_are_refused_without_blocking() {
    let dir = temp_dir("cli-fifo-in");
    for name in ["f.toml", "f.urdf", "f.safetensors"] {
        let made = std::process::Command::new("mkfifo")
            .arg(dir.join(name))
            .status()
            .expect("mkfifo");
        assert!(made.success());
    }
    let planar = scenario_text(GOOD_CONTROLLER, "").replace("links = 3", "urdf = \"f.urdf\"");
    std::fs::write(dir.join("urdf.toml"), planar).expect("write");
    let good = dir.join("good.toml");
    std::fs::write(&good, scenario_text(GOOD_CONTROLLER, "")).expect("write");
    let good_s = good.display().to_string();
    let cases: [(&[&str], &str); 4] = [
        (&["simulate", "f.toml", "--no-log"], "f.toml"),
        (&["simulate", "urdf.toml", "--no-log"], "f.urdf"),
        (
            &["simulate", &good_s, "--model", "f.safetensors", "--no-log"],
            "f.safetensors",
        ),
        (&["inspect", "f.safetensors"], "f.safetensors"),
    ];
    for (args, culprit) in cases {
        let o = osmc_bounded(args, &dir);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("not a regular file (a FIFO)") && err.contains(culprit),
            "{args:?}: {err}"
        );
    }
    let o = osmc_bounded(&["scenarios", "--dir", "."], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let listing = String::from_utf8_lossy(&o.stdout);
    assert!(listing.contains("not a regular file"), "{listing}");
}

/// A failed write to stdout is an error message and exit 1 (a full disk), or a quiet end
/// (a closed pipe), never a panic.
#[cfg(unix)]
#[test]
fn stdout_failures_do_not_panic() {
    let dir = temp_dir("cli-stdout");
    let model = common::repo().join("models/m5_3dof_x_inverse_mass/model.safetensors");
    let model_s = model.display().to_string();
    for args in [vec!["inspect", model_s.as_str()], vec!["scenarios"]] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_osmc"))
            .args(&args)
            .current_dir(common::repo())
            .stdout(full)
            .output()
            .expect("run");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("stdout") && err.contains("No space left") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_osmc"))
            .args(&args)
            .current_dir(common::repo())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn");
        drop(child.stdout.take());
        let o = child.wait_with_output().expect("wait");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let _ = dir;
}

/// A model path is a weight file or a model directory (the trainer's `--out DIR`): `inspect`
/// and `--model` read `DIR/model.safetensors`; a directory without one is refused by name.
#[test]
fn a_model_directory_names_its_weight_file() {
    let repo = common::repo();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_osmc"))
            .args(args)
            .current_dir(&repo)
            .output()
            .expect("run")
    };
    let dir = run(&["inspect", "models/m5_3dof_x_inverse_mass"]);
    let file = run(&["inspect", "models/m5_3dof_x_inverse_mass/model.safetensors"]);
    assert_eq!(dir.status.code(), Some(0), "{}", stderr(&dir));
    let body = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .skip(1) // the first line names the path given
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&dir), body(&file));
    let sim = run(&[
        "simulate",
        "scenarios/b_interleaved_3dof_zeta07.toml",
        "--model",
        "models/m5_3dof_x_inverse_mass",
        "--duration",
        "0.01",
        "--no-log",
    ]);
    assert_eq!(sim.status.code(), Some(0), "{}", stderr(&sim));
    let empty = temp_dir("cli-model-dir");
    let o = run(&["inspect", &empty.display().to_string()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("model.safetensors"), "{err}");
}

/// The URDF a model records is relative to the model's directory: a model directory moved
/// together with its URDF (as `models/` is laid out) still finds it, from any working directory.
#[test]
fn a_model_finds_its_urdf_relative_to_itself() {
    let repo = common::repo();
    let dir = temp_dir("cli-model-urdf");
    std::fs::create_dir_all(dir.join("robots/m")).expect("mkdir");
    std::fs::create_dir_all(dir.join("robots/urdf")).expect("mkdir");
    std::fs::copy(
        repo.join("models/panda_pose_inverse_mass/model.safetensors"),
        dir.join("robots/m/model.safetensors"),
    )
    .expect("copy model");
    let run = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_osmc"))
            .args(["integrability", "robots/m", "--samples", "2"])
            .current_dir(&dir)
            .output()
            .expect("run")
    };
    let o = run();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("urdf/panda.urdf"), "{err}");
    std::fs::copy(
        repo.join("models/urdf/panda.urdf"),
        dir.join("robots/urdf/panda.urdf"),
    )
    .expect("copy urdf");
    let o = run();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
