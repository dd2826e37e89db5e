//! Closed-loop diagnostics and design functions of osmc-core for Python: the eq. 6.5
//! task-acceleration decomposition, σ_min of a (augmented) Jacobian, and the null-space
//! baseline's joint impedance from damping ratios — the same functions the simulator logs
//! with.

use crate::convert::{array_any, out1, vector};
use crate::errors::{IntoPyResult, value_error};
use numpy::PyArray1;
use osmc_core::RobotVisitor;
use osmc_core::Task;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{
    AccelerationDecomposition, JointImpedance, augmented_sigma_min, joint_impedance_from_ratios,
};
use pyo3::prelude::*;

type Two<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

type Three<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The task-acceleration decomposition of thesis eq. 6.5 at (q, qd) for the self-motion part
/// ``u_self`` of a command: ``(xdd_err, xdd_curv, xdd_cc)`` with ẍ_err = J M⁻¹ τ_self,
/// ẍ_curv = J̇ q̇, ẍ_CC = J M⁻¹ C q̇; for the first-order loop (``kinematic=True``,
/// u_self a joint velocity) ẍ_err = J u_self and the other two are zero. ``chain`` is a
/// ``PlanarChain`` or a ``SpatialChain`` (``task`` defaults to ``"xy"``, a planar task: pass
/// e.g. ``"pose"`` for a spatial arm).
#[pyfunction]
#[pyo3(signature = (chain, q, qd, u_self, task="xy", kinematic=false))]
pub fn task_accelerations<'py>(
    py: Python<'py>,
    chain: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    u_self: &Bound<'py, PyAny>,
    task: &str,
    kinematic: bool,
) -> PyResult<Three<'py>> {
    let robot = crate::robot::robot_of(chain)?;
    let n = robot.dof();
    let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
    let u_self = vector(u_self, "u_self", n)?;
    let task = Task::parse(task).py_err()?;
    struct Decompose<'a> {
        q: &'a [f64],
        qd: &'a [f64],
        u_self: &'a [f64],
        task: Task,
        kinematic: bool,
    }
    impl RobotVisitor for Decompose<'_> {
        type Output = osmc_core::Result<[Vec<f64>; 3]>;
        fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
            let rows = robot.task_rows(&self.task)?;
            let mut d = AccelerationDecomposition::new(robot, rows);
            let a = if self.kinematic {
                d.kinematic(robot, self.q, self.u_self)
            } else {
                d.dynamic(robot, self.q, self.qd, self.u_self)
            }?;
            Ok([a.xdd_err.to_vec(), a.xdd_curv.to_vec(), a.xdd_cc.to_vec()])
        }
    }
    let [err, curv, cc] = robot
        .visit(Decompose {
            q: &q,
            qd: &qd,
            u_self: &u_self,
            task,
            kinematic,
        })
        .py_err()?;
    Ok((out1(py, &err), out1(py, &curv), out1(py, &cc)))
}

/// σ_min of an m × n matrix with m ≤ n (e.g. J_a = [J; N]) by the route the controllers use.
#[pyfunction]
pub fn sigma_min(a: &Bound<'_, PyAny>) -> PyResult<f64> {
    let arr = array_any(a, "a", false)?;
    let [rows, cols] = arr.shape[..] else {
        return Err(value_error(format!(
            "a: expected a 2-D array, got {} dimensions",
            arr.shape.len()
        )));
    };
    let m = nalgebra::DMatrix::from_row_slice(rows, cols, &arr.data);
    augmented_sigma_min(&m).py_err()
}

/// The null-space baseline's joint impedance for joint-subset coordinates ξ = (q_j for j in
/// ``joints``, joint numbers 1..n as q₁…qₙ): K₀ⱼ = K_ξ, D₀ⱼ = 2 ζ √(K₀ⱼ Mⱼⱼ(q0)); the other
/// joints get the smallest K_ξ and its damping. Returns ``(joint_stiffness, joint_damping)``
/// (n each), as :class:`NullspaceImpedance` takes them. ``chain`` is a ``PlanarChain`` or a
/// ``SpatialChain``.
#[pyfunction]
pub fn nullspace_joint_impedance<'py>(
    py: Python<'py>,
    chain: &Bound<'py, PyAny>,
    q0: &Bound<'py, PyAny>,
    joints: &Bound<'py, PyAny>,
    stiffness: &Bound<'py, PyAny>,
    damping_ratio: &Bound<'py, PyAny>,
) -> PyResult<Two<'py>> {
    let robot = crate::robot::robot_of(chain)?;
    let n = robot.dof();
    let q0 = vector(q0, "q0", n)?;
    let joints = crate::control::params::joint_indices(joints, "joints", n)?;
    let k = vector(stiffness, "stiffness", joints.len())?;
    let z = vector(damping_ratio, "damping_ratio", joints.len())?;
    struct Design<'a>(&'a [f64], &'a [usize], &'a [f64], &'a [f64]);
    impl RobotVisitor for Design<'_> {
        type Output = osmc_core::Result<JointImpedance>;
        fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
            joint_impedance_from_ratios(robot, self.0, self.1, self.2, self.3)
        }
    }
    let j = robot.visit(Design(&q0, &joints, &k, &z)).py_err()?;
    Ok((out1(py, j.stiffness()), out1(py, j.damping())))
}
