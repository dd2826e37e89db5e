//! Writing a weight file: the network's layers as F64 tensors and the metadata as JSON,
//! checked by reading the result back.

use super::METADATA_KEY;
use super::metadata::ModelMetadata;
use super::read::load_weights_from_bytes;
use crate::coords::mlp::Mlp;
use crate::coords::tensors::weights_err;
use crate::error::{OsmcError, Result};
use safetensors::{Dtype, tensor::TensorView};
use std::collections::HashMap;
use std::path::Path;

/// Serialises a network and its metadata (tensors as F64). The JSON's `normalisation` is
/// taken from the network. The result is validated by loading it back, so this never
/// produces a file [`load_weights`](super::load_weights) refuses.
pub fn weights_to_bytes(mlp: &Mlp, meta: &ModelMetadata) -> Result<Vec<u8>> {
    let mut meta = meta.clone();
    meta.normalisation = mlp.normalisation();
    let json = meta.to_json()?;
    let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::with_capacity(2 * mlp.num_layers());
    for l in 0..mlp.num_layers() {
        let (Some(w), Some(b)) = (mlp.weight(l), mlp.bias(l)) else {
            continue;
        };
        let mut wb = Vec::with_capacity(w.nrows() * w.ncols() * 8);
        for i in 0..w.nrows() {
            for j in 0..w.ncols() {
                wb.extend_from_slice(&w[(i, j)].to_le_bytes());
            }
        }
        owned.push((format!("layers.{l}.weight"), vec![w.nrows(), w.ncols()], wb));
        owned.push((
            format!("layers.{l}.bias"),
            vec![b.len()],
            b.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ));
    }
    let views = owned
        .iter()
        .map(|(name, shape, data)| {
            TensorView::new(Dtype::F64, shape.clone(), data)
                .map(|v| (name.clone(), v))
                .map_err(|e| weights_err(name, e.to_string()))
        })
        .collect::<Result<Vec<_>>>()?;
    let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
    let bytes = safetensors::serialize(views, Some(info))
        .map_err(|e| weights_err("file", e.to_string()))?;
    load_weights_from_bytes(&bytes)?;
    Ok(bytes)
}

/// Writes [`weights_to_bytes`] to `path` whole or not at all ([`crate::files::write_atomic`]:
/// a new file gets 0666 less the umask, a replaced one keeps its mode; [`OsmcError::Io`] when
/// that fails).
pub fn save_weights(path: impl AsRef<Path>, mlp: &Mlp, meta: &ModelMetadata) -> Result<()> {
    let bytes = weights_to_bytes(mlp, meta)?;
    let path = path.as_ref();
    crate::files::write_atomic(path, &bytes).map_err(|e| OsmcError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}
