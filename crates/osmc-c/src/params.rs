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
