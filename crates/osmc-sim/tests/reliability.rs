//! Regression tests of faults and bad input that once crashed, hung, corrupted or
//! overwrote, end to end through the `osmc` binary: signals, size limits, full disks, and
//! the messages of bad input (output targets and concurrent runs: output_targets.rs).

use crate::common::{
    GOOD_CONTROLLER as CONTROLLER, files_in, osmc, scenario_text, status_of, stderr, temp_dir,
    write_scenario,
};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------- 5. signals

/// Starts a long run (through `sh` with SIGHUP ignored, as `nohup` does, when
/// `ignore_hup`) and waits until it is simulating.
#[cfg(unix)]
fn start_long_run(tag: &str, ignore_hup: bool) -> (std::process::Child, PathBuf) {
    let dir = temp_dir(tag);
    let text = scenario_text(CONTROLLER, "").replace("duration = 0.5", "duration = 5000.0");
    let sc = write_scenario(&dir, &text);
    let out = dir.join("long.mcap");
    let args = [
        "simulate".to_string(),
        sc.display().to_string(),
        "--out".to_string(),
        out.display().to_string(),
    ];
    let mut cmd = if ignore_hup {
        // `trap '' HUP` sets SIG_IGN, which exec passes on, exactly like nohup.
        let mut c = Command::new("sh");
        c.args([
            "-c",
            "trap '' HUP; exec \"$0\" \"$@\"",
            env!("CARGO_BIN_EXE_osmc"),
        ]);
        c
    } else {
        Command::new(env!("CARGO_BIN_EXE_osmc"))
    };
    // The test sends SIGINT as Ctrl-C would; a shell that started the suite in the background
    // set it to ignored, which the run would inherit and keep (as under `nohup`). The child
    // gets the default disposition back, between fork and exec.
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: signal(2) is async-signal-safe, as code between fork and exec must be.
        #[allow(unsafe_code)]
        unsafe {
            cmd.pre_exec(|| {
                libc::signal(libc::SIGINT, libc::SIG_DFL);
                Ok(())
            });
        }
    }
    let child = cmd
        .args(args)
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait until the temporary has grown past its header: the loop is running.
    let start = Instant::now();
    loop {
        let grown = files_in(&dir).iter().any(|f| {
            f.ends_with(".partial")
                && std::fs::metadata(dir.join(f)).is_ok_and(|m| m.len() > 200_000)
        });
        if grown || start.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    (child, out)
}

#[cfg(unix)]
fn send(child: &std::process::Child, signal: &str) {
    let killed = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
}

/// Waits for the end of `child` (at most 30 s): its exit code and stderr.
#[cfg(unix)]
fn wait_for(mut child: std::process::Child, what: &str) -> (Option<i32>, String) {
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        assert!(Instant::now() < deadline, "{what}: the run did not stop");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut err);
    }
    (status.code(), err)
}

/// Starts a long run, waits until it is simulating, sends `signal`, and returns the exit
/// code and the log.
#[cfg(unix)]
fn interrupt_run(tag: &str, signal: &str) -> (Option<i32>, String, PathBuf) {
    let (child, out) = start_long_run(tag, false);
    send(&child, signal);
    let (code, err) = wait_for(child, signal);
    (code, err, out)
}

/// Under `nohup` (SIGHUP inherited as ignored) a hang-up does not end the run; SIGTERM
/// still does.
#[cfg(unix)]
#[test]
fn an_inherited_ignored_sighup_stays_ignored() {
    let (mut child, out) = start_long_run("rel-nohup", true);
    send(&child, "-HUP");
    std::thread::sleep(Duration::from_millis(400));
    assert!(
        child.try_wait().expect("wait").is_none(),
        "SIGHUP ended a run that inherited SIGHUP as ignored"
    );
    send(&child, "-TERM");
    let (code, err) = wait_for(child, "SIGTERM");
    assert_eq!(code, Some(143), "{err}");
    assert_eq!(status_of(&out)["status"], "interrupted");
}

#[cfg(unix)]
#[test]
fn sigint_and_sigterm_finish_the_log_as_interrupted() {
    for (signal, code, name) in [("-INT", 130, "SIGINT"), ("-TERM", 143, "SIGTERM")] {
        let (got, err, out) = interrupt_run(&format!("rel-sig{}", &signal[1..]), signal);
        assert_eq!(got, Some(code), "{signal}: {err}");
        assert!(err.contains("interrupted"), "{err}");
        let st = status_of(&out);
        assert_eq!(st["status"], "interrupted", "{st}");
        assert!(
            st["reason"].as_str().is_some_and(|r| r.contains(name)),
            "{st}"
        );
        let t = st["t"].as_f64().expect("t");
        assert!(t > 0.0 && t < 5000.0, "{t}");
        let dir = out.parent().expect("dir");
        assert!(
            !files_in(dir).iter().any(|f| f.ends_with(".partial")),
            "{:?}",
            files_in(dir)
        );
    }
}

// ---------------------------------------------------------------- 10. size limits

#[test]
fn absurd_step_counts_are_refused_naming_the_limit() {
    let dir = temp_dir("rel-steps");
    let tiny =
        scenario_text(CONTROLLER, "").replace("duration = 0.5", "duration = 0.5\nstep = 1e-300");
    let sc = write_scenario(&dir, &tiny);
    let o = osmc(&["simulate", &sc.display().to_string(), "--no-log"], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("MAX_STEPS") && err.contains("step"), "{err}");

    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let sc_s = sc.display().to_string();
    let start = Instant::now();
    let o = osmc(&["simulate", &sc_s, "--duration", "1e15", "--no-log"], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--duration") && err.contains("MAX_STEPS"),
        "{err}"
    );
    assert!(start.elapsed() < Duration::from_secs(20));

    let o = osmc(
        &["simulate", &sc_s, "--duration", "0.0004", "--no-log"],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("shorter than one step"), "{err}");
}

// ---------------------------------------------------------------- 11. kinematic bound

#[test]
fn the_kinematic_loop_enforces_the_joint_velocity_bound() {
    let dir = temp_dir("rel-kinematic");
    let text = r#"
name = "kin"
duration = 2.0
step = 0.01
[robot]
links = 4
task = "xy"
[coordinates]
analytic = "joint_subset"
joints = [3, 4]
[controller]
kind = "kinematic"
stiffness_x = 1e4
stiffness_xi = 1.0
[initial]
q0 = [0.3, 0.4, 0.5, 0.6]
[[schedule]]
t = 0.1
dx = [0.2, 0.1]
"#;
    let sc = write_scenario(&dir, text);
    let o = osmc(
        &["simulate", &sc.display().to_string(), "--out", "k.mcap"],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("max_joint_velocity"), "{err}");
    let st = status_of(&dir.join("k.mcap"));
    assert_eq!(st["status"], "failed");
}

// ---------------------------------------------------------------- full disk

/// A write error (here: the file-size limit, EFBIG, with SIGXFSZ ignored — the same path as
/// ENOSPC) ends with exit 1, the OS cause in the message, no target and no temporary.
#[cfg(unix)]
#[test]
fn a_write_error_names_the_os_cause_and_leaves_nothing_behind() {
    let dir = temp_dir("rel-full");
    let text = scenario_text(CONTROLLER, "").replace("duration = 0.5", "duration = 20.0");
    let sc = write_scenario(&dir, &text);
    let cmd = format!(
        "trap '' XFSZ; ulimit -f 64; exec '{}' simulate '{}' --out full.mcap",
        env!("CARGO_BIN_EXE_osmc"),
        sc.display()
    );
    let o = Command::new("sh")
        .args(["-c", &cmd])
        .current_dir(&dir)
        .output()
        .expect("sh");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("os error"), "the OS cause is named: {err}");
    assert!(err.contains("full.mcap"), "{err}");
    assert_eq!(files_in(&dir), vec!["scenario.toml".to_string()]);
}

// ---------------------------------------------------------------- 13/14. bad input

#[test]
fn values_that_were_accepted_although_wrong_are_refused() {
    let base = scenario_text(CONTROLLER, "");
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "min-sigma",
            format!("{base}\n[limits]\nmin_sigma = -1\n"),
            "limits.min_sigma",
            ">= 0",
        ),
        (
            "settle",
            format!("{base}\n[metrics]\nsettle_fraction = -1\nsettle_abs = nan\n"),
            "metrics.settle_fraction",
            ">= 0",
        ),
        (
            "settle-abs",
            format!("{base}\n[metrics]\nsettle_abs = nan\n"),
            "metrics.settle_abs",
            "NaN",
        ),
        (
            "log-every",
            format!("{base}\n[log]\nevery = 0.0015\n"),
            "log.every",
            "not a multiple",
        ),
        (
            "late-schedule",
            format!("{base}\n[[schedule]]\nt = 3.0\ndx = [0.1]\n"),
            "schedule[0].t",
            "after the end",
        ),
        (
            "task-space",
            base.replace("task = \"x\"", "task = \" x\""),
            "robot.task",
            "white space",
        ),
        (
            "duplicate-joints",
            base.replace("joints = [2, 3]", "joints = [2, 2]"),
            "coordinates.joints[1]",
            "joint 2 is listed twice",
        ),
        (
            "huge-number",
            base.replace("duration = 0.5", "duration = -1e300"),
            "duration",
            "-1e300",
        ),
        (
            "zero-mass",
            base.replace(
                "links = 3",
                "lengths = [0.4, 0.3, 0.3]\nmasses = [1.0, 0.0, 1.0]",
            ),
            "robot.masses",
            "masses",
        ),
        (
            "one-or-many-type",
            base.replace("stiffness_x = 50.0", "stiffness_x = \"a\""),
            "controller.stiffness_x",
            "a number or a list of numbers",
        ),
        (
            "one-or-many-len",
            base.replace("stiffness_x = 50.0", "stiffness_x = [1.0, 2.0]"),
            "controller.stiffness_x",
            "expected one value",
        ),
        (
            "square-task",
            format!("{base}\n[square]\nside = 0.1\nperiod = 1.0\ncycles = 1\n"),
            "square",
            "not \"x\"",
        ),
    ];
    for (tag, text, field, words) in cases {
        let dir = temp_dir(&format!("rel-bad-{tag}"));
        let sc = write_scenario(&dir, &text);
        let o = osmc(
            &["simulate", &sc.display().to_string(), "--out", "o.mcap"],
            &dir,
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
        assert!(err.contains(field), "{tag}: {err} should name {field}");
        assert!(err.contains(words), "{tag}: {err} should say {words}");
        for internal in ["untagged", "OneOrMany", "Task {", "1 or 1", "000000000000"] {
            assert!(!err.contains(internal), "{tag}: Rust internals in {err}");
        }
        assert!(!dir.join("o.mcap").exists(), "{tag}");
    }
}

// ---------------------------------------------------------------- 13/14. divergence

/// With the limits disabled (a huge velocity bound, min_sigma = 0) a divergence used to
/// log `null`s in /state and to blame "J_a singular" for a failed RK4 stage.
#[test]
fn a_divergence_with_limits_disabled_logs_no_nulls_and_names_the_rk4_stage() {
    let dir = temp_dir("rel-nulls");
    let ctrl = r#"kind = "augmented_impedance"
stiffness_x = 1.0e8
stiffness_xi = 1.0e8
damping_ratio = 0.0"#;
    let text = scenario_text(
        ctrl,
        "[[schedule]]\nt = 0.01\ndx = [0.05]\n[limits]\nmax_joint_velocity = 1e308\nmin_sigma = 0.0\n",
    );
    let sc = write_scenario(&dir, &text);
    let o = osmc(
        &["simulate", &sc.display().to_string(), "--out", "n.mcap"],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("RK4 step") || err.contains("is not finite"),
        "{err}"
    );
    let path = dir.join("n.mcap");
    assert_eq!(status_of(&path)["status"], "failed");
    let bytes = std::fs::read(&path).expect("read");
    let mut states = 0;
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if m.channel.topic == "/state" {
            states += 1;
            let text = String::from_utf8_lossy(&m.data).to_string();
            assert!(!text.contains("null"), "a /state sample holds null: {text}");
        }
    }
    assert!(states > 0);

    // The reproducer that logged nulls: a passive arm with a huge (but within the disabled
    // bound) initial velocity, whose kinetic energy overflows at t = 0.
    let text = r#"
name = "pas"
duration = 0.1
[robot]
links = 3
task = "x"
[coordinates]
[controller]
kind = "passive"
[initial]
q0 = [1.2, 0.6, 0.4]
qd0 = [1e160, 0.0, 0.0]
[limits]
max_joint_velocity = 1e308
min_sigma = 0.0
"#;
    let sc = write_scenario(&dir, text);
    let o = osmc(
        &["simulate", &sc.display().to_string(), "--out", "p.mcap"],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not finite"), "{err}");
    let path = dir.join("p.mcap");
    assert_eq!(status_of(&path)["status"], "failed");
    let bytes = std::fs::read(&path).expect("read");
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if m.channel.topic != "/state" && m.channel.topic != "/arm" {
            continue; // the metrics may say null for "not available" (E(0) of this run)
        }
        let text = String::from_utf8_lossy(&m.data).to_string();
        assert!(
            !text.contains("null"),
            "{} holds null: {text}",
            m.channel.topic
        );
    }
}

/// /dev/zero as a scenario or as a model is refused (it used to be read for ever).
#[cfg(unix)]
#[test]
fn endless_input_files_are_refused_not_read_for_ever() {
    let dir = temp_dir("rel-zero");
    let o = osmc(&["simulate", "/dev/zero", "--no-log"], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not a regular file (a character device)"),
        "{err}"
    );
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let o = osmc(
        &[
            "simulate",
            &sc.display().to_string(),
            "--model",
            "/dev/zero",
            "--no-log",
        ],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not a regular file (a character device)"),
        "{err}"
    );
    let o = osmc(&["inspect", "/dev/zero"], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
}

/// A sweep whose every run diverges exits 1, and its failed rows carry NaN (not 0, a
/// perfect run) for the peaks and settling times.
#[test]
fn a_sweep_of_failed_runs_fails_and_reports_no_perfect_rows() {
    let dir = temp_dir("rel-sweep-failed");
    let text = scenario_text(
        CONTROLLER,
        "[[schedule]]\nt = 0.01\ndx = [0.2]\n[limits]\nmax_joint_velocity = 1e-6",
    );
    let sc = write_scenario(&dir, &text);
    let out = dir.join("sweep.csv");
    let o = osmc(
        &[
            "sweep",
            &sc.display().to_string(),
            "--samples",
            "3",
            "--jobs",
            "1",
            "--duration",
            "0.05",
            "--out",
            &out.display().to_string(),
        ],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("every one of the 3 runs failed"), "{err}");
    let table = std::fs::read_to_string(&out).expect("table");
    let header: Vec<&str> = table.lines().next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    for line in table.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[col("status")], "failed", "{line}");
        for name in [
            "peak_task_deviation",
            "peak_self_deviation",
            "max_settling_time",
        ] {
            assert_eq!(cells[col(name)], "NaN", "{name}: {line}");
        }
    }
}
