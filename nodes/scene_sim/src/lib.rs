//! Scene and robot simulator: stands in for the scanner arm (a PUMA 560 carrying the laser-stripe scanner), the hand arm, the tactile sensors and the scene.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `scene_sim` node (`config/scene_sim.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Name of the world frame (REP-103: x forward, y left, z up).
    pub world_frame: String,
    /// Simulated seconds per wall-clock second (> 0); larger runs faster than real time.
    pub time_scale: f64,
    /// Frame rate of the scanner's camera, Hz (the paper's 60 Hz video sampling).
    pub camera_rate_hz: f64,
    /// Scene to load (config/scenes/*.yaml); empty = none yet.
    pub scene_file: String,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            world_frame: "world".into(),
            time_scale: 1.0,
            camera_rate_hz: 60.0,
            scene_file: String::new(),
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        if self.time_scale > 0.0 && self.camera_rate_hz > 0.0 {
            Ok(())
        } else {
            Err("time_scale and camera_rate_hz must be > 0".to_string())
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
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scene_sim.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("scene_sim", &file),
            Ok(())
        );
    }
}
