//! GUS range-image assembly: turns the stream of stripe frames into one range image per subscan.
//!
//! The node's pure core, knowing nothing of DDS: [`stripe_detect`] finds the
//! stripe in each column of a camera frame with a sub-pixel peak,
//! [`assembly`] triangulates it (with the projection correction) and bins it
//! into the subscan's range image. `main.rs` wires it to the graph.
#![warn(missing_docs)]

pub mod assembly;
pub mod stripe_detect;

pub use assembly::{Assembler, FrameError, SubscanGeometry};
use retrieval_geometry::scanner_head::ScannerHead;

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `gus` node (`config/gus.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Frame rate of the camera, Hz (the paper's 60 Hz).
    pub camera_rate_hz: f64,
    /// Software projection correction (exact triangulation); false = the orthographic assumption.
    pub projection_correction: bool,
    /// Grey level a column's brightest pixel needs to count as the stripe (1..255).
    pub min_peak: i64,
    /// Seconds to wait after STOP for frames still on their way.
    pub late_frame_grace: f64,
    /// Seconds after START without STOP before the subscan is reported as failed.
    pub subscan_timeout: f64,
    /// Geometry of the scanner head (its calibration; the same as the simulator's).
    pub scanner: ScannerHead,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            camera_rate_hz: 60.0,
            projection_correction: true,
            min_peak: 40,
            late_frame_grace: 1.0,
            subscan_timeout: 60.0,
            scanner: ScannerHead::default(),
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        self.scanner.validate()
    }

    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("camera_rate_hz", Positive),
            ("min_peak", IntRange(1, 255)),
            ("late_frame_grace", AtLeast(0.0)),
            ("subscan_timeout", Positive),
        ]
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
