//! The parameters' JSON object as a `ControllerSpec`: each value by its kind, joint lists
//! from joint numbers 1..=n, and a refusal that names the key.

use osmc_c::params::set_json;
use osmc_c::status::{CResult, Failure};
use osmc_core::Task;
use osmc_core::control::ControllerSpec;
use osmc_core::control::params::RawValue;

fn spec_of(name: &str, json: &str, n: usize) -> CResult<ControllerSpec> {
    let reg = osmc_core::control::registration(name).map_err(Failure::from)?;
    let mut spec = ControllerSpec::new(Task::parse("pose").map_err(Failure::from)?);
    set_json(reg, &mut spec, json, n)?;
    Ok(spec)
}

#[test]
fn values_keep_their_kind_and_joint_lists_are_numbers_from_one() {
    let spec = spec_of(
        "cartesian_impedance",
        r#"{"stiffness": [1, 2.5], "damping_ratio": 0.7, "joints": [3, 1],
            "compensate_velocity": true, "joint_stiffness": null}"#,
        7,
    )
    .expect("parses");
    assert_eq!(
        spec.get("stiffness"),
        Some(&RawValue::Numbers(vec![1.0, 2.5]))
    );
    assert_eq!(spec.get("damping_ratio"), Some(&RawValue::Number(0.7)));
    assert_eq!(spec.get("joints"), Some(&RawValue::Joints(vec![2, 0])));
    assert_eq!(spec.get("compensate_velocity"), Some(&RawValue::Flag(true)));
    assert_eq!(spec.get("joint_stiffness"), None);
    assert!(spec_of("passive", "  ", 7).is_ok());
}

#[test]
fn refusals_name_the_key() {
    let e = spec_of("cartesian_impedance", r#"{"joints": [0]}"#, 7).expect_err("joint 0");
    assert!(
        e.message.starts_with("params.joints: joints[0] = 0"),
        "{}",
        e.message
    );
    let e = spec_of("passive", r#"{"stiffness": {"a": 1}}"#, 7).expect_err("object");
    assert!(
        e.message.contains("params.stiffness: expected"),
        "{}",
        e.message
    );
    let e = spec_of("passive", "[1, 2]", 7).expect_err("array");
    assert!(e.message.contains("got an array"), "{}", e.message);
    let e = spec_of("passive", "{", 7).expect_err("not JSON");
    assert!(e.message.starts_with("params: not JSON"), "{}", e.message);
}
