//! Python bindings (filled by the Python-package issue).
use pyo3::prelude::*;

#[pymodule]
fn _osmc(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
