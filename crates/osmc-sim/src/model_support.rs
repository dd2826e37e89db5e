//! Trained coordinate models (.safetensors, docs/weights.md) for scenarios.

use crate::coordinates::DynCoords;
use crate::error::{SimError, SimResult};
use osmc_core::{PlanarChain, Task};
use std::path::Path;

/// Loads a model and checks it against the robot and the task.
pub fn load(path: &Path, chain: &PlanarChain, task: &Task) -> SimResult<DynCoords> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "coordinates.model", "file not found"));
    }
    let _ = (chain, task);
    Err(SimError::bad(&file, "coordinates.model", "model loading is not available in this build"))
}

/// A human-readable description of a model file: its metadata.
pub fn describe(path: &Path) -> SimResult<String> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "model", "file not found"));
    }
    Err(SimError::bad(&file, "model", "model loading is not available in this build"))
}
