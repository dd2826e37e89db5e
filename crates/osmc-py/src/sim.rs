//! `osmc._osmc.simulate`: runs a scenario file through osmc-sim and hands back the logged
//! arrays and the metrics. Conversion only; the simulation is osmc-sim's.

use crate::convert::out_nd;
use crate::errors::{SignalCheck, file_error, value_error};
use osmc_sim::interrupt::Interrupt;
use osmc_sim::{RunOptions, RunResult, SimError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// Runs the scenario file `scenario` (TOML, see docs/logs.md) and returns a dict with
/// `name`, `dims` (n, m, r), `log` (path or None), `metrics_json` (str), `failure`
/// (None, or the reason when the run diverged — the arrays then hold what was simulated)
/// and `arrays`: one NumPy array (samples × width) per logged field (`t`, `q`, `qd`, `tau`,
/// `x`, `x_d`, `xi`, `xi_d`, `xdd_err`, `xdd_curv`, `xdd_cc`, `energy`, `sigma_min`, ...).
///
/// Bad scenarios raise `OsmcValueError` (a missing file `OsmcFileError`) naming the file
/// and the field. The GIL is released while the simulation runs; Ctrl-C stops it within
/// 0.1 s, finishes the log (status "interrupted") and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenario, model=None, out=None, duration=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    model: Option<PathBuf>,
    out: Option<PathBuf>,
    duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(d) = duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(value_error(format!(
            "duration: must be a positive number of seconds, got {d}"
        )));
    }
    if !scenario.is_file() {
        return Err(file_error(format!(
            "{}: scenario file not found",
            scenario.display()
        )));
    }
    let check = Arc::new(SignalCheck::default());
    let poll = Arc::clone(&check);
    let opts = RunOptions {
        model,
        out,
        duration,
        progress: false,
        interrupt: Some(Interrupt::new(move || {
            poll.stop().then(|| "KeyboardInterrupt".to_string())
        })),
        discard_samples: false,
    };
    let result: Result<RunResult, SimError> =
        py.detach(|| osmc_sim::run_scenario_file(&scenario, &opts));
    // A signal that arrived while the run finished is raised now, before NumPy is touched.
    py.check_signals()?;
    let run = result.map_err(|e| match e {
        SimError::BadInput { .. } => value_error(e.to_string()),
        SimError::Output { .. } => file_error(e.to_string()),
        other => value_error(other.to_string()),
    })?;
    if run.interrupted.is_some() {
        return Err(check.error());
    }
    let d = PyDict::new(py);
    d.set_item("name", &run.name)?;
    d.set_item("dims", run.dims)?;
    d.set_item(
        "log",
        run.log_path.as_ref().map(|p| p.display().to_string()),
    )?;
    d.set_item("metrics_json", run.metrics_json())?;
    d.set_item("failure", run.failure.as_ref().map(|f| f.to_string()))?;
    let arrays = PyDict::new(py);
    for field in RunResult::FIELDS {
        if let Some((rows, cols, data)) = run.array(field) {
            arrays.set_item(field, out_nd(py, data, &[rows, cols])?)?;
        }
    }
    d.set_item("arrays", arrays)?;
    Ok(d)
}
