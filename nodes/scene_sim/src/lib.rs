//! Scene and robot simulator: stands in for the scanner arm (a PUMA 560
//! carrying the laser-stripe scanner), the scanner itself and the scene.
//!
//! The node's pure core, knowing nothing of DDS: [`scene`] loads scene files,
//! [`stripe_render`] renders the scanner camera's view of the laser stripe,
//! [`scanner_arm`] drives the arm along straight fixed-velocity lines.
//! `main.rs` wires it to the graph.
#![warn(missing_docs)]

pub mod canonical;
pub mod hand_sim;
pub mod physics;
pub mod robot_description;
pub mod scanner_arm;
pub mod scene;
pub mod stripe_render;
pub mod trajectory;

use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};
pub use stripe_render::SensorNoise;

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
    /// Scene to load: a path, or a name in config/scenes/ without .yaml.
    pub scene_file: String,
    /// Seed of the sensor noise.
    pub seed: i64,
    /// Scanner arm base pose in the world: [x, y, z, yaw], metres and radians.
    pub scanner_arm_base: Vec<f64>,
    /// Flange to scanner laser source, metres.
    pub scanner_tool_length: f64,
    /// Safe position of the scanner (laser source), world metres [x, y, z].
    pub scanner_safe_position: Vec<f64>,
    /// Closest |q5| to the wrist singularity the arm accepts, radians.
    pub wrist_margin: f64,
    /// Rate of /tf while the arm is idle, Hz.
    pub tf_rate_hz: f64,
    /// Rate of `/clock` (rosgraph_msgs/Clock, the simulated time), wall-clock Hz; 0 = none.
    pub clock_rate_hz: f64,
    /// Hand arm base pose in the world: [x, y, z, yaw], metres and radians.
    pub hand_arm_base: Vec<f64>,
    /// Safe position of the hand arm's wrist, world metres [x, y, z].
    pub hand_safe_position: Vec<f64>,
    /// Control rate of the hand arm's trajectories, Hz.
    pub hand_rate_hz: f64,
    /// The hand arm is moved by another driver (a real arm's, or a stand-in):
    /// the simulator then neither serves `hand_arm/follow_joint_trajectory`
    /// nor publishes `hand_arm/joint_states`, but follows the joint states on
    /// `hand_arm/joint_states` (remap it to the driver's) and moves the hand
    /// through the scene with them.
    pub external_hand_arm: bool,
    /// The joint names in the other driver's joint states, base to wrist
    /// (`external_hand_arm` only).
    pub hand_joints: Vec<String>,
    /// Outer-sensor force at which the hand pushes an object it touches aside
    /// and a true collision is logged (without physics), newtons.
    pub contact_stop_force: f64,
    /// Grip force of each finger on a held object, newtons.
    pub grip_force: f64,
    /// The table's extent [x_min, x_max, y_min, y_max]: an object released outside it leaves the scene.
    pub table_extent: Vec<f64>,
    /// File the truth log (the JSON of `~/truth_log`) is written to on every
    /// change, for benchmarks; empty = none.
    pub truth_file: String,
    /// File the simulator keeps its world in (objects and their poses, the
    /// arms, the hand, the laser, the truth log) as it changes; a simulator
    /// started with this file present resumes the world it holds (a driver
    /// started again finds the cell as it was left); empty = none.
    pub world_file: String,
    /// Geometry of the scanner head.
    pub scanner: ScannerHead,
    /// Geometry of the hand (the same as the planner's).
    pub hand: retrieval_geometry::hand::HandModel,
    /// Sensor imperfections.
    pub noise: SensorNoise,
    /// The physical world.
    pub physics: physics::PhysicsParams,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            world_frame: "world".into(),
            time_scale: 4.0,
            camera_rate_hz: 60.0,
            scene_file: "demo".into(),
            seed: 1,
            scanner_arm_base: vec![0.0, 0.55, 0.35, 0.0],
            scanner_tool_length: 0.10,
            scanner_safe_position: vec![0.0, 0.25, 0.6],
            wrist_margin: 0.05,
            tf_rate_hz: 10.0,
            clock_rate_hz: 100.0,
            hand_arm_base: vec![0.0, -0.65, 0.35, 0.0],
            hand_safe_position: vec![0.0, -0.25, 0.6],
            hand_rate_hz: 50.0,
            external_hand_arm: false,
            hand_joints: (1..=6).map(|k| format!("hand_joint{k}")).collect(),
            contact_stop_force: 0.3,
            grip_force: 5.0,
            table_extent: vec![-0.3, 0.3, -0.3, 0.3],
            truth_file: String::new(),
            world_file: String::new(),
            scanner: ScannerHead::default(),
            hand: retrieval_geometry::hand::HandModel::default(),
            noise: SensorNoise::default(),
            physics: physics::PhysicsParams::default(),
        }
    }
}

impl NodeParams for Params {
    /// The simulator builds its world, its arms and its clock from its
    /// parameters once, at its start: all are read-only.
    fn read_only(_name: &str) -> bool {
        true
    }

    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("time_scale", Positive),
            ("camera_rate_hz", Positive),
            ("tf_rate_hz", Positive),
            ("clock_rate_hz", AtLeast(0.0)),
            ("hand_rate_hz", Positive),
            ("contact_stop_force", Positive),
            ("grip_force", Positive),
            ("scanner_tool_length", AtLeast(0.0)),
            ("wrist_margin", AtLeast(0.0)),
        ]
    }

    fn validate(&self) -> Result<(), String> {
        if self.hand_joints.len() != 6 || self.hand_joints.iter().any(String::is_empty) {
            return Err("hand_joints must name the hand arm's six joints".into());
        }
        if self.scanner_arm_base.len() != 4 || !self.scanner_arm_base.iter().all(|v| v.is_finite())
        {
            return Err("scanner_arm_base must be four finite numbers [x, y, z, yaw]".into());
        }
        if self.scanner_safe_position.len() != 3
            || !self.scanner_safe_position.iter().all(|v| v.is_finite())
        {
            return Err("scanner_safe_position must be three finite numbers".into());
        }
        if self.hand_arm_base.len() != 4
            || self.hand_safe_position.len() != 3
            || self.table_extent.len() != 4
        {
            return Err(
                "hand_arm_base needs 4 numbers, hand_safe_position 3, table_extent 4".into(),
            );
        }
        if !self
            .hand_arm_base
            .iter()
            .chain(&self.hand_safe_position)
            .chain(&self.table_extent)
            .all(|v| v.is_finite())
        {
            return Err("hand_arm_base, hand_safe_position and table_extent must be finite".into());
        }
        self.hand.validate()?;
        self.scanner.validate()?;
        self.physics.validate()?;
        self.noise.validate()
    }
}

impl Params {
    /// The scene file path: as given when it names a file, else
    /// `<config_dir>/scenes/<name>.yaml`.
    pub fn scene_path(&self, config_dir: Option<&std::path::Path>) -> std::path::PathBuf {
        let p = std::path::PathBuf::from(&self.scene_file);
        if p.is_file() {
            return p;
        }
        match config_dir {
            Some(d) => d.join("scenes").join(format!("{}.yaml", self.scene_file)),
            None => p,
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
