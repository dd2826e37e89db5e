//! `osmc._osmc.simulate`: runs a scenario file through osmc-sim and hands back the logged
//! arrays and the metrics. Conversion only; the simulation is osmc-sim's.

use crate::convert::{non_negative, out_nd, rows};
use crate::errors::{SignalCheck, file_error, value_error};
use osmc_sim::interrupt::Interrupt;
use osmc_sim::{RunOptions, RunResult, Scenario, SimError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// The checks both entry points make before touching the scenario.
fn check_run_args(scenario: &std::path::Path, duration: Option<f64>) -> PyResult<()> {
    if let Some(d) = duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(value_error(format!(
            "duration: must be a positive number of seconds, got {d}"
        )));
    }
    match std::fs::metadata(scenario) {
        Ok(md) if md.is_file() => Ok(()),
        Ok(md) => Err(file_error(format!(
            "{}: not a regular file (a {}); refusing to read it",
            scenario.display(),
            osmc_core::files::file_kind(&md)
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(file_error(format!(
            "{}: scenario file not found",
            scenario.display()
        ))),
        Err(e) => Err(file_error(format!("{}: {e}", scenario.display()))),
    }
}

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
    check_run_args(&scenario, duration)?;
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

/// Runs the scenario once per initial configuration (osmc-sim's sweep: all cores, no logs)
/// and returns the table as a dict of NumPy arrays, one entry per run: `q0` (runs × n),
/// `ok` (bool), `coupling_per_rad`, `peak_task_deviation`, `peak_self_deviation`,
/// `max_settling_time`, `left_domain` (NaN without a domain), `wall_time`, and `reason`
/// (a list of str, "" for runs that finished), plus `name`, `duration`, `jobs` and the
/// sweep's `wall_s`.
///
/// `q0` gives the configurations (runs × n); without it `samples` configurations are drawn
/// around the scenario's start, each joint offset uniformly by up to `spread` rad (the
/// first run is the start itself). The GIL is released; Ctrl-C stops the sweep within
/// 0.1 s and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenario, q0=None, samples=100, spread=0.3, seed=0, jobs=0, model=None, duration=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_many<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    q0: Option<&Bound<'py, PyAny>>,
    samples: i64,
    spread: f64,
    seed: i64,
    jobs: i64,
    model: Option<PathBuf>,
    duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    check_run_args(&scenario, duration)?;
    if !(spread.is_finite() && spread >= 0.0) {
        return Err(value_error(format!(
            "spread: must be a finite angle >= 0 (rad), got {spread}"
        )));
    }
    let samples = non_negative(samples, "samples")?;
    let jobs = non_negative(jobs, "jobs")?;
    let seed = non_negative(seed, "seed")? as u64;
    let to_py = |e: SimError| match e {
        SimError::Output { .. } => file_error(e.to_string()),
        other => value_error(other.to_string()),
    };
    let sc = Scenario::from_file(&scenario).map_err(to_py)?;
    let q0s: Vec<Vec<f64>> = match q0 {
        Some(obj) => {
            let start = py
                .detach(|| osmc_sim::sweep::initial_configuration(&sc))
                .map_err(to_py)?;
            let n = start.len();
            let (count, flat) = rows(obj, "q0", n)?;
            if count == 0 {
                return Err(value_error("q0: no configurations (0 rows)"));
            }
            flat.chunks(n).map(<[f64]>::to_vec).collect()
        }
        None => {
            if samples == 0 {
                return Err(value_error("samples: must be at least 1"));
            }
            py.detach(|| osmc_sim::perturbed_configurations(&sc, samples, spread, seed))
                .map_err(to_py)?
        }
    };
    let check = Arc::new(SignalCheck::default());
    let poll = Arc::clone(&check);
    let opts = osmc_sim::SweepOptions {
        model,
        duration,
        jobs,
        interrupt: Some(Interrupt::new(move || {
            poll.stop().then(|| "KeyboardInterrupt".to_string())
        })),
        progress: None,
    };
    let result = py.detach(|| osmc_sim::sweep(&sc, &q0s, &opts));
    py.check_signals()?;
    let res = result.map_err(to_py)?;
    if res.interrupted.is_some() {
        return Err(check.error());
    }
    let n = q0s.first().map_or(0, Vec::len);
    let k = res.rows.len();
    let col = |f: fn(&osmc_sim::SweepRow) -> f64| -> Vec<f64> { res.rows.iter().map(f).collect() };
    let d = PyDict::new(py);
    d.set_item("name", &res.name)?;
    d.set_item("duration", res.duration)?;
    d.set_item("jobs", res.jobs)?;
    d.set_item("wall_s", res.wall_time)?;
    let flat: Vec<f64> = res.rows.iter().flat_map(|r| r.q0.iter().copied()).collect();
    d.set_item("q0", out_nd(py, flat, &[k, n])?)?;
    let ok: Vec<bool> = res.rows.iter().map(|r| r.failure.is_none()).collect();
    d.set_item("ok", numpy::PyArray1::from_vec(py, ok))?;
    for (name, f) in [
        (
            "coupling_per_rad",
            (|r| r.coupling_per_rad) as fn(&osmc_sim::SweepRow) -> f64,
        ),
        ("peak_task_deviation", |r| r.peak_task_deviation),
        ("peak_self_deviation", |r| r.peak_self_deviation),
        ("max_settling_time", |r| r.max_settling_time),
        ("left_domain", |r| {
            r.left_domain.map_or(f64::NAN, |b| f64::from(u8::from(b)))
        }),
        ("wall_time", |r| r.wall_time),
    ] {
        d.set_item(name, out_nd(py, col(f), &[k])?)?;
    }
    let reasons: Vec<String> = res
        .rows
        .iter()
        .map(|r| r.failure.clone().unwrap_or_default())
        .collect();
    d.set_item("reason", reasons)?;
    Ok(d)
}
