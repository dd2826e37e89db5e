//! Output targets of the `osmc` binary, end to end: what is refused and left alone
//! (FIFOs, devices, directories, planted symlinks), what is replaced by a whole log, and
//! concurrent runs writing the same log.

use crate::common::{
    GOOD_CONTROLLER as CONTROLLER, files_in, is_root, osmc, scenario_text, status_of, stderr,
    temp_dir, write_scenario,
};
use std::process::{Command, Stdio};

// ---------------------------------------------------------------- 1. non-regular targets

#[test]
fn a_fifo_a_device_or_a_directory_as_out_is_refused_and_left_alone() {
    let dir = temp_dir("rel-fifo");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let sc_s = sc.display().to_string();
    let fifo = dir.join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success(), "mkfifo failed");
    let mut targets = vec![(fifo.clone(), "FIFO"), (dir.join("sub"), "directory")];
    std::fs::create_dir(dir.join("sub")).expect("mkdir");
    // A device node (a copy of /dev/null, char 1:3) can only be made as root.
    let null = dir.join("null");
    if is_root() {
        let ok = Command::new("mknod")
            .arg(&null)
            .args(["c", "1", "3"])
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            targets.push((null.clone(), "character device"));
        } else {
            eprintln!(
                "SKIPPED the device-node case: mknod failed although running as root (no CAP_MKNOD in this container)"
            );
        }
    } else {
        eprintln!(
            "SKIPPED the device-node case: not running as root, cannot mknod; the FIFO case covers non-regular files"
        );
    }
    for (target, kind) in targets {
        let t = target.display().to_string();
        let o = osmc(
            &["simulate", &sc_s, "--duration", "0.05", "--out", &t],
            &dir,
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{kind}: {err}");
        assert!(err.contains(kind) && err.contains("--out"), "{kind}: {err}");
        let md = std::fs::metadata(&target).expect("still there");
        assert!(!md.is_file(), "{kind} was replaced by a regular file");
    }
    assert!(
        !files_in(&dir).iter().any(|f| f.ends_with(".partial")),
        "{:?}",
        files_in(&dir)
    );
}

#[test]
fn a_regular_out_file_is_replaced_by_a_whole_log() {
    let dir = temp_dir("rel-replace");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let out = dir.join("x.mcap");
    std::fs::write(&out, b"old content").expect("write");
    let o = osmc(
        &[
            "simulate",
            &sc.display().to_string(),
            "--duration",
            "0.05",
            "--out",
            &out.display().to_string(),
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(status_of(&out)["status"], "ok");
}

#[test]
fn a_file_as_the_out_directory_is_named() {
    let dir = temp_dir("rel-afile");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    std::fs::write(dir.join("afile"), b"x").expect("write");
    let o = osmc(
        &[
            "simulate",
            &sc.display().to_string(),
            "--out",
            "afile/x.mcap",
        ],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("afile exists and is not a directory"), "{err}");
    assert!(!err.contains("File exists"), "{err}");
}

// ---------------------------------------------------------------- 2. planted symlinks

#[cfg(unix)]
#[test]
fn a_planted_partial_symlink_is_not_followed() {
    let dir = temp_dir("rel-symlink");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let victim = dir.join("victim");
    std::fs::write(&victim, b"precious").expect("write");
    // The old fixed temporary name, and a guess at the new naming scheme.
    std::os::unix::fs::symlink(&victim, dir.join("x.mcap.partial")).expect("symlink");
    std::os::unix::fs::symlink(&victim, dir.join(".x.mcap.partial")).expect("symlink");
    let o = osmc(
        &[
            "simulate",
            &sc.display().to_string(),
            "--duration",
            "0.05",
            "--out",
            "x.mcap",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&victim).expect("victim"), b"precious");
    assert_eq!(status_of(&dir.join("x.mcap"))["status"], "ok");
}

// ---------------------------------------------------------------- 3. scenario names

#[test]
fn scenario_names_that_are_not_plain_file_names_are_refused() {
    for (tag, name) in [
        ("dotdot", "../x"),
        ("abs", "<outside>/x"),
        ("empty", ""),
        ("hidden", ".x"),
        ("nul", "a\\u0000b"),
        ("newline", "a\\nb"),
    ] {
        let dir = temp_dir(&format!("rel-name-{tag}"));
        // An absolute name points into a fresh folder of its own, which must stay empty.
        let outside = temp_dir(&format!("rel-name-{tag}-outside"));
        let name = name.replace("<outside>", &outside.display().to_string());
        let text =
            scenario_text(CONTROLLER, "").replace("name = \"test\"", &format!("name = \"{name}\""));
        let sc = write_scenario(&dir, &text);
        let o = osmc(
            &["simulate", &sc.display().to_string(), "--duration", "0.05"],
            &dir,
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
        assert!(err.contains(": name:"), "{tag}: {err}");
        assert_eq!(files_in(&dir), vec!["scenario.toml".to_string()], "{tag}");
        assert!(
            files_in(&outside).is_empty(),
            "{tag}: wrote outside the working directory"
        );
    }
}

// ---------------------------------------------------------------- 4. concurrent runs

#[test]
fn two_runs_to_the_same_log_each_write_a_whole_file() {
    let dir = temp_dir("rel-concurrent");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let sc_s = sc.display().to_string();
    // Same scenario twice in one directory, default output name (<name>.mcap).
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_osmc"))
            .args(["simulate", &sc_s, "--duration", "0.4"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let (a, b) = (spawn(), spawn());
    for c in [a, b] {
        let o = c.wait_with_output().expect("wait");
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("log: test.mcap"));
    }
    let st = status_of(&dir.join("test.mcap"));
    assert_eq!(st["status"], "ok");
    assert_eq!(
        files_in(&dir),
        vec!["scenario.toml".to_string(), "test.mcap".to_string()]
    );
}

// ---------------------------------------------------------------- inputs, modes, read-only

/// `--out` naming an input of the run — the model, the scenario, the URDF, directly or
/// through a symlink — is refused with exit 2 and the input is left as it was.
#[test]
fn an_input_of_the_run_is_never_replaced_by_its_output() {
    let dir = temp_dir("out-input");
    let repo = crate::common::repo();
    let model = dir.join("m.safetensors");
    std::fs::copy(
        repo.join("models/m5_3dof_x_inverse_mass/model.safetensors"),
        &model,
    )
    .expect("copy model");
    let urdf = dir.join("planar3.urdf");
    std::fs::copy(repo.join("models/urdf/planar3.urdf"), &urdf).expect("copy urdf");
    let text = scenario_text(CONTROLLER, "").replace("links = 3", "urdf = \"planar3.urdf\"");
    let sc = write_scenario(&dir, &text);
    let link = dir.join("link.mcap");
    std::os::unix::fs::symlink(&model, &link).expect("symlink");
    let shipped = repo.join("scenarios/b_interleaved_3dof_zeta07.toml");
    let (m, s, u, l, b) = (
        model.display().to_string(),
        sc.display().to_string(),
        urdf.display().to_string(),
        link.display().to_string(),
        shipped.display().to_string(),
    );
    let before: Vec<Vec<u8>> = [&model, &sc, &urdf]
        .iter()
        .map(|p| std::fs::read(p).expect("read"))
        .collect();
    let runs: [&[&str]; 7] = [
        &[
            "simulate",
            &b,
            "--model",
            &m,
            "--duration",
            "0.05",
            "--out",
            &m,
        ],
        &[
            "simulate",
            &b,
            "--model",
            &m,
            "--duration",
            "0.05",
            "--out",
            &l,
        ],
        &["simulate", &s, "--duration", "0.05", "--out", &s],
        &["simulate", &s, "--duration", "0.05", "--out", &u],
        &[
            "sweep",
            &s,
            "--samples",
            "2",
            "--duration",
            "0.05",
            "--out",
            &s,
        ],
        &[
            "sweep",
            &b,
            "--model",
            &m,
            "--samples",
            "2",
            "--duration",
            "0.05",
            "--out",
            &l,
        ],
        &["demo", "--model", &m, "--duration", "0.05", "--out", &m],
    ];
    for args in runs {
        let o = osmc(args, &repo);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("an input of this run"), "{args:?}: {err}");
    }
    let after: Vec<Vec<u8>> = [&model, &sc, &urdf]
        .iter()
        .map(|p| std::fs::read(p).expect("read"))
        .collect();
    assert!(before == after, "an input was changed");
    assert!(std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()));
}

/// Runs `osmc args` in `dir` under `umask`.
#[cfg(unix)]
fn osmc_with_umask(umask: &str, args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("umask {umask}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_osmc"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run")
}

#[cfg(unix)]
fn mode_of(p: &std::path::Path) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).expect("metadata").permissions().mode() & 0o777
}

/// New logs and tables get 0666 less the umask; a replaced file keeps its mode; a
/// read-only one is refused and left alone.
#[cfg(unix)]
#[test]
fn outputs_get_the_umask_mode_keep_a_replaced_mode_and_refuse_read_only_files() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("out-modes");
    let sc = write_scenario(&dir, &scenario_text(CONTROLLER, ""));
    let s = sc.display().to_string();
    for (out, sweep) in [("new.mcap", false), ("new.csv", true)] {
        let args: Vec<&str> = if sweep {
            vec![
                "sweep",
                &s,
                "--samples",
                "1",
                "--duration",
                "0.05",
                "--out",
                out,
            ]
        } else {
            vec!["simulate", &s, "--duration", "0.05", "--out", out]
        };
        let o = osmc_with_umask("027", &args, &dir);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(mode_of(&dir.join(out)), 0o640, "{out}");
        std::fs::set_permissions(dir.join(out), std::fs::Permissions::from_mode(0o604))
            .expect("chmod");
        let o = osmc_with_umask("077", &args, &dir);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(mode_of(&dir.join(out)), 0o604, "{out}: the mode was reset");
        std::fs::set_permissions(dir.join(out), std::fs::Permissions::from_mode(0o444))
            .expect("chmod");
        let before = std::fs::read(dir.join(out)).expect("read");
        let o = osmc_with_umask("022", &args, &dir);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{out}: {err}");
        assert!(err.contains("read-only (mode 0444)"), "{err}");
        assert_eq!(std::fs::read(dir.join(out)).expect("read"), before);
    }
}
