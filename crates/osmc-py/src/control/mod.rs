//! The controllers of osmc-core as Python classes, all built through the core's registry
//! (`osmc_core::control::build`) and stepped through its one `Controller::step`. A class
//! only converts: its constructor turns keyword arguments into a `ControllerSpec`, its
//! methods turn arrays into a `State` and a `Setpoint` and the diagnostics into a dict.
//! [`PyController`] (`osmc.Controller`) reaches every registered controller by name, its
//! keyword arguments being the parameters the controller declares.

use crate::convert::{out1, vector};
use crate::coords::PyCoordinates;
use crate::errors::{IntoPyResult, value_error};
use numpy::PyArray1;
use osmc_core::control::{
    self, Controller, ControllerSpec, DEFAULT_DAMPING_RATIO, DEFAULT_SINGULAR_THRESHOLD,
    Diagnostic, Setpoint, State,
};
use osmc_core::coords::Coordinates;
use osmc_core::{RobotVisitor, Task};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use std::sync::{Mutex, MutexGuard};

mod classes;
pub(crate) mod params;
mod resolvers;

pub use classes::{
    PyAugmentedImpedance, PyFeedforward, PyKinematic, PyNullspaceImpedance, PyTaskImpedance,
};
pub use params::controller_parameters;
pub use resolvers::{PyAugmentedResolver, PyPseudoInverseResolver};

// Python signatures need literal defaults (a constant would show as `...` in the
// signature and the stubs); these checks keep the literals equal to the core's constants.
const _: () = assert!(DEFAULT_SINGULAR_THRESHOLD == 1e-6);
const _: () = assert!(DEFAULT_DAMPING_RATIO == 0.7);
const _: () = assert!(control::DEFAULT_CORRECTION_GAIN == 10.0);

pub(super) type Log<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>);

pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The task: `task` if given, else the one the coordinates complete (whether the two
/// agree is [`PyCoordinates::check_for`]'s, when the controller is built).
pub(super) fn task_of(task: Option<&str>, coords: Option<&PyCoordinates>) -> PyResult<Task> {
    match (task, coords.and_then(PyCoordinates::task_space)) {
        (Some(t), _) => Task::parse(t).py_err(),
        (None, Some(k)) => Ok(k),
        (None, None) => Err(value_error(
            "task: give task= (these coordinates record no task)",
        )),
    }
}

/// A registry-built controller and the Python strings of its diagnostics' names.
#[derive(Debug)]
struct Locked {
    ctl: Box<dyn Controller>,
    /// The names `Controller::diagnostics` visits, in its order, as Python strings: made
    /// once, so a step's log does not create and hash a new key string per entry.
    keys: Vec<(&'static str, Py<PyString>)>,
}

/// The Python string of the `i`-th name visited, `name`, from `keys` (made and kept there
/// the first time, or when a controller visits other names than the last step).
fn key<'py>(
    py: Python<'py>,
    keys: &mut Vec<(&'static str, Py<PyString>)>,
    i: usize,
    name: &'static str,
) -> Bound<'py, PyString> {
    match keys.get(i) {
        Some((k, s)) if *k == name => s.bind(py).clone(),
        _ => {
            let s = PyString::intern(py, name);
            keys.truncate(i);
            keys.push((name, s.clone().unbind()));
            s
        }
    }
}

/// A registry-built controller behind a lock: converts, steps, converts back.
#[derive(Debug)]
pub(super) struct Stepper {
    ctl: Mutex<Locked>,
    /// The zeros an omitted `qd`, `vel` or `acc` stands for (max(n, dim) entries).
    zeros: Vec<f64>,
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) dim: usize,
    pub(super) task: Task,
}

impl Stepper {
    /// The controller `name` for the Python chain object `chain` (a `PlanarChain` or a
    /// `SpatialChain`).
    pub(super) fn build(
        name: &str,
        chain: &Bound<'_, PyAny>,
        coords: Option<&PyCoordinates>,
        spec: &ControllerSpec,
    ) -> PyResult<Self> {
        struct Build<'a> {
            name: &'a str,
            coords: Option<&'a PyCoordinates>,
            spec: &'a ControllerSpec,
        }
        impl RobotVisitor for Build<'_> {
            type Output = PyResult<Stepper>;
            fn visit<R: control::registry::RegistryRobot>(self, robot: &R) -> Self::Output {
                Stepper::build_for(self.name, robot, self.coords, self.spec)
            }
        }
        crate::robot::robot_of(chain)?.visit(Build { name, coords, spec })
    }

    /// The same for any robot model the registry serves.
    pub(super) fn build_for<R: control::registry::RegistryRobot>(
        name: &str,
        chain: &R,
        coords: Option<&PyCoordinates>,
        spec: &ControllerSpec,
    ) -> PyResult<Self> {
        if let Some(c) = coords {
            c.check_for(chain, &spec.task)?;
        }
        let c: Option<&Coordinates> = coords.map(|c| &c.coords);
        let ctl = control::build(name, chain, c, spec).py_err()?;
        Ok(Stepper {
            zeros: vec![0.0; ctl.dof().max(ctl.setpoint_dim())],
            n: ctl.dof(),
            m: ctl.task().dim(),
            dim: ctl.setpoint_dim(),
            task: *ctl.task(),
            ctl: Mutex::new(Locked {
                ctl,
                keys: Vec::new(),
            }),
        })
    }

    /// One step; `qd`, `vel`, `acc` default to zeros.
    pub(super) fn run<'py>(
        &self,
        py: Python<'py>,
        q: &[f64],
        qd: Option<&[f64]>,
        pos: &[f64],
        vel: Option<&[f64]>,
        acc: Option<&[f64]>,
    ) -> PyResult<Log<'py>> {
        let (zeros_n, zeros_d) = (&self.zeros[..self.n], &self.zeros[..self.dim]);
        let mut locked = lock(&self.ctl);
        locked
            .ctl
            .step(
                State {
                    q,
                    qd: qd.unwrap_or(zeros_n),
                },
                Setpoint {
                    pos,
                    vel: vel.unwrap_or(zeros_d),
                    acc: acc.unwrap_or(zeros_d),
                },
            )
            .py_err()?;
        let log = PyDict::new(py);
        let mut failed = None;
        let Locked { ctl, keys } = &mut *locked;
        let mut i = 0;
        ctl.diagnostics(&mut |k, v| {
            let k = key(py, keys, i, k);
            i += 1;
            let r = match v {
                Diagnostic::Vector(v) => log.set_item(k, out1(py, v)),
                Diagnostic::Scalar(s) => log.set_item(k, s),
            };
            if let Err(e) = r {
                failed.get_or_insert(e);
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        Ok((out1(py, ctl.output().command), log))
    }
}

pub(super) fn concat(a: Vec<f64>, b: Vec<f64>) -> Vec<f64> {
    let mut v = a;
    v.extend(b);
    v
}

/// A spec for the augmented controllers: stiffness and damping ratios (n entries or a
/// scalar, task first, then ξ) and the singular threshold.
pub(super) fn augmented_spec(
    coords: &PyCoordinates,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    task: Option<&str>,
    singular_threshold: f64,
) -> PyResult<ControllerSpec> {
    let mut spec = ControllerSpec::new(task_of(task, Some(coords))?);
    gains(&mut spec, stiffness, damping_ratio)?;
    spec.set("singular_threshold", singular_threshold);
    Ok(spec)
}

/// Sets `stiffness` and (if given) `damping_ratio`, each a scalar or a vector.
pub(super) fn gains(
    spec: &mut ControllerSpec,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    spec.set("stiffness", params::raw_value(stiffness, "stiffness")?);
    if let Some(z) = damping_ratio {
        spec.set("damping_ratio", params::raw_value(z, "damping_ratio")?);
    }
    Ok(())
}

/// Any registered controller by name (``osmc.controllers()`` lists them), on learned or
/// analytic coordinates, for a ``PlanarChain`` or a ``SpatialChain``.
/// ``step(q, qd, pos, vel=None, acc=None)`` returns ``(command, log)``: torques or joint
/// velocities (``command_kind``) and the controller's named diagnostics. The set points
/// have ``setpoint_dim`` entries, task first. The keyword arguments are the parameters the
/// controller declares — ``osmc.controller_parameters(name)`` lists them with shape, unit,
/// default, bounds and meaning (docs/controllers.md has the same table); a keyword the
/// controller does not declare is refused, naming the controllers that take it. Numeric
/// parameters take a scalar (broadcast) or a vector; ``stiffness`` / ``damping_ratio`` of
/// n = m + r entries may also be given as their parts ``stiffness_x`` (m) and
/// ``stiffness_xi`` (r). A ``None`` value means "not given". ``joints`` are joint numbers
/// 1..n (``joints=[3]`` drives q₃), as in a scenario. Coordinates must belong to the chain
/// and the task (a trained model's robot record and task, as the simulator checks them;
/// analytic ones their n and task). For 7-DoF arms:
/// ``"projected_osmc"`` (learned or ``"swivel"`` coordinates), ``"nullspace"``, and the
/// practitioners' ``"cartesian_impedance"`` (franka_ros) and ``"operational_space"``
/// (robosuite); docs/nullspace.md compares them.
///
/// A controller pickles as the call that made it (``pickle.dumps(ctl)``: its name, chain,
/// coordinates, task and keyword arguments); state a controller carries between steps is
/// not kept.
#[derive(Debug)]
#[pyclass(name = "Controller", module = "osmc", frozen)]
pub struct PyController {
    inner: Stepper,
    name: &'static str,
    command: &'static str,
    args: Py<PyTuple>,
    params: Option<Py<PyDict>>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (name, chain, coords=None, task=None, **params))]
    fn new(
        name: &str,
        chain: &Bound<'_, PyAny>,
        coords: Option<&Bound<'_, PyCoordinates>>,
        task: Option<&str>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        // Refused before the keyword arguments are read: the chain comes first.
        let n = crate::robot::robot_of(chain)?.dof();
        let reg = control::registry::lookup(name).ok_or_else(|| {
            value_error(format!(
                "name: unknown controller {name:?}; known: {}",
                control::registry::names().join(", ")
            ))
        })?;
        let c = coords.map(|c| c.get());
        let mut spec = ControllerSpec::new(task_of(task, c)?);
        params::set_kwargs(reg, &mut spec, params, n)?;
        let inner = Stepper::build(reg.name, chain, c, &spec)?;
        let args = (name, chain, coords, task)
            .into_pyobject(chain.py())?
            .unbind();
        Ok(PyController {
            inner,
            name: reg.name,
            command: reg.command.name(),
            args,
            params: params.map(|p| p.copy()).transpose()?.map(Bound::unbind),
        })
    }

    /// Pickling: ``functools.partial(Controller, **params)(name, chain, coords, task)``.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        let partial = py.import("functools")?.getattr("partial")?;
        let kwargs = this.params.as_ref().map(|p| p.bind(py).clone());
        let make = partial.call((slf.get_type(),), kwargs.as_ref())?;
        Ok((make, this.args.bind(py).clone()))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let task = self.inner.task.to_string();
        Ok(format!(
            "Controller({}, task={}, command_kind={}, setpoint_dim={})",
            crate::convert::py_literal(py, self.name)?,
            crate::convert::py_literal(py, &task)?,
            crate::convert::py_literal(py, self.command)?,
            self.inner.dim
        ))
    }

    /// The registry name.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }

    /// ``"torque"`` or ``"velocity"``.
    #[getter]
    fn command_kind(&self) -> &'static str {
        self.command
    }

    /// The length of each set-point vector.
    #[getter]
    fn setpoint_dim(&self) -> usize {
        self.inner.dim
    }

    /// One step: ``(command, log)``.
    #[pyo3(signature = (q, qd, pos, vel=None, acc=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        pos: &Bound<'py, PyAny>,
        vel: Option<&Bound<'py, PyAny>>,
        acc: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Log<'py>> {
        let (n, d) = (self.inner.n, self.inner.dim);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let pos = vector(pos, "pos", d)?;
        let vel = vel.map(|v| vector(v, "vel", d)).transpose()?;
        let acc = acc.map(|v| vector(v, "acc", d)).transpose()?;
        self.inner
            .run(py, &q, Some(&qd), &pos, vel.as_deref(), acc.as_deref())
    }
}

/// The names of the registered controllers (for :class:`Controller`).
#[pyfunction]
pub fn controllers() -> Vec<&'static str> {
    control::registry::names()
}
