//! `coordinates.precision = "f32"`: the demo (experiment (d) on model 5, feed-forward with
//! prefilter, continuous RK4 at 1 kHz for 30 s) with the network evaluated in f32 stays within
//! the real-time issue's 1e-6 rad of the f64 trajectory; analytic coordinates refuse f32.
//!
//! Measured: max |q_f32 − q_f64| = 3.0e-7 rad over the 30 s. The f32 mode computes N and Ṅ
//! in f32 and φ in f64 from the same f32 weights: with φ in f32 as well the figure was
//! 1.6e-5 rad — the f32 rounding of φ (|φ| ≈ 13–36, one ulp ≈ 4e-6) moves the equilibrium
//! φ(q) = ξ_d by that error over σ_min(N).

use osmc_sim::{RunOptions, Scenario, run_scenario};
use std::path::Path;

/// The real-time issue's bound on the f32 demo trajectory (measured 3.0e-7 rad).
const F32_TRAJECTORY_TOL: f64 = 1e-6;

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
        worst <= F32_TRAJECTORY_TOL,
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
