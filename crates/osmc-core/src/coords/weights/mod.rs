//! The weight file of a learned coordinate model: safetensors with tensors
//! `layers.{i}.weight` (out × in, row-major, F32 or F64) and `layers.{i}.bias` (out), and one
//! JSON document under the metadata key `"osmc"` describing the robot, task, metric,
//! activation, input normalisation and training record. Specified in docs/weights.md.
//!
//! Loading validates everything a controller relies on and returns
//! [`OsmcError::Weights`] naming the tensor or metadata key and the shapes involved (or
//! [`OsmcError::Io`] when the file cannot be read). The network's own consistency (bias
//! lengths, chaining, finite numbers) is checked where the network is built
//! (`coords/tensors.rs`, shared with [`Mlp::new`]); here only what the file adds: tensor
//! names, dtypes and ranks, and agreement with the metadata (n inputs, r outputs). F32
//! tensors are kept as f32 for the f32 evaluation and widened (exactly) for the f64 one.
//!
//! By what they compute: `robot.rs` (the metric and the robot record), `metadata.rs` (the
//! JSON document), `read.rs` (file → network), `write.rs` (network → file).
//!
//! [`OsmcError::Weights`]: crate::error::OsmcError::Weights
//! [`OsmcError::Io`]: crate::error::OsmcError::Io
//! [`Mlp::new`]: super::Mlp::new

mod metadata;
mod read;
mod robot;
mod write;

pub use metadata::ModelMetadata;
pub use read::{
    MAX_WEIGHTS_BYTES, MODEL_FILE_IN_DIRECTORY, load_weights, load_weights_from_bytes, model_file,
    read_weights_file,
};
pub use robot::{Metric, RobotParams, RobotRecord, RobotReference, SpatialRobot};
pub use write::{save_weights, weights_to_bytes};

/// The only format version this osmc reads and writes.
pub const FORMAT_VERSION: u64 = 1;

/// The safetensors metadata key holding osmc's JSON document.
pub const METADATA_KEY: &str = "osmc";
