//! GUS range-image assembly: turns the stream of stripe frames into one range image per subscan.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `gus` node (`config/gus.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Frame rate of the camera, Hz.
    pub camera_rate_hz: f64,
    /// Metres per pixel across the stripe (the paper's 0.23 mm).
    pub resolution_x: f64,
    /// Metres per height level (the paper's 0.672 mm).
    pub resolution_z: f64,
    /// Height of the imaging volume, metres (the paper's 172 mm).
    pub imaging_height: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            camera_rate_hz: 60.0,
            resolution_x: 0.00023,
            resolution_z: 0.000672,
            imaging_height: 0.172,
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        if self.camera_rate_hz > 0.0
            && self.resolution_x > 0.0
            && self.resolution_z > 0.0
            && self.imaging_height > 0.0
        {
            Ok(())
        } else {
            Err("rates, resolutions and the imaging height must be > 0".to_string())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(Params::default().validate(), Ok(()));
    }

    #[test]
    fn shipped_config_states_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/gus.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("gus", &file),
            Ok(())
        );
    }
}
