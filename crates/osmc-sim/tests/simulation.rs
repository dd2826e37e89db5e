//! Properties of the simulator through the library entry points.

use crate::common::{scenario_text, scenarios, temp_dir};
use osmc_sim::{RunOptions, Scenario, run_scenario};
use std::path::Path;

fn parse(text: &str) -> Scenario {
    Scenario::from_str_in(text, "test.toml", Path::new(".")).expect("valid scenario")
}

/// Final joint angles of a passive run (3-DoF pendulum from a bent pose) with step `h`.
fn passive_final_q(h: f64, duration: f64) -> Vec<f64> {
    let text = scenario_text("kind = \"passive\"", "").replace(
        "duration = 0.5",
        &format!("duration = {duration}\nstep = {h}\n[log]\nevery = {duration}"),
    );
    let res = run_scenario(&parse(&text), &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    res.samples.last().expect("a final sample").q.clone()
}

/// RK4 order on the closed-loop plant: halving the step cuts the error against a fine
/// reference by ≈ 16.
#[test]
fn passive_pendulum_error_is_fourth_order() {
    const DURATION: f64 = 0.64;
    const RATIO_LOW: f64 = 12.0;
    const RATIO_HIGH: f64 = 20.0;
    let reference = passive_final_q(0.16e-3, DURATION);
    let err = |h: f64| {
        let q = passive_final_q(h, DURATION);
        q.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2, e3) = (err(8e-3), err(4e-3), err(2e-3));
    for (a, b) in [(e1, e2), (e2, e3)] {
        let ratio = a / b;
        assert!(
            (RATIO_LOW..RATIO_HIGH).contains(&ratio),
            "error ratio {ratio} (errors {a:e}, {b:e}) is not ≈ 16"
        );
    }
}

/// A passive run conserves T + V up to the integration error.
#[test]
fn passive_run_conserves_energy() {
    const MAX_DRIFT: f64 = 1e-4; // J, with E(0) ≈ 1 J and 1 ms steps
    let text = scenario_text("kind = \"passive\"", "").replace("duration = 0.5", "duration = 3.0");
    let res = run_scenario(&parse(&text), &RunOptions::default()).expect("runs");
    let e = res
        .metrics
        .energy_drift
        .expect("passive runs report the energy drift");
    assert!(e.max_abs < MAX_DRIFT, "energy drift {e:?}");
    assert!(
        e.max_abs > 0.0,
        "a moving pendulum shows some integration error"
    );
}

/// With the naive augmentation (ξ = joint angles, not orthogonal) a ξ jump disturbs x,
/// and the peak is reported for the self-only phase; the task jump settles.
#[test]
fn metrics_report_coupling_per_phase() {
    let ctrl = "kind = \"augmented_impedance\"\nstiffness_x = 50.0\nstiffness_xi = 5.0\ndamping_ratio = 0.7";
    let sched = "[[schedule]]\nt = 0.5\ndx = [0.05]\n[[schedule]]\nt = 2.5\ndxi = [0.2, 0.0]\n";
    let text = scenario_text(ctrl, sched).replace("duration = 0.5", "duration = 4.5");
    let res = run_scenario(&parse(&text), &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let p = &res.metrics.phases;
    assert_eq!(p.len(), 3, "{p:?}");
    assert_eq!(p[1].kind, osmc_sim::metrics::PhaseKind::TaskOnly);
    assert!((p[1].task_jump - 0.05).abs() < 1e-12);
    assert!(
        p[1].settling_time.is_some_and(|s| s > 0.0 && s < 2.0),
        "{:?}",
        p[1]
    );
    assert_eq!(p[2].kind, osmc_sim::metrics::PhaseKind::SelfOnly);
    assert!(
        p[2].peak_task_deviation > 1e-3,
        "naive coordinates couple: {:?}",
        p[2]
    );
}

/// ZOH and continuous evaluation agree to O(h) on a smooth run.
#[test]
fn zero_order_hold_is_close_to_continuous() {
    const TOL: f64 = 1e-3;
    let ctrl = |rate: &str| {
        format!(
            "kind = \"augmented_impedance\"\nstiffness_x = 50.0\nstiffness_xi = 5.0\ndamping_ratio = 0.7\nrate = \"{rate}\""
        )
    };
    let sched = "[[schedule]]\nt = 0.1\ndx = [0.05]\n";
    let run = |rate: &str| {
        let res = run_scenario(
            &parse(&scenario_text(&ctrl(rate), sched)),
            &RunOptions::default(),
        )
        .expect("runs");
        res.samples.last().expect("samples").q.clone()
    };
    let (a, b) = (run("continuous"), run("zoh"));
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(d < TOL && d > 0.0, "continuous vs zoh differ by {d}");
}

/// Every shipped scenario parses; those that need no trained model (or whose model file
/// exists) run for a short horizon without failing.
#[test]
fn shipped_scenarios_parse_and_run_briefly() {
    const SHORT: f64 = 0.2;
    let dir = temp_dir("shipped");
    let mut ran = 0;
    for entry in std::fs::read_dir(scenarios()).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let sc = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let Some(m) = &sc.spec.coordinates.model
            && !sc.resolve(m).exists()
        {
            continue; // trained model not present in this checkout
        }
        let out = dir.join(format!("{}.mcap", sc.spec.name));
        let opts = RunOptions {
            out: Some(out.clone()),
            duration: Some(SHORT),
            ..Default::default()
        };
        let res = run_scenario(&sc, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            res.failure.is_none(),
            "{}: {:?}",
            path.display(),
            res.failure
        );
        assert!(out.exists());
        ran += 1;
    }
    assert!(ran >= 2, "at least the model-free scenarios run");
}

/// The logged arrays come back with the documented shapes.
#[test]
fn run_result_arrays_have_documented_shapes() {
    let ctrl = "kind = \"augmented_impedance\"\nstiffness_x = 50.0\nstiffness_xi = 5.0\ndamping_ratio = 0.7";
    let res = run_scenario(&parse(&scenario_text(ctrl, "")), &RunOptions::default()).expect("runs");
    let (n, m, r) = res.dims;
    let rows = res.samples.len();
    assert_eq!(rows, 51, "0.5 s logged every 10 ms, both ends included");
    for (field, width) in [
        ("t", 1),
        ("q", n),
        ("tau", n),
        ("x", m),
        ("xi", r),
        ("xdd_curv", m),
        ("energy", 3),
        ("sigma_min", 1),
    ] {
        let (rr, w, data) = res.array(field).expect(field);
        assert_eq!((rr, w, data.len()), (rows, width, rows * width), "{field}");
    }
    assert!(res.array("nonsense").is_none());
}

/// Kinematic loop (eq. 6.2) with exactly orthogonal coordinates (ξ_k = q_k − q_{k+1} for the
/// task φ, J Nᵀ = 0): a ξ jump moves x by no more than integration (rounding) error, while
/// the non-orthogonal joint-subset coordinates move it visibly.
#[test]
fn orthogonal_coordinates_decouple_in_the_kinematic_loop() {
    const ORTHOGONAL_TOL: f64 = 1e-10; // rad; the loop is linear, RK4 leaves rounding only
    const NAIVE_MIN: f64 = 1e-3; // rad
    let text = |coords: &str| {
        format!(
            r#"
name = "orth"
duration = 3.0
[robot]
links = 3
task = "phi"
[coordinates]
{coords}
[controller]
kind = "kinematic"
stiffness_x = 2.0
stiffness_xi = 2.0
[initial]
q0 = [0.4, 0.7, -0.3]
[[schedule]]
t = 0.5
dxi = [0.4, -0.3]
"#
        )
    };
    let peak = |coords: &str| {
        let res = run_scenario(&parse(&text(coords)), &RunOptions::default()).expect("runs");
        assert!(res.failure.is_none(), "{:?}", res.failure);

        res.metrics
            .phases
            .iter()
            .find(|p| p.kind == osmc_sim::metrics::PhaseKind::SelfOnly)
            .expect("a self-only phase")
            .clone()
    };
    let orth_phase = peak("analytic = \"joint_differences\"");
    assert!(
        orth_phase.settling_time.is_some(),
        "the xi jump settles: {orth_phase:?}"
    );
    let orth = orth_phase.peak_task_deviation;
    assert!(
        orth < ORTHOGONAL_TOL,
        "orthogonal coordinates moved x by {orth:e}"
    );
    let naive = peak("analytic = \"joint_subset\"\njoints = [2, 3]").peak_task_deviation;
    assert!(
        naive > NAIVE_MIN,
        "joint-subset coordinates should couple, moved x by {naive:e}"
    );
}

/// Dynamic loop with the closed-form M⁻¹-orthogonal coordinate of the 2-link arm (task φ):
/// with feed-forward and prefilter the ξ jump leaves φ at integration-error level; the plain
/// augmented impedance controller shows the velocity couplings of eq. 6.5 (J̇q̇, Coriolis).
#[test]
fn inverse_mass_orthogonal_coordinate_with_feedforward_decouples() {
    const FEEDFORWARD_TOL: f64 = 1e-6; // rad
    let text = |kind: &str, prefilter: &str| {
        format!(
            r#"
name = "orth-dyn"
duration = 3.0
[robot]
lengths = [0.5, 0.5]
masses = [1.0, 1.0]
task = "phi"
[coordinates]
analytic = "two_link_inverse_mass_phi"
[controller]
kind = "{kind}"
stiffness_x = 20.0
stiffness_xi = 20.0
damping_ratio = 0.7
[initial]
q0 = [0.3, 0.9]
{prefilter}
[[schedule]]
t = 0.5
dxi = [0.4]
"#
        )
    };
    let peak = |kind: &str, prefilter: &str| {
        let res =
            run_scenario(&parse(&text(kind, prefilter)), &RunOptions::default()).expect("runs");
        assert!(res.failure.is_none(), "{kind}: {:?}", res.failure);
        res.metrics
            .phases
            .iter()
            .find(|p| p.kind == osmc_sim::metrics::PhaseKind::SelfOnly)
            .expect("self-only phase")
            .peak_task_deviation
    };
    let ff = peak(
        "augmented_feedforward",
        "[prefilter]\nomega = 6.283185307179586\nzeta = 0.7",
    );
    assert!(
        ff < FEEDFORWARD_TOL,
        "feed-forward: xi jump moved phi by {ff:e}"
    );
    let fb = peak("augmented_impedance", "");
    assert!(
        fb > 10.0 * ff,
        "feedback only should show velocity coupling: {fb:e} vs {ff:e}"
    );
}

/// A controller registered in osmc-core runs from a scenario with no osmc-sim code of its
/// own: the Jacobian-transpose PD (task gains only) brings x to a set-point step.
#[test]
fn a_registered_controller_runs_from_a_scenario() {
    let ctrl = "kind = \"jacobian_transpose\"\nstiffness_x = 200.0\ndamping_ratio = 1.0";
    let text = scenario_text(ctrl, "[[schedule]]\nt = 0.1\ndx = [0.05]")
        .replace("duration = 0.5", "duration = 3.0");
    let res = run_scenario(&parse(&text), &RunOptions::default()).expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let last = res.samples.last().expect("samples");
    let err = (last.x[0] - last.x_set[0]).abs();
    assert!(err < 0.01, "x = {:?}, set point {:?}", last.x, last.x_set);
    assert_eq!(last.tau.len(), 3);
}

/// A passive run whose energy drifts far (a step too large for the motion) is flagged by
/// the named threshold, not reported as a clean run.
#[test]
fn an_excessive_energy_drift_is_flagged() {
    let text = crate::common::scenario_text("kind = \"passive\"", "[log]\nevery = 0.1")
        .replace("duration = 0.5", "duration = 2.0\nstep = 0.1");
    let sc = osmc_sim::Scenario::from_str_in(&text, "p.toml", std::path::Path::new("."))
        .expect("scenario");
    let res = osmc_sim::run_scenario(&sc, &osmc_sim::RunOptions::default()).expect("run");
    let e = res.metrics.energy_drift.as_ref().expect("energy tracked");
    assert!(e.excessive, "{e:?}");
    assert!(res.metrics.table().contains("MAX_PASSIVE_ENERGY_DRIFT"));
    let fine = text.replace("step = 0.1", "step = 0.001");
    let fine = fine.replace("every = 0.1", "every = 0.01");
    let sc = osmc_sim::Scenario::from_str_in(&fine, "p.toml", std::path::Path::new("."))
        .expect("scenario");
    let res = osmc_sim::run_scenario(&sc, &osmc_sim::RunOptions::default()).expect("run");
    assert!(!res.metrics.energy_drift.expect("energy").excessive);
}

/// A kinematic loop whose gain makes its explicit step unstable commands speeds no arm has:
/// the run stops naming that, not the singular J_a its next jump would reach.
#[test]
fn a_diverging_kinematic_loop_is_named_as_such() {
    let text = crate::common::scenario_text(
        "kind = \"kinematic\"\nstiffness_x = 1e9\nstiffness_xi = 1.0",
        "[[schedule]]\nt = 0.05\ndx = [0.1]",
    );
    let sc = osmc_sim::Scenario::from_str_in(&text, "k.toml", std::path::Path::new("."))
        .expect("scenario");
    let res = osmc_sim::run_scenario(&sc, &osmc_sim::RunOptions::default()).expect("run");
    let reason = res.failure.expect("the run fails").to_string();
    assert!(reason.contains("kinematic loop diverged"), "{reason}");
    assert!(!reason.contains("singular"), "{reason}");
    // The same loop with a stable gain runs to the end.
    let stable = text.replace("stiffness_x = 1e9", "stiffness_x = 10.0");
    let sc = osmc_sim::Scenario::from_str_in(&stable, "k.toml", std::path::Path::new("."))
        .expect("scenario");
    let res = osmc_sim::run_scenario(&sc, &osmc_sim::RunOptions::default()).expect("run");
    assert!(res.failure.is_none(), "{:?}", res.failure);
}
