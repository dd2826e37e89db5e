//! The Python exception hierarchy and the mapping of [`OsmcError`] onto it.
//!
//! ```text
//! OsmcError(Exception)
//! ├── OsmcValueError(OsmcError, ValueError)    bad argument value, shape, dtype, task string
//! ├── OsmcFileError(OsmcError, OSError)        unreadable or malformed file (I/O, URDF, weights)
//! ├── OsmcSamplingError(OsmcError, RuntimeError)  the sampler's draw budget ran out
//! └── OsmcNumericalError(OsmcError, ArithmeticError)  singular / not positive definite
//! ```
//!
//! An allocation that does not fit raises the built-in `MemoryError`; Ctrl-C during a
//! long call raises `KeyboardInterrupt` (the calls poll for signals at least every 0.1 s).
//!
//! The classes need multiple inheritance, which `create_exception!` cannot express, so they
//! are created once by a few lines of Python at import time and kept in a [`PyOnceLock`].

use osmc_core::OsmcError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

/// The exception classes, created at module import.
pub struct Exceptions {
    pub base: Py<PyType>,
    pub value: Py<PyType>,
    pub file: Py<PyType>,
    pub sampling: Py<PyType>,
    pub numerical: Py<PyType>,
}

static EXCEPTIONS: PyOnceLock<Exceptions> = PyOnceLock::new();

const DEFINITIONS: &std::ffi::CStr = cr#"
class OsmcError(Exception):
    """Base class of every error raised by osmc."""
    __module__ = "osmc"

class OsmcValueError(OsmcError, ValueError):
    """An argument has the wrong value, shape or dtype (the message names it)."""
    __module__ = "osmc"

class OsmcFileError(OsmcError, OSError):
    """A file could not be read, or its content (URDF, weights) is malformed."""
    __module__ = "osmc"

class OsmcSamplingError(OsmcError, RuntimeError):
    """The sampler accepted fewer samples than requested within its draw budget."""
    __module__ = "osmc"

class OsmcNumericalError(OsmcError, ArithmeticError):
    """A matrix is singular or not positive definite where it must be invertible."""
    __module__ = "osmc"
"#;

fn create(py: Python<'_>) -> PyResult<Exceptions> {
    let ns = PyDict::new(py);
    py.run(DEFINITIONS, Some(&ns), None)?;
    let get = |name: &str| -> PyResult<Py<PyType>> {
        let obj = ns.get_item(name)?.ok_or_else(|| {
            pyo3::exceptions::PyRuntimeError::new_err(format!("{name} not defined"))
        })?;
        Ok(obj.cast_into::<PyType>()?.unbind())
    };
    Ok(Exceptions {
        base: get("OsmcError")?,
        value: get("OsmcValueError")?,
        file: get("OsmcFileError")?,
        sampling: get("OsmcSamplingError")?,
        numerical: get("OsmcNumericalError")?,
    })
}

/// The exception classes (created on first use).
pub fn exceptions(py: Python<'_>) -> PyResult<&Exceptions> {
    EXCEPTIONS.get_or_try_init(py, || create(py))
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let e = exceptions(py)?;
    m.add("OsmcError", e.base.bind(py))?;
    m.add("OsmcValueError", e.value.bind(py))?;
    m.add("OsmcFileError", e.file.bind(py))?;
    m.add("OsmcSamplingError", e.sampling.bind(py))?;
    m.add("OsmcNumericalError", e.numerical.bind(py))?;
    Ok(())
}

fn raise(pick: fn(&Exceptions) -> &Py<PyType>, msg: String) -> PyErr {
    Python::attach(|py| match exceptions(py) {
        Ok(e) => PyErr::from_type(pick(e).bind(py).clone(), msg),
        Err(err) => err,
    })
}

/// An `OsmcValueError` with `msg`.
pub fn value_error(msg: impl Into<String>) -> PyErr {
    raise(|e| &e.value, msg.into())
}

/// An `OsmcFileError` (also `OSError`) with `msg`.
pub fn file_error(msg: impl Into<String>) -> PyErr {
    raise(|e| &e.file, msg.into())
}

/// Maps a core error onto the exception hierarchy; the message is the error's own
/// (which names the culprit and carries the numbers).
pub fn to_py(err: OsmcError) -> PyErr {
    let msg = err.to_string();
    match err {
        OsmcError::Io { .. } | OsmcError::Urdf { .. } | OsmcError::Weights { .. } => {
            raise(|e| &e.file, msg)
        }
        OsmcError::SamplingExhausted { .. } => raise(|e| &e.sampling, msg),
        OsmcError::OutOfMemory { .. } => pyo3::exceptions::PyMemoryError::new_err(msg),
        OsmcError::Interrupted { .. } => pyo3::exceptions::PyKeyboardInterrupt::new_err(msg),
        OsmcError::NotPositiveDefinite { .. } | OsmcError::Singular { .. } => {
            raise(|e| &e.numerical, msg)
        }
        OsmcError::DimensionMismatch { .. }
        | OsmcError::NonFinite { .. }
        | OsmcError::InvalidParameter { .. }
        | OsmcError::DofOutOfRange { .. }
        | OsmcError::InvalidTask { .. }
        | OsmcError::UnknownName { .. }
        | OsmcError::Missing { .. } => raise(|e| &e.value, msg),
        // `OsmcError` is non-exhaustive: a future variant lands on the base class.
        _ => raise(|e| &e.base, msg),
    }
}

/// `.py_err()` on core results.
pub trait IntoPyResult<T> {
    /// Converts the error with [`to_py`].
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for osmc_core::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// A stop check for long calls running with the GIL released: takes the GIL, runs the
/// interpreter's signal handlers (`PyErr_CheckSignals`) and keeps the exception they raise
/// (KeyboardInterrupt) so that the call can return it.
#[derive(Debug, Default)]
pub struct SignalCheck {
    pending: std::sync::Mutex<Option<PyErr>>,
}

impl SignalCheck {
    /// True once a signal handler raised; the exception is kept for [`SignalCheck::error`].
    pub fn stop(&self) -> bool {
        if let Ok(p) = self.pending.lock()
            && p.is_some()
        {
            return true;
        }
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                if let Ok(mut p) = self.pending.lock() {
                    *p = Some(e);
                }
                true
            }
        }
    }

    /// The exception a signal handler raised, or KeyboardInterrupt.
    pub fn error(&self) -> PyErr {
        self.pending
            .lock()
            .ok()
            .and_then(|mut p| p.take())
            .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"))
    }
}

/// A zeroed buffer of `len` numbers, or `MemoryError` naming `what` when it cannot be had
/// (instead of aborting the interpreter).
///
/// The size is first reserved fallibly; the buffer itself then comes from `vec![0.0; len]`,
/// i.e. `calloc`, whose zero pages are mapped lazily — filling 800 MB with zeros while
/// holding the GIL would stall every other Python thread for a second.
pub fn zeros(len: usize, what: &str) -> PyResult<Vec<f64>> {
    let mut probe: Vec<f64> = Vec::new();
    probe.try_reserve_exact(len).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "{what}: cannot allocate {len} numbers ({} bytes)",
            len.saturating_mul(8)
        ))
    })?;
    drop(probe);
    Ok(vec![0.0; len])
}
