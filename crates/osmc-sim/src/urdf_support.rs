//! URDF robots for scenarios, through the core's loader.

use osmc_core::PlanarChain;
use std::path::Path;

/// Loads a planar chain from a URDF file (`osmc_core::planar::urdf::load_urdf`).
pub fn load(path: &Path, tip: Option<&str>) -> Result<PlanarChain, String> {
    osmc_core::planar::urdf::load_urdf(path, tip).map_err(|e| e.to_string())
}
