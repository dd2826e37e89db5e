//! `coordinates.precision = "f32"`: the demo (experiment (d) on model 5, feed-forward with
//! prefilter, continuous RK4 at 1 kHz for 30 s) with the network evaluated in f32 stays close
//! to the f64 trajectory; analytic coordinates refuse f32.
//!
//! Measured: max |q_f32 − q_f64| = 1.6e-5 rad over the 30 s (not the 1e-6 rad the real-time
//! issue asks for). The f32 network's own error — ≈ 1e-6 relative on φ from accumulating
//! 512 and 256 products in f32 — moves the equilibrium the ξ controller settles at, φ(q) = ξ_d,
//! by that error over the size of N; the test guards that figure against regressions.

use osmc_sim::{RunOptions, Scenario, run_scenario};
use std::path::Path;

/// Regression guard: 3× the measured 1.6e-5 rad (see the module docs; not the target).
const F32_TRAJECTORY_GUARD: f64 = 5e-5;

fn demo(precision: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("d_feedforward_long_3dof.toml")).expect("demo");
    let text = text.replace(
        "[coordinates]\n",
        &format!("[coordinates]\nprecision = \"{precision}\"\n"),
    );
    Scenario::from_str_in(&text, "d_feedforward_long_3dof.toml", &dir).expect("valid")
}

#[test]
fn the_demo_in_f32_follows_the_f64_trajectory() {
    let opts = RunOptions::default();
    let a = run_scenario(&demo("f64"), &opts).expect("f64 run");
    let b = run_scenario(&demo("f32"), &opts).expect("f32 run");
    assert!(a.failure.is_none() && b.failure.is_none());
    assert_eq!(a.samples.len(), b.samples.len());
    let mut worst = 0.0f64;
    for (sa, sb) in a.samples.iter().zip(&b.samples) {
        for (qa, qb) in sa.q.iter().zip(&sb.q) {
            worst = worst.max((qa - qb).abs());
        }
    }
    assert!(
        worst > 0.0,
        "the f32 run must differ from the f64 one (not the same path)"
    );
    assert!(
        worst <= F32_TRAJECTORY_GUARD,
        "max |q_f32 − q_f64| = {worst:.3e} rad"
    );
}

#[test]
fn analytic_coordinates_refuse_f32() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("d_feedforward_joint_subset_3dof.toml"))
        .expect("scenario");
    let text = text.replace("[coordinates]\n", "[coordinates]\nprecision = \"f32\"\n");
    let sc = Scenario::from_str_in(&text, "x.toml", &dir).expect("parses");
    let e = run_scenario(&sc, &RunOptions::default()).expect_err("refused");
    assert!(e.to_string().contains("coordinates.precision"), "{e}");
}
