//! Motion coordinator: executes one grasp at a time on the hand arm, watches
//! the tactile sensors and backs off on any anomaly; runs the retrieval loop.
//!
//! The node's pure core, knowing nothing of DDS: [`queue`] turns a grasp
//! plan into the motion queue (preshape, approach and enclose, close, lift,
//! transport, release, retreat) after checking it and its reachability;
//! [`report`] writes the run report. `main.rs` wires them to the graph.
#![warn(missing_docs)]

pub mod queue;
pub mod report;
pub mod sweep;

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
    /// Inner-finger force that counts as contact with the target, newtons.
    pub inner_contact_threshold: f64,
    /// Drop-off position [x, y, z] of the wrist in the world frame, metres (off the table).
    pub drop_off: Vec<f64>,
    /// Hand arm base [x, y, z, yaw] (the same as the arm's), for the reach check.
    pub hand_arm_base: Vec<f64>,
    /// Closest |q5| to the wrist singularity accepted, radians.
    pub wrist_margin: f64,
    /// The hand arm's safe position [x, y, z] (tool pointing down), the
    /// arm's: it returns there after each grasp, and the scanner may move
    /// only while it is there.
    pub hand_safe_position: Vec<f64>,
    /// The arm driver's joint names, base to wrist (its `joint_states` and
    /// `follow_joint_trajectory`).
    pub hand_joints: Vec<String>,
    /// Fastest joint in a free move, rad/s.
    pub joint_velocity: f64,
    /// Joint acceleration of a free move, rad/s^2.
    pub joint_acceleration: f64,
    /// The tool's acceleration at the ends of a line, m/s^2.
    pub line_acceleration: f64,
    /// Time between the points of a trajectory, seconds.
    pub trajectory_period: f64,
    /// After a line that must keep the target held, the tactile readings
    /// of this long are waited for before the inner sensors are checked,
    /// seconds (an arm driver's result can come before the readings of
    /// its last periods).
    pub settle_time: f64,
    /// Back-off distance up from where an anomaly stopped the hand, metres.
    pub back_off: f64,
    /// Silence of the hand arm's joint states that counts as the link to
    /// its driver lost (a network partition, a stopped driver): a guarded
    /// line is cancelled, the attempt ends once the link is back, and the
    /// loop scans again; seconds, 0 = never.
    pub link_timeout: f64,
    /// Attempts of a retrieval goal when it gives none.
    pub default_max_attempts: i64,
    /// Region scanned when a retrieval goal gives a zero size: [x, y, z, length_x, length_y].
    pub default_region: Vec<f64>,
    /// The largest area a retrieval's region may grow to when a scan cuts an
    /// object off, and the area of a whole-table goal: [x, y, z, length_x, length_y] (the table).
    pub max_region: Vec<f64>,
    /// Margin added around an object cut off by the region's edge when the region grows to see it, metres.
    pub look_around_margin: f64,
    /// Times the region may grow in one retrieval (0 = never look again).
    pub max_look_arounds: i64,
    /// A fresh scan's highest surface more than this above the height its
    /// stripes cover makes the retrieval scan again covering it (plus this
    /// margin); a surface within this of the top of the imaging volume may
    /// stand above it, metres.
    pub higher_look_margin: f64,
    /// How much higher than the imaging volume's top the scan again images
    /// when a surface reaches that top (the image coordinator adds a raised
    /// layer of subscans), metres.
    pub higher_look_raise: f64,
    /// Times one retrieval may scan again for higher tops (0 = never).
    pub max_higher_looks: i64,
    /// Scan directions of the retrieval's scans (1, 2 or 4).
    pub scan_directions: i64,
    /// Scan velocity of the retrieval's scans, m/s.
    pub scan_velocity: f64,
    /// Simulated-to-wall time ratio of the arms (bounds the waits; 1 on hardware).
    /// Ignored under `use_sim_time`: the waits then follow `/clock`.
    pub time_scale: f64,
    /// Folder for the run reports; empty = none.
    pub report_dir: String,
    /// The simulator's ground truth (`SceneObjects`), compared with each
    /// scan's fits in the report; empty = none (on hardware).
    pub ground_truth_topic: String,
    /// The simulator's truth log (JSON in `std_msgs/String`), whose true
    /// collisions the report lists; empty = none (on hardware).
    pub truth_log_topic: String,
    /// Stop the retrieval after this many unsuccessful attempts in a row
    /// (the clutter benchmark's rounds stop at 2, as VGN's do); 0 = never.
    pub stop_after_failures: i64,
    /// Scan again after every successful retrieval (true), or only after
    /// an anomaly, a failure, or when the scene carried over (the last scan
    /// less the objects taken) has nothing graspable left (false: the
    /// paper's least commitment).
    pub rescan_after_success: bool,
    /// Screen every free move of the hand arm against the scene (the arm's
    /// links, the hand and what it carries against the fitted objects and
    /// the table), with a detour over the scene when the straight move
    /// strikes something (false: unscreened, as before).
    pub screen_motions: bool,
    /// Radii of the hand arm's upper arm, forearm and wrist links, metres
    /// (capsules between its link frames, as the robot description draws them).
    pub arm_link_radii: Vec<f64>,
    /// Distance a screened move keeps from every object and the table, metres.
    pub motion_clearance: f64,
    /// Geometry of the hand (the same as the planner's).
    pub hand: retrieval_geometry::hand::HandModel,
    /// Speed of a push's sweep (a plan with `push`), m/s.
    pub push_speed: f64,
    /// Pushes to singulate one retrieval makes at most (0 = none: a plan
    /// with a push ends the retrieval as one with nothing graspable).
    pub max_pushes: i64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            approach_speed: 0.05,
            transport_speed: 0.15,
            contact_threshold: 0.3,
            inner_contact_threshold: 0.5,
            drop_off: vec![0.35, -0.4, 0.3],
            hand_arm_base: vec![0.0, -0.65, 0.35, 0.0],
            wrist_margin: 0.05,
            hand_safe_position: vec![0.0, -0.25, 0.6],
            hand_joints: (1..=6).map(|k| format!("hand_joint{k}")).collect(),
            joint_velocity: 1.0,
            joint_acceleration: 4.0,
            line_acceleration: 1.0,
            trajectory_period: 0.02,
            settle_time: 0.2,
            back_off: 0.08,
            link_timeout: 1.0,
            default_max_attempts: 30,
            default_region: vec![0.0, 0.0, 0.0, 0.3, 0.3],
            max_region: vec![0.0, 0.0, 0.0, 0.6, 0.6],
            look_around_margin: 0.06,
            max_look_arounds: 3,
            higher_look_margin: 0.01,
            higher_look_raise: 0.05,
            max_higher_looks: 2,
            scan_directions: 2,
            scan_velocity: 0.04,
            time_scale: 4.0,
            report_dir: String::new(),
            ground_truth_topic: "/scene_sim/ground_truth".into(),
            truth_log_topic: "/scene_sim/truth_log".into(),
            stop_after_failures: 0,
            rescan_after_success: false,
            screen_motions: true,
            arm_link_radii: vec![0.07, 0.06, 0.045],
            motion_clearance: 0.01,
            push_speed: 0.03,
            max_pushes: 6,
            hand: retrieval_geometry::hand::HandModel::default(),
        }
    }
}

impl NodeParams for Params {
    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("approach_speed", Positive),
            ("transport_speed", Positive),
            ("contact_threshold", Positive),
            ("inner_contact_threshold", Positive),
            ("back_off", Positive),
            ("scan_velocity", Positive),
            ("time_scale", Positive),
            ("stop_after_failures", IntAtLeast(0)),
            ("scan_directions", IntOneOf(&[1, 2, 4])),
            ("default_max_attempts", IntAtLeast(1)),
            ("wrist_margin", AtLeast(0.0)),
            ("joint_velocity", Positive),
            ("joint_acceleration", Positive),
            ("line_acceleration", Positive),
            ("trajectory_period", Positive),
            ("settle_time", AtLeast(0.0)),
            ("link_timeout", AtLeast(0.0)),
            ("motion_clearance", Positive),
            ("push_speed", Positive),
            ("max_pushes", IntAtLeast(0)),
            ("look_around_margin", AtLeast(0.0)),
            ("max_look_arounds", IntAtLeast(0)),
            ("higher_look_margin", Positive),
            ("higher_look_raise", Positive),
            ("max_higher_looks", IntAtLeast(0)),
        ]
    }

    fn validate(&self) -> Result<(), String> {
        if self.hand_safe_position.len() != 3
            || !self.hand_safe_position.iter().all(|v| v.is_finite())
        {
            return Err("hand_safe_position must be three finite numbers".into());
        }
        if self.hand_joints.len() != 6 || self.hand_joints.iter().any(String::is_empty) {
            return Err("hand_joints must name the arm's six joints".into());
        }
        if self.drop_off.len() != 3
            || self.hand_arm_base.len() != 4
            || self.default_region.len() != 5
            || self.max_region.len() != 5
        {
            return Err(
                "drop_off needs 3 numbers, hand_arm_base 4, default_region and max_region 5".into(),
            );
        }
        if !self
            .drop_off
            .iter()
            .chain(&self.hand_arm_base)
            .chain(&self.default_region)
            .chain(&self.max_region)
            .all(|v| v.is_finite())
        {
            return Err(
                "drop_off, hand_arm_base, default_region and max_region must be finite".into(),
            );
        }
        if self.arm_link_radii.len() != 3
            || !self
                .arm_link_radii
                .iter()
                .all(|r| r.is_finite() && *r > 0.0)
        {
            return Err(
                "arm_link_radii must be three positive radii (upper arm, forearm, wrist)".into(),
            );
        }
        self.hand.validate()
    }
}

impl Params {
    /// The arm driver's joint names.
    pub fn joint_names(&self) -> [String; 6] {
        std::array::from_fn(|k| self.hand_joints.get(k).cloned().unwrap_or_default())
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

/// The height a scan must cover again, if the last one's highest surface
/// (`highest`, above the plane) rose more than `margin` above the height its
/// stripes covered (`covered`): the surface plus `margin`, or, when it is
/// within `margin` of the set's `imaging_top` (beyond which nothing images),
/// that top plus `raise`. All in metres.
#[must_use]
pub fn higher_look(
    highest: f64,
    covered: f64,
    imaging_top: f64,
    margin: f64,
    raise: f64,
) -> Option<f64> {
    if !(highest.is_finite() && covered > 0.0) || highest <= covered + margin {
        return None;
    }
    Some(if highest >= imaging_top - margin {
        imaging_top + raise
    } else {
        highest + margin
    })
}

#[cfg(test)]
mod higher_look_tests {
    use super::higher_look;

    #[test]
    fn only_tops_above_the_covered_height_look_again_and_the_volume_top_raises_it() {
        // A scan covering 60 mm, imaging up to 172 mm.
        assert_eq!(higher_look(0.041, 0.06, 0.172, 0.01, 0.05), None);
        assert_eq!(higher_look(0.069, 0.06, 0.172, 0.01, 0.05), None);
        let w = higher_look(0.141, 0.06, 0.172, 0.01, 0.05).expect("a rod's top");
        assert!((w - 0.151).abs() < 1e-12);
        // A top at the volume's edge: something may stand above it.
        let w = higher_look(0.1756, 0.06, 0.172, 0.01, 0.05).expect("at the top");
        assert!((w - 0.222).abs() < 1e-12);
        // Once covered, no further look; above the raised top, once more.
        assert_eq!(higher_look(0.178, 0.222, 0.222, 0.01, 0.05), None);
        let w = higher_look(0.235, 0.222, 0.240, 0.01, 0.05).expect("higher still");
        assert!((w - 0.29).abs() < 1e-12);
        // An empty map (0) or a scan that reported no coverage never looks.
        assert_eq!(higher_look(0.0, 0.06, 0.172, 0.01, 0.05), None);
        assert_eq!(higher_look(0.15, 0.0, 0.0, 0.01, 0.05), None);
    }
}

/// Why a scene on `scene_objects` cannot be used, if it cannot: two
/// objects with one id, or an object whose pose or size is not finite (or
/// whose size is not positive). Segmentation never sends such a scene; a
/// scan whose scene is dropped times out and is scanned again.
pub fn scene_problem(scene: &retrieval_msgs::msg::SceneObjects) -> Option<String> {
    let mut ids = std::collections::BTreeSet::new();
    for o in &scene.objects {
        if !ids.insert(o.id) {
            return Some(format!("object id {} appears twice", o.id));
        }
        let pose = [o.x, o.y, o.z, o.phi, o.theta, o.psi];
        if !pose.iter().all(|v| v.is_finite()) {
            return Some(format!("object {}: its pose is not finite", o.id));
        }
        if ![o.a1, o.a2, o.a3, o.e1, o.e2]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
        {
            return Some(format!(
                "object {}: sizes and squareness must be finite positive numbers",
                o.id
            ));
        }
    }
    None
}

/// Why a tactile reading cannot be used, if it cannot: no fingers, the
/// outer and inner sensors of different counts, or a force that is not a
/// finite number of at least zero.
pub fn tactile_problem(t: &retrieval_msgs::msg::TactileState) -> Option<String> {
    if t.outer_contacts.is_empty() || t.outer_contacts.len() != t.inner_contacts.len() {
        return Some(format!(
            "{} outer and {} inner sensors: one of each per finger is expected",
            t.outer_contacts.len(),
            t.inner_contacts.len()
        ));
    }
    let forces = t.outer_contacts.iter().chain(&t.inner_contacts);
    if let Some(f) = forces.clone().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Some(format!(
            "a force of {f} N: forces are finite and at least 0"
        ));
    }
    None
}

#[cfg(test)]
mod input_tests {
    use super::*;
    use retrieval_msgs::msg::{SceneObject, SceneObjects, TactileState};

    fn object(id: u32) -> SceneObject {
        SceneObject {
            id,
            a1: 0.02,
            a2: 0.02,
            a3: 0.03,
            e1: 0.1,
            e2: 1.0,
            ..Default::default()
        }
    }

    #[test]
    fn malformed_scenes_and_readings_are_named() {
        let mut scene = SceneObjects {
            objects: vec![object(1), object(2)],
            ..Default::default()
        };
        assert_eq!(scene_problem(&scene), None);
        scene.objects[1].id = 1;
        assert!(scene_problem(&scene).is_some_and(|m| m.contains("twice")));
        scene.objects[1].id = 2;
        scene.objects[1].x = f64::NAN;
        assert!(scene_problem(&scene).is_some_and(|m| m.contains("object 2: its pose")));
        scene.objects[1].x = 0.0;
        scene.objects[1].a2 = -1.0;
        assert!(scene_problem(&scene).is_some_and(|m| m.contains("finite positive")));
        let mut t = TactileState {
            outer_contacts: vec![0.0; 3],
            inner_contacts: vec![0.1; 3],
            ..Default::default()
        };
        assert_eq!(tactile_problem(&t), None);
        t.inner_contacts.pop();
        assert!(tactile_problem(&t).is_some_and(|m| m.contains("3 outer and 2 inner")));
        t.inner_contacts.push(f64::INFINITY);
        assert!(tactile_problem(&t).is_some_and(|m| m.contains("inf N")));
        t.inner_contacts[2] = -0.5;
        assert!(tactile_problem(&t).is_some_and(|m| m.contains("-0.5 N")));
        assert!(tactile_problem(&TactileState::default()).is_some());
    }
}

/// An axis-aligned rectangle of the table, world frame: centre and lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Area {
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Height of the support plane, metres.
    pub z: f64,
    /// Length along x, metres.
    pub lx: f64,
    /// Length along y, metres.
    pub ly: f64,
}

impl Area {
    /// From `[x, y, z, length_x, length_y]`.
    pub fn from_slice(v: &[f64]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
            lx: v[3],
            ly: v[4],
        }
    }

    fn bounds(&self) -> [f64; 4] {
        [
            self.x - self.lx / 2.0,
            self.x + self.lx / 2.0,
            self.y - self.ly / 2.0,
            self.y + self.ly / 2.0,
        ]
    }

    fn from_bounds(b: [f64; 4], z: f64) -> Self {
        Self {
            x: (b[0] + b[1]) / 2.0,
            y: (b[2] + b[3]) / 2.0,
            z,
            lx: b[1] - b[0],
            ly: b[3] - b[2],
        }
    }

    /// The area grown to hold the boxes (`[x_min, x_max, y_min, y_max]`, each
    /// grown by `margin`), and no larger than `limit`; `None` when that adds
    /// less than 5 mm on every side (nothing more to see within the limit).
    pub fn grown_to(&self, boxes: &[[f64; 4]], margin: f64, limit: &Area) -> Option<Area> {
        let mut b = self.bounds();
        for o in boxes {
            b[0] = b[0].min(o[0] - margin);
            b[1] = b[1].max(o[1] + margin);
            b[2] = b[2].min(o[2] - margin);
            b[3] = b[3].max(o[3] + margin);
        }
        let l = limit.bounds();
        let b = [
            b[0].max(l[0]),
            b[1].min(l[1]),
            b[2].max(l[2]),
            b[3].min(l[3]),
        ];
        let old = self.bounds();
        let gain = (old[0] - b[0])
            .max(b[1] - old[1])
            .max(old[2] - b[2])
            .max(b[3] - old[3]);
        (gain >= 0.005).then(|| Area::from_bounds(b, self.z))
    }

    /// Whether a box (`[x_min, x_max, y_min, y_max]`) reaches within `tol` of this area's edge.
    pub fn reaches_edge(&self, o: &[f64; 4], tol: f64) -> bool {
        let b = self.bounds();
        o[0] <= b[0] + tol || o[1] >= b[1] - tol || o[2] <= b[2] + tol || o[3] >= b[3] - tol
    }
}

#[cfg(test)]
mod area_tests {
    use super::Area;

    #[test]
    fn grows_towards_the_cut_object_within_the_table() {
        let region = Area {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            lx: 0.3,
            ly: 0.3,
        };
        let table = Area {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            lx: 0.6,
            ly: 0.6,
        };
        // An object across the +x edge.
        let g = region
            .grown_to(&[[0.12, 0.20, -0.02, 0.02]], 0.04, &table)
            .expect("the region grows towards +x");
        assert!((g.x + g.lx / 2.0 - 0.24).abs() < 1e-9, "{g:?}");
        assert!(
            (g.x - g.lx / 2.0 + 0.15).abs() < 1e-9,
            "the other sides stay: {g:?}"
        );
        assert!((g.ly - 0.3).abs() < 1e-9);
        // Beyond the table: clamped; and once there, nothing more to see.
        let g = region
            .grown_to(&[[0.25, 0.40, -0.02, 0.02]], 0.04, &table)
            .expect("the region grows to the table's edge");
        assert!((g.x + g.lx / 2.0 - 0.3).abs() < 1e-9, "{g:?}");
        assert!(
            g.grown_to(&[[0.25, 0.40, -0.02, 0.02]], 0.04, &table)
                .is_none()
        );
        assert!(table.reaches_edge(&[0.25, 0.40, -0.02, 0.02], 0.004));
        assert!(!table.reaches_edge(&[0.0, 0.1, -0.02, 0.02], 0.004));
    }
}
