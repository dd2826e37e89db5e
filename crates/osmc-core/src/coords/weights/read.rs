//! Reading a weight file: the safetensors container, its tensor names, dtypes and shapes,
//! checked against the metadata, into an [`Mlp`].

use super::METADATA_KEY;
use super::metadata::ModelMetadata;
use crate::coords::mlp::Mlp;
use crate::coords::tensors::{RawLayer, Values, shape_str, weights_err};
use crate::error::{OsmcError, Result};
use safetensors::{Dtype, SafeTensorError, SafeTensors, tensor::TensorView};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The weight file inside a model directory (the trainer's `--out DIR`: `DIR/model.safetensors`
/// beside its config, log and evaluation).
pub const MODEL_FILE_IN_DIRECTORY: &str = "model.safetensors";

/// The weight file a model path names: the path itself, or a directory's
/// [`MODEL_FILE_IN_DIRECTORY`]. Every reader of models (scenarios, `--model`, `osmc inspect`,
/// Python's `Coordinates.load`) accepts both, as the trainer's `evaluate` does.
pub fn model_file(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join(MODEL_FILE_IN_DIRECTORY)
    } else {
        path.to_path_buf()
    }
}

/// Reads `path` (a weight file, or a model directory: [`model_file`]) with
/// [`load_weights_from_bytes`]; a file that cannot be read is [`OsmcError::Io`].
pub fn load_weights(path: impl AsRef<Path>) -> Result<(Mlp, ModelMetadata)> {
    load_weights_from_bytes(&read_weights_file(path)?)
}

/// The bytes of the weight file `path` names ([`model_file`]: a file, or a model directory's
/// [`MODEL_FILE_IN_DIRECTORY`]; a regular file of at most [`MAX_WEIGHTS_BYTES`]), unparsed; a
/// file that cannot be read is [`OsmcError::Io`].
pub fn read_weights_file(path: impl AsRef<Path>) -> Result<Vec<u8>> {
    let path = &model_file(path.as_ref());
    // A FIFO, a device or a file over the limit is refused before it is opened.
    crate::files::read_regular(
        path,
        MAX_WEIGHTS_BYTES as u64,
        "osmc_core::coords::MAX_WEIGHTS_BYTES; a coordinate network is a few MB",
    )
    .map_err(|e| OsmcError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Largest weight file read (bytes): 1 GiB, far above any coordinate network.
pub const MAX_WEIGHTS_BYTES: usize = 1 << 30;

/// Parses a weight file held in memory and validates it against its own metadata: the
/// layers chain, in₀ = n (the robot's joints), out_{L−1} = r = n − m, every number is
/// finite, and the metadata is complete and of a known version.
pub fn load_weights_from_bytes(bytes: &[u8]) -> Result<(Mlp, ModelMetadata)> {
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| file_error(bytes, e))?;
    let tensors = SafeTensors::deserialize(bytes).map_err(|e| file_error(bytes, e))?;
    let json = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
        .ok_or_else(|| {
            weights_err(
                "metadata",
                format!("the safetensors metadata has no \"{METADATA_KEY}\" entry"),
            )
        })?;
    let meta = ModelMetadata::from_json(json)?;
    let n = meta.dof();
    let m = meta.task_space()?.dim();
    let r = n - m;

    // Collect layer indices; everything else is refused.
    let mut indices = BTreeSet::new();
    for name in tensors.names() {
        let index = name
            .strip_prefix("layers.")
            .and_then(|rest| {
                rest.strip_suffix(".weight")
                    .or_else(|| rest.strip_suffix(".bias"))
            })
            .and_then(|i| i.parse::<usize>().ok());
        match index {
            Some(i) => {
                indices.insert(i);
            }
            None => {
                return Err(weights_err(
                    name,
                    "unexpected tensor; an osmc file holds only layers.{i}.weight and layers.{i}.bias",
                ));
            }
        }
    }
    let count = indices.len();
    if count == 0 {
        return Err(weights_err(
            "layers.0.weight",
            "missing: the file holds no layers",
        ));
    }
    if let Some(i) = (0..count).find(|i| !indices.contains(i)) {
        return Err(weights_err(
            format!("layers.{i}.weight"),
            format!(
                "missing layer: the file has layers {:?}, which must be numbered contiguously from 0",
                indices.iter().collect::<Vec<_>>()
            ),
        ));
    }

    let mut layers = Vec::with_capacity(count);
    for l in 0..count {
        let wname = format!("layers.{l}.weight");
        let bname = format!("layers.{l}.bias");
        let w = get_tensor(&tensors, &wname)?;
        let b = get_tensor(&tensors, &bname)?;
        let (ws, bs) = (w.shape().to_vec(), b.shape().to_vec());
        let [rows, cols] = ws[..] else {
            return Err(weights_err(
                &wname,
                format!("shape {} must have 2 dimensions (out, in)", shape_str(&ws)),
            ));
        };
        if bs.len() != 1 {
            return Err(weights_err(
                &bname,
                format!("shape {} must have 1 dimension (out,)", shape_str(&bs)),
            ));
        }
        if l == 0 && cols != n {
            return Err(weights_err(
                &wname,
                format!(
                    "shape {}: input size {cols} does not match the robot's n = {n} joints",
                    shape_str(&ws)
                ),
            ));
        }
        if l == count - 1 && rows != r {
            return Err(weights_err(
                &wname,
                format!(
                    "shape {}: output size {rows} does not match r = n - m = {n} - {m} = {r} (task {:?})",
                    shape_str(&ws),
                    meta.task
                ),
            ));
        }
        layers.push(RawLayer {
            weight: read_values(&wname, &w)?,
            shape: [rows, cols],
            bias: read_values(&bname, &b)?,
        });
    }
    let mlp = Mlp::from_raw(layers, meta.normalisation.clone())?;
    Ok((mlp, meta))
}

fn get_tensor<'a>(tensors: &SafeTensors<'a>, name: &str) -> Result<TensorView<'a>> {
    tensors
        .tensor(name)
        .map_err(|_| weights_err(name, "missing tensor"))
}

/// The numbers of an F32 or F64 tensor, in their own precision (finiteness is checked with
/// the network, `tensors::check_network`).
fn read_values(name: &str, t: &TensorView<'_>) -> Result<Values> {
    let data = t.data();
    Ok(match t.dtype() {
        Dtype::F64 => Values::F64(
            data.chunks_exact(8)
                .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                .collect(),
        ),
        Dtype::F32 => Values::F32(
            data.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
        other => {
            return Err(weights_err(
                name,
                format!(
                    "dtype {other:?} of shape {} is not supported; use F32 or F64",
                    shape_str(t.shape())
                ),
            ));
        }
    })
}

/// Classifies a safetensors parse failure: a file whose header announces more bytes than
/// it has is truncated; anything else is not a safetensors file.
fn file_error(bytes: &[u8], e: SafeTensorError) -> OsmcError {
    let declared = bytes
        .get(..8)
        .map(|h| u64::from_le_bytes([h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7]]));
    let looks_like_header = bytes.get(8) == Some(&b'{');
    let reason = match (&e, declared) {
        (SafeTensorError::MetadataIncompleteBuffer, _) => {
            format!(
                "truncated or padded file ({} bytes): the header's tensor offsets do not end at the end of the file",
                bytes.len()
            )
        }
        (SafeTensorError::InvalidHeaderLength, Some(n)) if looks_like_header => format!(
            "truncated file: the header declares {n} bytes of JSON but only {} bytes follow the 8-byte length",
            bytes.len() - 8
        ),
        (SafeTensorError::HeaderTooSmall, _) => {
            format!(
                "not a safetensors file: {} bytes, shorter than the 8-byte header length",
                bytes.len()
            )
        }
        _ => format!("not a safetensors file: {e}"),
    };
    weights_err("file", reason)
}
