//! The position-level resolvers (thesis eq. 7.3, 7.4) of the core's `ResolvedRate`.

use super::{Log, lock, task_of};
use crate::convert::{out1, vector};
use crate::coords::PyCoordinates;
use crate::errors::IntoPyResult;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{ControllerSpec, ResolvedRate, ResolverOutput};
use osmc_core::{RobotModel, RobotVisitor, Task};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};
use std::sync::Mutex;

/// The class and its constructor's arguments (pickling; a resolver keeps no state).
type Reduced<'py> = (Bound<'py, PyType>, Bound<'py, PyTuple>);

/// A core `ResolvedRate` on any robot model, behind one object type.
trait Resolve: Send + std::fmt::Debug {
    fn delta(
        &mut self,
        q: &[f64],
        dx: &[f64],
        xi_ref: &[f64],
    ) -> osmc_core::Result<&ResolverOutput>;
    fn toward(
        &mut self,
        q: &[f64],
        x_target: &[f64],
        xi_ref: &[f64],
    ) -> osmc_core::Result<&ResolverOutput>;
}

impl<R: RobotModel> Resolve for ResolvedRate<R> {
    fn delta(
        &mut self,
        q: &[f64],
        dx: &[f64],
        xi_ref: &[f64],
    ) -> osmc_core::Result<&ResolverOutput> {
        ResolvedRate::delta(self, q, dx, xi_ref)
    }
    fn toward(
        &mut self,
        q: &[f64],
        x_target: &[f64],
        xi_ref: &[f64],
    ) -> osmc_core::Result<&ResolverOutput> {
        ResolvedRate::toward(self, q, x_target, xi_ref)
    }
}

/// Builds the resolver on the concrete model: the pseudo-inverse one without coordinates,
/// the augmented one with them (checked against the chain and task first).
struct Build<'a> {
    coords: Option<&'a PyCoordinates>,
    spec: &'a ControllerSpec,
}

impl RobotVisitor for Build<'_> {
    type Output = PyResult<Box<dyn Resolve>>;
    fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
        Ok(match self.coords {
            None => Box::new(ResolvedRate::pseudoinverse(robot, self.spec).py_err()?),
            Some(c) => {
                c.check_for(robot, &self.spec.task)?;
                Box::new(
                    ResolvedRate::augmented_inverse(robot, c.coords.clone(), self.spec).py_err()?,
                )
            }
        })
    }
}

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
    res: Mutex<Box<dyn Resolve>>,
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

/// Position-level resolver with the pseudo-inverse, Δq = J⁺(q) Δx (thesis eq. 7.3), on a
/// ``PlanarChain`` or a ``SpatialChain`` (the task error x_target ⊖ f(q) of ``toward`` is
/// the controllers', on SO(3) for orientation rows).
/// ``delta(q, dx)`` and ``toward(q, x_target)`` return ``(dq, log)``.
#[derive(Debug)]
#[pyclass(name = "PseudoInverseResolver", module = "osmc", frozen)]
pub struct PyPseudoInverseResolver {
    inner: Resolver,
    args: Py<PyTuple>,
}

#[pymethods]
impl PyPseudoInverseResolver {
    #[new]
    #[pyo3(signature = (chain, task="xy", singular_threshold=1e-6))]
    fn new(chain: &Bound<'_, PyAny>, task: &str, singular_threshold: f64) -> PyResult<Self> {
        let robot = crate::robot::robot_of(chain)?;
        let mut spec = ControllerSpec::new(Task::parse(task).py_err()?);
        spec.set("singular_threshold", singular_threshold);
        let res = robot.visit(Build {
            coords: None,
            spec: &spec,
        })?;
        Ok(PyPseudoInverseResolver {
            inner: Resolver {
                res: Mutex::new(res),
                n: robot.dof(),
                m: spec.task.dim(),
                r: 0,
            },
            args: (chain, task, singular_threshold)
                .into_pyobject(chain.py())?
                .unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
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
    args: Py<PyTuple>,
}

#[pymethods]
impl PyAugmentedResolver {
    #[new]
    #[pyo3(signature = (chain, coords, xi_gain=0.0, task=None, singular_threshold=1e-6))]
    fn new(
        chain: &Bound<'_, PyAny>,
        coords: &Bound<'_, PyCoordinates>,
        xi_gain: f64,
        task: Option<&str>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let robot = crate::robot::robot_of(chain)?;
        let c = coords.get();
        let mut spec = ControllerSpec::new(task_of(task, Some(c))?);
        spec.set("xi_gain", xi_gain);
        spec.set("singular_threshold", singular_threshold);
        let res = robot.visit(Build {
            coords: Some(c),
            spec: &spec,
        })?;
        let (n, m) = (robot.dof(), spec.task.dim());
        let args = (chain, coords, xi_gain, task, singular_threshold);
        Ok(PyAugmentedResolver {
            inner: Resolver {
                res: Mutex::new(res),
                n,
                m,
                r: n - m,
            },
            args: args.into_pyobject(chain.py())?.unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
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
