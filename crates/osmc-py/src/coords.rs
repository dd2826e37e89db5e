//! `osmc.Coordinates`: learned self-motion coordinates ξ = φ(q) read from a weight file.

use crate::chain::PyPlanarChain;
use crate::convert::{out_matrix, out_nd, out1, rows, vector};
use crate::errors::{IntoPyResult, to_py, zeros};
use numpy::{PyArray1, PyArrayDyn};
use osmc_core::OsmcError;
use osmc_core::batch;
use osmc_core::coords::{Mlp, MlpWorkspace, ModelMetadata, SelfMotionCoordinates, load_weights};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

/// Rows per signal-checked block of the batched network calls (a network row costs ~10 µs).
const MLP_BLOCK: usize = 2048;

/// Learned orthogonal self-motion coordinates ξ = φ(q) ∈ ℝʳ of a chain (thesis eq. 5.5), a
/// tanh MLP read from a safetensors weight file (format in docs/weights.md).
///
/// Example:
///     >>> xi = osmc.Coordinates.load("models/thesis3_x.safetensors")  # doctest: +SKIP
///     >>> xi.phi([0.1, 0.2, 0.3]).shape, xi.jacobian([0.1, 0.2, 0.3]).shape  # doctest: +SKIP
///     ((2,), (2, 3))
#[derive(Debug)]
#[pyclass(name = "Coordinates", module = "osmc", frozen)]
pub struct PyCoordinates {
    pub(crate) mlp: Mlp,
    pub(crate) meta: ModelMetadata,
    path: PathBuf,
    ws: Mutex<MlpWorkspace>,
}

impl PyCoordinates {
    fn ws(&self) -> MutexGuard<'_, MlpWorkspace> {
        self.ws.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn n(&self) -> usize {
        self.mlp.input_dim()
    }

    /// n of the network (for the controllers' dof check).
    pub(crate) fn mlp_dof(&self) -> usize {
        self.mlp.input_dim()
    }

    fn r(&self) -> usize {
        self.mlp.output_dim()
    }
}

#[pymethods]
impl PyCoordinates {
    /// Reads and validates a weight file; raises :class:`OsmcFileError` (naming the file and
    /// the tensor or metadata key) when it is missing, truncated or inconsistent.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let (mlp, meta) = load_weights(&path).map_err(|e| match e {
            // Format errors name the tensor; add the file so the message is complete.
            OsmcError::Weights { tensor, reason } => to_py(OsmcError::Weights {
                tensor: format!("{} {tensor}", path.display()),
                reason,
            }),
            e => to_py(e),
        })?;
        let ws = Mutex::new(mlp.workspace());
        Ok(PyCoordinates {
            mlp,
            meta,
            path,
            ws,
        })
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

    /// The task string the coordinates complete (``"x"``, ``"xy"``, …).
    #[getter]
    fn task(&self) -> String {
        self.meta.task.clone()
    }

    /// The orthogonality metric, ``"identity"`` or ``"inverse_mass"``.
    #[getter]
    fn metric(&self) -> &'static str {
        self.meta.metric.name()
    }

    /// The file's metadata document (format version, robot, task, metric, normalisation,
    /// training record) as a dict.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = self.meta.to_json().py_err()?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// The robot the coordinates were trained for, as a :class:`PlanarChain`.
    fn chain(&self) -> PyResult<PyPlanarChain> {
        Ok(PyPlanarChain::wrap(self.meta.chain().py_err()?))
    }

    fn __repr__(&self) -> String {
        format!(
            "Coordinates(path={:?}, dof={}, dim={}, task={:?}, metric={:?}, layers={:?})",
            self.path.display().to_string(),
            self.n(),
            self.r(),
            self.meta.task,
            self.meta.metric.name(),
            self.mlp.sizes()
        )
    }

    /// ξ = φ(q), shape (r,).
    fn phi<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vector(q, "q", self.n())?;
        let mut phi = vec![0.0; self.r()];
        self.mlp.value(&mut self.ws(), &q, &mut phi).py_err()?;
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
        self.mlp
            .value_and_jacobian(&mut self.ws(), &q, &mut phi, &mut jac)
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
        self.mlp
            .jacobian_dot_times(&mut self.ws(), &q, &qd, &mut out)
            .py_err()?;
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
        crate::chain::blocked_by(py, MLP_BLOCK, self.n(), self.r(), &qs, &mut out, |q, o| {
            batch::coordinate_values(&self.mlp, q, o)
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
        crate::chain::blocked_by(py, MLP_BLOCK, self.n(), per, &qs, &mut out, |q, o| {
            batch::coordinate_jacobians(&self.mlp, q, o)
        })?;
        out_nd(py, out, &[k, self.r(), self.n()])
    }
}
