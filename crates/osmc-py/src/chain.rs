//! `osmc.PlanarChain`: the planar chain model of osmc-core with NumPy in and out.

use crate::blocks::blocked;
use crate::convert::{any_vector, boxes, finite, out_matrix, out_nd, out1, rows, vector};
use crate::errors::{IntoPyResult, value_error, zeros};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::planar::kinematics;
use osmc_core::{Link, PlanarChain, Task, Workspace, batch};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Mutex, MutexGuard};

/// A planar serial chain of revolute joints (thesis appendix B).
///
/// Joint angles q are relative; link i has length ``lengths[i]`` along its x axis, mass
/// ``masses[i]``, centre of mass ``com[i]`` (in the link frame, default the middle of the
/// link) and inertia ``inertia[i]`` about its centre of mass (default m l²/12, a uniform
/// rod). Gravity acts along −y with magnitude ``gravity`` (0 = horizontal plane).
///
/// Example:
///     >>> import osmc
///     >>> arm = osmc.PlanarChain([0.5, 0.3, 0.2])
///     >>> arm.dof
///     3
///     >>> arm.forward_kinematics([0.0, 0.0, 0.0]).tolist()
///     [1.0, 0.0, 0.0]
///     >>> arm.jacobian([0.0, 0.0, 0.0], "xy").shape
///     (2, 3)
#[derive(Debug)]
#[pyclass(name = "PlanarChain", module = "osmc", frozen)]
pub struct PyPlanarChain {
    pub(crate) chain: PlanarChain,
    ws: Mutex<Workspace>,
    /// The URDF text and tip it was read from (pickling; `None`: made from parameters).
    urdf: Option<(String, Option<String>)>,
}

impl PyPlanarChain {
    /// The shared method bodies on this chain and its workspace.
    fn calls(&self) -> crate::robot_calls::Calls<'_, PlanarChain> {
        crate::robot_calls::Calls {
            robot: &self.chain,
            ws: &self.ws,
        }
    }

    pub(crate) fn wrap(chain: PlanarChain) -> Self {
        let ws = Mutex::new(Workspace::new(&chain));
        PyPlanarChain {
            chain,
            ws,
            urdf: None,
        }
    }

    /// The shared workspace of the single-configuration calls (a poisoned lock is harmless:
    /// every algorithm overwrites what it reads).
    fn ws(&self) -> MutexGuard<'_, Workspace> {
        self.ws.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn q(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        vector(obj, what, self.chain.dof())
    }

    fn task(task: &str) -> PyResult<Task> {
        Task::parse(task).py_err()
    }
}

fn named_link(v: &[f64], n: usize, what: &str) -> PyResult<()> {
    if v.len() != n {
        return Err(value_error(format!(
            "{what}: expected shape ({n},) (one per link, like lengths), got ({},)",
            v.len()
        )));
    }
    Ok(())
}

#[pymethods]
impl PyPlanarChain {
    #[new]
    #[pyo3(signature = (lengths, masses=None, com=None, inertia=None, gravity=9.81))]
    fn new(
        lengths: &Bound<'_, PyAny>,
        masses: Option<&Bound<'_, PyAny>>,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
        gravity: f64,
    ) -> PyResult<Self> {
        let lengths = any_vector(lengths, "lengths")?;
        let n = lengths.len();
        let masses = match masses {
            Some(m) => any_vector(m, "masses")?,
            None => vec![1.0; n],
        };
        named_link(&masses, n, "masses")?;
        let com: Vec<[f64; 2]> = match com {
            Some(c) => boxes(c, "com", n, false)?,
            None => lengths.iter().map(|&l| [0.5 * l, 0.0]).collect(),
        };
        let inertia = match inertia {
            Some(i) => any_vector(i, "inertia")?,
            None => lengths
                .iter()
                .zip(&masses)
                .map(|(&l, &m)| m * l * l / 12.0)
                .collect(),
        };
        named_link(&inertia, n, "inertia")?;
        let gravity = finite(gravity, "gravity")?;
        let links = (0..n)
            .map(|i| Link {
                length: lengths[i],
                mass: masses[i],
                com: com[i],
                inertia: inertia[i],
            })
            .collect();
        Ok(Self::wrap(PlanarChain::new(links, gravity).py_err()?))
    }

    /// Reads a planar chain from a URDF file (a URDF carries no gravity: pass ``gravity``).
    ///
    /// Accepted: a serial chain of revolute/continuous joints about ±z, ending in fixed
    /// joints to the tip link (the leaf, or the link named ``tip``). Raises
    /// :class:`OsmcFileError` naming the joint or link when the file is unreadable or not
    /// a planar chain.
    ///
    /// Example:
    ///     >>> arm = osmc.PlanarChain.from_urdf("models/planar3.urdf", tip="tip")  # doctest: +SKIP
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, gravity=9.81))]
    fn from_urdf(path: std::path::PathBuf, tip: Option<&str>, gravity: f64) -> PyResult<Self> {
        let gravity = finite(gravity, "gravity")?;
        let mut text = String::new();
        let chain = osmc_core::planar::urdf::load_with(&path, |xml| {
            text = xml.to_string();
            osmc_core::planar::urdf::parse_urdf(xml, tip)
        })
        .py_err()?;
        let mut c = Self::wrap(chain.with_gravity(gravity).py_err()?);
        c.urdf = Some((text, tip.map(str::to_string)));
        Ok(c)
    }

    /// The same from URDF text (what pickling stores for a chain read from a URDF).
    #[staticmethod]
    #[pyo3(signature = (text, tip=None, gravity=9.81))]
    fn from_urdf_string(text: &str, tip: Option<&str>, gravity: f64) -> PyResult<Self> {
        let gravity = finite(gravity, "gravity")?;
        let chain = osmc_core::planar::urdf::parse_urdf(text, tip).py_err()?;
        let mut c = Self::wrap(chain.with_gravity(gravity).py_err()?);
        c.urdf = Some((text.to_string(), tip.map(str::to_string)));
        Ok(c)
    }

    /// Pickling: the constructor and its arguments, or :meth:`from_urdf_string` with the
    /// URDF text for a chain read from a URDF.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        let g = this.chain.gravity();
        if let Some((text, tip)) = &this.urdf {
            let args = (text.as_str(), tip.as_deref(), g).into_pyobject(py)?;
            return Ok((slf.get_type().getattr("from_urdf_string")?, args));
        }
        let links = this.chain.links();
        let args = (
            links.iter().map(|l| l.length).collect::<Vec<_>>(),
            links.iter().map(|l| l.mass).collect::<Vec<_>>(),
            links.iter().map(|l| l.com.to_vec()).collect::<Vec<_>>(),
            links.iter().map(|l| l.inertia).collect::<Vec<_>>(),
            g,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Link lengths (n,) in m.
    #[getter]
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.chain.links().iter().map(|l| l.length).collect();
        out1(py, &v)
    }

    /// Link masses (n,) in kg.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.chain.links().iter().map(|l| l.mass).collect();
        out1(py, &v)
    }

    /// Centres of mass (n, 2) in the link frames, in m.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.chain.links().iter().flat_map(|l| l.com).collect();
        out_nd(py, v, &[self.chain.dof(), 2])
    }

    /// Inertias about the centres of mass (n,) in kg·m².
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.chain.links().iter().map(|l| l.inertia).collect();
        out1(py, &v)
    }

    /// Gravity along −y in m/s².
    #[getter]
    fn gravity(&self) -> f64 {
        self.chain.gravity()
    }

    /// Joint names (``joint1``, … unless read from a URDF).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names().to_vec()
    }

    fn __repr__(&self) -> String {
        let fmt = |v: Vec<f64>| {
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let links = self.chain.links();
        format!(
            "PlanarChain(lengths=[{}], masses=[{}], com=[{}], inertia=[{}], gravity={:?})",
            fmt(links.iter().map(|l| l.length).collect()),
            fmt(links.iter().map(|l| l.mass).collect()),
            links
                .iter()
                .map(|l| format!("[{:?}, {:?}]", l.com[0], l.com[1]))
                .collect::<Vec<_>>()
                .join(", "),
            fmt(links.iter().map(|l| l.inertia).collect()),
            self.chain.gravity()
        )
    }

    /// Forward kinematics f(q) = [x, y, phi] of the tip, shape (3,) (thesis eq. B.3).
    ///
    /// Example:
    ///     >>> osmc.PlanarChain([1.0, 1.0]).forward_kinematics([0.0, 1.5707963267948966]).round(12).tolist()
    ///     [1.0, 1.0, 1.570796326795]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q, "q")?;
        let f = kinematics::forward_kinematics(&self.chain, &mut self.ws(), &q).py_err()?;
        Ok(out1(py, &f))
    }

    /// Positions of the base, every joint and the tip, shape (n+1, 2).
    ///
    /// Example:
    ///     >>> osmc.PlanarChain([1.0, 1.0]).joint_positions([0.0, 0.0]).tolist()
    ///     [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    fn joint_positions<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q, "q")?;
        let mut ws = self.ws();
        let p = kinematics::joint_positions(&self.chain, &mut ws, &q).py_err()?;
        let data: Vec<f64> = p.iter().flatten().copied().collect();
        out_nd(py, data, &[p.len(), 2])
    }

    /// Task Jacobian J(q) = ∂x/∂q, shape (m, n); ``task`` is an ordered subset of
    /// x, y, phi such as ``"xy"`` or ``"xyphi"`` (rows in that order).
    ///
    /// Example:
    ///     >>> osmc.PlanarChain([1.0, 1.0]).jacobian([0.0, 0.0], "xy").tolist()
    ///     [[-0.0, -0.0], [2.0, 1.0]]
    #[pyo3(signature = (q, task="xy"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Self::task(task)?;
        let q = self.q(q, "q")?;
        let mut out = nalgebra::DMatrix::zeros(t.dim(), self.chain.dof());
        kinematics::task_jacobian(&self.chain, &mut self.ws(), &q, &t, &mut out).py_err()?;
        out_matrix(py, &out)
    }

    /// Time derivative J̇(q, q̇) of the task Jacobian, shape (m, n).
    #[pyo3(signature = (q, qd, task="xy"))]
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Self::task(task)?;
        let (q, qd) = (self.q(q, "q")?, self.q(qd, "qd")?);
        let mut out = nalgebra::DMatrix::zeros(t.dim(), self.chain.dof());
        kinematics::task_jacobian_dot(&self.chain, &mut self.ws(), &q, &qd, &t, &mut out)
            .py_err()?;
        out_matrix(py, &out)
    }

    /// Smallest singular value σ_min of the task Jacobian J(q) (the m-th singular value;
    /// 0 when n < m), computed from the m × m Gram matrix J Jᵀ.
    #[pyo3(signature = (q, task="xy"))]
    fn min_singular_value(&self, q: &Bound<'_, PyAny>, task: &str) -> PyResult<f64> {
        let t = Self::task(task)?;
        let q = self.q(q, "q")?;
        let mut ws = self.ws();
        let rows = osmc_core::RobotModel::task_rows(&self.chain, &t).py_err()?;
        let j = kinematics::jacobian(&self.chain, &mut ws, &q).py_err()?;
        osmc_core::singular::pose_rows_min_singular_value(j, &rows).py_err()
    }

    /// The task vector x(q) the controllers work in, shape (m,): the rows of the tip pose
    /// ``task`` names (an ordered subset of (x, y, phi), e.g. ``"xy"``).
    #[pyo3(signature = (q, task="xy"))]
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
    #[pyo3(signature = (q, x_d, task="xy"))]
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
    #[pyo3(signature = (q, x_d, task="xy"))]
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

    /// Mass matrix M(q), shape (n, n), symmetric positive definite (CRBA).
    ///
    /// Example:
    ///     >>> M = osmc.PlanarChain([1.0]).mass_matrix([0.3])  # rod about its end: m l²/3
    ///     >>> round(float(M[0, 0]), 12)
    ///     0.333333333333
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrix(py, q)
    }

    /// Coriolis matrix C(q, q̇), shape (n, n), from the Christoffel symbols of M, so that
    /// Ṁ = C + Cᵀ (thesis eq. 3.16).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().coriolis_matrix(py, q, qd)
    }

    /// Gravity torques g(q) = ∂V/∂q, shape (n,).
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().gravity_torques(py, q)
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q), shape (n,) (RNEA).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().inverse_dynamics(py, q, qd, qdd)
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − g), shape (n,) (thesis eq. 3.17).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.calls().forward_dynamics(py, q, qd, tau)
    }

    /// Kinetic energy T = ½ q̇ᵀ M(q) q̇ in J (computed from the link velocities).
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.calls().kinetic_energy(q, qd)
    }

    /// Potential energy V(q) = Σ m_k g y_{c,k} in J (zero at the base height).
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.calls().potential_energy(q)
    }

    /// Task Jacobians of K configurations Q (K, n), shape (K, m, n). Runs in parallel
    /// with the GIL released.
    ///
    /// Example:
    ///     >>> import numpy as np
    ///     >>> osmc.PlanarChain([1.0, 1.0]).jacobians(np.zeros((5, 2)), "xy").shape
    ///     (5, 2, 2)
    #[pyo3(signature = (Q, task="xy"))]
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

    /// Mass matrices of K configurations Q (K, n), shape (K, n, n); parallel, GIL released.
    #[allow(non_snake_case)]
    fn mass_matrices<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrices(py, Q, false)
    }

    /// Inverse mass matrices M⁻¹ of K configurations Q (K, n), shape (K, n, n), by Cholesky;
    /// parallel, GIL released.
    #[allow(non_snake_case)]
    fn inverse_mass_matrices<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.calls().mass_matrices(py, Q, true)
    }

    /// σ_min of the task Jacobian for K configurations Q (K, n), shape (K,); see
    /// :meth:`min_singular_value`. Parallel, GIL released.
    #[pyo3(signature = (Q, task="xy"))]
    #[allow(non_snake_case)]
    fn min_singular_values<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = Self::task(task)?;
        let n = self.chain.dof();
        let (k, qs) = rows(Q, "Q", n)?;
        let mut out = zeros(k, "min_singular_values")?;
        blocked(py, n, 1, &qs, &mut out, |q, o| {
            batch::min_singular_values(&self.chain, &t, q, o)
        })?;
        out_nd(py, out, &[k])
    }

    /// Training configurations by rejection sampling (thesis Algorithm 1), shape (count, n).
    ///
    /// q is drawn uniformly in ``bounds`` ((n, 2) array of [lo, hi] per joint, default
    /// [−π, π] each). A draw is rejected when the task Jacobian's smallest singular value is
    /// below ``threshold``: osmc tests **σ_min ≥ threshold** (the thesis tests √σ_min ≥ α, so
    /// pass ``threshold=α**2`` to reproduce it). With ``region`` ((m, 2) array of [lo, hi] per
    /// task coordinate, in task order; ±inf allowed) only configurations whose task
    /// coordinates lie inside are kept.
    ///
    /// Deterministic for a given ``seed`` (independent of the number of threads). Raises
    /// :class:`OsmcSamplingError` when fewer than ``count`` samples are accepted within
    /// ``max_draws`` draws (default 1000·count + 10⁶). Runs on all cores, GIL released.
    ///
    /// Example:
    ///     >>> arm = osmc.PlanarChain([1/3, 1/3, 1/3])
    ///     >>> Q = arm.sample_configurations(100, "xy", region=[[0.0, float("inf")], [-0.5, 0.5]])
    ///     >>> Q.shape, bool((arm.min_singular_values(Q, "xy") >= 0.2).all())
    ///     ((100, 3), True)
    #[pyo3(signature = (count, task="xy", threshold=0.2, bounds=None, region=None, seed=0, max_draws=None))]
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
