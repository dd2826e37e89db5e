//! A controller's parameters as a C caller writes them — one JSON object, the keys of a
//! scenario's `[controller]` table (`{"stiffness": [1500, 1500, 1500, 150, 150, 150],
//! "damping_ratio": 0.7}`) — as osmc-core's [`ControllerSpec`]: each value converted by its
//! JSON kind (and a joint list, by the declaration, from joint numbers 1..=n), then checked
//! by the core's `params::resolve` against what the controller declares, as the simulator
//! and Python do. No parameter is named here; the declarations decide.

use crate::status::{CResult, Failure};
use osmc_core::control::params::{self, ControllerSpec, RawValue, Shape};
use osmc_core::control::registry::Registration;
use serde_json::Value;

/// `spec` with every key of the JSON object `json` set (an empty or all-blank string: no
/// parameters) for a robot of `n` joints. A refusal names `params.<key>`.
pub fn set_json(
    reg: &Registration,
    spec: &mut ControllerSpec,
    json: &str,
    n: usize,
) -> CResult<()> {
    if json.trim().is_empty() {
        return Ok(());
    }
    let doc: Value = serde_json::from_str(json).map_err(|e| {
        Failure::invalid(format!(
            "params: not JSON ({e}); expected an object such as {{\"damping_ratio\": 0.7}}"
        ))
    })?;
    let Value::Object(map) = doc else {
        return Err(Failure::invalid(format!(
            "params: expected a JSON object of parameters, got {}",
            kind(&doc)
        )));
    };
    for (key, value) in &map {
        if value.is_null() {
            continue; // "not given", as Python's None
        }
        let shape = params::declaration(reg, key).map(|p| p.shape);
        let raw = raw_value(value, key, shape, n)
            .map_err(|reason| Failure::invalid(format!("params.{key}: {reason}")))?;
        spec.set(key, raw);
    }
    Ok(())
}

/// One JSON value by its kind; a joint list (when the declaration says so) is written as
/// joint numbers 1..=n, as a scenario's `joints` and Python's `joints=` are.
fn raw_value(v: &Value, key: &str, shape: Option<Shape>, n: usize) -> Result<RawValue, String> {
    match v {
        Value::Array(a) if shape == Some(Shape::JointList) => {
            let mut numbers = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                numbers.push(x.as_i64().ok_or_else(|| {
                    format!("[{i}]: expected a joint number (1..={n}), got {}", kind(x))
                })?);
            }
            osmc_core::joint_numbers::joint_indices(key, &numbers, n)
                .map(RawValue::Joints)
                .map_err(|e| e.to_string())
        }
        Value::Number(x) => Ok(RawValue::Number(x.as_f64().unwrap_or(f64::NAN))),
        Value::Bool(b) => Ok(RawValue::Flag(*b)),
        Value::String(s) => Ok(RawValue::Text(s.clone())),
        Value::Array(a) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                out.push(
                    x.as_f64()
                        .ok_or_else(|| format!("[{i}]: expected a number, got {}", kind(x)))?,
                );
            }
            Ok(RawValue::Numbers(out))
        }
        other => Err(format!(
            "expected {}, got {}",
            shape.map_or_else(|| "a value".to_string(), Shape::describe),
            kind(other)
        )),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use osmc_core::Task;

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
}
