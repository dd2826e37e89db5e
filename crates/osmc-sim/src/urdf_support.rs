//! URDF robots for scenarios, through the core's loader.

use osmc_core::PlanarChain;
use std::path::Path;

/// Loads a planar chain from a URDF file.
pub fn load(path: &Path, tip: Option<&str>) -> Result<PlanarChain, String> {
    let _ = (path, tip);
    Err("URDF loading is not available in this build (osmc_core::urdf::load_urdf pending)".into())
}
