//! `osmc.Prefilter`: the set-point prefilter of osmc-core as a Python class.

// The signature needs ω₀ = 2π as a literal (pyo3 shows constants as `...`); the const
// check below ties it to THESIS_OMEGA0, so clippy's "use TAU" does not apply.
#![allow(clippy::approx_constant)]

use crate::convert::{finite, out1, vector};
use crate::errors::{IntoPyResult, value_error};
use numpy::PyArray1;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{ChartPrefilter, Prefilter, PrefilterState, THESIS_OMEGA0, THESIS_ZETA};
use osmc_core::{RobotVisitor, Task};
use pyo3::prelude::*;

// Python signatures need literal defaults; these keep them equal to the core's constants.
const _: () = assert!(THESIS_OMEGA0 == 6.283185307179586);
const _: () = assert!(THESIS_ZETA == 0.7);

/// The second-order set-point prefilter of thesis eq. 6.13,
/// ẍ_d = ω₀²(x̂_d − x_d) − 2ζω₀ẋ_d, with its own RK4 step (defaults: the thesis's
/// ω₀ = 2π, ζ = 0.7). Start it at ``x0``; ``step(target, dt)`` advances the state and
/// returns ``(x_d, x_d_dot, x_d_ddot)`` after the step.
///
/// With ``chain`` and ``task`` the set point is [x (the task's m rows); rest] and it is
/// filtered on the rotation group, as the simulator does: orientation rows in the chart
/// log(R R₀ᵀ) around ``x0``'s, handed back as the rotation vector of R_d, the angular
/// velocity ω_d and its rate (componentwise filtering of rotation vectors goes wrong where
/// they wrap at a half turn, e.g. at the Panda's ready pose).
#[derive(Debug)]
#[pyclass(name = "Prefilter", module = "osmc")]
pub struct PyPrefilter {
    filter: Filter,
}

#[derive(Debug)]
enum Filter {
    Plain(PrefilterState),
    Chart(Box<ChartPrefilter>),
}

/// Builds the charted prefilter on the concrete robot model.
struct Charted<'a> {
    task: &'a Task,
    x0: &'a [f64],
    omega0: f64,
    zeta: f64,
}

impl RobotVisitor for Charted<'_> {
    type Output = osmc_core::Result<ChartPrefilter>;
    fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
        ChartPrefilter::new(robot, self.task, self.x0, self.omega0, self.zeta)
    }
}

impl PyPrefilter {
    fn dim(&self) -> usize {
        match &self.filter {
            Filter::Plain(s) => s.filter().dim(),
            Filter::Chart(c) => c.dim(),
        }
    }

    /// (x_d, ẋ_d, ẍ_d) for `target` (validated).
    fn desired_of(&mut self, target: &[f64]) -> PyResult<[Vec<f64>; 3]> {
        let d = self.dim();
        let (mut x, mut v, mut a) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        match &mut self.filter {
            Filter::Plain(s) => s
                .filter()
                .desired(s.state(), target, &mut x, &mut v, &mut a)
                .py_err()?,
            Filter::Chart(c) => c.desired(target, (&mut x, &mut v, &mut a)).py_err()?,
        }
        Ok([x, v, a])
    }
}

#[pymethods]
impl PyPrefilter {
    #[new]
    #[pyo3(signature = (x0, omega0=6.283185307179586, zeta=0.7, chain=None, task=None))]
    fn new(
        x0: &Bound<'_, PyAny>,
        omega0: f64,
        zeta: f64,
        chain: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
    ) -> PyResult<Self> {
        let x0 = crate::convert::any_vector(x0, "x0")?;
        let filter = match (chain, task) {
            (None, None) => {
                let filter = Prefilter::new(x0.len(), omega0, zeta).py_err()?;
                Filter::Plain(PrefilterState::new(filter, &x0).py_err()?)
            }
            (Some(chain), Some(task)) => {
                let task = Task::parse(task).py_err()?;
                let robot = crate::robot::robot_of(chain)?;
                let charted = robot
                    .visit(Charted {
                        task: &task,
                        x0: &x0,
                        omega0,
                        zeta,
                    })
                    .py_err()?;
                Filter::Chart(Box::new(charted))
            }
            _ => {
                return Err(value_error(
                    "chain and task: give both (a prefilter on the task's rotation group) or neither",
                ));
            }
        };
        Ok(PyPrefilter { filter })
    }

    /// x_d, the filtered position (with a chain: the pose as a task vector).
    #[getter]
    fn position<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(match &self.filter {
            Filter::Plain(s) => out1(py, s.position()),
            Filter::Chart(_) => {
                let zero = vec![0.0; self.dim()];
                let [x, ..] = self.desired_of(&zero)?;
                out1(py, &x)
            }
        })
    }

    /// ẋ_d, the filtered velocity (with a chain: ω_d on orientation rows).
    #[getter]
    fn velocity<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(match &self.filter {
            Filter::Plain(s) => out1(py, s.velocity()),
            Filter::Chart(_) => {
                let zero = vec![0.0; self.dim()];
                let [_, v, _] = self.desired_of(&zero)?;
                out1(py, &v)
            }
        })
    }

    /// (x_d, ẋ_d, ẍ_d) of the current state for the input ``target`` (no step).
    #[allow(clippy::type_complexity)]
    fn desired<'py>(
        &mut self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let target = vector(target, "target", self.dim())?;
        let [x, v, a] = self.desired_of(&target)?;
        Ok((out1(py, &x), out1(py, &v), out1(py, &a)))
    }

    /// Advances by ``dt`` (RK4) toward ``target``; returns (x_d, ẋ_d, ẍ_d) after the step.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let t = vector(target, "target", self.dim())?;
        let dt = finite(dt, "dt")?;
        if dt <= 0.0 {
            return Err(value_error(format!("dt must be > 0, got {dt}")));
        }
        match &mut self.filter {
            Filter::Plain(s) => s.step_rk4(&t, dt).py_err()?,
            Filter::Chart(c) => c.step_rk4(&t, dt).py_err()?,
        }
        let [x, v, a] = self.desired_of(&t)?;
        Ok((out1(py, &x), out1(py, &v), out1(py, &a)))
    }
}
