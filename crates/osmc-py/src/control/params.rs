//! Python keyword arguments as controller parameters: each value converted by its Python
//! type (and a joint list by the declaration), then checked by osmc-core against what the
//! controller declares. `osmc.controller_parameters()` shows the declarations.

use crate::convert::any_vector;
use crate::errors::{IntoPyResult, value_error};
use osmc_core::control::params::{self, ControllerSpec, Param, RawValue, Shape};
use osmc_core::control::registry::{REGISTRY, Registration};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

/// One keyword value: bool, str, number or a vector (a joint list: [`joint_indices`]).
pub(crate) fn raw_value(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<RawValue> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(RawValue::Flag(obj.extract::<bool>()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(RawValue::Text(s.to_str()?.to_string()));
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(RawValue::Number(v));
    }
    Ok(RawValue::Numbers(any_vector(obj, key)?))
}

/// The 0-based indices of a list of joint numbers 1..=n (as q₁…qₙ), checked by the core as
/// a scenario's are.
pub(crate) fn joint_indices(obj: &Bound<'_, PyAny>, key: &str, n: usize) -> PyResult<Vec<usize>> {
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| value_error(format!("{key}: expected a list of joint numbers (1..={n})")))?
        .collect::<PyResult<_>>()?;
    let mut numbers = Vec::with_capacity(items.len());
    for (i, it) in items.iter().enumerate() {
        if it.is_instance_of::<PyBool>() {
            return Err(value_error(format!(
                "{key}[{i}]: expected a joint number (an int in 1..={n}), got a bool"
            )));
        }
        numbers.push(it.extract::<i64>().map_err(|_| {
            value_error(format!(
                "{key}[{i}]: expected a joint number (an int in 1..={n})"
            ))
        })?);
    }
    osmc_core::joint_numbers::joint_indices(key, &numbers, n).py_err()
}

/// `spec` with the keyword arguments set for a robot of `n` joints (a `None` value means
/// "not given").
pub(crate) fn set_kwargs(
    reg: &Registration,
    spec: &mut ControllerSpec,
    kwargs: Option<&Bound<'_, PyDict>>,
    n: usize,
) -> PyResult<()> {
    let Some(kw) = kwargs else {
        return Ok(());
    };
    for (k, v) in kw.iter() {
        if v.is_none() {
            continue;
        }
        let key: String = k.extract()?;
        let raw = match params::declaration(reg, &key).map(|p| p.shape) {
            Some(Shape::JointList) => RawValue::Joints(joint_indices(&v, &key, n)?),
            _ => raw_value(&v, &key)?,
        };
        spec.set(&key, raw);
    }
    Ok(())
}

fn describe<'py>(py: Python<'py>, p: &Param) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", p.name)?;
    d.set_item("shape", p.shape.describe())?;
    d.set_item("unit", p.unit)?;
    d.set_item("default", p.default.describe())?;
    d.set_item("bounds", p.bounds.describe())?;
    d.set_item("doc", p.doc)?;
    Ok(d)
}

/// The declared parameters of controller ``name`` (or of every controller: each entry then
/// also lists the ``controllers`` that take it), as dicts with ``name``, ``shape``,
/// ``unit``, ``default``, ``bounds`` and ``doc`` — the keyword arguments of
/// :class:`Controller` and the keys of a scenario's ``[controller]`` table.
#[pyfunction]
#[pyo3(signature = (name=None))]
pub fn controller_parameters<'py>(
    py: Python<'py>,
    name: Option<&str>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    match name {
        Some(n) => {
            let reg = osmc_core::control::registry::lookup(n).ok_or_else(|| {
                value_error(format!(
                    "name: unknown controller {n:?}; known: {}",
                    osmc_core::control::registry::names().join(", ")
                ))
            })?;
            reg.params.iter().map(|p| describe(py, p)).collect()
        }
        None => params::all_params()
            .into_iter()
            .map(|p| {
                let d = describe(py, p)?;
                let takers: Vec<&str> = REGISTRY
                    .iter()
                    .filter(|r| r.params.iter().any(|q| q.name == p.name))
                    .map(|r| r.name)
                    .collect();
                d.set_item("controllers", takers)?;
                Ok(d)
            })
            .collect(),
    }
}
