//! `osmc sweep` / `osmc.simulate_many`: many runs of one scenario. Each row is the run
//! `osmc simulate` makes from that configuration (same metrics, bit for bit), the table
//! does not depend on the number of threads, the draws are seeded and start from the
//! scenario's own start, a run that fails is a row with its reason, and the per-radian
//! coupling is the phase's peak over its joint travel.

use osmc_sim::metrics::PhaseKind;
use osmc_sim::sweep::{MIN_TRAVEL_RAD, initial_configuration};
use osmc_sim::{RunOptions, Scenario, SweepOptions, perturbed_configurations, run_scenario, sweep};
use std::path::Path;

/// Short horizon: the first ξ jump of (b) at 4 s settles within 2 s.
const DURATION: f64 = 6.5;

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    Scenario::from_file(&dir.join(name)).expect("shipped scenario")
}

fn opts(jobs: usize) -> SweepOptions {
    SweepOptions {
        duration: Some(DURATION),
        jobs,
        ..SweepOptions::default()
    }
}

#[test]
fn rows_are_the_single_runs_whatever_the_threads() {
    let sc = scenario("b_interleaved_3dof_zeta07.toml");
    let q0s = perturbed_configurations(&sc, 4, 0.1, 7).expect("draws");
    assert_eq!(q0s[0], initial_configuration(&sc).expect("start"));
    assert_ne!(q0s[1], q0s[0]);
    assert_eq!(
        q0s,
        perturbed_configurations(&sc, 4, 0.1, 7).expect("draws")
    );
    assert_ne!(
        q0s,
        perturbed_configurations(&sc, 4, 0.1, 8).expect("draws")
    );
    for q in &q0s[1..] {
        assert!(q.iter().zip(&q0s[0]).all(|(a, b)| (a - b).abs() <= 0.1));
    }
    let one = sweep(&sc, &q0s, &opts(1)).expect("sweep");
    let two = sweep(&sc, &q0s, &opts(2)).expect("sweep");
    assert_eq!(one.rows.len(), 4);
    assert_eq!(two.jobs, 2);
    for (a, b) in one.rows.iter().zip(&two.rows) {
        assert_eq!(
            (a.coupling_per_rad.to_bits(), a.peak_task_deviation, &a.q0),
            (b.coupling_per_rad.to_bits(), b.peak_task_deviation, &b.q0)
        );
    }
    // Row k is the run `osmc simulate` makes from q0s[k].
    for (q, row) in q0s.iter().zip(&one.rows) {
        let mut single = sc.clone();
        single.spec.initial.q0 = Some(q.clone());
        single.spec.initial.x0 = None;
        let res = run_scenario(
            &single,
            &RunOptions {
                duration: Some(DURATION),
                discard_samples: true,
                ..RunOptions::default()
            },
        )
        .expect("run");
        let xi_phase = res
            .metrics
            .phases
            .iter()
            .find(|p| p.kind == PhaseKind::SelfOnly)
            .expect("a xi-only phase");
        assert!(xi_phase.joint_travel > MIN_TRAVEL_RAD, "{xi_phase:?}");
        assert_eq!(row.peak_task_deviation, xi_phase.peak_task_deviation);
        assert_eq!(
            row.coupling_per_rad,
            xi_phase.peak_task_deviation / xi_phase.joint_travel
        );
        assert!(row.failure.is_none());
        assert_eq!(row.left_domain, Some(false));
    }
    let csv = one.csv();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.starts_with("run,q0_1,q0_2,q0_3,status,coupling_per_rad"));
    assert!(one.summary().contains("4 runs (0 failed"));
}

#[test]
fn a_failing_configuration_is_a_row_and_a_bad_scenario_an_error() {
    let sc = scenario("b_interleaved_3dof_zeta07.toml");
    let start = initial_configuration(&sc).expect("start");
    // The stretched arm: J_a is singular at once, the run fails at t = 0.
    let q0s = vec![start.clone(), vec![0.0, 0.0, 0.0], vec![0.0; 2]];
    let res = sweep(&sc, &q0s, &opts(2)).expect("sweep");
    assert_eq!(res.rows.len(), 3);
    assert!(res.rows[0].failure.is_none());
    let why = res.rows[1]
        .failure
        .as_deref()
        .expect("singular start fails");
    assert!(why.contains("singular") || why.contains("σ_min"), "{why}");
    let why = res.rows[2].failure.as_deref().expect("wrong length fails");
    assert!(why.contains("initial.q0"), "{why}");
    // The scenario's own start cannot be built: the sweep is refused.
    let err = sweep(&sc, &[vec![0.0; 2]], &opts(1)).expect_err("wrong length");
    assert!(err.to_string().contains("initial.q0"), "{err}");
    let err = perturbed_configurations(&sc, 2, f64::NAN, 0).expect_err("NaN spread");
    assert!(err.to_string().contains("spread"), "{err}");
}

/// What would fail every run — a model that does not load, a duration that is not one —
/// fails the sweep up front with that error, instead of a table of failed rows; a count
/// past the limit is refused before anything is allocated for it.
#[test]
fn what_fails_every_run_fails_the_sweep_and_absurd_counts_are_refused() {
    let sc = scenario("b_interleaved_3dof_zeta07.toml");
    let q0s = perturbed_configurations(&sc, 3, 0.1, 0).expect("draws");
    let dir = tempfile::tempdir().expect("tmp");
    let junk = dir.path().join("junk.safetensors");
    std::fs::write(&junk, b"not a safetensors file").expect("write");
    let bad_model = SweepOptions {
        model: Some(junk.clone()),
        ..opts(2)
    };
    let err = sweep(&sc, &q0s, &bad_model).expect_err("model cannot load");
    let msg = err.to_string();
    assert!(
        msg.contains("junk.safetensors") && msg.contains("safetensors"),
        "{msg}"
    );
    for d in [f64::NAN, -1.0, 0.0] {
        let err = sweep(
            &sc,
            &q0s,
            &SweepOptions {
                duration: Some(d),
                ..opts(1)
            },
        )
        .expect_err("no duration");
        assert!(err.to_string().contains("--duration"), "{d}: {err}");
    }
    let limit = osmc_sim::limits::MAX_SWEEP_RUNS;
    let err = perturbed_configurations(&sc, 99_999_999_999, 0.1, 0).expect_err("too many");
    let msg = err.to_string();
    assert!(
        msg.contains("--samples") && msg.contains("MAX_SWEEP_RUNS"),
        "{msg}"
    );
    assert!(perturbed_configurations(&sc, limit + 1, 0.1, 0).is_err());
}
