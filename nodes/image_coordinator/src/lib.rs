//! Image coordinator: decomposes a region into n x m subscans, drives the scanner arm along them, triggers GUS and collects the subscan set.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `image_coordinator` node (`config/image_coordinator.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Width (X) of one subscan's imaging volume, metres (the paper's 135 mm).
    pub imaging_width: f64,
    /// Length (Y) of one subscan at the reference velocity, metres (the paper's 164 mm).
    pub imaging_length: f64,
    /// Height (Z) of the imaging volume, metres (the paper's 172 mm).
    pub imaging_height: f64,
    /// Scan velocity when a goal gives none, m/s (the paper's 4 cm/s).
    pub default_velocity: f64,
    /// Scan directions when a goal gives none (1, 2 or 4).
    pub default_directions: i64,
    /// Overlap between neighbouring subscans, metres.
    pub overlap: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            imaging_width: 0.135,
            imaging_length: 0.164,
            imaging_height: 0.172,
            default_velocity: 0.04,
            default_directions: 2,
            overlap: 0.01,
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        if self.imaging_width > 0.0
            && self.imaging_length > 0.0
            && self.imaging_height > 0.0
            && self.default_velocity > 0.0
            && matches!(self.default_directions, 1 | 2 | 4)
            && self.overlap >= 0.0
            && self.overlap < self.imaging_width
        {
            Ok(())
        } else {
            Err("imaging volume and velocity must be > 0, directions 1, 2 or 4, overlap in [0, imaging_width)".to_string())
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
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../config/image_coordinator.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("image_coordinator", &file),
            Ok(())
        );
    }
}
