//! Property-based fuzzing of the scenario parser (TOML) and of everything a parsed scenario
//! reaches (robot, coordinates, controller, initial state, a few steps of the loop), with a
//! bounded number of cases: whatever the text, the result is `Ok` or a named error, never a
//! panic or a hang.
//!
//! Inputs are the shipped scenarios with lines deleted, duplicated or given extreme values.

use crate::common;

use osmc_sim::{RunOptions, Scenario, SimError, run_scenario};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property (each may run a few steps of a simulation).
const CASES: u32 = 200;

fn config() -> Config {
    Config {
        // OSMC_FUZZ_CASES=100000 fuzzes longer locally; CI runs the bounded default.
        cases: std::env::var("OSMC_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(CASES),
        max_shrink_iters: 100,
        failure_persistence: None,
        ..Config::default()
    }
}

/// Values that stress the checks: extreme, non-finite, wrong types, empty, negative.
const VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e300",
    "1e-300",
    "-0.0",
    "\"\"",
    "\"x\"",
    "[]",
    "[1e308, 1e308, 0]",
    "[nan]",
    "[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]",
    "true",
    "{}",
    "18446744073709551615",
    "-9223372036854775808",
    "0.0015",
    "[2, 2]",
    "\" x\"",
    "\"../x\"",
    "\"phi\"",
    "\"xyphi\"",
    "3",
    "100000",
];

fn shipped() -> Vec<(String, String)> {
    let mut v: Vec<_> = std::fs::read_dir(common::scenarios())
        .expect("scenarios dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            (
                p.display().to_string(),
                std::fs::read_to_string(&p).expect("read scenario"),
            )
        })
        .collect();
    v.sort();
    v
}

#[derive(Debug, Clone)]
enum LineEdit {
    Delete(usize),
    Duplicate(usize),
    Value(usize, usize),
}

fn line_edit() -> impl Strategy<Value = LineEdit> {
    prop_oneof![
        any::<usize>().prop_map(LineEdit::Delete),
        any::<usize>().prop_map(LineEdit::Duplicate),
        (any::<usize>(), 0..VALUES.len()).prop_map(|(l, v)| LineEdit::Value(l, v)),
    ]
}

fn edited(text: &str, edits: &[LineEdit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        if lines.is_empty() {
            break;
        }
        match *e {
            LineEdit::Delete(l) => {
                lines.remove(l % lines.len());
            }
            LineEdit::Duplicate(l) => {
                let l = l % lines.len();
                let d = lines[l].clone();
                lines.insert(l, d);
            }
            LineEdit::Value(l, v) => {
                let l = l % lines.len();
                if let Some((k, _)) = lines[l].split_once('=') {
                    lines[l] = format!("{k}= {}", VALUES[v]);
                }
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn edited_scenarios_parse_and_run_or_fail_cleanly(which in any::<usize>(), edits in prop::collection::vec(line_edit(), 1..5)) {
        let files = shipped();
        let (file, text) = &files[which % files.len()];
        let text = edited(text, &edits);
        let base = common::scenarios();
        match Scenario::from_str_in(&text, file, &base) {
            Ok(sc) => {
                let opts = RunOptions {
                    duration: Some(0.01),
                    discard_samples: true,
                    ..Default::default()
                };
                match run_scenario(&sc, &opts) {
                    Ok(res) => prop_assert!(res.samples.is_empty()),
                    Err(SimError::BadInput { field, reason, .. }) => {
                        prop_assert!(!field.is_empty() && !reason.is_empty());
                        prop_assert!(!reason.contains("untagged") && !reason.contains("Task {"), "{}", reason);
                    }
                    Err(e) => prop_assert!(false, "a run without a log can only fail as bad input: {}", e),
                }
            }
            Err(SimError::BadInput { field, reason, .. }) => {
                prop_assert!(!field.is_empty() && !reason.is_empty());
                prop_assert!(!reason.contains("untagged"), "{}", reason);
            }
            Err(e) => prop_assert!(false, "parsing can only fail as bad input: {}", e),
        }
    }

    #[test]
    fn arbitrary_text_is_refused_as_bad_input(text in "(?s).{0,300}") {
        match Scenario::from_str_in(&text, "fuzz.toml", std::path::Path::new(".")) {
            Ok(_) => {}
            Err(e) => prop_assert_eq!(e.exit_code(), 2),
        }
    }
}
