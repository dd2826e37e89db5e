//! NumPy ⇄ Rust conversion: every argument goes through [`array_any`], which accepts lists,
//! integer and float arrays (converted to float64), refuses bool, complex, object and
//! string data, checks the shape and that every number is finite, and names the argument
//! in every message.
//!
//! Most arguments are already what the calls want — a C-ordered float64 `ndarray` — and are
//! read in place without calling into Python (`float64_in_place`); everything else goes
//! through `numpy.asarray`. Both routes end in the same checks, so a value gets the same
//! result or the same message whichever way it arrives. Results are allocated as NumPy
//! arrays of their final shape and written in place.

use crate::errors::value_error;
use nalgebra::DMatrix;
use numpy::ndarray::Array2;
use numpy::prelude::*;
use numpy::{PyArray1, PyArrayDyn, PyReadonlyArrayDyn, ToPyArray};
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

/// `obj` borrowed for reading when it is a native-endian, C-contiguous float64 `ndarray`
/// (or a subclass: `numpy.asarray` would return a base-class view of the same memory), with
/// no Python call; `None` for anything else.
fn float64_in_place<'py>(obj: &Bound<'py, PyAny>) -> Option<PyReadonlyArrayDyn<'py, f64>> {
    // The cast compares the dtype with native float64 by `PyArray_EquivTypes`: a
    // byte-swapped or float32 array is not one, and takes the general route.
    let arr = obj.cast::<PyArrayDyn<f64>>().ok()?;
    if !arr.is_c_contiguous() {
        return None;
    }
    // A borrow refused (another extension writes to the array) takes the general route
    // too, which reports it as it always did.
    arr.try_readonly().ok()
}

/// Converts `obj` with `numpy.asarray`: lists, integer arrays, float32, strided views.
fn converted(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Array> {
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
        _ => {
            let dtype = arr.getattr("dtype")?.str()?.to_string();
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
    Ok(Array { shape, data })
}

/// Refuses NaN (and ±inf unless `allow_infinite`), naming the multi-index of the first.
fn check_finite(shape: &[usize], data: &[f64], what: &str, allow_infinite: bool) -> PyResult<()> {
    let Some(i) = data
        .iter()
        .position(|x| x.is_nan() || (!allow_infinite && x.is_infinite()))
    else {
        return Ok(());
    };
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
    Err(value_error(format!(
        "{what}[{idx}] is not finite ({})",
        data[i]
    )))
}

/// Runs `f` on the checked float64 shape and data of `obj`, in place when it is already a
/// C-ordered float64 array, else on a converted copy; `allow_infinite` permits ±inf (never NaN).
fn with_array<T>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    allow_infinite: bool,
    f: impl FnOnce(&[usize], &[f64]) -> PyResult<T>,
) -> PyResult<T> {
    // `as_slice` refuses unaligned memory: that too is left to the general route.
    if let Some(ro) = float64_in_place(obj)
        && let Ok(data) = ro.as_slice()
    {
        check_finite(ro.shape(), data, what, allow_infinite)?;
        return f(ro.shape(), data);
    }
    let a = converted(obj, what)?;
    check_finite(&a.shape, &a.data, what, allow_infinite)?;
    f(&a.shape, &a.data)
}

/// Converts `obj` to float64 data; `allow_infinite` permits ±inf (never NaN).
pub fn array_any(obj: &Bound<'_, PyAny>, what: &str, allow_infinite: bool) -> PyResult<Array> {
    with_array(obj, what, allow_infinite, |shape, data| {
        Ok(Array {
            shape: shape.to_vec(),
            data: data.to_vec(),
        })
    })
}

fn expect_shape(
    shape: &[usize],
    what: &str,
    want: &[Option<usize>],
    expected: &str,
) -> PyResult<()> {
    let ok = shape.len() == want.len()
        && shape
            .iter()
            .zip(want)
            .all(|(&d, w)| w.is_none_or(|w| w == d));
    if ok {
        Ok(())
    } else {
        Err(value_error(format!(
            "{what}: expected shape {expected}, got {}",
            shape_str(shape)
        )))
    }
}

/// A vector of length `n`, shape (n,).
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    with_array(obj, what, false, |shape, data| {
        // The expected shape is only formatted for the message.
        if shape != [n] {
            expect_shape(shape, what, &[Some(n)], &format!("({n},)"))?;
        }
        Ok(data.to_vec())
    })
}

/// A vector of any length (shape (k,)).
pub fn any_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    with_array(obj, what, false, |shape, data| {
        expect_shape(shape, what, &[None], "(n,)")?;
        Ok(data.to_vec())
    })
}

/// A matrix with `cols` columns, shape (K, cols); returns K and the row-major data.
pub fn rows(obj: &Bound<'_, PyAny>, what: &str, cols: usize) -> PyResult<(usize, Vec<f64>)> {
    with_array(obj, what, false, |shape, data| {
        expect_shape(shape, what, &[None, Some(cols)], &format!("(K, {cols})"))?;
        Ok((shape[0], data.to_vec()))
    })
}

/// A box (len, 2) of [lo, hi] pairs.
pub fn boxes(
    obj: &Bound<'_, PyAny>,
    what: &str,
    len: usize,
    allow_infinite: bool,
) -> PyResult<Vec<[f64; 2]>> {
    with_array(obj, what, allow_infinite, |shape, data| {
        expect_shape(shape, what, &[Some(len), Some(2)], &format!("({len}, 2)"))?;
        Ok(data.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    })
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

/// An array of `shape` from row-major data (the batch calls: the array takes the `Vec`
/// without a copy).
pub fn out_nd<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    PyArray1::from_vec(py, data).reshape(shape.to_vec())
}

/// A (rows, cols) C-ordered array from a column-major nalgebra matrix: one copy, into the
/// buffer `to_pyarray` copies into a new array of that shape (no reshaping view).
pub fn out_matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let rows = Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]);
    Ok(rows.to_pyarray(py).to_dyn().clone())
}

/// `s` as a Python string literal (its `repr`), for a `__repr__` that shows Python syntax.
pub fn py_literal(py: Python<'_>, s: &str) -> PyResult<String> {
    Ok(pyo3::types::PyString::new(py, s).repr()?.to_string())
}
