//! Motion coordinator: executes one grasp at a time on the hand arm, watches the tactile sensors and backs off on any anomaly.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `motion_coordinator` node (`config/motion_coordinator.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Cartesian speed near objects, m/s.
    pub approach_speed: f64,
    /// Cartesian speed in free space, m/s.
    pub transport_speed: f64,
    /// Outer-finger force that counts as an unexpected contact, newtons.
    pub contact_threshold: f64,
    /// Drop-off position [x, y, z] in the world frame, metres.
    pub drop_off: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            approach_speed: 0.05,
            transport_speed: 0.15,
            contact_threshold: 0.5,
            drop_off: vec![0.0, -0.45, 0.25],
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        if self.approach_speed > 0.0
            && self.transport_speed > 0.0
            && self.contact_threshold > 0.0
            && self.drop_off.len() == 3
            && self.drop_off.iter().all(|v| v.is_finite())
        {
            Ok(())
        } else {
            Err("speeds and threshold must be > 0, drop_off three finite numbers".to_string())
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
            .join("../../config/motion_coordinator.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("motion_coordinator", &file),
            Ok(())
        );
    }
}
