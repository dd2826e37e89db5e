//! The controllers of osmc-core as Python classes, all built through the core's registry
//! (`osmc_core::control::build`) and stepped through its one `Controller::step`. A class
//! only converts: its constructor turns keyword arguments into a `ControllerSpec`, its
//! methods turn arrays into a `State` and a `Setpoint` and the diagnostics into a dict.
//! [`PyController`] (`osmc.Controller`) reaches every registered controller by name.

use crate::chain::PyPlanarChain;
use crate::convert::{finite, out_matrix, out1, vector};
use crate::coords::PyCoordinates;
use crate::errors::{IntoPyResult, value_error};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::Task;
use osmc_core::control::{
    self, Controller, ControllerSpec, DEFAULT_DAMPING_RATIO, DEFAULT_SINGULAR_THRESHOLD,
    Diagnostic, JointGains, JointImpedance, KinematicConfig, KinematicController, KinematicStepper,
    NeedsCoordinates, ResolvedRate, ResolverOutput, Setpoint, State, Stiffness,
};
use osmc_core::coords::Coordinates;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Mutex, MutexGuard};

// Python signatures need literal defaults (a constant would show as `...` in the
// signature and the stubs); these checks keep the literals equal to the core's constants.
const _: () = assert!(DEFAULT_SINGULAR_THRESHOLD == 1e-6);
const _: () = assert!(DEFAULT_DAMPING_RATIO == 0.7);
const _: () = assert!(control::DEFAULT_CORRECTION_GAIN == 10.0);

type Log<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A scalar (the same for every coordinate) or a vector of `dim` entries.
fn per_coordinate(obj: &Bound<'_, PyAny>, what: &str, dim: usize) -> PyResult<Vec<f64>> {
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![finite(v, what)?; dim]);
    }
    vector(obj, what, dim)
}

/// Damping ratios ζ: `None` = [`DEFAULT_DAMPING_RATIO`] for every coordinate.
fn damping(obj: Option<&Bound<'_, PyAny>>, dim: usize) -> PyResult<Vec<f64>> {
    match obj {
        Some(o) => per_coordinate(o, "damping_ratio", dim),
        None => Ok(vec![DEFAULT_DAMPING_RATIO; dim]),
    }
}

/// The task: `task` if given (it must agree with the one the coordinates record), else the
/// coordinates' task.
fn task_of(task: Option<&str>, coords: Option<&PyCoordinates>) -> PyResult<Task> {
    let known = coords.and_then(PyCoordinates::task_space);
    match (task, known) {
        (Some(t), Some(k)) => {
            let t = Task::parse(t).py_err()?;
            if t != k {
                return Err(value_error(format!(
                    "task: the coordinates complete task {:?}, got {:?}",
                    k.to_string(),
                    t.to_string()
                )));
            }
            Ok(t)
        }
        (Some(t), None) => Task::parse(t).py_err(),
        (None, Some(k)) => Ok(k),
        (None, None) => Err(value_error(
            "task: give task= (these coordinates record no task)",
        )),
    }
}

fn check_dof(chain: &PyPlanarChain, coords: &PyCoordinates) -> PyResult<()> {
    if chain.chain.dof() != coords.input_dim() {
        return Err(value_error(format!(
            "coords: expected coordinates for {} joints (the chain's), got {}",
            chain.chain.dof(),
            coords.input_dim()
        )));
    }
    Ok(())
}

/// A registry-built controller behind a lock: converts, steps, converts back.
#[derive(Debug)]
struct Stepper {
    ctl: Mutex<Box<dyn Controller>>,
    n: usize,
    m: usize,
    dim: usize,
}

impl Stepper {
    fn build(
        name: &str,
        chain: &PyPlanarChain,
        coords: Option<&PyCoordinates>,
        spec: &ControllerSpec,
    ) -> PyResult<Self> {
        if let Some(c) = coords {
            check_dof(chain, c)?;
        }
        let c: Option<&Coordinates> = coords.map(|c| &c.coords);
        let ctl = control::build(name, &chain.chain, c, spec).py_err()?;
        Ok(Stepper {
            n: ctl.dof(),
            m: ctl.task().dim(),
            dim: ctl.setpoint_dim(),
            ctl: Mutex::new(ctl),
        })
    }

    /// One step; `qd`, `vel`, `acc` default to zeros.
    fn run<'py>(
        &self,
        py: Python<'py>,
        q: &[f64],
        qd: Option<&[f64]>,
        pos: &[f64],
        vel: Option<&[f64]>,
        acc: Option<&[f64]>,
    ) -> PyResult<Log<'py>> {
        let zeros_n = vec![0.0; self.n];
        let zeros_d = vec![0.0; self.dim];
        let mut ctl = lock(&self.ctl);
        ctl.step(
            State {
                q,
                qd: qd.unwrap_or(&zeros_n),
            },
            Setpoint {
                pos,
                vel: vel.unwrap_or(&zeros_d),
                acc: acc.unwrap_or(&zeros_d),
            },
        )
        .py_err()?;
        let log = PyDict::new(py);
        let mut failed = None;
        ctl.diagnostics(&mut |k, v| {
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

fn concat(a: Vec<f64>, b: Vec<f64>) -> Vec<f64> {
    let mut v = a;
    v.extend(b);
    v
}

/// A spec for the augmented controllers: n gains (task first, then ξ).
fn augmented_spec(
    chain: &PyPlanarChain,
    coords: &PyCoordinates,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    task: Option<&str>,
    singular_threshold: f64,
) -> PyResult<ControllerSpec> {
    check_dof(chain, coords)?;
    let n = chain.chain.dof();
    let mut spec = ControllerSpec::new(task_of(task, Some(coords))?);
    spec.stiffness = per_coordinate(stiffness, "stiffness", n)?;
    spec.damping_ratio = damping(damping_ratio, n)?;
    spec.singular_threshold = finite(singular_threshold, "singular_threshold")?;
    Ok(spec)
}

/// Any registered controller by name (``osmc.controllers()`` lists them), on learned or
/// analytic coordinates. ``step(q, qd, pos, vel=None, acc=None)`` returns
/// ``(command, log)``: torques or joint velocities (``command_kind``) and the
/// controller's named diagnostics. The set points have ``setpoint_dim`` entries, task
/// first. Gains are scalars or vectors (n entries with coordinates, else m).
#[derive(Debug)]
#[pyclass(name = "Controller", module = "osmc", frozen)]
pub struct PyController {
    inner: Stepper,
    name: &'static str,
    command: &'static str,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (name, chain, coords=None, stiffness=None, damping_ratio=None, task=None, singular_threshold=1e-6, correction_gain=10.0, xi_gain=0.0, joint_stiffness=None, joint_damping=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &str,
        chain: PyRef<'_, PyPlanarChain>,
        coords: Option<PyRef<'_, PyCoordinates>>,
        stiffness: Option<&Bound<'_, PyAny>>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        singular_threshold: f64,
        correction_gain: f64,
        xi_gain: f64,
        joint_stiffness: Option<&Bound<'_, PyAny>>,
        joint_damping: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let reg = control::registry::lookup(name).ok_or_else(|| {
            value_error(format!(
                "name: unknown controller {name:?}; known: {}",
                control::registry::names().join(", ")
            ))
        })?;
        let coords = coords.as_deref();
        let task = task_of(task, coords)?;
        let n = chain.chain.dof();
        let dim = if reg.coordinates == NeedsCoordinates::Required {
            n
        } else {
            task.dim()
        };
        let mut spec = ControllerSpec::new(task);
        if let Some(k) = stiffness {
            spec.stiffness = per_coordinate(k, "stiffness", dim)?;
        } else if reg.uses.stiffness {
            return Err(value_error(format!("stiffness: {} needs it", reg.name)));
        }
        spec.damping_ratio = damping(damping_ratio, dim)?;
        spec.singular_threshold = finite(singular_threshold, "singular_threshold")?;
        spec.correction_gain = finite(correction_gain, "correction_gain")?;
        spec.xi_gain = finite(xi_gain, "xi_gain")?;
        if let (Some(k), Some(d)) = (joint_stiffness, joint_damping) {
            spec.joint_gains = Some(JointGains::Impedance(
                JointImpedance::new(
                    &per_coordinate(k, "joint_stiffness", n)?,
                    &per_coordinate(d, "joint_damping", n)?,
                )
                .py_err()?,
            ));
        }
        let inner = Stepper::build(reg.name, &chain, coords, &spec)?;
        Ok(PyController {
            inner,
            name: reg.name,
            command: reg.command.name(),
        })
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

/// Augmented impedance on J_a = [J; N] (thesis eq. 4.27–4.29): τ = J_aᵀ(−K_a e − D_a ẋ_a) + g
/// with the damping design of eq. 3.29, plus the acceleration decomposition of eq. 6.5.
///
/// ``stiffness`` and ``damping_ratio`` (default 0.7) are scalars or n-vectors (task
/// coordinates first, then ξ). ``torque(q, qd, x_d, xi_d)`` returns ``(tau, log)``.
///
/// Example:
///     >>> ctrl = osmc.AugmentedImpedance(arm, xi, stiffness=100.0, damping_ratio=None)  # doctest: +SKIP
///     >>> tau, log = ctrl.torque(q, qd, x_d, xi_d)  # doctest: +SKIP
#[derive(Debug)]
#[pyclass(name = "AugmentedImpedance", module = "osmc", frozen)]
pub struct PyAugmentedImpedance {
    inner: Stepper,
}

#[pymethods]
impl PyAugmentedImpedance {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, damping_ratio=None, task=None, singular_threshold=1e-6))]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        coords: PyRef<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let spec = augmented_spec(
            &chain,
            &coords,
            stiffness,
            damping_ratio,
            task,
            singular_threshold,
        )?;
        let inner = Stepper::build("augmented_impedance", &chain, Some(&coords), &spec)?;
        Ok(PyAugmentedImpedance { inner })
    }

    /// One step: ``(tau, log)`` for the state (q, qd) and the set points x_d (m), xi_d (r).
    /// log: x, xi, x_error, xi_error, xa_dot, f_a, sigma_min_ja, xdd_err, xdd_curv, xdd_cc.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xi_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let pos = concat(vector(x_d, "x_d", m)?, vector(xi_d, "xi_d", n - m)?);
        self.inner.run(py, &q, Some(&qd), &pos, None, None)
    }

    /// Alias of :meth:`torque`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xi_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.torque(py, q, qd, x_d, xi_d)
    }
}

/// Feed-forward + feedback on the augmented coordinates (thesis eq. 6.12 and the overall
/// controller of ch. 6): tracks a desired augmented trajectory xa_d, ẋa_d, ẍa_d (n each,
/// [task; ξ]), e.g. from :class:`Prefilter`. ``torque(q, qd, xa_d, xa_d_dot, xa_d_ddot)``
/// returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "FeedforwardController", module = "osmc", frozen)]
pub struct PyFeedforward {
    inner: Stepper,
}

#[pymethods]
impl PyFeedforward {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, damping_ratio=None, task=None, singular_threshold=1e-6))]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        coords: PyRef<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let spec = augmented_spec(
            &chain,
            &coords,
            stiffness,
            damping_ratio,
            task,
            singular_threshold,
        )?;
        let inner = Stepper::build("augmented_feedforward", &chain, Some(&coords), &spec)?;
        Ok(PyFeedforward { inner })
    }

    /// One step: ``(tau, log)``; log: x, xi, xa_error, xa_dot_error, f_ff, f_fb, qd_d,
    /// ja_dot_qd_d, sigma_min_ja, xdd_err, xdd_curv, xdd_cc.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        xa_d: &Bound<'py, PyAny>,
        xa_d_dot: &Bound<'py, PyAny>,
        xa_d_ddot: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let n = self.inner.n;
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let xa_d = vector(xa_d, "xa_d", n)?;
        let xa_d_dot = vector(xa_d_dot, "xa_d_dot", n)?;
        let xa_d_ddot = vector(xa_d_ddot, "xa_d_ddot", n)?;
        self.inner
            .run(py, &q, Some(&qd), &xa_d, Some(&xa_d_dot), Some(&xa_d_ddot))
    }
}

/// The first-order kinematic controller of thesis eq. 6.2, q̇ = J_aᵀ K_a (x_a,d − x_a),
/// and its linearisation (eq. 6.3). ``velocity(q, x_d, xi_d)`` returns ``(qd, log)``.
#[derive(Debug)]
#[pyclass(name = "KinematicController", module = "osmc", frozen)]
pub struct PyKinematic {
    inner: Stepper,
    linear: Mutex<KinematicStepper<Coordinates>>,
}

#[pymethods]
impl PyKinematic {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, task=None))]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        coords: PyRef<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        task: Option<&str>,
    ) -> PyResult<Self> {
        check_dof(&chain, &coords)?;
        let n = chain.chain.dof();
        let mut spec = ControllerSpec::new(task_of(task, Some(&coords))?);
        spec.stiffness = per_coordinate(stiffness, "stiffness", n)?;
        let inner = Stepper::build("kinematic", &chain, Some(&coords), &spec)?;
        // The linearisation (eq. 6.3) is not a control step: the concrete controller.
        let config = KinematicConfig {
            task: spec.task,
            stiffness: Stiffness::new(&spec.stiffness).py_err()?,
        };
        let ctl = KinematicController::new(&chain.chain, coords.coords.clone(), config).py_err()?;
        Ok(PyKinematic {
            inner,
            linear: Mutex::new(KinematicStepper::new(ctl)),
        })
    }

    /// One step: ``(qd, log)``; log: x, xi, x_error, xi_error, sigma_min_ja.
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xi_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let q = vector(q, "q", n)?;
        let pos = concat(vector(x_d, "x_d", m)?, vector(xi_d, "xi_d", n - m)?);
        self.inner.run(py, &q, None, &pos, None, None)
    }

    /// Alias of :meth:`velocity`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xi_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        self.velocity(py, q, x_d, xi_d)
    }

    /// The linearisation −J_aᵀ K_a J_a at q (eq. 6.3), shape (n, n).
    fn linearisation<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = vector(q, "q", self.inner.n)?;
        let mut lin = lock(&self.linear);
        out_matrix(py, lin.linearisation(&q).py_err()?)
    }
}

/// Task impedance (thesis eq. 3.31): τ = Jᵀ(−K e − D ẋ_e) + g with the damping design of
/// eq. 3.29 on the task mass Λ = (J M⁻¹ Jᵀ)⁻¹. Gains are scalars or m-vectors.
/// ``torque(q, qd, x_d, xd_d)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "TaskImpedance", module = "osmc", frozen)]
pub struct PyTaskImpedance {
    inner: Stepper,
}

fn task_spec(
    task: &str,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    singular_threshold: f64,
) -> PyResult<ControllerSpec> {
    let mut spec = ControllerSpec::new(Task::parse(task).py_err()?);
    let m = spec.task.dim();
    spec.stiffness = per_coordinate(stiffness, "stiffness", m)?;
    spec.damping_ratio = damping(damping_ratio, m)?;
    spec.singular_threshold = finite(singular_threshold, "singular_threshold")?;
    Ok(spec)
}

#[pymethods]
impl PyTaskImpedance {
    #[new]
    #[pyo3(signature = (chain, task, stiffness, damping_ratio=None, singular_threshold=1e-6))]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        task: &str,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let spec = task_spec(task, stiffness, damping_ratio, singular_threshold)?;
        let inner = Stepper::build("task_impedance", &chain, None, &spec)?;
        Ok(PyTaskImpedance { inner })
    }

    /// One step: ``(tau, log)``; log: x, x_error, x_dot, f, sigma_min_j.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xd_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let (x_d, xd_d) = (vector(x_d, "x_d", m)?, vector(xd_d, "xd_d", m)?);
        self.inner.run(py, &q, Some(&qd), &x_d, Some(&xd_d), None)
    }
}

/// The state-of-the-art baseline (thesis eq. 3.33): task impedance plus a joint impedance
/// τ₀ = −K_q (q − q_d) − D_q q̇ projected into the null space with the dynamically consistent
/// projector. ``torque(q, qd, x_d, xd_d, q_d)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "NullspaceImpedance", module = "osmc", frozen)]
pub struct PyNullspaceImpedance {
    inner: Stepper,
}

#[pymethods]
impl PyNullspaceImpedance {
    #[new]
    #[pyo3(signature = (chain, task, stiffness, joint_stiffness, joint_damping, damping_ratio=None, singular_threshold=1e-6))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        chain: PyRef<'_, PyPlanarChain>,
        task: &str,
        stiffness: &Bound<'_, PyAny>,
        joint_stiffness: &Bound<'_, PyAny>,
        joint_damping: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let n = chain.chain.dof();
        let mut spec = task_spec(task, stiffness, damping_ratio, singular_threshold)?;
        spec.joint_gains = Some(JointGains::Impedance(
            JointImpedance::new(
                &per_coordinate(joint_stiffness, "joint_stiffness", n)?,
                &per_coordinate(joint_damping, "joint_damping", n)?,
            )
            .py_err()?,
        ));
        spec.joints = Some((0..n).collect());
        let inner = Stepper::build("nullspace", &chain, None, &spec)?;
        Ok(PyNullspaceImpedance { inner })
    }

    /// One step: ``(tau, log)``; log: x, x_error, x_dot, f, sigma_min_j (task part), tau_task,
    /// tau0, tau_null.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xd_d: &Bound<'py, PyAny>,
        q_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let (x_d, xd_d) = (vector(x_d, "x_d", m)?, vector(xd_d, "xd_d", m)?);
        let pos = concat(x_d, vector(q_d, "q_d", n)?);
        let vel = concat(xd_d, vec![0.0; n]);
        self.inner.run(py, &q, Some(&qd), &pos, Some(&vel), None)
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
        spec.singular_threshold = finite(singular_threshold, "singular_threshold")?;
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
        check_dof(&chain, &coords)?;
        let mut spec = ControllerSpec::new(task_of(task, Some(&coords))?);
        spec.xi_gain = finite(xi_gain, "xi_gain")?;
        spec.singular_threshold = finite(singular_threshold, "singular_threshold")?;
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
