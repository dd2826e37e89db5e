//! A scenario's `[controller]` parameters as osmc-core's [`ControllerSpec`]: each TOML value
//! converted by its kind (and a joint list from 1-based joint numbers), then checked against
//! the parameters the controller declares. No controller is named here; the declarations
//! decide.

use crate::error::SimResult;
use crate::scenario::Scenario;
use osmc_core::Task;
use osmc_core::control::params::{self, Context, ControllerSpec, Params, RawValue, Shape};
use osmc_core::control::registry::Registration;

/// The checked parameters of the scenario's controller on a robot of `n` joints;
/// [`params::Default::InitialConfiguration`] takes `q0`. A refusal names
/// `controller.<key>`.
pub fn controller_params(
    sc: &Scenario,
    reg: &Registration,
    n: usize,
    task: Task,
    q0: &[f64],
) -> SimResult<(ControllerSpec, Params)> {
    let mut spec = ControllerSpec::new(task);
    for (key, value) in &sc.spec.controller.params {
        let field = format!("controller.{key}");
        let shape = params::declaration(reg, key).map(|p| p.shape);
        let raw = raw_value(value, &field, shape, n).map_err(|e| sc.bad(&field, e))?;
        spec.set(key, raw);
    }
    let ctx = Context {
        initial_configuration: Some(q0),
    };
    let p = params::resolve(reg, n, &spec, ctx)
        .map_err(|e| sc.bad(&format!("controller.{}", e.key), e.error))?;
    Ok((spec, p))
}

/// One TOML value by its kind; a joint list (when the declaration says so) is written as
/// joint numbers 1..=n, like `coordinates.joints`.
fn raw_value(
    v: &toml::Value,
    field: &str,
    shape: Option<Shape>,
    n: usize,
) -> Result<RawValue, String> {
    use toml::Value as V;
    let number = |x: &V| match x {
        V::Float(f) => Some(*f),
        V::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match v {
        V::Float(_) | V::Integer(_) if shape != Some(Shape::JointList) => {
            Ok(RawValue::Number(number(v).unwrap_or(f64::NAN)))
        }
        V::Boolean(b) => Ok(RawValue::Flag(*b)),
        V::String(s) => Ok(RawValue::Text(s.clone())),
        V::Array(a) if shape == Some(Shape::JointList) => {
            let mut numbers = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                match x {
                    V::Integer(k) => numbers.push(*k),
                    other => {
                        return Err(format!(
                            "[{i}]: expected a joint number, got {}",
                            other.type_str()
                        ));
                    }
                }
            }
            // The core's check, as for `coordinates.joints` and Python's `joints=`.
            osmc_core::joint_numbers::joint_indices(field, &numbers, n)
                .map(RawValue::Joints)
                .map_err(|e| e.to_string())
        }
        V::Array(a) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                out.push(
                    number(x)
                        .ok_or_else(|| format!("[{i}]: expected a number, got {}", x.type_str()))?,
                );
            }
            Ok(RawValue::Numbers(out))
        }
        other => Err(format!(
            "expected {}, got {}",
            shape.map_or_else(|| "a value".to_string(), Shape::describe),
            other.type_str()
        )),
    }
}
