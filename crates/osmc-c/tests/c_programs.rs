//! The C interface from C and C++: `examples/step_controller.cpp` compiled with the system's
//! C++ compiler against `include/osmc.h`, linked with the `libosmc_c.so` cargo built for this
//! test, run on the shipped Panda; its torques are osmc-core's for the same inputs, called
//! from Rust (1e-12). `tests/c/error_paths.c` compiled as C99 and linked with `libosmc_c.a`
//! shows the failures a C caller meets: codes and messages with the file and the numbers.
//!
//! The compiler is `$CXX`/`$CC` or the first of c++, g++, clang++ (cc, gcc, clang) on PATH;
//! none is a failure, not a skip.

use osmc_core::Task;
use osmc_core::control::{self, ControllerSpec};
use osmc_core::coords::{Coordinates, load_weights};
use osmc_core::spatial::SpatialChain;
use osmc_core::spatial::urdf::load_spatial_urdf;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Torques agree to this (absolute, and relative above 1 N·m).
const TOLERANCE: f64 = 1e-12;

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn root() -> PathBuf {
    crate_dir().join("../..")
}

/// Where cargo put this build's `libosmc_c.so` and `libosmc_c.a`: this test executable's
/// `deps/` (a `cargo build` copies them one directory up, where an older build may lie).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    let deps = exe.parent().expect("deps/");
    for dir in [deps, deps.parent().unwrap_or(deps)] {
        if dir.join("libosmc_c.so").is_file() && dir.join("libosmc_c.a").is_file() {
            return dir.to_path_buf();
        }
    }
    panic!(
        "libosmc_c.so and libosmc_c.a not found next to {}: cargo builds them with the test \
         (crate-type cdylib and staticlib in crates/osmc-c/Cargo.toml)",
        deps.display()
    );
}

/// `$var` or the first of `names` that runs.
fn compiler(var: &str, names: &[&str]) -> String {
    if let Ok(c) = std::env::var(var)
        && !c.trim().is_empty()
    {
        return c;
    }
    for name in names {
        if Command::new(name)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
        {
            return (*name).to_string();
        }
    }
    panic!(
        "no compiler for the C interface's test: set {var} or put one of {names:?} on PATH \
         (Debian: apt-get install g++)"
    );
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{cmd:?}\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("osmc-c");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

/// One printed step: the inputs and the torques.
#[derive(Debug)]
struct Step {
    controller: String,
    coordinates: String,
    k: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
    tau: Vec<f64>,
}

fn parse(line: &str) -> Step {
    let mut words = line.split_whitespace();
    let mut next = || {
        words
            .next()
            .unwrap_or_else(|| panic!("short line {line:?}"))
    };
    let (controller, coordinates) = (next().to_string(), next().to_string());
    let k = next().parse().expect("step number");
    let mut groups: Vec<(String, Vec<f64>)> = Vec::new();
    for w in line.split_whitespace().skip(3) {
        match w.parse::<f64>() {
            Ok(v) => groups.last_mut().expect("a label first").1.push(v),
            Err(_) => groups.push((w.to_string(), Vec::new())),
        }
    }
    let mut take = |label: &str| {
        let i = groups
            .iter()
            .position(|(l, _)| l == label)
            .unwrap_or_else(|| panic!("no {label} in {line:?}"));
        groups.remove(i).1
    };
    Step {
        controller,
        coordinates,
        k,
        q: take("q"),
        qd: take("qd"),
        pos: take("pos"),
        vel: take("vel"),
        acc: take("acc"),
        tau: take("tau"),
    }
}

/// The spec the example's JSON says, written in Rust.
fn spec(controller: &str, coordinates: &str) -> ControllerSpec {
    let pose = Task::parse("pose").expect("pose");
    let k = vec![1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0];
    match (controller, coordinates) {
        ("projected_osmc", "model") => ControllerSpec::new(pose)
            .with("stiffness_x", k)
            .with("stiffness_xi", 20.0)
            .with("damping_ratio", 0.7)
            .with("projection", "auto")
            .with("compensate_velocity", true),
        ("projected_osmc", "swivel") => ControllerSpec::new(pose)
            .with("stiffness_x", k)
            .with("stiffness_xi", 20.0)
            .with("damping_ratio", 0.7),
        ("cartesian_impedance", "none") => ControllerSpec::new(pose)
            .with("stiffness_x", k)
            .with("stiffness_xi", 10.0)
            .with("damping_ratio", 1.0)
            .with("joints", vec![2usize]),
        other => panic!("the example printed a case this test does not know: {other:?}"),
    }
}

fn reference_controller(
    panda: &SpatialChain,
    controller: &str,
    coordinates: &str,
) -> Box<dyn control::Controller> {
    let coords = match coordinates {
        "model" => Some(Coordinates::from(
            load_weights(root().join("models/panda_pose_inverse_mass"))
                .expect("the shipped Panda model")
                .0,
        )),
        "swivel" => Some(Coordinates::analytic("swivel", panda, None).expect("swivel")),
        _ => None,
    };
    control::build(
        controller,
        panda,
        coords.as_ref(),
        &spec(controller, coordinates),
    )
    .expect("the reference controller builds")
}

#[test]
fn the_cpp_example_steps_the_controllers_as_osmc_core_does() {
    let exe = scratch("step_controller");
    let cxx = compiler("CXX", &["c++", "g++", "clang++"]);
    let lib = library_dir();
    run(
        Command::new(&cxx)
            .args(["-std=c++17", "-O1", "-Wall", "-Wextra", "-Werror", "-I"])
            .arg(crate_dir().join("include"))
            .arg(crate_dir().join("examples/step_controller.cpp"))
            .arg("-L")
            .arg(&lib)
            .arg("-losmc_c")
            .arg(format!("-Wl,-rpath,{}", lib.display()))
            .arg("-o")
            .arg(&exe),
        "compiling examples/step_controller.cpp",
    );
    let printed = run(Command::new(&exe).arg(root()), "running step_controller");
    let steps: Vec<Step> = printed.lines().map(parse).collect();
    assert_eq!(steps.len(), 15, "3 controllers × 5 steps:\n{printed}");

    let panda = load_spatial_urdf(
        &root().join("models/urdf/panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("the shipped Panda");
    let mut reference: Option<(String, Box<dyn control::Controller>)> = None;
    for s in &steps {
        let case = format!("{} {}", s.controller, s.coordinates);
        if s.k == 0 {
            reference = Some((
                case.clone(),
                reference_controller(&panda, &s.controller, &s.coordinates),
            ));
        }
        let (name, ctl) = reference.as_mut().expect("step 0 first");
        assert_eq!(*name, case, "steps of one controller in order");
        ctl.step(
            control::State { q: &s.q, qd: &s.qd },
            control::Setpoint {
                pos: &s.pos,
                vel: &s.vel,
                acc: &s.acc,
            },
        )
        .expect("the reference step");
        let tau = ctl.output().command;
        assert_eq!(tau.len(), s.tau.len(), "{case} step {}", s.k);
        for (j, (c, r)) in s.tau.iter().zip(tau).enumerate() {
            assert!(
                (c - r).abs() <= TOLERANCE * r.abs().max(1.0),
                "{case} step {} tau[{j}]: C++ {c:e}, Rust {r:e}",
                s.k
            );
        }
        assert!(
            s.tau.iter().any(|t| t.abs() > 1e-3),
            "{case}: the torques hold gravity"
        );
    }
}

#[test]
fn c_callers_get_codes_and_messages_with_the_culprit() {
    let exe = scratch("error_paths");
    let cc = compiler("CC", &["cc", "gcc", "clang"]);
    let lib = library_dir();
    run(
        Command::new(&cc)
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-I"])
            .arg(crate_dir().join("include"))
            .arg(crate_dir().join("tests/c/error_paths.c"))
            .arg(lib.join("libosmc_c.a"))
            // What the Rust standard library needs of the system in a static link.
            .args(["-lpthread", "-ldl", "-lm", "-o"])
            .arg(&exe),
        "compiling tests/c/error_paths.c",
    );
    let printed = run(Command::new(&exe).arg(root()), "running error_paths");
    let line = |case: &str| -> String {
        printed
            .lines()
            .find(|l| l.split(' ').next() == Some(case))
            .unwrap_or_else(|| panic!("no line {case}:\n{printed}"))
            .to_string()
    };
    for (case, status, words) in [
        ("missing_file", "FILE", &["no/such/robot.urdf"][..]),
        ("bad_urdf_text", "FILE", &["URDF"]),
        ("null_path", "INVALID_ARGUMENT", &["path: NULL"]),
        ("robot", "OK", &[]),
        (
            "unknown_controller",
            "UNKNOWN_NAME",
            &["no_such_controller", "projected_osmc"],
        ),
        ("missing_coordinates", "INVALID_ARGUMENT", &["coordinates"]),
        (
            "bad_parameter",
            "INVALID_ARGUMENT",
            &["damping_ratio", "-1"],
        ),
        ("bad_json", "INVALID_ARGUMENT", &["params: not JSON"]),
        ("controller", "OK", &[]),
        ("short_q", "DIMENSION_MISMATCH", &["q: expected 7, got 6"]),
        (
            "short_setpoint",
            "DIMENSION_MISMATCH",
            &["expected 7, got 5"],
        ),
        (
            "short_output",
            "DIMENSION_MISMATCH",
            &["command_out: expected 7, got 3"],
        ),
        ("nan_q", "NON_FINITE", &["q[4]"]),
        ("null_controller", "INVALID_ARGUMENT", &["ctrl: NULL"]),
        ("step", "OK", &[]),
    ] {
        let l = line(case);
        assert!(
            l.starts_with(&format!("{case} OSMC_STATUS_{status} ")),
            "{case}: expected OSMC_STATUS_{status}: {l}"
        );
        for w in words {
            assert!(l.contains(w), "{case}: the message lacks {w:?}: {l}");
        }
    }
}
