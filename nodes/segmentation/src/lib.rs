//! Segmentation and superquadric fitting: merges a subscan set into one height map, thresholds, grows 8-connected regions and fits a superquadric to each.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `segmentation` node (`config/segmentation.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Height above the support plane a pixel needs to belong to an object, metres (the paper's 5 mm).
    pub height_threshold: f64,
    /// Regions with fewer pixels are dropped (the paper's 500).
    pub min_region_area: i64,
    /// Radius of the erosion applied to each subscan, pixels (0 = none).
    pub erosion_radius: i64,
    /// Largest range image accepted, pixels.
    pub max_pixels: i64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            height_threshold: 0.005,
            min_region_area: 500,
            erosion_radius: 1,
            max_pixels: 16777216,
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        if self.height_threshold >= 0.0
            && self.min_region_area >= 1
            && self.erosion_radius >= 0
            && self.max_pixels > 0
        {
            Ok(())
        } else {
            Err(
                "height_threshold >= 0, min_region_area >= 1, erosion_radius >= 0, max_pixels > 0"
                    .to_string(),
            )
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
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/segmentation.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("segmentation", &file),
            Ok(())
        );
    }
}

mod input_check;
pub use input_check::{InputError, check_subscan_set};

pub mod erosion;
pub mod height_map;
pub mod merge;
pub mod region_growing;
pub mod superquadric_fit;
