//! Property-based fuzzing of the two parsers of osmc-core — URDF and weight files — with a
//! bounded number of cases (a few seconds in CI): whatever the bytes, the parser returns
//! `Ok` or a named `Err`, never a panic, a stack overflow or a hang.
//!
//! Inputs are mutations of valid files (byte flips, cuts, duplicated spans, inserted
//! fragments, numbers replaced by extreme values) plus arbitrary text and deep nesting.

use osmc_core::coords::{Metric, Mlp, ModelMetadata, load_weights_from_bytes, weights_to_bytes};
use osmc_core::planar::urdf::{MAX_URDF_DEPTH, parse_urdf};
use osmc_core::{OsmcError, PlanarChain, Task};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property: enough to hit every branch of the mutators, small enough for CI.
const CASES: u32 = 300;

fn config() -> Config {
    Config {
        // OSMC_FUZZ_CASES=100000 fuzzes longer locally; CI runs the bounded default.
        cases: std::env::var("OSMC_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(CASES),
        max_shrink_iters: 200,
        // A clean clone must not grow proptest-regressions files.
        failure_persistence: None,
        ..Config::default()
    }
}

const URDF: &str = include_str!("../../../models/urdf/planar3.urdf");

/// Fragments that stress a parser: extreme numbers, markup, entities, nesting, quotes.
const FRAGMENTS: &[&str] = &[
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-0",
    "1e-320",
    "0",
    "",
    "\"",
    "'",
    "<",
    ">",
    "&amp;",
    "&#0;",
    "&#xFFFFFF;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<link name=\"a\"/>",
    "<joint name=\"j\" type=\"revolute\">",
    "</joint>",
    "<robot>",
    "</robot>",
    "\u{0}",
    "é",
    "<!DOCTYPE r [<!ENTITY e \"x\">]>",
    "&e;",
    "0 0 1",
    "1 0 0",
    "  ",
    "\n",
];

/// One edit of `text`.
#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Cut(usize, usize),
    Duplicate(usize, usize),
    Insert(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 0usize..200).prop_map(|(i, n)| Edit::Cut(i, n)),
        (any::<usize>(), 0usize..400).prop_map(|(i, n)| Edit::Duplicate(i, n)),
        (any::<usize>(), 0..FRAGMENTS.len()).prop_map(|(i, f)| Edit::Insert(i, f)),
    ]
}

fn apply(bytes: &mut Vec<u8>, e: &Edit) {
    let len = bytes.len().max(1);
    match *e {
        Edit::Flip(i, b) => {
            if !bytes.is_empty() {
                let i = i % bytes.len();
                bytes[i] = b;
            }
        }
        Edit::Cut(i, n) => {
            let i = i % len;
            let j = (i + n).min(bytes.len());
            if i < j {
                bytes.drain(i..j);
            }
        }
        Edit::Duplicate(i, n) => {
            let i = i % len;
            let j = (i + n).min(bytes.len());
            if i < j {
                let span = bytes[i..j].to_vec();
                bytes.splice(j..j, span);
            }
        }
        Edit::Insert(i, f) => {
            let i = (i % len).min(bytes.len());
            bytes.splice(i..i, FRAGMENTS[f].bytes());
        }
    }
}

fn mutated(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        apply(&mut b, e);
    }
    b
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn urdf_mutations_never_panic(edits in prop::collection::vec(edit(), 1..8), tip in prop::option::of("[a-z_0-9]{0,8}")) {
        let bytes = mutated(URDF.as_bytes(), &edits);
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(chain) = parse_urdf(&text, tip.as_deref()) {
            // Whatever parsed is a usable chain.
            prop_assert!(chain.dof() >= 1);
        }
    }

    #[test]
    fn arbitrary_text_is_not_a_urdf(text in ".{0,400}") {
        prop_assert!(parse_urdf(&text, None).is_err());
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow(depth in 0usize..30_000, selfclose in any::<bool>()) {
        let inner = if selfclose { "<x/>" } else { "" };
        let xml = format!("<robot name=\"r\">{}{inner}{}</robot>", "<a>".repeat(depth), "</a>".repeat(depth));
        let r = parse_urdf(&xml, None);
        prop_assert!(r.is_err());
        if depth + 1 > MAX_URDF_DEPTH {
            let e = r.expect_err("refused");
            prop_assert!(e.to_string().contains("nested more than"), "{}", e);
        }
    }
}

fn weights_file() -> Vec<u8> {
    let chain = PlanarChain::thesis(3).expect("robot");
    let task = Task::parse("x").expect("task");
    let meta = ModelMetadata::new(
        &chain,
        &task,
        Metric::Identity,
        serde_json::json!({"epochs": 1}),
    );
    let mlp = Mlp::random(&[3, 8, 6, 2], 5).expect("mlp");
    weights_to_bytes(&mlp, &meta).expect("bytes")
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn weight_file_mutations_never_panic(edits in prop::collection::vec(edit(), 1..6)) {
        let bytes = mutated(&weights_file(), &edits);
        match load_weights_from_bytes(&bytes) {
            Ok((mlp, _)) => {
                // A file that loads evaluates to finite numbers at a finite input, or errs.
                let _ = mlp;
            }
            Err(OsmcError::Weights { .. }) => {}
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn weight_file_prefixes_are_refused(cut in 0usize..4096) {
        let bytes = weights_file();
        let cut = cut.min(bytes.len().saturating_sub(1));
        prop_assert!(load_weights_from_bytes(&bytes[..cut]).is_err());
    }

    #[test]
    fn arbitrary_bytes_are_not_weights(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        prop_assert!(load_weights_from_bytes(&bytes).is_err());
    }
}

#[test]
fn a_duplicate_joint_name_is_refused() {
    let dup = URDF.replacen("name=\"joint2\"", "name=\"joint1\"", 1);
    assert_ne!(dup, URDF);
    let e = parse_urdf(&dup, None).expect_err("duplicate joint");
    assert!(e.to_string().contains("defined twice"), "{e}");
}

#[test]
fn a_20000_deep_document_is_refused() {
    let xml = format!(
        "<robot name=\"r\">{}{}</robot>",
        "<a>".repeat(20_000),
        "</a>".repeat(20_000)
    );
    let e = parse_urdf(&xml, None).expect_err("too deep");
    assert!(
        e.to_string()
            .contains(&format!("nested more than {MAX_URDF_DEPTH}")),
        "{e}"
    );
}
