//! The work cell as a robot description (URDF) and the transforms it implies.
//!
//! Both PUMA 560s, the scanner head on the scanner arm's tool and the hand
//! on the other's, as `robot_state_publisher` would read them: per arm a
//! fixed mount from the world to `<arm>_base`, then for each joint `i` a
//! revolute joint `<arm>_joint<i>` about z (the Denavit–Hartenberg turn) into
//! `<arm>_shaft<i>`, and a fixed joint with the constant rest of the DH
//! transform into `<arm>_link<i>` (the DH link frame), the flange to
//! `<arm>_tool`. The simulator publishes the revolute joints' transforms on
//! `/tf` and the fixed ones on `/tf_static` from this one description, so
//! its frames are those `robot_state_publisher` computes from the URDF and
//! the joint states.

use std::fmt::Write as _;

use retrieval_geometry::Iso3;
use retrieval_geometry::hand::HandModel;
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::scanner_head::ScannerHead;

/// The two arms, in the order of the joint vectors passed to
/// [`RobotDescription::transforms`].
pub const ARMS: [&str; 2] = ["scanner", "hand"];

/// The joint names of arm `prefix` (`scanner` or `hand`), as in its
/// `joint_states` and trajectories.
pub fn joint_names(prefix: &str) -> [String; 6] {
    std::array::from_fn(|i| format!("{prefix}_joint{}", i + 1))
}

/// Joint speed written into the URDF's limits, rad/s. The simulator moves
/// the arms at 1 rad/s on free moves and follows any trajectory it is given
/// (as a position-controlled arm); it does not enforce this.
pub const URDF_JOINT_VELOCITY: f64 = 2.0;

/// Joint effort written into the URDF's limits, N m (not simulated).
pub const URDF_JOINT_EFFORT: f64 = 100.0;

/// What a joint of the description does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// A constant transform.
    Fixed,
    /// A turn about the child's z by joint `index` of arm `arm` (into
    /// [`ARMS`]), within `limits` (rad).
    Revolute {
        /// Which arm.
        arm: usize,
        /// Which of its six joints.
        index: usize,
        /// Lower and upper limit, rad.
        limits: (f64, f64),
    },
}

/// One joint of the description.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Parent link (frame).
    pub parent: String,
    /// Child link (frame).
    pub child: String,
    /// Pose of the child in the parent at joint position zero.
    pub origin: Iso3,
    /// Fixed or revolute.
    pub kind: JointKind,
}

/// A simple visual shape of a link: a box of `size` at `origin` in the
/// link's frame, or a cylinder (radius, length) along the origin's z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Visual {
    /// A box of full size x, y, z.
    Box {
        /// Pose in the link frame.
        origin: Iso3,
        /// Full size, m.
        size: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Pose in the link frame.
        origin: Iso3,
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
    },
}

/// One transform of the description: parent frame, child frame, and the
/// child's pose in the parent.
pub type Edge<'a> = (&'a str, &'a str, Iso3);

/// The cell's robot description.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    /// The root link: the world frame.
    pub root: String,
    /// Every joint, parents before children.
    pub joints: Vec<Joint>,
    /// Visual shapes by link.
    pub visuals: Vec<(String, Visual)>,
}

/// Link segments of the PUMA drawn as boxes this thick, m.
const SEGMENT: f64 = 0.06;

impl RobotDescription {
    /// The description of the cell: `scanner` and `hand` arms placed in
    /// `world_frame`, the scanner head on the scanner's tool, the hand
    /// `hand` on the other's.
    pub fn cell(
        world_frame: &str,
        scanner: &Puma560,
        hand_arm: &Puma560,
        hand: &HandModel,
    ) -> Self {
        let mut joints = Vec::new();
        let mut visuals = Vec::new();
        for (k, (prefix, arm)) in ARMS.iter().zip([scanner, hand_arm]).enumerate() {
            let base = format!("{prefix}_base");
            joints.push(Joint {
                name: format!("{prefix}_base_mount"),
                parent: world_frame.to_string(),
                child: base.clone(),
                origin: arm.world_from_base,
                kind: JointKind::Fixed,
            });
            visuals.push((
                base.clone(),
                Visual::Cylinder {
                    origin: Iso3::translation(0.0, 0.0, -0.1),
                    radius: 0.08,
                    length: 0.2,
                },
            ));
            let mut parent = base;
            for (i, limits) in Puma560::limits().into_iter().enumerate() {
                let shaft = format!("{prefix}_shaft{}", i + 1);
                let link = format!("{prefix}_link{}", i + 1);
                joints.push(Joint {
                    name: format!("{prefix}_joint{}", i + 1),
                    parent: parent.clone(),
                    child: shaft.clone(),
                    origin: Iso3::identity(),
                    kind: JointKind::Revolute {
                        arm: k,
                        index: i,
                        limits,
                    },
                });
                let offset = Puma560::link_offset(i);
                joints.push(Joint {
                    name: format!("{prefix}_link{}_offset", i + 1),
                    parent: shaft.clone(),
                    child: link.clone(),
                    origin: offset,
                    kind: JointKind::Fixed,
                });
                // The link drawn along its DH offsets: d along the shaft's z, then a along x.
                let t = offset.translation.vector;
                let (a, d) = (t.x.hypot(t.y), t.z);
                if d.abs() > 1e-6 {
                    visuals.push((
                        shaft.clone(),
                        Visual::Box {
                            origin: Iso3::translation(0.0, 0.0, d / 2.0),
                            size: [SEGMENT, SEGMENT, d.abs()],
                        },
                    ));
                }
                if a > 1e-6 {
                    visuals.push((
                        shaft.clone(),
                        Visual::Box {
                            origin: Iso3::translation(t.x / 2.0, t.y / 2.0, d),
                            size: [a, SEGMENT, SEGMENT],
                        },
                    ));
                }
                parent = link;
            }
            let tool = format!("{prefix}_tool");
            joints.push(Joint {
                name: format!("{prefix}_flange"),
                parent,
                child: tool.clone(),
                origin: arm.flange_from_tool,
                kind: JointKind::Fixed,
            });
            // The tool's shaft from the flange.
            let length = arm.flange_from_tool.translation.vector.z;
            if length.abs() > 1e-6 {
                visuals.push((
                    tool.clone(),
                    Visual::Cylinder {
                        origin: Iso3::translation(0.0, 0.0, -length / 2.0),
                        radius: 0.02,
                        length: length.abs(),
                    },
                ));
            }
        }
        joints.push(Joint {
            name: "scanner_head_mount".into(),
            parent: "scanner_tool".into(),
            child: "scanner_head".into(),
            origin: ScannerHead::tool_from_head(),
            kind: JointKind::Fixed,
        });
        visuals.push((
            "scanner_head".into(),
            Visual::Box {
                origin: Iso3::identity(),
                size: [0.12, 0.08, 0.05],
            },
        ));
        // The hand: the palm about the tool axis, three fingers below it
        // (open, at the preshape of a cylindrical grasp).
        visuals.push((
            "hand_tool".into(),
            Visual::Cylinder {
                origin: Iso3::translation(0.0, 0.0, -hand.finger_length - 0.01),
                radius: hand.palm_radius,
                length: 0.02,
            },
        ));
        let open = hand.max_aperture / 2.0 + hand.finger_thickness / 2.0;
        for (x, y) in [
            (0.0, -open),
            (-hand.finger_spacing / 2.0, open),
            (hand.finger_spacing / 2.0, open),
        ] {
            visuals.push((
                "hand_tool".into(),
                Visual::Box {
                    origin: Iso3::translation(x, y, -hand.finger_length / 2.0),
                    size: [hand.finger_width, hand.finger_thickness, hand.finger_length],
                },
            ));
        }
        Self {
            root: world_frame.to_string(),
            joints,
            visuals,
        }
    }

    /// The transforms of every joint, `(parent, child, parent_from_child)`:
    /// the revolute ones at the arms' joint positions `q` (in [`ARMS`]
    /// order), and the fixed ones.
    pub fn transforms(&self, q: &[Joints; 2]) -> (Vec<Edge<'_>>, Vec<Edge<'_>>) {
        let mut moving = Vec::new();
        let mut fixed = Vec::new();
        for j in &self.joints {
            match j.kind {
                JointKind::Fixed => fixed.push((j.parent.as_str(), j.child.as_str(), j.origin)),
                JointKind::Revolute { arm, index, .. } => {
                    let turn = Iso3::rotation(retrieval_geometry::Vec3::z() * q[arm][index]);
                    moving.push((j.parent.as_str(), j.child.as_str(), j.origin * turn));
                }
            }
        }
        (moving, fixed)
    }

    /// The URDF document.
    pub fn urdf(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\"?>\n<robot name=\"retrieval_cell\">\n");
        let _ = writeln!(
            out,
            "  <!-- Generated by scene_sim from the PUMA 560's standard Denavit-Hartenberg parameters; joint i turns <arm>_shaft<i> about its z, the fixed <arm>_link<i>_offset carries the rest of the DH transform. -->"
        );
        let mut links: Vec<&str> = vec![self.root.as_str()];
        for j in &self.joints {
            links.push(j.child.as_str());
        }
        for l in links {
            let shapes: Vec<&Visual> = self
                .visuals
                .iter()
                .filter(|(name, _)| name == l)
                .map(|(_, v)| v)
                .collect();
            if shapes.is_empty() {
                let _ = writeln!(out, "  <link name=\"{l}\"/>");
                continue;
            }
            let _ = writeln!(out, "  <link name=\"{l}\">");
            for v in shapes {
                let (origin, geometry) = match v {
                    Visual::Box { origin, size } => (
                        origin,
                        format!("<box size=\"{} {} {}\"/>", size[0], size[1], size[2]),
                    ),
                    Visual::Cylinder {
                        origin,
                        radius,
                        length,
                    } => (
                        origin,
                        format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>"),
                    ),
                };
                let _ = writeln!(
                    out,
                    "    <visual>{}<geometry>{geometry}</geometry><material name=\"grey\"><color rgba=\"0.7 0.7 0.72 1\"/></material></visual>",
                    origin_xml(origin)
                );
            }
            let _ = writeln!(out, "  </link>");
        }
        for j in &self.joints {
            match j.kind {
                JointKind::Fixed => {
                    let _ = writeln!(
                        out,
                        "  <joint name=\"{}\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/>{}</joint>",
                        j.name,
                        j.parent,
                        j.child,
                        origin_xml(&j.origin)
                    );
                }
                JointKind::Revolute { limits, .. } => {
                    let _ = writeln!(
                        out,
                        "  <joint name=\"{}\" type=\"revolute\"><parent link=\"{}\"/><child link=\"{}\"/>{}<axis xyz=\"0 0 1\"/><limit lower=\"{}\" upper=\"{}\" effort=\"{URDF_JOINT_EFFORT}\" velocity=\"{URDF_JOINT_VELOCITY}\"/></joint>",
                        j.name,
                        j.parent,
                        j.child,
                        origin_xml(&j.origin),
                        limits.0,
                        limits.1
                    );
                }
            }
        }
        out.push_str("</robot>\n");
        out
    }
}

/// `<origin xyz=".." rpy=".."/>` of a pose (URDF's rpy: R = Rz(y) Ry(p) Rx(r)).
fn origin_xml(t: &Iso3) -> String {
    let v = t.translation.vector;
    let (r, p, y) = t.rotation.euler_angles();
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        v.x, v.y, v.z, r, p, y
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::puma560::Puma560;

    fn cell() -> (RobotDescription, Puma560, Puma560) {
        let scanner = Puma560::new(Iso3::translation(-0.6, 0.0, 0.0), 0.1);
        let hand_arm = Puma560::new(
            Iso3::from_parts(
                nalgebra::Translation3::new(0.6, 0.1, 0.05),
                nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 2.5),
            ),
            0.15,
        );
        (
            RobotDescription::cell("world", &scanner, &hand_arm, &HandModel::default()),
            scanner,
            hand_arm,
        )
    }

    /// The world pose of `frame`, walking the description's transforms up to the root.
    fn world_pose(d: &RobotDescription, q: &[Joints; 2], frame: &str) -> Iso3 {
        let (moving, fixed) = d.transforms(q);
        let all: Vec<_> = moving.into_iter().chain(fixed).collect();
        let mut pose = Iso3::identity();
        let mut at = frame.to_string();
        while at != d.root {
            let (parent, _, t) = all
                .iter()
                .find(|(_, c, _)| *c == at)
                .unwrap_or_else(|| panic!("{at} has no parent"));
            pose = t * pose;
            at = (*parent).to_string();
        }
        pose
    }

    #[test]
    fn the_descriptions_frames_are_the_kinematics_link_frames() {
        let (d, scanner, hand_arm) = cell();
        let q = [
            [0.3, -0.4, 0.9, 0.2, -0.7, 1.1],
            [-1.0, 0.6, -0.2, 1.4, 0.5, -2.0],
        ];
        for (k, (prefix, arm)) in ARMS.iter().zip([&scanner, &hand_arm]).enumerate() {
            let links = arm.link_poses(&q[k]);
            for (i, l) in links.iter().enumerate() {
                let got = world_pose(&d, &q, &format!("{prefix}_link{}", i + 1));
                assert!((got.translation.vector - l.translation.vector).norm() < 1e-12);
                assert!(got.rotation.angle_to(&l.rotation) < 1e-12);
            }
            let tool = world_pose(&d, &q, &format!("{prefix}_tool"));
            let want = arm.forward(&q[k]);
            assert!((tool.translation.vector - want.translation.vector).norm() < 1e-12);
        }
        let head = world_pose(&d, &q, "scanner_head");
        let want = scanner.forward(&q[0]) * ScannerHead::tool_from_head();
        assert!((head.translation.vector - want.translation.vector).norm() < 1e-12);
    }

    #[test]
    fn the_urdf_names_every_link_once_and_each_arms_six_joints_with_their_limits() {
        let (d, ..) = cell();
        let urdf = d.urdf();
        for prefix in ARMS {
            for (i, name) in joint_names(prefix).iter().enumerate() {
                assert_eq!(
                    urdf.matches(&format!("<joint name=\"{name}\" type=\"revolute\""))
                        .count(),
                    1
                );
                let (lo, hi) = Puma560::limits()[i];
                assert!(urdf.contains(&format!("<limit lower=\"{lo}\" upper=\"{hi}\"")));
            }
        }
        let links = urdf.matches("<link name=").count();
        assert_eq!(
            links,
            1 + d.joints.len(),
            "the root and one child per joint"
        );
        // A tree: every child appears once.
        let mut children: Vec<&str> = d.joints.iter().map(|j| j.child.as_str()).collect();
        children.sort_unstable();
        children.dedup();
        assert_eq!(children.len(), d.joints.len());
    }
}
