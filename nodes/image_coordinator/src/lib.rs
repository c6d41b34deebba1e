//! Image coordinator: decomposes a region into n x m subscans, drives the
//! scanner arm along them, triggers GUS and collects the subscan set.
//!
//! The node's pure core, knowing nothing of DDS: [`decompose`] turns a
//! region into subscan lines, [`reach`] checks them against the scanner
//! arm's kinematics. `main.rs` wires it to the graph.
#![warn(missing_docs)]

pub mod decompose;
pub mod reach;

use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

pub use decompose::{Coverage, Limits, RegionRequest, SubscanPlan, coverage, decompose};

/// Parameters of the `image_coordinator` node (`config/image_coordinator.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Longest subscan line, metres (the paper's 164 mm imaging length).
    pub imaging_length: f64,
    /// Height up to which neighbouring stripes must overlap, metres (tops up
    /// to it fall in no gap between two stripes).
    pub coverage_height: f64,
    /// Camera frame rate, Hz (the paper's 60 Hz).
    pub camera_rate_hz: f64,
    /// Scan velocity when a goal gives none, m/s (the paper's 4 cm/s).
    pub default_velocity: f64,
    /// Scan directions when a goal gives none (1, 2 or 4).
    pub default_directions: i64,
    /// Fastest scan velocity accepted, m/s.
    pub max_velocity: f64,
    /// Largest region side accepted, metres.
    pub max_length: f64,
    /// Most subscans in one set.
    pub max_subscans: i64,
    /// Retries of a subscan that failed or lost frames.
    pub max_retries: i64,
    /// The scanner arm's joint states silent this long (wall seconds) mean
    /// the link to its driver is lost (a partition, a driver that stopped):
    /// the move in flight is cancelled and the subscan fails (and is retried
    /// once they are back); 0 = not watched.
    pub link_timeout: f64,
    /// Seconds to wait for GUS's range image after STOP.
    pub subscan_timeout: f64,
    /// Simulated-to-wall time ratio of the arm (to bound waits; 1 on hardware).
    /// Ignored under `use_sim_time`: the waits then follow `/clock`.
    pub time_scale: f64,
    /// Scanner arm base [x, y, z, yaw] (the same as the arm's), for the reach check.
    pub scanner_arm_base: Vec<f64>,
    /// Flange to laser source, metres (the same as the arm's).
    pub scanner_tool_length: f64,
    /// Closest |q5| to the wrist singularity accepted, radians.
    pub wrist_margin: f64,
    /// The scanner's safe position (tool pointing down), the arm's: the arm
    /// returns there after a scan, and the hand arm may move only while it is there.
    pub scanner_safe_position: Vec<f64>,
    /// The arm driver's joint names, base to wrist (its `joint_states` and
    /// `follow_joint_trajectory`).
    pub scanner_joints: Vec<String>,
    /// Fastest joint in a free move, rad/s.
    pub joint_velocity: f64,
    /// Joint acceleration of a free move, rad/s^2.
    pub joint_acceleration: f64,
    /// Time between the points of a free move's trajectory, seconds (a
    /// subscan line has one per camera frame).
    pub trajectory_period: f64,
    /// Geometry of the scanner head.
    pub scanner: ScannerHead,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            imaging_length: 0.164,
            coverage_height: 0.06,
            camera_rate_hz: 60.0,
            default_velocity: 0.04,
            default_directions: 2,
            max_velocity: 0.5,
            max_length: 1.0,
            max_subscans: 64,
            max_retries: 2,
            link_timeout: 2.0,
            subscan_timeout: 10.0,
            time_scale: 4.0,
            scanner_arm_base: vec![0.0, 0.55, 0.35, 0.0],
            scanner_tool_length: 0.10,
            wrist_margin: 0.05,
            scanner_safe_position: vec![0.0, 0.25, 0.6],
            scanner_joints: (1..=6).map(|k| format!("scanner_joint{k}")).collect(),
            joint_velocity: 1.0,
            joint_acceleration: 4.0,
            trajectory_period: 0.02,
            scanner: ScannerHead::default(),
        }
    }
}

impl NodeParams for Params {
    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("imaging_length", Positive),
            ("camera_rate_hz", Positive),
            ("default_velocity", Positive),
            ("max_velocity", Positive),
            ("max_length", Positive),
            ("subscan_timeout", Positive),
            ("time_scale", Positive),
            ("default_directions", IntOneOf(&[1, 2, 4])),
            ("coverage_height", AtLeast(0.0)),
            ("max_subscans", IntAtLeast(1)),
            ("max_retries", IntAtLeast(0)),
            ("link_timeout", AtLeast(0.0)),
            ("wrist_margin", AtLeast(0.0)),
            ("joint_velocity", Positive),
            ("joint_acceleration", Positive),
            ("trajectory_period", Positive),
        ]
    }

    fn validate(&self) -> Result<(), String> {
        if self.scanner_arm_base.len() != 4 || !self.scanner_arm_base.iter().all(|v| v.is_finite())
        {
            return Err("scanner_arm_base must be four finite numbers".into());
        }
        if self.scanner_safe_position.len() != 3
            || !self.scanner_safe_position.iter().all(|v| v.is_finite())
        {
            return Err("scanner_safe_position must be three finite numbers".into());
        }
        if self.scanner_joints.len() != 6 || self.scanner_joints.iter().any(String::is_empty) {
            return Err("scanner_joints must name the arm's six joints".into());
        }
        self.scanner.validate()
    }
}

impl Params {
    /// The arm driver's joint names.
    pub fn joint_names(&self) -> [String; 6] {
        std::array::from_fn(|k| self.scanner_joints.get(k).cloned().unwrap_or_default())
    }

    /// The decomposition limits.
    pub fn limits(&self) -> Limits {
        Limits {
            imaging_length: self.imaging_length,
            coverage_height: self.coverage_height,
            frame_rate: self.camera_rate_hz,
            max_length: self.max_length,
            max_velocity: self.max_velocity,
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            max_subscans: self.max_subscans as u32,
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
