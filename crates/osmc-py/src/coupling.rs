//! `osmc.coupling_per_rad`: osmc-sim's coupling per radian of a run, from the `metrics`
//! dict of `osmc.simulate` (or the `osmc simulate --json` output). Conversion only; the
//! definition is `osmc_sim::coupling`.

use crate::errors::value_error;
use osmc_sim::coupling::max_per_rad;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Reads one number of a phase dict, naming the phase and the key when it is missing.
fn number(phase: &Bound<'_, PyAny>, index: usize, key: &str) -> PyResult<f64> {
    let v = phase
        .get_item(key)
        .map_err(|_| value_error(format!("phases[{index}]: no {key:?}")))?;
    v.extract::<f64>()
        .map_err(|_| value_error(format!("phases[{index}].{key}: expected a number, got {v}")))
}

/// The coupling per radian of a run: max over its `self_only` phases of
/// `peak_task_deviation / joint_travel`, phases whose joints travelled at most
/// `COUPLING_MIN_TRAVEL_RAD` (0.05 rad) skipped; None when no phase counts.
///
/// `metrics` is the `metrics` dict of `osmc.simulate` (its `phases` are read) or the list of
/// phase dicts itself (keys `kind`, `peak_task_deviation`, `joint_travel`); bad entries raise
/// `OsmcValueError` naming the phase and the key.
///
/// Example:
///     >>> phases = [{"kind": "self_only", "peak_task_deviation": 0.02, "joint_travel": 0.5},
///     ...           {"kind": "self_only", "peak_task_deviation": 0.01, "joint_travel": 0.01}]
///     >>> osmc.coupling_per_rad(phases)
///     0.04
#[pyfunction]
pub fn coupling_per_rad(metrics: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    let phases = match metrics.cast::<PyDict>() {
        Ok(d) => d.get_item("phases")?.ok_or_else(|| {
            value_error("metrics: no \"phases\" (pass osmc.simulate(...)[\"metrics\"])")
        })?,
        Err(_) => metrics.clone(),
    };
    let mut pairs = Vec::new();
    for (i, p) in phases.try_iter()?.enumerate() {
        let p = p?;
        let kind = p
            .get_item("kind")
            .map_err(|_| value_error(format!("phases[{i}]: no \"kind\"")))?;
        if kind.extract::<String>().ok().as_deref() != Some("self_only") {
            continue;
        }
        pairs.push((
            number(&p, i, "peak_task_deviation")?,
            number(&p, i, "joint_travel")?,
        ));
    }
    Ok(max_per_rad(pairs))
}
