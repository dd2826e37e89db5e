//! Every integration test of osmc-sim in one binary (`cargo test -p osmc-sim --test suite`;
//! a file's tests alone: `--test suite <file name>::`). One binary links the crate and
//! instantiates its generic code once, where a binary per file did it once per file.
//! A file under tests/ that is not declared here fails `every_test_file_is_declared`.

mod common;
#[path = "../../osmc-core/tests/counting_alloc/mod.rs"]
mod counting_alloc;

mod cli;
mod fuzz_scenario;
mod fuzz_schedule;
mod measured_loop;
mod models;
mod orientation_prefilter;
mod output_targets;
mod precision;
mod reliability;
mod robot_limits;
mod scenario_schema_doc;
mod simulation;
mod spatial;
mod spatial_osmc;
mod sweep;

#[test]
fn every_test_file_is_declared() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let suite = include_str!("suite.rs");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("tests/").flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".rs") else {
            continue;
        };
        if stem != "suite" && !suite.contains(&format!("mod {stem};")) {
            missing.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "tests/ files not declared in tests/suite.rs (they would never run): {missing:?}"
    );
}
