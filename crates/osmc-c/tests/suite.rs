//! Every integration test of osmc-c in one binary (`cargo test -p osmc-c --test suite`; a
//! file's tests alone: `--test suite <file name>::`). A file under tests/ that is not
//! declared here fails `every_test_file_is_declared`.

// The tests call the C entry points as C does (raw pointers, `unsafe extern "C"`), and the
// counting allocator is a `GlobalAlloc`: both are unsafe by definition.
#![allow(unsafe_code)]

// The counting allocator of osmc-core's zero-allocation tests, the same file.
#[path = "../../osmc-core/tests/counting_alloc/mod.rs"]
mod counting_alloc;

mod c_programs;
mod calls;
mod header;
mod params;
mod status;
mod step_allocations;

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
