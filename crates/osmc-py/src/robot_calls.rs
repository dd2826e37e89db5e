//! The method bodies `osmc.PlanarChain` and `osmc.SpatialChain` share: one function per
//! call, generic over osmc-core's [`RobotModel`], that converts the arrays in, calls the
//! model through its checked calls and converts the result out. The classes keep only what
//! differs — their docstrings, their default tasks and their own accessors — so a fix or a
//! check made here holds for both (and for a model added later).

use crate::blocks::{SIGNAL_BLOCK, blocked_by};
use crate::convert::{boxes, finite, non_negative, out_matrix, out_nd, out1, rows, vector};
use crate::errors::{IntoPyResult, SignalCheck, to_py, zeros};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::sampling::{SamplingOptions, sample_configurations_until};
use osmc_core::{OsmcError, RobotModel, Task, batch, task_error};
use pyo3::prelude::*;
use std::sync::{Mutex, MutexGuard};

/// A model with the workspace its single-configuration calls share.
pub(crate) struct Calls<'a, R: RobotModel> {
    /// The model.
    pub robot: &'a R,
    /// Its workspace (a poisoned lock is harmless: every algorithm overwrites what it reads).
    pub ws: &'a Mutex<R::Workspace>,
}

impl<R: RobotModel> Calls<'_, R> {
    fn ws(&self) -> MutexGuard<'_, R::Workspace> {
        self.ws.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn q(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        vector(obj, what, self.robot.dof())
    }

    /// M(q), (n, n).
    pub fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q, "q")?;
        out_matrix(py, self.robot.mass_matrix(&mut self.ws(), &q).py_err()?)
    }

    /// C(q, q̇), (n, n).
    pub fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, qd) = (self.q(q, "q")?, self.q(qd, "qd")?);
        out_matrix(
            py,
            self.robot
                .coriolis_matrix(&mut self.ws(), &q, &qd)
                .py_err()?,
        )
    }

    /// g(q), (n,).
    pub fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q, "q")?;
        let mut ws = self.ws();
        let g = self.robot.gravity_torques(&mut ws, &q).py_err()?;
        Ok(out1(py, g.as_slice()))
    }

    /// τ = M q̈ + C q̇ + g, (n,).
    pub fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (self.q(q, "q")?, self.q(qd, "qd")?, self.q(qdd, "qdd")?);
        let mut ws = self.ws();
        let tau = self
            .robot
            .inverse_dynamics(&mut ws, &q, &qd, &qdd)
            .py_err()?;
        Ok(out1(py, tau.as_slice()))
    }

    /// q̈ = M⁻¹ (τ − C q̇ − g), (n,).
    pub fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (self.q(q, "q")?, self.q(qd, "qd")?, self.q(tau, "tau")?);
        let mut ws = self.ws();
        let qdd = self
            .robot
            .forward_dynamics(&mut ws, &q, &qd, &tau)
            .py_err()?;
        Ok(out1(py, qdd.as_slice()))
    }

    /// T(q, q̇) (J).
    pub fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (q, qd) = (self.q(q, "q")?, self.q(qd, "qd")?);
        self.robot.kinetic_energy(&mut self.ws(), &q, &qd).py_err()
    }

    /// V(q) (J).
    pub fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = self.q(q, "q")?;
        self.robot.potential_energy(&mut self.ws(), &q).py_err()
    }

    /// x(q) in the task's rows, (m,).
    pub fn task_vector<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        task: &Task,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q, "q")?;
        let x = task_error::task_vector(self.robot, &mut self.ws(), &q, task).py_err()?;
        Ok(out1(py, &x))
    }

    /// x(q) ⊖ x_d, (m,).
    pub fn task_error<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        task: &Task,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q, "q")?;
        let x_d = vector(x_d, "x_d", task.dim())?;
        let e = task_error::task_error(self.robot, &mut self.ws(), &q, &x_d, task).py_err()?;
        Ok(out1(py, &e))
    }

    /// ∂(x(q) ⊖ x_d)/∂q, (m, n).
    pub fn task_error_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        task: &Task,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q, "q")?;
        let x_d = vector(x_d, "x_d", task.dim())?;
        let j =
            task_error::task_error_jacobian(self.robot, &mut self.ws(), &q, &x_d, task).py_err()?;
        out_matrix(py, &j)
    }

    /// The task Jacobians of K configurations, (K, m, n); parallel, GIL released.
    pub fn jacobians<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        task: &Task,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.robot.task_rows(task).py_err()?;
        let n = self.robot.dof();
        let (k, qs) = rows(qs, "Q", n)?;
        let mut out = zeros(k.saturating_mul(task.dim() * n), "jacobians")?;
        blocked_by(
            py,
            SIGNAL_BLOCK,
            n,
            task.dim() * n,
            &qs,
            &mut out,
            |q, o| batch::jacobians(self.robot, task, q, o),
        )?;
        out_nd(py, out, &[k, task.dim(), n])
    }

    /// M (or M⁻¹ with `inverse`) of K configurations, (K, n, n); parallel, GIL released.
    pub fn mass_matrices<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        inverse: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.robot.dof();
        let (k, qs) = rows(qs, "Q", n)?;
        let what = if inverse {
            "inverse_mass_matrices"
        } else {
            "mass_matrices"
        };
        let mut out = zeros(k.saturating_mul(n * n), what)?;
        blocked_by(py, SIGNAL_BLOCK, n, n * n, &qs, &mut out, |q, o| {
            if inverse {
                batch::inverse_mass_matrices(self.robot, q, o)
            } else {
                batch::mass_matrices(self.robot, q, o)
            }
        })?;
        out_nd(py, out, &[k, n, n])
    }

    /// Algorithm 1's rejection sampling, (count, n): `bounds` default to the model's
    /// [`RobotModel::sampling_box`]; all cores, GIL released, Ctrl-C honoured.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_configurations<'py>(
        &self,
        py: Python<'py>,
        count: i64,
        task: &Task,
        threshold: f64,
        bounds: Option<&Bound<'py, PyAny>>,
        region: Option<&Bound<'py, PyAny>>,
        seed: i64,
        max_draws: Option<i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.robot.dof();
        let opts = SamplingOptions {
            count: non_negative(count, "count")?,
            threshold: finite(threshold, "threshold")?,
            bounds: Some(match bounds {
                Some(b) => boxes(b, "bounds", n, false)?,
                None => self.robot.sampling_box(),
            }),
            region: region
                .map(|r| boxes(r, "region", task.dim(), true))
                .transpose()?,
            seed: non_negative(seed, "seed")? as u64,
            max_draws: max_draws
                .map(|d| non_negative(d, "max_draws"))
                .transpose()?,
        };
        let check = SignalCheck::default();
        let stop = || check.stop();
        let out = match py.detach(|| sample_configurations_until(self.robot, task, &opts, &stop)) {
            Ok(out) => out,
            Err(OsmcError::Interrupted { .. }) => return Err(check.error()),
            Err(e) => return Err(to_py(e)),
        };
        out_nd(py, out, &[opts.count, n])
    }
}
