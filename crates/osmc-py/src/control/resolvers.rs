//! The position-level resolvers (thesis eq. 7.3, 7.4) of the core's `ResolvedRate`.

use super::{Log, check_dof, lock, task_of};
use crate::chain::PyPlanarChain;
use crate::convert::{out1, vector};
use crate::coords::PyCoordinates;
use crate::errors::IntoPyResult;
use osmc_core::Task;
use osmc_core::control::{ControllerSpec, ResolvedRate, ResolverOutput};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

fn resolver_log<'py>(py: Python<'py>, o: &ResolverOutput) -> PyResult<Log<'py>> {
    let log = PyDict::new(py);
    log.set_item("x", out1(py, &o.x))?;
    log.set_item("xi", out1(py, &o.xi))?;
    log.set_item("sigma_min", o.sigma_min)?;
    Ok((out1(py, &o.dq), log))
}

/// The position-level side of a resolved-rate controller (core `ResolvedRate`).
#[derive(Debug)]
struct Resolver {
    res: Mutex<ResolvedRate>,
    n: usize,
    m: usize,
    r: usize,
}

impl Resolver {
    fn delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dx: &Bound<'py, PyAny>,
        xi_ref: Option<&Bound<'py, PyAny>>,
        target: bool,
    ) -> PyResult<Log<'py>> {
        let q = vector(q, "q", self.n)?;
        let v = vector(dx, if target { "x_target" } else { "dx" }, self.m)?;
        let xi_ref = match xi_ref {
            Some(x) => vector(x, "xi_ref", self.r)?,
            None => Vec::new(),
        };
        let mut res = lock(&self.res);
        let o = if target {
            res.toward(&q, &v, &xi_ref)
        } else {
            res.delta(&q, &v, &xi_ref)
        };
        resolver_log(py, o.py_err()?)
    }
}

/// Position-level resolver with the pseudo-inverse, Δq = J⁺(q) Δx (thesis eq. 7.3).
/// ``delta(q, dx)`` and ``toward(q, x_target)`` return ``(dq, log)``.
#[derive(Debug)]
#[pyclass(name = "PseudoInverseResolver", module = "osmc", frozen)]
pub struct PyPseudoInverseResolver {
    inner: Resolver,
}

#[pymethods]
impl PyPseudoInverseResolver {
    #[new]
    #[pyo3(signature = (chain, task="xy", singular_threshold=1e-6))]
    fn new(chain: PyRef<'_, PyPlanarChain>, task: &str, singular_threshold: f64) -> PyResult<Self> {
        let mut spec = ControllerSpec::new(Task::parse(task).py_err()?);
        spec.set("singular_threshold", singular_threshold);
        let res = ResolvedRate::pseudoinverse(&chain.chain, &spec).py_err()?;
        Ok(PyPseudoInverseResolver {
            inner: Resolver {
                res: Mutex::new(res),
                n: chain.chain.dof(),
                m: spec.task.dim(),
                r: 0,
            },
        })
    }

    /// Δq = J⁺(q) Δx: ``(dq, log)``; log: x, xi (empty), sigma_min.
    fn delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dx: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.inner.delta(py, q, dx, None, false)
    }

    /// Δq = J⁺(q)(x_target − f(q)): ``(dq, log)``.
    fn toward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_target: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.inner.delta(py, q, x_target, None, true)
    }
}

/// Position-level resolver with the augmented Jacobian, Δq = J_a⁻¹[Δx; k(ξ_ref − φ(q))]
/// (thesis eq. 7.4 for k = 0, the default). ``delta(q, dx, xi_ref)`` and
/// ``toward(q, x_target, xi_ref)`` return ``(dq, log)``.
#[derive(Debug)]
#[pyclass(name = "AugmentedResolver", module = "osmc", frozen)]
pub struct PyAugmentedResolver {
    inner: Resolver,
}

#[pymethods]
impl PyAugmentedResolver {
    #[new]
    #[pyo3(signature = (chain, coords, xi_gain=0.0, task=None, singular_threshold=1e-6))]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        coords: PyRef<'_, PyCoordinates>,
        xi_gain: f64,
        task: Option<&str>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        check_dof(chain.chain.dof(), &coords)?;
        let mut spec = ControllerSpec::new(task_of(task, Some(&coords))?);
        spec.set("xi_gain", xi_gain);
        spec.set("singular_threshold", singular_threshold);
        let res =
            ResolvedRate::augmented_inverse(&chain.chain, coords.coords.clone(), &spec).py_err()?;
        let (n, m) = (chain.chain.dof(), spec.task.dim());
        Ok(PyAugmentedResolver {
            inner: Resolver {
                res: Mutex::new(res),
                n,
                m,
                r: n - m,
            },
        })
    }

    /// Δq = J_a⁻¹[Δx; k(ξ_ref − φ(q))]: ``(dq, log)``; log: x, xi, sigma_min.
    fn delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dx: &Bound<'py, PyAny>,
        xi_ref: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.inner.delta(py, q, dx, Some(xi_ref), false)
    }

    /// Δq = J_a⁻¹[x_target − f(q); k(ξ_ref − φ(q))]: ``(dq, log)``.
    fn toward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_target: &Bound<'py, PyAny>,
        xi_ref: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.inner.delta(py, q, x_target, Some(xi_ref), true)
    }
}
