//! `osmc.Prefilter`: the set-point prefilter of osmc-core as a Python class.

// The signature needs ω₀ = 2π as a literal (pyo3 shows constants as `...`); the const
// check below ties it to THESIS_OMEGA0, so clippy's "use TAU" does not apply.
#![allow(clippy::approx_constant)]

use crate::convert::{finite, out1, vector};
use crate::errors::{IntoPyResult, value_error};
use numpy::PyArray1;
use osmc_core::control::{Prefilter, PrefilterState, THESIS_OMEGA0, THESIS_ZETA};
use pyo3::prelude::*;

// Python signatures need literal defaults; these keep them equal to the core's constants.
const _: () = assert!(THESIS_OMEGA0 == 6.283185307179586);
const _: () = assert!(THESIS_ZETA == 0.7);

/// The second-order set-point prefilter of thesis eq. 6.13,
/// ẍ_d = ω₀²(x̂_d − x_d) − 2ζω₀ẋ_d, with its own RK4 step (defaults: the thesis's
/// ω₀ = 2π, ζ = 0.7). Start it at ``x0``; ``step(target, dt)`` advances the state and
/// returns ``(x_d, x_d_dot, x_d_ddot)`` after the step.
#[derive(Debug)]
#[pyclass(name = "Prefilter", module = "osmc")]
pub struct PyPrefilter {
    state: PrefilterState,
}

#[pymethods]
impl PyPrefilter {
    #[new]
    #[pyo3(signature = (x0, omega0=6.283185307179586, zeta=0.7))]
    fn new(x0: &Bound<'_, PyAny>, omega0: f64, zeta: f64) -> PyResult<Self> {
        let x0 = crate::convert::any_vector(x0, "x0")?;
        let filter = Prefilter::new(x0.len(), omega0, zeta).py_err()?;
        Ok(PyPrefilter {
            state: PrefilterState::new(filter, &x0).py_err()?,
        })
    }

    /// x_d, the filtered position.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, self.state.position())
    }

    /// ẋ_d, the filtered velocity.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, self.state.velocity())
    }

    /// (x_d, ẋ_d, ẍ_d) of the current state for the input ``target`` (no step).
    #[allow(clippy::type_complexity)]
    fn desired<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let d = self.state.filter().dim();
        let target = vector(target, "target", d)?;
        let (mut x, mut v, mut a) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        self.state
            .filter()
            .desired(self.state.state(), &target, &mut x, &mut v, &mut a)
            .py_err()?;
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
        let d = self.state.filter().dim();
        let t = vector(target, "target", d)?;
        let dt = finite(dt, "dt")?;
        if dt <= 0.0 {
            return Err(value_error(format!("dt must be > 0, got {dt}")));
        }
        self.state.step_rk4(&t, dt).py_err()?;
        self.desired(py, target)
    }
}
