//! The network tensors of the weight format (docs/weights.md) and the one place their
//! shapes and numbers are checked: `layers.{l}.weight` (out × in, row-major),
//! `layers.{l}.bias` (out), `normalisation.offset` / `.scale` (n). Both the file loader
//! ([`super::weights`]) and the network's constructors ([`super::Mlp::new`] …) build
//! [`RawLayer`]s and call [`check_network`]; errors are [`OsmcError::Weights`] naming the
//! tensor, with the shapes and the offending number.

use super::mlp::Normalisation;
use crate::error::{OsmcError, Result};

/// A [`OsmcError::Weights`] on `tensor`.
pub(crate) fn weights_err(tensor: impl Into<String>, reason: impl Into<String>) -> OsmcError {
    OsmcError::Weights {
        tensor: tensor.into(),
        reason: reason.into(),
    }
}

/// A shape as Python prints it: `(7,)`, `(7, 12)`.
pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The numbers of one tensor in the precision they were given (a file's F32 tensors stay
/// f32, so the f32 network evaluates the weights as trained).
#[derive(Debug, Clone)]
pub enum Values {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Values {
    pub(crate) fn len(&self) -> usize {
        match self {
            Values::F32(v) => v.len(),
            Values::F64(v) => v.len(),
        }
    }

    /// Element `i`, widened (exact for f32).
    pub(crate) fn get_f64(&self, i: usize) -> f64 {
        match self {
            Values::F32(v) => f64::from(v[i]),
            Values::F64(v) => v[i],
        }
    }

    /// Element `i` as an f32: the stored number for f32 data, the rounding of f64 data.
    pub(crate) fn get_f32(&self, i: usize) -> f32 {
        match self {
            Values::F32(v) => v[i],
            Values::F64(v) => v[i] as f32,
        }
    }
}

/// One layer as the format stores it: W row-major of shape `[out, in]`, and b.
#[derive(Debug, Clone)]
pub struct RawLayer {
    pub weight: Values,
    pub shape: [usize; 2],
    pub bias: Values,
}

/// Every element finite, else an error naming the tensor, the element (row/column of a
/// matrix, index of a vector), the shape and the number.
fn check_finite(name: &str, v: &Values, shape: &[usize]) -> Result<()> {
    match (0..v.len()).find(|&i| !v.get_f64(i).is_finite()) {
        None => Ok(()),
        Some(i) => {
            let at = if shape.len() == 2 {
                format!("row {}, column {}", i / shape[1], i % shape[1])
            } else {
                format!("index {i}")
            };
            Err(weights_err(
                name,
                format!(
                    "element at {at} of shape {} is not finite ({})",
                    shape_str(shape),
                    v.get_f64(i)
                ),
            ))
        }
    }
}

/// Checks a network: at least one layer; per layer a non-empty shape, as many numbers as
/// the shape needs, a bias of length out, in = the previous layer's out, all finite; then
/// the normalisation (length n = in₀, finite).
pub(crate) fn check_network(
    layers: &[RawLayer],
    normalisation: Option<&Normalisation>,
) -> Result<()> {
    if layers.is_empty() {
        return Err(weights_err(
            "layers.0.weight",
            "a network needs at least one layer",
        ));
    }
    for (l, layer) in layers.iter().enumerate() {
        let wname = format!("layers.{l}.weight");
        let bname = format!("layers.{l}.bias");
        let [rows, cols] = layer.shape;
        let shape = shape_str(&layer.shape);
        if rows == 0 || cols == 0 {
            return Err(weights_err(wname, format!("shape {shape} is empty")));
        }
        if rows.checked_mul(cols) != Some(layer.weight.len()) {
            return Err(weights_err(
                wname,
                format!(
                    "shape {shape} needs {} numbers, got {}",
                    rows * cols,
                    layer.weight.len()
                ),
            ));
        }
        if layer.bias.len() != rows {
            return Err(weights_err(
                bname,
                format!(
                    "shape {} does not match {wname} of shape {shape}: expected ({rows},)",
                    shape_str(&[layer.bias.len()])
                ),
            ));
        }
        if l > 0 {
            let prev = layers[l - 1].shape[0];
            if cols != prev {
                return Err(weights_err(
                    wname,
                    format!(
                        "shape {shape} does not chain: layers.{}.weight has {prev} outputs, so {prev} inputs are expected",
                        l - 1
                    ),
                ));
            }
        }
        check_finite(&wname, &layer.weight, &layer.shape)?;
        check_finite(&bname, &layer.bias, &[rows])?;
    }
    if let Some(norm) = normalisation {
        check_normalisation(layers[0].shape[1], norm)?;
    }
    Ok(())
}

/// A normalisation for a network with n inputs: offset and scale of length n, finite, no
/// scale 0.
pub(crate) fn check_normalisation(n: usize, norm: &Normalisation) -> Result<()> {
    for (what, v) in [
        ("normalisation.offset", &norm.offset),
        ("normalisation.scale", &norm.scale),
    ] {
        if v.len() != n {
            return Err(weights_err(
                what,
                format!(
                    "length {} does not match the network input size n = {n}",
                    v.len()
                ),
            ));
        }
        check_finite(what, &Values::F64(v.clone()), &[n])?;
    }
    // A zero scale erases its joint from the input: φ would not depend on it and N's
    // column would be 0, which no trained network means.
    if let Some(i) = norm.scale.iter().position(|&s| s == 0.0) {
        return Err(weights_err(
            "normalisation.scale",
            format!(
                "element at index {i} is 0: the network would ignore joint {}; a scale must be non-zero",
                i + 1
            ),
        ));
    }
    Ok(())
}
