//! `osmc.SpatialChain`: osmc-core's spatial serial chain with NumPy in and out.

use crate::convert::{finite, out_matrix, out_nd, py_literal, vector};
use crate::errors::IntoPyResult;
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::Task;
use osmc_core::planar::kinematics::select_task_rows;
use osmc_core::robot::{RobotModel, TaskRows, TaskSpace};
use osmc_core::spatial::{SpatialChain, SpatialWorkspace, kinematics, urdf};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Mutex, MutexGuard};

/// A spatial serial chain of revolute and prismatic joints read from a URDF (a Franka
/// Panda, an xArm7), with fixed joints merged into their parent body.
///
/// Task strings name rows of the tip pose: ``"x"``, ``"y"``, ``"z"``, the orientation rows
/// ``"rx"``, ``"ry"``, ``"rz"``, subsets such as ``"xyz"`` or ``"xz"``, and ``"pose"`` (all
/// six). The Jacobian is Pinocchio's frame Jacobian in LOCAL_WORLD_ALIGNED: rows
/// (v_x, v_y, v_z, ω_x, ω_y, ω_z) of the tip origin in world-aligned axes.
///
/// Example:
///     >>> import osmc
///     >>> arm = osmc.SpatialChain.from_urdf("models/urdf/panda.urdf", tip="panda_hand_tcp")
///     >>> arm.dof, arm.joint_names[0], arm.tip
///     (7, 'panda_joint1', 'panda_hand_tcp')
///     >>> arm.jacobian([0.0] * 7, "pose").shape
///     (6, 7)
#[derive(Debug)]
#[pyclass(name = "SpatialChain", module = "osmc", frozen)]
pub struct PySpatialChain {
    pub(crate) chain: SpatialChain,
    ws: Mutex<SpatialWorkspace>,
    /// The URDF text, the tip asked for and the gravity given (pickling).
    urdf: String,
    tip: Option<String>,
    gravity: f64,
}

impl PySpatialChain {
    /// The shared method bodies on this chain and its workspace.
    fn calls(&self) -> crate::robot_calls::Calls<'_, SpatialChain> {
        crate::robot_calls::Calls {
            robot: &self.chain,
            ws: &self.ws,
        }
    }

    fn ws(&self) -> MutexGuard<'_, SpatialWorkspace> {
        self.ws.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn q(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        vector(obj, what, self.chain.dof())
    }

    fn with(chain: SpatialChain, urdf: String, tip: Option<&str>, gravity: f64) -> PyResult<Self> {
        let gravity = finite(gravity, "gravity")?;
        let chain = chain
            .with_gravity(nalgebra::Vector3::new(0.0, 0.0, -gravity))
            .py_err()?;
        let ws = Mutex::new(SpatialWorkspace::new(&chain));
        Ok(PySpatialChain {
            chain,
            ws,
            urdf,
            tip: tip.map(str::to_string),
            gravity,
        })
    }

    fn rows(&self, task: &str) -> PyResult<(Task, TaskRows)> {
        let t = Task::parse(task).py_err()?;
        let r = self.chain.task_rows(&t).py_err()?;
        Ok((t, r))
    }
}

#[pymethods]
impl PySpatialChain {
    /// Reads a URDF; ``tip`` names the tip link (needed when the tree has several leaves,
    /// e.g. the Panda's fingers: ``tip="panda_hand_tcp"``). Gravity acts along −z of the
    /// root frame with magnitude ``gravity``.
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, gravity=9.81))]
    pub(crate) fn from_urdf(
        path: std::path::PathBuf,
        tip: Option<&str>,
        gravity: f64,
    ) -> PyResult<Self> {
        let mut text = String::new();
        let chain = osmc_core::planar::urdf::load_with(&path, |xml| {
            text = xml.to_string();
            urdf::parse_spatial_urdf(xml, tip)
        })
        .py_err()?;
        Self::with(chain, text, tip, gravity)
    }

    /// The same from URDF text (what pickling stores).
    #[staticmethod]
    #[pyo3(signature = (text, tip=None, gravity=9.81))]
    fn from_urdf_string(text: &str, tip: Option<&str>, gravity: f64) -> PyResult<Self> {
        let chain = urdf::parse_spatial_urdf(text, tip).py_err()?;
        Self::with(chain, text.to_string(), tip, gravity)
    }

    /// Pickling: :meth:`from_urdf_string` with the URDF text, the tip and the gravity.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let this = slf.get();
        let args =
            (this.urdf.as_str(), this.tip.as_deref(), this.gravity).into_pyobject(slf.py())?;
        Ok((slf.get_type().getattr("from_urdf_string")?, args))
    }

    /// Number of moving joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The moving joints' names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names().to_vec()
    }

    /// The tip link's name.
    #[getter]
    fn tip(&self) -> String {
        self.chain.tip_name().to_string()
    }

    /// Joint limits, shape (n, 2) (lower, upper); ±inf where the URDF gives none.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let data = self
            .chain
            .limits()
            .iter()
            .flat_map(|l| {
                let (lo, hi) = l.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                [lo, hi]
            })
            .collect();
        out_nd(py, data, &[self.chain.dof(), 2])
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let names = self
            .chain
            .joint_names()
            .iter()
            .map(|j| py_literal(py, j))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(format!(
            "SpatialChain(dof={}, tip={}, joints=[{}], gravity={:?})",
            self.chain.dof(),
            py_literal(py, self.chain.tip_name())?,
            names.join(", "),
            self.gravity
        ))
    }

    /// The tip frame f(q) as a homogeneous 4 × 4 matrix.
    fn frame_pose<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q, "q")?;
        let t = kinematics::frame_pose(&self.chain, &mut self.ws(), &q).py_err()?;
        out_matrix(
            py,
            &nalgebra::DMatrix::from_iterator(4, 4, t.iter().copied()),
        )
    }

    /// Origins of the n joints, then the tip, shape (n+1, 3) (for drawing).
    fn joint_origins<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q, "q")?;
        let mut ws = self.ws();
        kinematics::frame_pose(&self.chain, &mut ws, &q).py_err()?;
        let data: Vec<f64> = ws.joint_origins().flat_map(|p| [p.x, p.y, p.z]).collect();
        out_nd(py, data, &[self.chain.dof() + 1, 3])
    }

    /// The task rows of the tip frame Jacobian, shape (m, n).
    #[pyo3(signature = (q, task="pose"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (_, r) = self.rows(task)?;
        let q = self.q(q, "q")?;
        let mut out = nalgebra::DMatrix::zeros(r.dim(), self.chain.dof());
        self.chain
            .task_jacobian(&mut self.ws(), &q, &r, &mut out)
            .py_err()?;
        out_matrix(py, &out)
    }

    /// The task rows of J̇(q, q̇), shape (m, n).
    #[pyo3(signature = (q, qd, task="pose"))]
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (_, r) = self.rows(task)?;
        let (q, qd) = (self.q(q, "q")?, self.q(qd, "qd")?);
        let mut out = nalgebra::DMatrix::zeros(r.dim(), self.chain.dof());
        let mut ws = self.ws();
        let jd = kinematics::jacobian_dot(&self.chain, &mut ws, &q, &qd).py_err()?;
        select_task_rows(&r, jd, &mut out).py_err()?;
        out_matrix(py, &out)
    }

    /// The task vector x(q) the controllers work in, shape (m,): the rows of the tip pose
    /// ``task`` names (``"pose"``: the tip position, then its rotation vector log(R), |angle| ≤ π; ``"xyz"``: the position).
    #[pyo3(signature = (q, task="pose"))]
    fn task_vector<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = Task::parse(task).py_err()?;
        self.calls().task_vector(py, q, &t)
    }

    /// The task error x(q) ⊖ x_d the controllers feed back, shape (m,): x − x_d in position
    /// rows (and φ), and for an orientation (``"pose"``: rows rx, ry, rz) log(R(q) R_dᵀ), the
    /// world-frame rotation vector taking R_d = exp(x_d's rotation vector) to R(q) —
    /// continuous where R and R_d are close, even across the half turn where rotation vectors
    /// jump. Zero at ``x_d = task_vector(q, task)``.
    #[pyo3(signature = (q, x_d, task="pose"))]
    fn task_error<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = Task::parse(task).py_err()?;
        self.calls().task_error(py, q, x_d, &t)
    }

    /// ∂(x(q) ⊖ x_d)/∂q, shape (m, n): the task Jacobian's rows, the orientation rows mapped
    /// through the inverse left Jacobian of SO(3) at the error, J_l⁻¹(e) J_ω (exact; the
    /// controllers use J itself, its limit as the error vanishes).
    #[pyo3(signature = (q, x_d, task="pose"))]
    fn task_error_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Task::parse(task).py_err()?;
        self.calls().task_error_jacobian(py, q, x_d, &t)
    }

    /// Mass matrix M(q), shape (n, n).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrix(py, q)
    }

    /// Coriolis matrix C(q, q̇) with Ṁ = C + Cᵀ, shape (n, n).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().coriolis_matrix(py, q, qd)
    }

    /// Gravity torques g(q), shape (n,).
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().gravity_torques(py, q)
    }

    /// Inverse dynamics τ = M q̈ + C q̇ + g (recursive Newton–Euler), shape (n,).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().inverse_dynamics(py, q, qd, qdd)
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − g), shape (n,).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().forward_dynamics(py, q, qd, tau)
    }

    /// Kinetic energy T = ½ q̇ᵀ M q̇ in J (from the body velocities).
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.calls().kinetic_energy(q, qd)
    }

    /// Potential energy V(q) = −Σ mᵢ g₀ · cᵢ in J.
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.calls().potential_energy(q)
    }

    /// Task Jacobians of K configurations Q (K, n), shape (K, m, n); parallel, GIL released.
    #[pyo3(signature = (Q, task="pose"))]
    #[allow(non_snake_case)]
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Task::parse(task).py_err()?;
        self.calls().jacobians(py, Q, &t)
    }

    /// Mass matrices of K configurations, shape (K, n, n); parallel, GIL released.
    #[allow(non_snake_case)]
    fn mass_matrices<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrices(py, Q, false)
    }

    /// Inverse mass matrices of K configurations, shape (K, n, n); parallel, GIL released.
    #[allow(non_snake_case)]
    fn inverse_mass_matrices<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrices(py, Q, true)
    }

    /// ``count`` configurations (count, n) whose task Jacobian has σ_min ≥ ``threshold``
    /// (thesis Algorithm 1), drawn uniformly inside ``bounds`` (default: the URDF's joint
    /// limits, [−π, π] where it gives none), optionally with the task coordinates inside
    /// ``region``. Deterministic for a seed; all cores, GIL released.
    #[pyo3(signature = (count, task="xyz", threshold=0.05, bounds=None, region=None, seed=0, max_draws=None))]
    #[allow(clippy::too_many_arguments)]
    fn sample_configurations<'py>(
        &self,
        py: Python<'py>,
        count: i64,
        task: &str,
        threshold: f64,
        bounds: Option<&Bound<'py, PyAny>>,
        region: Option<&Bound<'py, PyAny>>,
        seed: i64,
        max_draws: Option<i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Task::parse(task).py_err()?;
        self.calls()
            .sample_configurations(py, count, &t, threshold, bounds, region, seed, max_draws)
    }
}
