//! Property-based fuzzing of a scenario's schedule, torque pulses and square (bounded and
//! seeded): whatever the times and values, parsing gives a named error or a scenario whose
//! schedule is strictly increasing within the run, whose pulses start inside it and whose
//! square sides last at least a step — and a short run of it never panics.

use crate::common;

use osmc_sim::{RunOptions, Scenario, run_scenario};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases per property (each may run a few steps).
const CASES: u32 = 64;
/// The run's length and step (s): a few steps only.
const DURATION: f64 = 0.02;
const STEP: f64 = 0.001;

fn config() -> Config {
    Config {
        cases: CASES,
        max_shrink_iters: 50,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(7),
        ..Config::default()
    }
}

/// Times that stress the checks: duplicates, the ends, beyond them, off the grid.
fn time() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(DURATION),
        Just(DURATION * 2.0),
        Just(-STEP),
        Just(0.005),
        Just(0.0105),
        0.0..DURATION * 1.5,
    ]
}

fn text(times: &[f64], dxs: &[f64], pulses: &[(f64, f64)], square: Option<f64>) -> String {
    let mut s = format!(
        "name = \"fuzz\"\nduration = {DURATION}\nstep = {STEP}\n[robot]\nlinks = 3\ntask = \"{}\"\n\
         [coordinates]\nanalytic = \"joint_subset\"\njoints = [{}]\n[controller]\n{}\n[initial]\nq0 = [1.2, 0.6, 0.4]\n",
        if square.is_some() { "xy" } else { "x" },
        if square.is_some() { "3" } else { "2, 3" },
        common::GOOD_CONTROLLER
    );
    for (t, dx) in times.iter().zip(dxs) {
        let dx = if square.is_some() {
            format!("[{dx}, 0.0]")
        } else {
            format!("[{dx}]")
        };
        s += &format!("[[schedule]]\nt = {t:?}\ndx = {dx}\n");
    }
    for (start, d) in pulses {
        s += &format!(
            "[[torque_pulse]]\nstart = {start:?}\nduration = {d:?}\ntau = [0.0, 1.0, 0.0]\n"
        );
    }
    if let Some(p) = square {
        s += &format!("[square]\nside = 0.05\nperiod = {p:?}\ncycles = 1\n");
    }
    s
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn schedules_are_refused_by_name_or_mean_what_they_say(
        times in prop::collection::vec(time(), 0..4),
        dxs in prop::collection::vec(-0.2f64..0.2, 4),
        pulses in prop::collection::vec((time(), prop_oneof![Just(0.0), Just(0.003), Just(1.0)]), 0..2),
        square in prop::option::of(prop_oneof![Just(0.0), Just(STEP), Just(3.0 * STEP), Just(0.01), Just(1.0)]),
    ) {
        let t = text(&times, &dxs, &pulses, square);
        match Scenario::from_str_in(&t, "fuzz.toml", std::path::Path::new(".")) {
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with("fuzz.toml: "), "{msg}");
                prop_assert_eq!(e.exit_code(), 2);
            }
            Ok(sc) => {
                let ts: Vec<f64> = sc.spec.schedule.iter().map(|s| s.t).collect();
                prop_assert!(ts.windows(2).all(|w| w[0] < w[1]), "{ts:?}");
                prop_assert!(ts.iter().all(|&x| (0.0..=DURATION).contains(&x)), "{ts:?}");
                prop_assert!(sc.spec.torque_pulse.iter().all(|p| p.start >= 0.0 && p.start < DURATION));
                if let Some(sq) = &sc.spec.square {
                    prop_assert!(sq.period / 4.0 >= STEP, "{}", sq.period);
                }
                let opts = RunOptions { discard_samples: true, ..RunOptions::default() };
                // A run may fail (exit 1) or be refused by the build (exit 2), never panic.
                if let Err(e) = run_scenario(&sc, &opts) {
                    prop_assert!(matches!(e.exit_code(), 1 | 2), "{e}");
                }
            }
        }
    }
}

/// The three cases that were accepted although they mean nothing.
#[test]
fn duplicate_times_short_square_periods_and_late_pulses_are_refused() {
    let base = Path::new(".");
    let dup = text(&[0.005, 0.005], &[0.1, 0.2], &[], None);
    let e = Scenario::from_str_in(&dup, "s.toml", base).expect_err("duplicate t");
    assert!(
        e.to_string().contains("schedule[1].t") && e.to_string().contains("schedule[0]"),
        "{e}"
    );
    let short = text(&[], &[], &[], Some(STEP));
    let e = Scenario::from_str_in(&short, "s.toml", base).expect_err("short period");
    assert!(
        e.to_string().contains("square.period") && e.to_string().contains("step"),
        "{e}"
    );
    let late = text(&[], &[], &[(DURATION * 2.0, 0.003)], None);
    let e = Scenario::from_str_in(&late, "s.toml", base).expect_err("late pulse");
    assert!(
        e.to_string().contains("torque_pulse[0].start") && e.to_string().contains("end of the run"),
        "{e}"
    );
}

use std::path::Path;
