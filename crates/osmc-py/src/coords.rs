//! `osmc.Coordinates`: self-motion coordinates ξ = φ(q) — learned ones read from a weight
//! file, or analytic ones — as osmc-core's run-time [`Coordinates`].

use crate::chain::PyPlanarChain;
use crate::convert::{out_matrix, out_nd, out1, py_literal, rows, vector};
use crate::errors::{IntoPyResult, to_py, value_error, zeros};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::OsmcError;
use osmc_core::RobotVisitor;
use osmc_core::Task;
use osmc_core::batch;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::coords::{
    Coordinates, CoordinatesWorkspace, ModelMetadata, SelfMotionCoordinates,
    load_weights_from_bytes, read_weights_file,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

/// Rows per signal-checked block of the batched network calls (a network row costs ~10 µs).
const MLP_BLOCK: usize = 2048;

/// Self-motion coordinates ξ = φ(q) ∈ ℝʳ of a chain: learned orthogonal coordinates (thesis
/// eq. 5.5, a tanh MLP read from a safetensors weight file, format in docs/weights.md) or
/// analytic ones (:meth:`analytic`). Every controller accepts either.
///
/// Example:
///     >>> xi = osmc.Coordinates.load("models/m5_3dof_x_inverse_mass/model.safetensors")  # doctest: +SKIP
///     >>> xi.phi([0.1, 0.2, 0.3]).shape, xi.jacobian([0.1, 0.2, 0.3]).shape  # doctest: +SKIP
///     ((2,), (2, 3))
///     >>> osmc.Coordinates.analytic("joint_differences", osmc.PlanarChain([0.5, 0.5]), task="phi").dim  # doctest: +SKIP
///     1
#[derive(Debug)]
#[pyclass(name = "Coordinates", module = "osmc", frozen)]
pub struct PyCoordinates {
    pub(crate) coords: Coordinates,
    pub(crate) meta: Option<ModelMetadata>,
    task: Option<Task>,
    origin: Origin,
    ws: Mutex<CoordinatesWorkspace>,
}

/// What the coordinates were made from: enough to make them again (pickling) and to name
/// them (the repr, the messages).
#[derive(Debug)]
enum Origin {
    /// A weight file's bytes, the file they came from (if any) and the precision asked for.
    Weights {
        bytes: Vec<u8>,
        path: Option<String>,
        precision: String,
    },
    /// `Coordinates.analytic(name, chain, joints, task)` as called (joints 1-based).
    Analytic {
        name: String,
        chain: Py<PyAny>,
        joints: Option<Vec<i64>>,
    },
}

impl PyCoordinates {
    fn ws(&self) -> MutexGuard<'_, CoordinatesWorkspace> {
        self.ws.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn n(&self) -> usize {
        self.coords.input_dim()
    }

    /// n (for the controllers' dof check).
    pub(crate) fn input_dim(&self) -> usize {
        self.coords.input_dim()
    }

    /// The task the coordinates complete, when known (a model's, or given to `analytic`).
    pub(crate) fn task_space(&self) -> Option<Task> {
        self.task
    }

    fn r(&self) -> usize {
        self.coords.output_dim()
    }

    /// How messages name these coordinates: the model file, or the analytic name.
    pub(crate) fn label(&self) -> String {
        match &self.origin {
            Origin::Weights { path: Some(p), .. } => p.clone(),
            Origin::Weights { path: None, .. } => "a model from bytes".to_string(),
            Origin::Analytic { name, .. } => format!("analytic {name}"),
        }
    }

    fn from_weights(bytes: Vec<u8>, path: Option<String>, precision: &str) -> PyResult<Self> {
        let (mlp, meta) = load_weights_from_bytes(&bytes).map_err(|e| match (e, &path) {
            // Format errors name the tensor; add the file so the message is complete.
            (OsmcError::Weights { tensor, reason }, Some(p)) => to_py(OsmcError::Weights {
                tensor: format!("{p} {tensor}"),
                reason,
            }),
            (e, _) => to_py(e),
        })?;
        let task = Some(meta.task_space().py_err()?);
        let chosen = osmc_core::coords::Precision::parse(precision).map_err(|_| {
            value_error(format!(
                "precision: expected \"f64\", \"f32\" or \"mixed\", got {precision:?}"
            ))
        })?;
        let coords = Coordinates::from(mlp).with_precision(chosen).py_err()?;
        let ws = Mutex::new(coords.workspace());
        Ok(PyCoordinates {
            coords,
            meta: Some(meta),
            task,
            origin: Origin::Weights {
                bytes,
                path,
                precision: chosen.name().to_string(),
            },
            ws,
        })
    }
}

#[pymethods]
impl PyCoordinates {
    /// Reads and validates a weight file; raises :class:`OsmcFileError` (naming the file and
    /// the tensor or metadata key) when it is missing, truncated or inconsistent.
    /// ``precision="f32"`` evaluates the network in f32 — its weights as trained, about 2.5×
    /// faster — with q rounded in and φ, N, Ṅq̇ widened out (the robot math and the
    /// controllers built on it stay f64). ``precision="mixed"`` does the same with φ in f64
    /// from the same weights (φ as the f64 evaluation gives it; the derivatives f32).
    #[staticmethod]
    #[pyo3(signature = (path, precision="f64"))]
    fn load(path: PathBuf, precision: &str) -> PyResult<Self> {
        let bytes = read_weights_file(&path).py_err()?;
        Self::from_weights(bytes, Some(path.display().to_string()), precision)
    }

    /// The same from the bytes of a weight file held in memory (``path``, if given, names
    /// the file they came from in the repr and in messages).
    #[staticmethod]
    #[pyo3(signature = (data, precision="f64", path=None))]
    fn from_bytes(data: &[u8], precision: &str, path: Option<String>) -> PyResult<Self> {
        Self::from_weights(data.to_vec(), path, precision)
    }

    /// Analytic coordinates by name for ``chain``: ``"joint_subset"`` (ξ = (q_j for j in
    /// ``joints``), joint numbers 1..n as q₁…qₙ — ``joints=[3]`` is ξ = q₃, as a scenario's
    /// ``joints = [3]`` — the naive augmentation of thesis §7.4), ``"joint_differences"``
    /// (ξ_k = q_k − q_{k+1}, exactly orthogonal to the task "phi" under the identity metric)
    /// or ``"two_link_inverse_mass_phi"`` (2 links, task "phi", orthogonal under M⁻¹).
    /// ``task`` (the task they complete, m = n − r) lets controllers default to it.
    /// ``chain`` is a ``PlanarChain`` or a ``SpatialChain`` (joint subsets and differences),
    /// and for a 7-DoF ``SpatialChain`` also ``"swivel"``: the elbow's swivel (arm) angle about
    /// the shoulder–wrist axis with its exact Jacobian (r = 1; ``joints`` = the shoulder,
    /// elbow and wrist joint numbers whose origins define it, default ``[2, 4, 6]``). A joint
    /// number outside 1..n, or one listed twice, is refused naming ``joints[k]``.
    ///
    /// Example:
    ///     >>> arm = osmc.PlanarChain([0.4, 0.3, 0.2])
    ///     >>> osmc.Coordinates.analytic("joint_subset", arm, joints=[3]).phi([0.1, 0.2, 0.3]).tolist()
    ///     [0.3]
    #[staticmethod]
    #[pyo3(signature = (name, chain, joints=None, task=None))]
    fn analytic(
        name: &str,
        chain: &Bound<'_, PyAny>,
        joints: Option<Vec<i64>>,
        task: Option<&str>,
    ) -> PyResult<Self> {
        let robot = crate::robot::robot_of(chain)?;
        // Joint numbers 1..=n, checked by the core as a scenario's `coordinates.joints` is.
        let indices = joints
            .as_deref()
            .map(|js| osmc_core::joint_numbers::joint_indices("joints", js, robot.dof()))
            .transpose()
            .py_err()?;
        struct Analytic<'a>(&'a str, Option<&'a [usize]>);
        impl RobotVisitor for Analytic<'_> {
            type Output = osmc_core::Result<Coordinates>;
            fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
                Coordinates::analytic(self.0, robot, self.1)
            }
        }
        let coords = robot.visit(Analytic(name, indices.as_deref())).py_err()?;
        let task = match task {
            Some(t) => {
                let t = Task::parse(t).py_err()?;
                if t.dim() + coords.output_dim() != coords.input_dim() {
                    return Err(value_error(format!(
                        "task: {name} has r = {} coordinates on {} joints, so it completes a task of {} coordinates, not {:?}",
                        coords.output_dim(),
                        coords.input_dim(),
                        coords.input_dim() - coords.output_dim(),
                        t.to_string()
                    )));
                }
                Some(t)
            }
            None => None,
        };
        let ws = Mutex::new(coords.workspace());
        Ok(PyCoordinates {
            coords,
            meta: None,
            task,
            origin: Origin::Analytic {
                name: name.to_string(),
                chain: chain.clone().unbind(),
                joints,
            },
            ws,
        })
    }

    /// Pickling: a learned model is made again from its weight file's bytes (kept in the
    /// pickle, so it does not depend on the file), analytic ones from their arguments.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        let cls = slf.get_type();
        match &this.origin {
            Origin::Weights {
                bytes,
                path,
                precision,
            } => Ok((
                cls.getattr("from_bytes")?,
                (PyBytes::new(py, bytes), precision, path).into_pyobject(py)?,
            )),
            Origin::Analytic {
                name,
                chain,
                joints,
            } => Ok((
                cls.getattr("analytic")?,
                (
                    name,
                    chain.bind(py),
                    joints.clone(),
                    this.task.map(|t| t.to_string()),
                )
                    .into_pyobject(py)?,
            )),
        }
    }

    /// ``"mlp"`` for a trained network, else the analytic name.
    #[getter]
    fn kind(&self) -> &'static str {
        self.coords.kind()
    }

    /// ``"f32"`` for a network evaluated in single precision, ``"mixed"`` with φ in f64,
    /// else ``"f64"``.
    #[getter]
    fn precision(&self) -> &'static str {
        self.coords.precision().name()
    }

    /// n, the number of joints (input size).
    #[getter]
    fn dof(&self) -> usize {
        self.n()
    }

    /// r = n − m, the number of coordinates (output size).
    #[getter]
    fn dim(&self) -> usize {
        self.r()
    }

    /// The task string the coordinates complete (``"x"``, ``"xy"``, …); ``None`` for
    /// analytic coordinates made without ``task``.
    #[getter]
    fn task(&self) -> Option<String> {
        self.task.map(|t| t.to_string())
    }

    /// The orthogonality metric of a trained model, ``"identity"`` or ``"inverse_mass"``;
    /// ``None`` for analytic coordinates.
    #[getter]
    fn metric(&self) -> Option<&'static str> {
        self.meta.as_ref().map(|m| m.metric.name())
    }

    /// The file's metadata document (format version, robot, task, metric, normalisation,
    /// training record) as a dict; ``None`` for analytic coordinates.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.meta {
            Some(m) => {
                let json = m.to_json().py_err()?;
                Ok(Some(py.import("json")?.call_method1("loads", (json,))?))
            }
            None => Ok(None),
        }
    }

    /// The robot the coordinates were trained for: a :class:`PlanarChain` from a planar
    /// model's record, or a :class:`SpatialChain` read from the URDF a spatial model records
    /// (relative to the model's directory: docs/logs.md, "Paths"), with its tip and gravity.
    /// Analytic coordinates, and a spatial model made from bytes without a path, record no
    /// chain: :class:`OsmcValueError`; a recorded URDF that cannot be read:
    /// :class:`OsmcFileError` naming it.
    fn chain(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let Some(m) = &self.meta else {
            return Err(value_error(format!(
                "chain: {} coordinates record no robot",
                self.coords.kind()
            )));
        };
        let Some(s) = m.robot.spatial() else {
            return Ok(Py::new(py, PyPlanarChain::wrap(m.chain().py_err()?))?.into_any());
        };
        let Origin::Weights { path: Some(p), .. } = &self.origin else {
            return Err(value_error(format!(
                "chain: the model records its URDF {:?} relative to its file, and these \
                 coordinates were made from bytes without a path",
                s.urdf
            )));
        };
        let urdf = s.urdf_path(std::path::Path::new(p));
        let chain = crate::spatial::PySpatialChain::from_urdf(urdf, Some(&s.tip), s.gravity)?;
        Ok(Py::new(py, chain)?.into_any())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let source = match &self.origin {
            Origin::Weights {
                path, precision, ..
            } => {
                let precision = if precision != "f64" {
                    format!(", precision={}", py_literal(py, precision)?)
                } else {
                    String::new()
                };
                match path {
                    Some(p) => format!("path={}{precision}", py_literal(py, p)?),
                    None => format!("path=None{precision}"),
                }
            }
            Origin::Analytic { name, joints, .. } => match joints {
                Some(j) => format!("analytic={}, joints={j:?}", py_literal(py, name)?),
                None => format!("analytic={}", py_literal(py, name)?),
            },
        };
        let layers = match self.coords.mlp() {
            Some(m) => format!(", layers={:?}", m.sizes()),
            None => String::new(),
        };
        let task = match self.task {
            Some(t) => py_literal(py, &t.to_string())?,
            None => "None".to_string(),
        };
        let metric = match &self.meta {
            Some(m) => py_literal(py, m.metric.name())?,
            None => "None".to_string(),
        };
        Ok(format!(
            "Coordinates({source}, dof={}, dim={}, task={task}, metric={metric}{layers})",
            self.n(),
            self.r(),
        ))
    }

    /// ξ = φ(q), shape (r,).
    fn phi<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vector(q, "q", self.n())?;
        let mut phi = vec![0.0; self.r()];
        self.coords.value(&mut *self.ws(), &q, &mut phi).py_err()?;
        Ok(out1(py, &phi))
    }

    /// N(q) = ∂φ/∂q, shape (r, n).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = vector(q, "q", self.n())?;
        let mut phi = vec![0.0; self.r()];
        let mut jac = nalgebra::DMatrix::zeros(self.r(), self.n());
        self.coords
            .value_and_jacobian(&mut *self.ws(), &q, &mut phi, &mut jac)
            .py_err()?;
        out_matrix(py, &jac)
    }

    /// Ṅ(q, q̇) q̇ = Σ_kl ∂²φ/∂q_k∂q_l q̇_k q̇_l, shape (r,).
    fn jacobian_dot_times<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vector(q, "q", self.n())?;
        let qd = vector(qd, "qd", self.n())?;
        let mut out = vec![0.0; self.r()];
        self.coords
            .jacobian_dot_times(&mut *self.ws(), &q, &qd, &mut out)
            .py_err()?;
        // Finite arguments may still overflow (q̇ = 1e300 squared): name the argument
        // rather than hand back inf or NaN.
        if let Some(v) = out.iter().find(|v| !v.is_finite()) {
            return Err(crate::errors::value_error(format!(
                "qd: too large: Ṅ(q, qd) qd overflows to {v} (the result must be finite)"
            )));
        }
        Ok(out1(py, &out))
    }

    /// φ for K configurations Q (K, n), shape (K, r); parallel, GIL released.
    #[allow(non_snake_case)]
    fn phis<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (k, qs) = rows(Q, "Q", self.n())?;
        let mut out = zeros(k.saturating_mul(self.r()), "phis")?;
        crate::blocks::blocked_by(py, MLP_BLOCK, self.n(), self.r(), &qs, &mut out, |q, o| {
            batch::coordinate_values(&self.coords, q, o)
        })?;
        out_nd(py, out, &[k, self.r()])
    }

    /// N for K configurations Q (K, n), shape (K, r, n); parallel, GIL released.
    #[allow(non_snake_case)]
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        Q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (k, qs) = rows(Q, "Q", self.n())?;
        let mut out = zeros(k.saturating_mul(self.r() * self.n()), "jacobians")?;
        let per = self.r() * self.n();
        crate::blocks::blocked_by(py, MLP_BLOCK, self.n(), per, &qs, &mut out, |q, o| {
            batch::coordinate_jacobians(&self.coords, q, o)
        })?;
        out_nd(py, out, &[k, self.r(), self.n()])
    }
}
