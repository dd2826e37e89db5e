//! `coordinates.precision = "mixed"` and `"f32"`: the demo (experiment (d) on model 5,
//! feed-forward with prefilter, continuous RK4 at 1 kHz) with the network's derivatives in
//! f32 and φ in f64 ("mixed") stays within the real-time goal's 1e-6 rad of the f64
//! trajectory; all in f32 ("f32") it does not, by the measured cause below; analytic
//! coordinates refuse both. The runs cover the demo's first [`SPAN_S`] seconds — a task
//! step and a self-motion step each way, where the rounding shows — and share one f64
//! reference; the whole 30 s is `make reproduce`'s.
//!
//! Measured: max |q − q_f64| = 3.0e-7 rad ("mixed") and 1.6e-5 rad ("f32") over the 30 s.
//! The f32 rounding of φ (|φ| ≈ 13–36, one ulp ≈ 4e-6) moves the equilibrium φ(q) = ξ_d by
//! that error over σ_min(N); derivatives rounded to f32 only perturb the torque.

use osmc_sim::{RunOptions, RunResult, Scenario, run_scenario};
use std::path::Path;
use std::sync::OnceLock;

/// The simulated span (s): the demo's first four set-point changes (t = 1, 3.5, 6, 8.5).
const SPAN_S: f64 = 9.0;

/// The real-time goal's bound on the demo trajectory with f32 derivatives (measured
/// 3.0e-7 rad with φ in f64).
const MIXED_TRAJECTORY_TOL: f64 = 1e-6;
/// Regression guard for the all-f32 mode: 3× its measured 1.6e-5 rad (not the target).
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

fn span() -> RunOptions {
    RunOptions {
        duration: Some(SPAN_S),
        ..RunOptions::default()
    }
}

/// The f64 reference run, once for every test of this file.
fn reference() -> &'static RunResult {
    static RUN: OnceLock<RunResult> = OnceLock::new();
    RUN.get_or_init(|| run_scenario(&demo("f64"), &span()).expect("f64 run"))
}

/// max |q − q_f64| of the demo in `precision` against the f64 run.
fn demo_difference(precision: &str) -> f64 {
    let a = reference();
    let b = run_scenario(&demo(precision), &span()).expect("reduced-precision run");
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
        "the {precision} run must differ from the f64 one (not the same path)"
    );
    worst
}

#[test]
fn the_demo_with_f32_derivatives_follows_the_f64_trajectory() {
    let worst = demo_difference("mixed");
    assert!(
        worst <= MIXED_TRAJECTORY_TOL,
        "max |q_mixed − q_f64| = {worst:.3e} rad"
    );
}

#[test]
fn the_demo_all_in_f32_stays_near_the_f64_trajectory() {
    let worst = demo_difference("f32");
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
    for precision in ["f32", "mixed"] {
        let text = text.replace(
            "[coordinates]\n",
            &format!("[coordinates]\nprecision = \"{precision}\"\n"),
        );
        let sc = Scenario::from_str_in(&text, "x.toml", &dir).expect("parses");
        let e = run_scenario(&sc, &RunOptions::default()).expect_err("refused");
        assert!(e.to_string().contains("coordinates.precision"), "{e}");
    }
}
