//! NumPy ⇄ Rust conversion: every argument goes through [`array`], which accepts lists,
//! integer and float arrays (converted to float64), refuses bool, complex, object and
//! string data, checks the shape and that every number is finite, and names the argument
//! in every message.

use crate::errors::value_error;
use nalgebra::DMatrix;
use numpy::prelude::*;
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;

/// A C-ordered float64 copy of an argument.
#[derive(Debug)]
pub struct Array {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Converts `obj` to float64 data; `allow_infinite` permits ±inf (never NaN).
pub fn array_any(obj: &Bound<'_, PyAny>, what: &str, allow_infinite: bool) -> PyResult<Array> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        value_error(format!(
            "{what}: cannot be read as an array of numbers ({e})"
        ))
    })?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    match kind.as_str() {
        "f" | "i" | "u" => {}
        "c" => {
            return Err(value_error(format!(
                "{what}: expected real numbers, got a complex array"
            )));
        }
        other => {
            let dtype = arr.getattr("dtype")?.str()?.to_string();
            let _ = other;
            return Err(value_error(format!(
                "{what}: expected real numbers (float or int), got dtype {dtype}"
            )));
        }
    }
    // `ascontiguousarray` would turn a 0-d array into shape (1,); `asarray(order="C")` keeps it.
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    kwargs.set_item("order", "C")?;
    let arr = np.call_method("asarray", (arr,), Some(&kwargs))?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| value_error(format!("{what}: {e}")))?;
    let ro = arr.readonly();
    let shape = ro.shape().to_vec();
    let data = ro
        .as_slice()
        .map_err(|e| value_error(format!("{what}: {e}")))?
        .to_vec();
    if let Some(i) = data
        .iter()
        .position(|x| x.is_nan() || (!allow_infinite && x.is_infinite()))
    {
        // Report the multi-index of the first bad entry.
        let mut idx = vec![0; shape.len()];
        let mut rest = i;
        for d in (0..shape.len()).rev() {
            idx[d] = rest % shape[d];
            rest /= shape[d];
        }
        let idx = idx
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        return Err(value_error(format!(
            "{what}[{idx}] is not finite ({})",
            data[i]
        )));
    }
    Ok(Array { shape, data })
}

fn expect_shape(a: &Array, what: &str, want: &[Option<usize>], expected: &str) -> PyResult<()> {
    let ok = a.shape.len() == want.len()
        && a.shape
            .iter()
            .zip(want)
            .all(|(&d, w)| w.is_none_or(|w| w == d));
    if ok {
        Ok(())
    } else {
        Err(value_error(format!(
            "{what}: expected shape {expected}, got {}",
            shape_str(&a.shape)
        )))
    }
}

/// A vector of length `n`, shape (n,).
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    let a = array_any(obj, what, false)?;
    expect_shape(&a, what, &[Some(n)], &format!("({n},)"))?;
    Ok(a.data)
}

/// A vector of any length (shape (k,)).
pub fn any_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let a = array_any(obj, what, false)?;
    expect_shape(&a, what, &[None], "(n,)")?;
    Ok(a.data)
}

/// A matrix with `cols` columns, shape (K, cols); returns K and the row-major data.
pub fn rows(obj: &Bound<'_, PyAny>, what: &str, cols: usize) -> PyResult<(usize, Vec<f64>)> {
    let a = array_any(obj, what, false)?;
    expect_shape(&a, what, &[None, Some(cols)], &format!("(K, {cols})"))?;
    Ok((a.shape[0], a.data))
}

/// A box (len, 2) of [lo, hi] pairs.
pub fn boxes(
    obj: &Bound<'_, PyAny>,
    what: &str,
    len: usize,
    allow_infinite: bool,
) -> PyResult<Vec<[f64; 2]>> {
    let a = array_any(obj, what, allow_infinite)?;
    expect_shape(&a, what, &[Some(len), Some(2)], &format!("({len}, 2)"))?;
    Ok(a.data.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

/// A finite float scalar.
pub fn finite(v: f64, what: &str) -> PyResult<f64> {
    if !v.is_finite() {
        return Err(value_error(format!("{what} is not finite ({v})")));
    }
    Ok(v)
}

/// A non-negative integer.
pub fn non_negative(v: i64, what: &str) -> PyResult<usize> {
    usize::try_from(v)
        .map_err(|_| value_error(format!("{what}: expected a non-negative integer, got {v}")))
}

/// A 1-D float64 array from a slice.
pub fn out1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// An array of `shape` from row-major data.
pub fn out_nd<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    PyArray1::from_vec(py, data).reshape(shape.to_vec())
}

/// A (rows, cols) array from a column-major nalgebra matrix.
pub fn out_matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (r, c) = m.shape();
    let mut data = Vec::with_capacity(r * c);
    for i in 0..r {
        for j in 0..c {
            data.push(m[(i, j)]);
        }
    }
    out_nd(py, data, &[r, c])
}

/// `s` as a Python string literal (its `repr`), for a `__repr__` that shows Python syntax.
pub fn py_literal(py: Python<'_>, s: &str) -> PyResult<String> {
    Ok(pyo3::types::PyString::new(py, s).repr()?.to_string())
}
