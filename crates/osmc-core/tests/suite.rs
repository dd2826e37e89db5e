//! Every integration test of osmc-core in one binary (`cargo test -p osmc-core --test suite`;
//! a file's tests alone: `--test suite <file name>::`). One binary links the crate and
//! instantiates its generic code once, where a binary per file did it once per file.
//! A file under tests/ that is not declared here fails `every_test_file_is_declared`.

mod common;
mod control_support;
mod counting_alloc;
mod weights_support;

mod alloc_dynamics;
mod architecture_paths;
mod control_allocations;
mod control_analytic;
mod control_augmented;
mod control_feedforward;
mod control_kinematic;
mod control_nullspace;
mod control_params;
mod control_prefilter;
mod control_projected;
mod control_registry;
mod control_resolve;
mod coords_alloc;
mod coords_alloc_f32;
mod coords_f32;
mod coords_mlp;
mod coords_weights;
mod coords_weights_errors;
mod dynamics;
mod energy_conservation;
mod fuzz_parsers;
mod integrability_allocations;
mod kinematics;
mod robot_limits;
mod robot_model_generic;
mod spatial;
mod urdf;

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
