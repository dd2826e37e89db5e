//! The controllers of osmc-core as Python classes. Each holds the immutable controller and
//! its preallocated workspace; a call converts the arguments, runs one allocation-free step
//! and returns the command together with a dict of the quantities a log needs, so a user
//! can drive it from a Python loop or from a simulator of their own (MuJoCo, PyBullet).

// The Prefilter signature needs ω₀ = 2π as a literal (pyo3 shows constants as `...`);
// the const check below ties it to THESIS_OMEGA0, so clippy's "use TAU" does not apply.
#![allow(clippy::approx_constant)]

use crate::chain::PyPlanarChain;
use crate::convert::{finite, out_matrix, out1, vector};
use crate::coords::PyCoordinates;
use crate::errors::{IntoPyResult, value_error};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::Task;
use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, AugmentedImpedanceWorkspace, AugmentedResolver,
    AugmentedResolverConfig, AugmentedResolverWorkspace, DEFAULT_SINGULAR_THRESHOLD,
    FeedforwardConfig, FeedforwardController, FeedforwardWorkspace, Gains, JointImpedance,
    KinematicConfig, KinematicController, KinematicWorkspace, NullspaceImpedance,
    NullspaceImpedanceConfig, NullspaceImpedanceWorkspace, Prefilter, PrefilterState,
    PseudoInverseResolver, PseudoInverseWorkspace, ResolverOutput, Stiffness, THESIS_OMEGA0,
    THESIS_ZETA, TaskImpedance, TaskImpedanceConfig, TaskImpedanceWorkspace,
};
use osmc_core::coords::{Mlp, MlpWorkspace};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Mutex, MutexGuard};

// Python signatures need literal defaults (a constant would show as `...` in the
// signature and the stubs); these checks keep the literals equal to the core's constants.
const _: () = assert!(DEFAULT_SINGULAR_THRESHOLD == 1e-6);
const _: () = assert!(THESIS_OMEGA0 == 6.283185307179586);
const _: () = assert!(THESIS_ZETA == 0.7);

/// ζ when none is given: the thesis's choice for its impedance experiments.
const DEFAULT_DAMPING_RATIO: f64 = 0.7;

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

fn task_of(task: Option<&str>, coords: &PyCoordinates) -> PyResult<Task> {
    let t = Task::parse(task.unwrap_or(&coords.meta.task)).py_err()?;
    if t.to_string() != coords.meta.task {
        return Err(value_error(format!(
            "task: the coordinates complete task {:?}, got {:?}",
            coords.meta.task,
            t.to_string()
        )));
    }
    Ok(t)
}

/// Task and per-coordinate gains (n entries: task first, then ξ) of the augmented
/// controllers, after checking that the coordinates belong to the chain.
fn augmented_gains(
    chain: &PyPlanarChain,
    coords: &PyCoordinates,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    task: Option<&str>,
) -> PyResult<(Task, Gains)> {
    check_dof(chain, coords)?;
    let n = chain.chain.dof();
    let task = task_of(task, coords)?;
    let gains = Gains::new(
        &per_coordinate(stiffness, "stiffness", n)?,
        &damping(damping_ratio, n)?,
    )
    .py_err()?;
    Ok((task, gains))
}

fn check_dof(chain: &PyPlanarChain, coords: &PyCoordinates) -> PyResult<()> {
    if chain.chain.dof() != coords.mlp_dof() {
        return Err(value_error(format!(
            "coords: expected coordinates for {} joints (the chain's), got {}",
            chain.chain.dof(),
            coords.mlp_dof()
        )));
    }
    Ok(())
}

fn dict<'py>(
    py: Python<'py>,
    vectors: &[(&str, &[f64])],
    scalars: &[(&str, f64)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in vectors {
        d.set_item(*k, out1(py, v))?;
    }
    for (k, v) in scalars {
        d.set_item(*k, *v)?;
    }
    Ok(d)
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
    ctrl: AugmentedImpedance<Mlp>,
    ws: Mutex<AugmentedImpedanceWorkspace<MlpWorkspace>>,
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
        let (task, gains) = augmented_gains(&chain, &coords, stiffness, damping_ratio, task)?;
        let mut config = AugmentedImpedanceConfig::new(task, gains);
        config.singular_threshold = finite(singular_threshold, "singular_threshold")?;
        let ctrl = AugmentedImpedance::new(&chain.chain, coords.mlp.clone(), config).py_err()?;
        let ws = Mutex::new(ctrl.workspace());
        Ok(PyAugmentedImpedance { ctrl, ws })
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
        let n = self.ctrl.chain().dof();
        let m = self.ctrl.config().task.dim();
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let (x_d, xi_d) = (vector(x_d, "x_d", m)?, vector(xi_d, "xi_d", n - m)?);
        let mut ws = lock(&self.ws);
        let o = self.ctrl.torque(&mut ws, &q, &qd, &x_d, &xi_d).py_err()?;
        let log = dict(
            py,
            &[
                ("x", &o.x),
                ("xi", &o.xi),
                ("x_error", &o.x_error),
                ("xi_error", &o.xi_error),
                ("xa_dot", &o.xa_dot),
                ("f_a", &o.f_a),
                ("xdd_err", &o.xdd_err),
                ("xdd_curv", &o.xdd_curv),
                ("xdd_cc", &o.xdd_cc),
            ],
            &[("sigma_min_ja", o.sigma_min_ja)],
        )?;
        Ok((out1(py, &o.tau), log))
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
    ctrl: FeedforwardController<Mlp>,
    ws: Mutex<FeedforwardWorkspace<MlpWorkspace>>,
    n: usize,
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
        let n = chain.chain.dof();
        let (task, gains) = augmented_gains(&chain, &coords, stiffness, damping_ratio, task)?;
        let mut config = FeedforwardConfig::new(task, gains);
        config.singular_threshold = finite(singular_threshold, "singular_threshold")?;
        let ctrl = FeedforwardController::new(&chain.chain, coords.mlp.clone(), config).py_err()?;
        let ws = Mutex::new(ctrl.workspace());
        Ok(PyFeedforward { ctrl, ws, n })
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
        let n = self.n;
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let xa_d = vector(xa_d, "xa_d", n)?;
        let xa_d_dot = vector(xa_d_dot, "xa_d_dot", n)?;
        let xa_d_ddot = vector(xa_d_ddot, "xa_d_ddot", n)?;
        let mut ws = lock(&self.ws);
        let o = self
            .ctrl
            .torque(&mut ws, &q, &qd, &xa_d, &xa_d_dot, &xa_d_ddot)
            .py_err()?;
        let log = dict(
            py,
            &[
                ("x", &o.x),
                ("xi", &o.xi),
                ("xa_error", &o.xa_error),
                ("xa_dot_error", &o.xa_dot_error),
                ("f_ff", &o.f_ff),
                ("f_fb", &o.f_fb),
                ("qd_d", &o.qd_d),
                ("ja_dot_qd_d", &o.ja_dot_qd_d),
                ("xdd_err", &o.xdd_err),
                ("xdd_curv", &o.xdd_curv),
                ("xdd_cc", &o.xdd_cc),
            ],
            &[("sigma_min_ja", o.sigma_min_ja)],
        )?;
        Ok((out1(py, &o.tau), log))
    }
}

/// The second-order set-point prefilter of thesis eq. 6.13,
/// ẍ_d = ω₀²(x̂_d − x_d) − 2ζω₀ẋ_d, with its own RK4 step (defaults: the thesis's
/// ω₀ = 2π, ζ = 0.7). Start it at ``x0``; ``step(target, dt)`` advances the state and
/// returns ``(x_d, xd_d, xdd_d)`` after the step.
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

/// The first-order kinematic controller of thesis eq. 6.2, q̇ = J_aᵀ K_a (x_a,d − x_a),
/// and its linearisation (eq. 6.3). ``velocity(q, x_d, xi_d)`` returns ``(qd, log)``.
#[derive(Debug)]
#[pyclass(name = "KinematicController", module = "osmc", frozen)]
pub struct PyKinematic {
    ctrl: KinematicController<Mlp>,
    ws: Mutex<KinematicWorkspace<MlpWorkspace>>,
    n: usize,
    m: usize,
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
        let task = task_of(task, &coords)?;
        let m = task.dim();
        let stiffness = Stiffness::new(&per_coordinate(stiffness, "stiffness", n)?).py_err()?;
        let config = KinematicConfig { task, stiffness };
        let ctrl = KinematicController::new(&chain.chain, coords.mlp.clone(), config).py_err()?;
        let ws = Mutex::new(ctrl.workspace());
        Ok(PyKinematic { ctrl, ws, n, m })
    }

    /// One step: ``(qd, log)``; log: x, xi, x_error, xi_error, sigma_min_ja.
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xi_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let q = vector(q, "q", self.n)?;
        let (x_d, xi_d) = (
            vector(x_d, "x_d", self.m)?,
            vector(xi_d, "xi_d", self.n - self.m)?,
        );
        let mut ws = lock(&self.ws);
        let o = self.ctrl.velocity(&mut ws, &q, &x_d, &xi_d).py_err()?;
        let log = dict(
            py,
            &[
                ("x", &o.x),
                ("xi", &o.xi),
                ("x_error", &o.x_error),
                ("xi_error", &o.xi_error),
            ],
            &[("sigma_min_ja", o.sigma_min_ja)],
        )?;
        Ok((out1(py, &o.qd), log))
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
        let q = vector(q, "q", self.n)?;
        let mut ws = lock(&self.ws);
        out_matrix(py, self.ctrl.linearisation(&mut ws, &q).py_err()?)
    }
}

fn task_gains(
    chain: &PyPlanarChain,
    task: &str,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    singular_threshold: f64,
) -> PyResult<TaskImpedanceConfig> {
    let _ = chain;
    let task = Task::parse(task).py_err()?;
    let m = task.dim();
    let gains = Gains::new(
        &per_coordinate(stiffness, "stiffness", m)?,
        &damping(damping_ratio, m)?,
    )
    .py_err()?;
    let mut config = TaskImpedanceConfig::new(task, gains);
    config.singular_threshold = finite(singular_threshold, "singular_threshold")?;
    Ok(config)
}

/// Task impedance (thesis eq. 3.31): τ = Jᵀ(−K e − D ẋ_e) + g with the damping design of
/// eq. 3.29 on the task mass Λ = (J M⁻¹ Jᵀ)⁻¹. Gains are scalars or m-vectors.
/// ``torque(q, qd, x_d, xd_d)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "TaskImpedance", module = "osmc", frozen)]
pub struct PyTaskImpedance {
    ctrl: TaskImpedance,
    ws: Mutex<TaskImpedanceWorkspace>,
    n: usize,
    m: usize,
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
        let config = task_gains(&chain, task, stiffness, damping_ratio, singular_threshold)?;
        let m = config.task.dim();
        let ctrl = TaskImpedance::new(&chain.chain, config).py_err()?;
        let ws = Mutex::new(ctrl.workspace());
        Ok(PyTaskImpedance {
            ctrl,
            ws,
            n: chain.chain.dof(),
            m,
        })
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
        let (q, qd) = (vector(q, "q", self.n)?, vector(qd, "qd", self.n)?);
        let (x_d, xd_d) = (vector(x_d, "x_d", self.m)?, vector(xd_d, "xd_d", self.m)?);
        let mut ws = lock(&self.ws);
        let o = self.ctrl.torque(&mut ws, &q, &qd, &x_d, &xd_d).py_err()?;
        let log = dict(
            py,
            &[
                ("x", &o.x),
                ("x_error", &o.x_error),
                ("x_dot", &o.x_dot),
                ("f", &o.f),
            ],
            &[("sigma_min_j", o.sigma_min_j)],
        )?;
        Ok((out1(py, &o.tau), log))
    }
}

/// The state-of-the-art baseline (thesis eq. 3.33): task impedance plus a joint impedance
/// τ₀ = −K_q (q − q_d) − D_q q̇ projected into the null space with the dynamically consistent
/// projector. ``torque(q, qd, x_d, xd_d, q_d)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "NullspaceImpedance", module = "osmc", frozen)]
pub struct PyNullspaceImpedance {
    ctrl: NullspaceImpedance,
    ws: Mutex<NullspaceImpedanceWorkspace>,
    n: usize,
    m: usize,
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
        let task_cfg = task_gains(&chain, task, stiffness, damping_ratio, singular_threshold)?;
        let m = task_cfg.task.dim();
        let joint = JointImpedance::new(
            &per_coordinate(joint_stiffness, "joint_stiffness", n)?,
            &per_coordinate(joint_damping, "joint_damping", n)?,
        )
        .py_err()?;
        let config = NullspaceImpedanceConfig {
            task: task_cfg,
            joint,
        };
        let ctrl = NullspaceImpedance::new(&chain.chain, config).py_err()?;
        let ws = Mutex::new(ctrl.workspace());
        Ok(PyNullspaceImpedance { ctrl, ws, n, m })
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
        let (q, qd) = (vector(q, "q", self.n)?, vector(qd, "qd", self.n)?);
        let (x_d, xd_d) = (vector(x_d, "x_d", self.m)?, vector(xd_d, "xd_d", self.m)?);
        let q_d = vector(q_d, "q_d", self.n)?;
        let mut ws = lock(&self.ws);
        let o = self
            .ctrl
            .torque(&mut ws, &q, &qd, &x_d, &xd_d, &q_d)
            .py_err()?;
        let t = &o.task;
        let log = dict(
            py,
            &[
                ("x", &t.x),
                ("x_error", &t.x_error),
                ("x_dot", &t.x_dot),
                ("f", &t.f),
                ("tau_task", &t.tau),
                ("tau0", &o.tau0),
                ("tau_null", &o.tau_null),
            ],
            &[("sigma_min_j", t.sigma_min_j)],
        )?;
        Ok((out1(py, &o.tau), log))
    }
}

fn resolver_log<'py>(py: Python<'py>, o: &ResolverOutput) -> PyResult<Log<'py>> {
    let log = dict(
        py,
        &[("x", &o.x), ("xi", &o.xi)],
        &[("sigma_min", o.sigma_min)],
    )?;
    Ok((out1(py, &o.dq), log))
}

/// Position-level resolver with the pseudo-inverse, Δq = J⁺(q) Δx (thesis eq. 7.3).
/// ``delta(q, dx)`` and ``toward(q, x_target)`` return ``(dq, log)``.
#[derive(Debug)]
#[pyclass(name = "PseudoInverseResolver", module = "osmc", frozen)]
pub struct PyPseudoInverseResolver {
    res: PseudoInverseResolver,
    ws: Mutex<PseudoInverseWorkspace>,
    n: usize,
    m: usize,
}

#[pymethods]
impl PyPseudoInverseResolver {
    #[new]
    #[pyo3(signature = (chain, task="xy", singular_threshold=1e-6))]
    fn new(chain: PyRef<'_, PyPlanarChain>, task: &str, singular_threshold: f64) -> PyResult<Self> {
        let task = Task::parse(task).py_err()?;
        let m = task.dim();
        let res = PseudoInverseResolver::new(
            &chain.chain,
            task,
            finite(singular_threshold, "singular_threshold")?,
        )
        .py_err()?;
        let ws = Mutex::new(res.workspace());
        Ok(PyPseudoInverseResolver {
            res,
            ws,
            n: chain.chain.dof(),
            m,
        })
    }

    /// Δq = J⁺(q) Δx: ``(dq, log)``; log: x, xi (empty), sigma_min.
    fn delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dx: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (q, dx) = (vector(q, "q", self.n)?, vector(dx, "dx", self.m)?);
        let mut ws = lock(&self.ws);
        resolver_log(py, self.res.delta(&mut ws, &q, &dx).py_err()?)
    }

    /// Δq = J⁺(q)(x_target − f(q)): ``(dq, log)``.
    fn toward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_target: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (q, x) = (
            vector(q, "q", self.n)?,
            vector(x_target, "x_target", self.m)?,
        );
        let mut ws = lock(&self.ws);
        resolver_log(py, self.res.toward(&mut ws, &q, &x).py_err()?)
    }
}

/// Position-level resolver with the augmented Jacobian, Δq = J_a⁻¹[Δx; k(ξ_ref − φ(q))]
/// (thesis eq. 7.4 for k = 0, the default). ``delta(q, dx, xi_ref)`` and
/// ``toward(q, x_target, xi_ref)`` return ``(dq, log)``.
#[derive(Debug)]
#[pyclass(name = "AugmentedResolver", module = "osmc", frozen)]
pub struct PyAugmentedResolver {
    res: AugmentedResolver<Mlp>,
    ws: Mutex<AugmentedResolverWorkspace<MlpWorkspace>>,
    n: usize,
    m: usize,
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
        let task = task_of(task, &coords)?;
        let m = task.dim();
        let config = AugmentedResolverConfig {
            task,
            xi_gain: finite(xi_gain, "xi_gain")?,
            singular_threshold: finite(singular_threshold, "singular_threshold")?,
        };
        let res = AugmentedResolver::new(&chain.chain, coords.mlp.clone(), config).py_err()?;
        let ws = Mutex::new(res.workspace());
        Ok(PyAugmentedResolver {
            res,
            ws,
            n: chain.chain.dof(),
            m,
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
        let (q, dx) = (vector(q, "q", self.n)?, vector(dx, "dx", self.m)?);
        let xi_ref = vector(xi_ref, "xi_ref", self.n - self.m)?;
        let mut ws = lock(&self.ws);
        resolver_log(py, self.res.delta(&mut ws, &q, &dx, &xi_ref).py_err()?)
    }

    /// Δq = J_a⁻¹[x_target − f(q); k(ξ_ref − φ(q))]: ``(dq, log)``.
    fn toward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_target: &Bound<'py, PyAny>,
        xi_ref: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (q, x) = (
            vector(q, "q", self.n)?,
            vector(x_target, "x_target", self.m)?,
        );
        let xi_ref = vector(xi_ref, "xi_ref", self.n - self.m)?;
        let mut ws = lock(&self.ws);
        resolver_log(py, self.res.toward(&mut ws, &q, &x, &xi_ref).py_err()?)
    }
}
