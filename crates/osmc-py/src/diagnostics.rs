//! Closed-loop diagnostics and design functions of osmc-core for Python: the eq. 6.5
//! task-acceleration decomposition, σ_min of a (augmented) Jacobian, and the null-space
//! baseline's joint impedance from damping ratios — the same functions the simulator logs
//! with.

use crate::chain::PyPlanarChain;
use crate::convert::{array_any, out1, vector};
use crate::errors::{IntoPyResult, value_error};
use numpy::PyArray1;
use osmc_core::RobotModel;
use osmc_core::Task;
use osmc_core::control::{
    AccelerationDecomposition, augmented_sigma_min, joint_impedance_from_ratios,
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
/// u_self a joint velocity) ẍ_err = J u_self and the other two are zero.
#[pyfunction]
#[pyo3(signature = (chain, q, qd, u_self, task="xy", kinematic=false))]
pub fn task_accelerations<'py>(
    py: Python<'py>,
    chain: PyRef<'py, PyPlanarChain>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    u_self: &Bound<'py, PyAny>,
    task: &str,
    kinematic: bool,
) -> PyResult<Three<'py>> {
    let n = chain.chain.dof();
    let (q, qd) = (vector(q, "q", n)?, vector(qd, "qd", n)?);
    let u_self = vector(u_self, "u_self", n)?;
    let rows = chain
        .chain
        .task_rows(&Task::parse(task).py_err()?)
        .py_err()?;
    let mut d = AccelerationDecomposition::new(&chain.chain, rows);
    let a = if kinematic {
        d.kinematic(&chain.chain, &q, &u_self)
    } else {
        d.dynamic(&chain.chain, &q, &qd, &u_self)
    }
    .py_err()?;
    Ok((
        out1(py, a.xdd_err),
        out1(py, a.xdd_curv),
        out1(py, a.xdd_cc),
    ))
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

/// The null-space baseline's joint impedance for joint-subset coordinates ξ = q_k
/// (``joints`` 0-based): K₀ₖ = K_ξ, D₀ₖ = 2 ζ √(K₀ₖ Mₖₖ(q0)); the other joints get the smallest
/// K_ξ and its damping. Returns ``(joint_stiffness, joint_damping)`` (n each), as
/// :class:`NullspaceImpedance` takes them.
#[pyfunction]
pub fn nullspace_joint_impedance<'py>(
    py: Python<'py>,
    chain: PyRef<'py, PyPlanarChain>,
    q0: &Bound<'py, PyAny>,
    joints: Vec<usize>,
    stiffness: &Bound<'py, PyAny>,
    damping_ratio: &Bound<'py, PyAny>,
) -> PyResult<Two<'py>> {
    let n = chain.chain.dof();
    let q0 = vector(q0, "q0", n)?;
    let k = vector(stiffness, "stiffness", joints.len())?;
    let z = vector(damping_ratio, "damping_ratio", joints.len())?;
    let j = joint_impedance_from_ratios(&chain.chain, &q0, &joints, &k, &z).py_err()?;
    Ok((out1(py, j.stiffness()), out1(py, j.damping())))
}
