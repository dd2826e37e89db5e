//! The dedicated controller classes: each turns its keyword arguments into a
//! `ControllerSpec` and its arrays into one registry-built [`Stepper`] step.

use super::{Log, Stepper, augmented_spec, concat, gains, lock, params, task_of};
use crate::convert::{out_matrix, vector};
use crate::coords::PyCoordinates;
use crate::errors::IntoPyResult;
use nalgebra::DMatrix;
use numpy::PyArrayDyn;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{
    ControllerSpec, KinematicConfig, KinematicController, KinematicStepper, RawValue, Stiffness,
};
use osmc_core::coords::Coordinates;
use osmc_core::{RobotModel, RobotVisitor, Task};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};
use std::sync::Mutex;

/// What `__reduce__` of a dedicated class returns: the class and the arguments it was made
/// with, so ``pickle`` makes an equal controller (the classes keep no state between steps).
type Reduced<'py> = (Bound<'py, PyType>, Bound<'py, PyTuple>);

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
    args: Py<PyTuple>,
}

#[pymethods]
impl PyAugmentedImpedance {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, damping_ratio=None, task=None, singular_threshold=1e-6, damping_design="augmented"))]
    fn new(
        chain: &Bound<'_, PyAny>,
        coords: &Bound<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        singular_threshold: f64,
        damping_design: &str,
    ) -> PyResult<Self> {
        let c = coords.get();
        let mut spec = augmented_spec(c, stiffness, damping_ratio, task, singular_threshold)?;
        spec.set("damping_design", damping_design);
        let inner = Stepper::build("augmented_impedance", chain, Some(c), &spec)?;
        let args = (
            chain,
            coords,
            stiffness,
            damping_ratio,
            task,
            singular_threshold,
            damping_design,
        );
        Ok(PyAugmentedImpedance {
            inner,
            args: args.into_pyobject(chain.py())?.unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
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
    args: Py<PyTuple>,
}

#[pymethods]
impl PyFeedforward {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, damping_ratio=None, task=None, singular_threshold=1e-6))]
    fn new(
        chain: &Bound<'_, PyAny>,
        coords: &Bound<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let c = coords.get();
        let spec = augmented_spec(c, stiffness, damping_ratio, task, singular_threshold)?;
        let inner = Stepper::build("augmented_feedforward", chain, Some(c), &spec)?;
        let args = (
            chain,
            coords,
            stiffness,
            damping_ratio,
            task,
            singular_threshold,
        );
        Ok(PyFeedforward {
            inner,
            args: args.into_pyobject(chain.py())?.unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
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

/// The linearisation of eq. 6.3 on any robot model (the concrete controller behind
/// :class:`KinematicController`, whose step goes through the registry).
trait Linearise: Send + std::fmt::Debug {
    fn linearisation(&mut self, q: &[f64]) -> osmc_core::Result<&DMatrix<f64>>;
}

impl<R: RobotModel> Linearise for KinematicStepper<Coordinates, R> {
    fn linearisation(&mut self, q: &[f64]) -> osmc_core::Result<&DMatrix<f64>> {
        KinematicStepper::linearisation(self, q)
    }
}

/// The first-order kinematic controller of thesis eq. 6.2, q̇ = J_aᵀ K_a (x_a,d − x_a),
/// and its linearisation (eq. 6.3), on a ``PlanarChain`` or a ``SpatialChain``.
/// ``velocity(q, x_d, xi_d)`` returns ``(qd, log)``.
#[derive(Debug)]
#[pyclass(name = "KinematicController", module = "osmc", frozen)]
pub struct PyKinematic {
    inner: Stepper,
    linear: Mutex<Box<dyn Linearise>>,
    args: Py<PyTuple>,
}

#[pymethods]
impl PyKinematic {
    #[new]
    #[pyo3(signature = (chain, coords, stiffness, task=None))]
    fn new(
        chain: &Bound<'_, PyAny>,
        coords: &Bound<'_, PyCoordinates>,
        stiffness: &Bound<'_, PyAny>,
        task: Option<&str>,
    ) -> PyResult<Self> {
        let c = coords.get();
        let robot = crate::robot::robot_of(chain)?;
        let n = robot.dof();
        let mut spec = ControllerSpec::new(task_of(task, Some(c))?);
        spec.set("stiffness", params::raw_value(stiffness, "stiffness")?);
        let inner = Stepper::build("kinematic", chain, Some(c), &spec)?;
        // The linearisation (eq. 6.3) is not a control step: the concrete controller.
        let k = match spec.get("stiffness") {
            Some(RawValue::Number(k)) => vec![*k; n],
            Some(RawValue::Numbers(k)) => k.clone(),
            _ => unreachable!("set above and accepted by the build"),
        };
        let config = KinematicConfig {
            task: spec.task,
            stiffness: Stiffness::new(&k).py_err()?,
        };
        struct Build(Coordinates, KinematicConfig);
        impl RobotVisitor for Build {
            type Output = osmc_core::Result<Box<dyn Linearise>>;
            fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
                let ctl = KinematicController::new(robot, self.0, self.1)?;
                Ok(Box::new(KinematicStepper::new(ctl)))
            }
        }
        let linear = robot.visit(Build(c.coords.clone(), config)).py_err()?;
        Ok(PyKinematic {
            inner,
            linear: Mutex::new(linear),
            args: (chain, coords, stiffness, task)
                .into_pyobject(chain.py())?
                .unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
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
/// ``torque(q, qd, x_d, x_d_dot)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "TaskImpedance", module = "osmc", frozen)]
pub struct PyTaskImpedance {
    inner: Stepper,
    args: Py<PyTuple>,
}

fn task_spec(
    task: &str,
    stiffness: &Bound<'_, PyAny>,
    damping_ratio: Option<&Bound<'_, PyAny>>,
    singular_threshold: f64,
) -> PyResult<ControllerSpec> {
    let mut spec = ControllerSpec::new(Task::parse(task).py_err()?);
    gains(&mut spec, stiffness, damping_ratio)?;
    spec.set("singular_threshold", singular_threshold);
    Ok(spec)
}

#[pymethods]
impl PyTaskImpedance {
    #[new]
    #[pyo3(signature = (chain, task, stiffness, damping_ratio=None, singular_threshold=1e-6))]
    fn new(
        chain: &Bound<'_, PyAny>,
        task: &str,
        stiffness: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let spec = task_spec(task, stiffness, damping_ratio, singular_threshold)?;
        let inner = Stepper::build("task_impedance", chain, None, &spec)?;
        let args = (chain, task, stiffness, damping_ratio, singular_threshold);
        Ok(PyTaskImpedance {
            inner,
            args: args.into_pyobject(chain.py())?.unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
    }

    /// One step: ``(tau, log)``; log: x, x_error, x_dot, f, sigma_min_j.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        x_d_dot: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let (x_d, x_d_dot) = (vector(x_d, "x_d", m)?, vector(x_d_dot, "x_d_dot", m)?);
        self.inner
            .run(py, &q, Some(&qd), &x_d, Some(&x_d_dot), None)
    }
}

/// The state-of-the-art baseline (thesis eq. 3.33): task impedance plus a joint impedance
/// τ₀ = −K_q (q − q_d) − D_q q̇ projected into the null space with the dynamically consistent
/// projector. ``torque(q, qd, x_d, x_d_dot, q_d)`` returns ``(tau, log)``.
#[derive(Debug)]
#[pyclass(name = "NullspaceImpedance", module = "osmc", frozen)]
pub struct PyNullspaceImpedance {
    inner: Stepper,
    args: Py<PyTuple>,
}

#[pymethods]
impl PyNullspaceImpedance {
    #[new]
    #[pyo3(signature = (chain, task, stiffness, joint_stiffness, joint_damping, damping_ratio=None, singular_threshold=1e-6))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        chain: &Bound<'_, PyAny>,
        task: &str,
        stiffness: &Bound<'_, PyAny>,
        joint_stiffness: &Bound<'_, PyAny>,
        joint_damping: &Bound<'_, PyAny>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
        singular_threshold: f64,
    ) -> PyResult<Self> {
        let n = crate::robot::robot_of(chain)?.dof();
        // The task gains are m entries; the controller's ξ part of them is not used with a
        // joint impedance given (0 here).
        let mut spec = ControllerSpec::new(Task::parse(task).py_err()?);
        spec.set("stiffness_x", params::raw_value(stiffness, "stiffness")?);
        spec.set("stiffness_xi", 0.0);
        if let Some(z) = damping_ratio {
            spec.set("damping_ratio_x", params::raw_value(z, "damping_ratio")?);
        }
        spec.set("singular_threshold", singular_threshold);
        let js = params::raw_value(joint_stiffness, "joint_stiffness")?;
        spec.set("joint_stiffness", js);
        let jd = params::raw_value(joint_damping, "joint_damping")?;
        spec.set("joint_damping", jd);
        spec.set("joints", (0..n).collect::<Vec<usize>>());
        let inner = Stepper::build("nullspace", chain, None, &spec)?;
        let args = (
            chain,
            task,
            stiffness,
            joint_stiffness,
            joint_damping,
            damping_ratio,
            singular_threshold,
        );
        Ok(PyNullspaceImpedance {
            inner,
            args: args.into_pyobject(chain.py())?.unbind(),
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        Ok((slf.get_type(), slf.get().args.bind(slf.py()).clone()))
    }

    /// One step: ``(tau, log)``; log: x, x_error, x_dot, f, sigma_min_j (task part), tau_task,
    /// tau0, tau_null.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        x_d_dot: &Bound<'py, PyAny>,
        q_d: &Bound<'py, PyAny>,
    ) -> PyResult<Log<'py>> {
        let (n, m) = (self.inner.n, self.inner.m);
        let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
        let (x_d, x_d_dot) = (vector(x_d, "x_d", m)?, vector(x_d_dot, "x_d_dot", m)?);
        let pos = concat(x_d, vector(q_d, "q_d", n)?);
        let vel = concat(x_d_dot, vec![0.0; n]);
        self.inner.run(py, &q, Some(&qd), &pos, Some(&vel), None)
    }
}
