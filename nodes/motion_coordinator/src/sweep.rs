//! Every free move screened against the scene (issue 17): the hand arm's
//! joint-space moves between poses swept against the fitted objects and
//! the table, and a detour over the scene when the straight interpolation
//! strikes something.
//!
//! The robot is what the arm's driver moves: the PUMA's upper arm, forearm
//! and wrist as capsules between its link frames (`arm_link_radii`), the
//! wrist and palm as a capsule down the tool axis, the fingers as the solid
//! cylinder they sweep at the hand's opening, and the carried object (its
//! fitted shape where the hand took it). The scene is what segmentation
//! fitted: each object the convex hull of its superquadric's surface and of
//! that surface dropped onto the table (nothing lies under an object), an
//! unidentified region its bounding box down to the table, and the table
//! itself. Queries are parry3d's (GJK distances between convex shapes),
//! culled by bounding boxes.
//!
//! A joint path is sampled so that no point of the robot moves more than
//! [`Screen::clearance`] between samples (the reach of any point from any
//! joint axis is bounded by [`REACH`]), and every sample must keep the
//! robot `clearance` from every obstacle: a move that passes keeps at least
//! half the clearance everywhere between the samples too.

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cylinder, SharedShape};
use retrieval_geometry::hand::HandModel;
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::superquadric::{Superquadric, surface_point_local};
use retrieval_geometry::{Iso3, Vec3};
use retrieval_msgs::msg::{SceneObject, SceneObjects};

/// The farthest a point of the robot (the hand's fingertips, a carried
/// object) can be from any of the arm's joint axes, metres: the PUMA 560's
/// reach plus the hand and what it holds.
pub const REACH: f64 = 1.5;

/// Closer than this is touching, metres.
const TOUCH: f64 = 1e-6;

/// Samples of a superquadric's hull along each of its two angles.
const HULL_SAMPLES: u32 = 10;

fn vector(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn pose(iso: &Iso3) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        vector(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// Something the robot must not touch: `id` is the scene object's, 0 the table.
#[derive(Clone)]
pub struct Obstacle {
    /// Scene object id; 0 = the table.
    pub id: u32,
    /// What it takes up (an object with the space under it).
    shape: SharedShape,
    /// The object alone, when the hand may take it.
    own: Option<SharedShape>,
    aabb: Aabb,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("id", &self.id)
            .finish_non_exhaustive()
    }
}

impl Obstacle {
    fn new(id: u32, shape: SharedShape, own: Option<SharedShape>) -> Self {
        let aabb = shape.compute_aabb(&Pose::IDENTITY);
        Self {
            id,
            shape,
            own,
            aabb,
        }
    }
}

/// The surface of a superquadric in the world, sampled.
fn surface(sq: &Superquadric) -> Vec<Vec3> {
    let n = HULL_SAMPLES;
    let mut out = Vec::new();
    for i in 0..=n {
        let eta = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(i) / f64::from(n);
        for j in 0..(2 * n) {
            let omega = -std::f64::consts::PI + std::f64::consts::PI * f64::from(j) / f64::from(n);
            let local = surface_point_local(sq.a, sq.e1, sq.e2, eta, omega);
            out.push(
                sq.world_from_object
                    .transform_point(&nalgebra::Point3::from(local))
                    .coords,
            );
        }
    }
    out
}

fn hull(points: &[Vec3]) -> Option<SharedShape> {
    let pts: Vec<Vector> = points.iter().map(vector).collect();
    ConvexPolyhedron::from_convex_hull(&pts).map(SharedShape::new)
}

/// A scene object as an obstacle in the world frame (see the module's text).
fn object_obstacle(o: &SceneObject, plane_z: f64) -> Option<Obstacle> {
    let mut pts = if o.status == SceneObject::STATUS_FITTED {
        let sq = Superquadric::from_params(&retrieval_geometry::scene_object_params(o));
        surface(&sq)
    } else {
        let (lo, hi) = retrieval_geometry::scene_object_bbox(o);
        let mut c = Vec::new();
        for x in [lo.x, hi.x] {
            for y in [lo.y, hi.y] {
                c.push(Vec3::new(x, y, hi.z));
            }
        }
        c
    };
    if !pts.iter().all(|p| p.iter().all(|v| v.is_finite())) {
        return None;
    }
    let own = hull(&pts);
    let dropped: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p.x, p.y, plane_z)).collect();
    pts.extend(dropped);
    hull(&pts).map(|s| Obstacle::new(o.id, s, own))
}

/// One part of the robot.
#[derive(Clone)]
enum Part {
    /// An arm link: a capsule of `radius` from link frame `link - 1`'s
    /// origin to link frame `link`'s.
    Link {
        name: &'static str,
        link: usize,
        radius: f64,
    },
    /// A convex shape riding the tool frame at `local`.
    Tool {
        name: &'static str,
        shape: SharedShape,
        local: Iso3,
    },
}

impl Part {
    fn name(&self) -> &'static str {
        match self {
            Self::Link { name, .. } | Self::Tool { name, .. } => name,
        }
    }
}

const CARRIED: &str = "the carried object";

/// What a move would strike.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// The part of the robot ("the upper arm", "the fingers", "the carried object", ...).
    pub part: &'static str,
    /// The obstacle: a scene object's id, 0 for the table.
    pub object: u32,
    /// Where along the move, 0 to 1.
    pub at: f64,
}

impl std::fmt::Display for Hit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = if self.object == 0 {
            "the table".to_string()
        } else {
            format!("object {}", self.object)
        };
        write!(
            f,
            "{} would strike {what} at {:.0} % of the move",
            self.part,
            self.at * 100.0
        )
    }
}

/// The scene and the robot for screening the hand arm's moves.
#[derive(Clone)]
pub struct Screen {
    obstacles: Vec<Obstacle>,
    /// The scene's top, metres (the table's when it is empty).
    top: f64,
    parts: Vec<Part>,
    /// Distance kept from every obstacle, metres.
    pub clearance: f64,
    /// The arm's link radii (upper arm, forearm, wrist) and the hand.
    link_radii: Vec<f64>,
    hand: HandModel,
}

/// A free move that strikes nothing ([`Screen::free_path`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FreePath {
    /// The joints to go through, the move's end last.
    pub joints: Vec<Joints>,
    /// What the straight move would have struck, when it goes over the
    /// scene instead, and the height it goes over at (the tool, metres).
    pub avoided: Option<(Hit, f64)>,
}

impl std::fmt::Debug for Screen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Screen")
            .field("obstacles", &self.obstacles)
            .finish_non_exhaustive()
    }
}

impl Screen {
    /// The scene `scene` (the table spanning `table` `[x_min, x_max, y_min,
    /// y_max]` at its support plane), the arm's links of `link_radii`
    /// (upper arm, forearm, wrist), the hand `hand` open to `opening`.
    pub fn new(
        scene: &SceneObjects,
        table: [f64; 4],
        link_radii: &[f64],
        hand: &HandModel,
        opening: f64,
        clearance: f64,
    ) -> Self {
        let mut obstacles: Vec<Obstacle> = scene
            .objects
            .iter()
            .filter_map(|o| object_obstacle(o, scene.support_plane_z))
            .collect();
        // The table: a slab 5 cm thick under the support plane.
        let z = scene.support_plane_z;
        let mut corners = Vec::new();
        for x in [table[0], table[1]] {
            for y in [table[2], table[3]] {
                for zz in [z, z - 0.05] {
                    corners.push(Vec3::new(x, y, zz));
                }
            }
        }
        if let Some(slab) = hull(&corners) {
            obstacles.push(Obstacle::new(0, slab, None));
        }
        let top = obstacles
            .iter()
            .filter(|o| o.id != 0)
            .map(|o| o.aabb.maxs.z)
            .fold(scene.support_plane_z, f64::max);
        let mut s = Self {
            obstacles,
            top,
            parts: Vec::new(),
            clearance,
            link_radii: link_radii.to_vec(),
            hand: hand.clone(),
        };
        s.open_to(opening);
        s
    }

    /// The hand now open to `opening` (a preshape, a close, an open).
    pub fn open_to(&mut self, opening: f64) {
        let hand = &self.hand;
        let carried: Vec<Part> = self
            .parts
            .iter()
            .filter(|p| p.name() == CARRIED)
            .cloned()
            .collect();
        let names = ["the upper arm", "the forearm", "the wrist"];
        let mut parts: Vec<Part> = self
            .link_radii
            .iter()
            .enumerate()
            .take(3)
            .map(|(k, r)| Part::Link {
                name: names[k],
                link: k + 1,
                radius: *r,
            })
            .collect();
        // The wrist and palm down the tool axis (the tool frame is the wrist
        // centre, z towards the fingertips).
        parts.push(Part::Tool {
            name: "the palm",
            shape: SharedShape::new(Capsule::new(
                Vector::ZERO,
                Vector::new(0.0, 0.0, hand.palm_to_wrist),
                hand.palm_radius,
            )),
            local: Iso3::identity(),
        });
        // The fingers: the solid cylinder they sweep at this opening.
        let radius = (opening / 2.0 + hand.finger_thickness).max(hand.finger_width);
        let half = hand.finger_length / 2.0;
        parts.push(Part::Tool {
            name: "the fingers",
            // parry's cylinder stands along its y axis; the hand's is z.
            shape: SharedShape::new(Cylinder::new(half, radius)),
            local: Iso3::from_parts(
                nalgebra::Translation3::new(0.0, 0.0, hand.palm_to_wrist + half),
                nalgebra::UnitQuaternion::from_axis_angle(
                    &Vec3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                ),
            ),
        });
        parts.extend(carried);
        self.parts = parts;
    }

    /// The hand takes scene object `id`, the tool at `tool` (the grasp): from
    /// now on the object moves with the hand and is no obstacle.
    pub fn carry(&mut self, id: u32, tool: &Iso3) {
        let Some(k) = self.obstacles.iter().position(|o| o.id == id) else {
            return;
        };
        let o = self.obstacles.remove(k);
        // The object's shape is in the world: in the tool frame it rides at
        // the inverse of the grasp.
        if let Some(shape) = o.own {
            self.parts.push(Part::Tool {
                name: CARRIED,
                shape,
                local: tool.inverse(),
            });
        }
    }

    /// The hand let go of what it carried (at the drop-off: it left the scene).
    pub fn release(&mut self) {
        self.parts.retain(|p| p.name() != CARRIED);
    }

    /// The tool's height above which the hand and what it carries clear the
    /// scene by `clearance`: the scene's top plus the hand's length (and the
    /// carried object's reach below the tool).
    pub fn clear_height(&self) -> f64 {
        let below = self
            .parts
            .iter()
            .filter_map(|p| match p {
                Part::Tool { shape, local, .. } => {
                    let a = shape.compute_aabb(&pose(local));
                    Some(a.maxs.z.max(-a.mins.z))
                }
                Part::Link { .. } => None,
            })
            .fold(0.0, f64::max);
        self.top + below + 2.0 * self.clearance
    }

    /// The robot's parts at `q`: name, shape, pose, whether the table counts.
    fn placed(&self, arm: &Puma560, q: &Joints) -> Vec<(&'static str, SharedShape, Pose, bool)> {
        let links = arm.link_poses(q);
        let tool = arm.forward(q);
        let mut out = Vec::new();
        for part in &self.parts {
            match part {
                Part::Link { name, link, radius } => {
                    // Fixed in the later frame, whatever the joint angles.
                    let from = links[*link]
                        .inverse_transform_point(&links[link - 1].translation.vector.into())
                        .coords;
                    if from.norm() < 1e-6 {
                        continue;
                    }
                    let shape =
                        SharedShape::new(Capsule::new(vector(&from), Vector::ZERO, *radius));
                    // The arm's links stay far above the table.
                    out.push((*name, shape, pose(&links[*link]), false));
                }
                Part::Tool { name, shape, local } => {
                    out.push((*name, shape.clone(), pose(&(tool * local)), true));
                }
            }
        }
        out
    }

    /// Every (part, obstacle, distance) of the robot at `q` closer than the
    /// clearance, the obstacles in `touched` left out; those in `near`
    /// only when the robot touches them.
    fn hits_at(
        &self,
        arm: &Puma560,
        q: &Joints,
        near: &[u32],
        touched: &[u32],
    ) -> Vec<(&'static str, u32, f64)> {
        let mut out = Vec::new();
        for (name, shape, at, table) in self.placed(arm, q) {
            let aabb = shape.compute_aabb(&at).loosened(self.clearance);
            for o in &self.obstacles {
                if (o.id == 0 && !table) || touched.contains(&o.id) || !aabb.intersects(&o.aabb) {
                    continue;
                }
                let keep = if near.contains(&o.id) {
                    TOUCH
                } else {
                    self.clearance
                };
                let d = query::distance(&at, &*shape, &Pose::IDENTITY, &*o.shape)
                    .map_or(0.0, |d| d.distance);
                if d < keep {
                    out.push((name, o.id, d));
                }
            }
        }
        out
    }

    /// The first hit of the joint-interpolated move from `from` to `to`.
    /// Where the move starts or ends near something (the start of a guarded
    /// line the planner screened, the hand rising from the target), it may
    /// come that near on the way but not touch it; what the robot touches
    /// where the move starts (the open hand about the target after the
    /// enclosure line) it is leaving, and does not count.
    pub fn first_hit(&self, arm: &Puma560, from: &Joints, to: &Joints) -> Option<Hit> {
        let total: f64 = from.iter().zip(to).map(|(a, b)| (a - b).abs()).sum();
        if total < 1e-4 {
            return None;
        }
        let at_start = self.hits_at(arm, from, &[], &[]);
        let touched: Vec<u32> = at_start
            .iter()
            .filter(|h| h.2 < TOUCH)
            .map(|h| h.1)
            .collect();
        let mut near: Vec<u32> = at_start.iter().map(|h| h.1).collect();
        near.extend(self.hits_at(arm, to, &[], &touched).iter().map(|h| h.1));
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((total * REACH / self.clearance.max(1e-3)).ceil() as usize).max(1);
        for k in 1..=n {
            #[allow(clippy::cast_precision_loss)]
            let s = k as f64 / n as f64;
            let q: Joints = std::array::from_fn(|i| from[i] + (to[i] - from[i]) * s);
            if let Some((part, object, _)) = self.hits_at(arm, &q, &near, &touched).first() {
                return Some(Hit {
                    part,
                    object: *object,
                    at: s,
                });
            }
        }
        None
    }

    /// A free move from `from` to `to` that strikes nothing: the straight
    /// joint interpolation when it is clear, else a detour over the scene
    /// (straight up to a clear height, across, straight down), the height
    /// raised in 10 cm steps up to three times; the straight move's hit
    /// when no detour is clear either.
    pub fn free_path(
        &self,
        arm: &Puma560,
        from: &Joints,
        to: &Joints,
        wrist_margin: f64,
    ) -> Result<FreePath, String> {
        let Some(hit) = self.first_hit(arm, from, to) else {
            return Ok(FreePath {
                joints: vec![*to],
                avoided: None,
            });
        };
        let (a, b) = (arm.forward(from), arm.forward(to));
        let base = self.clear_height();
        let mut why = Vec::new();
        for k in 0..3 {
            let h = base + 0.1 * f64::from(k);
            let raise = |t: &Iso3| {
                let mut u = *t;
                u.translation.z = u.translation.z.max(h);
                u
            };
            let (up_a, up_b) = (raise(&a), raise(&b));
            let qa = match arm.inverse(&up_a, from, wrist_margin) {
                Ok(q) => q,
                Err(e) => {
                    why.push(format!("{h:.2} m: {e}"));
                    continue;
                }
            };
            let qb = match arm.inverse(&up_b, &qa, wrist_margin) {
                Ok(q) => q,
                Err(e) => {
                    why.push(format!("{h:.2} m: {e}"));
                    continue;
                }
            };
            let legs = [(*from, qa), (qa, qb), (qb, *to)];
            match legs.iter().find_map(|(x, y)| self.first_hit(arm, x, y)) {
                None => {
                    let mut joints = vec![qa, qb, *to];
                    joints
                        .dedup_by(|x, y| x.iter().zip(y.iter()).all(|(u, v)| (u - v).abs() < 1e-9));
                    let over = arm.forward(&joints[0]).translation.z;
                    return Ok(FreePath {
                        joints,
                        avoided: Some((hit, over)),
                    });
                }
                Some(h2) => why.push(format!("over at {h:.2} m: {h2}")),
            }
        }
        Err(format!(
            "{hit}, and no detour over the scene is clear ({})",
            why.join("; ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::puma560::tool_down;

    const LINKS: [f64; 3] = [0.07, 0.06, 0.045];
    const TABLE: [f64; 4] = [-0.3, 0.3, -0.3, 0.3];

    fn arm() -> Puma560 {
        crate::queue::hand_arm(&[0.0, -0.65, 0.35, 0.0])
    }

    fn block(id: u32, x: f64, y: f64, half: [f64; 3]) -> SceneObject {
        SceneObject {
            id,
            status: SceneObject::STATUS_FITTED,
            x,
            y,
            z: half[2],
            a1: half[0],
            a2: half[1],
            a3: half[2],
            e1: 0.1,
            e2: 0.1,
            ..Default::default()
        }
    }

    fn scene(objects: Vec<SceneObject>) -> SceneObjects {
        SceneObjects {
            objects,
            ..Default::default()
        }
    }

    fn screen(objects: Vec<SceneObject>) -> Screen {
        Screen::new(
            &scene(objects),
            TABLE,
            &LINKS,
            &HandModel::default(),
            0.08,
            0.01,
        )
    }

    /// The safe joints and those above (x, y) at height z, tool down.
    fn ends(x: f64, y: f64, z: f64) -> (Joints, Joints) {
        let a = arm();
        let safe = a
            .safe_joints(Vec3::new(0.0, -0.25, 0.6), 0.05)
            .expect("safe");
        let to = a
            .inverse(&tool_down(Vec3::new(x, y, z), 0.0), &safe, 0.05)
            .expect("reachable");
        (safe, to)
    }

    /// Where the tool is halfway along the joint-interpolated move.
    fn midway(from: &Joints, to: &Joints) -> Vec3 {
        let q: Joints = std::array::from_fn(|i| (from[i] + to[i]) / 2.0);
        arm().forward(&q).translation.vector
    }

    #[test]
    fn a_move_over_an_empty_table_goes_straight() {
        let (from, to) = ends(0.1, 0.1, 0.35);
        let s = screen(Vec::new());
        assert_eq!(s.first_hit(&arm(), &from, &to), None);
        assert_eq!(
            s.free_path(&arm(), &from, &to, 0.05),
            Ok(FreePath {
                joints: vec![to],
                avoided: None
            })
        );
    }

    #[test]
    fn a_tall_object_in_the_way_is_struck_and_the_detour_over_it_clears_it() {
        let (from, to) = ends(0.15, 0.15, 0.4);
        let m = midway(&from, &to);
        // A block under the midpoint, its top 2 cm into the fingers' reach.
        let top = m.z - 0.19 + 0.02;
        let s = screen(vec![block(7, m.x, m.y, [0.04, 0.04, top / 2.0])]);
        let hit = s.first_hit(&arm(), &from, &to).expect("struck");
        assert_eq!(hit.object, 7, "{hit}");
        let detour = s.free_path(&arm(), &from, &to, 0.05).expect("a detour");
        assert_eq!(detour.avoided.as_ref().map(|a| &a.0), Some(&hit));
        let path = detour.joints;
        assert!(path.len() >= 2, "{path:?}");
        assert_eq!(path.last(), Some(&to));
        let mut at = from;
        for q in &path {
            assert_eq!(s.first_hit(&arm(), &at, q), None, "leg to {q:?}");
            at = *q;
        }
        // Over it: every waypoint but the last at the clear height or higher.
        for q in &path[..path.len() - 1] {
            assert!(arm().forward(q).translation.z >= s.clear_height() - 1e-6);
        }
    }

    #[test]
    fn an_object_the_arm_cannot_pass_over_is_refused_with_what_strikes_it() {
        let (from, to) = ends(0.15, 0.15, 0.4);
        let m = midway(&from, &to);
        // Taller than the arm reaches over.
        let s = screen(vec![block(3, m.x, m.y, [0.08, 0.08, 0.6])]);
        let e = s.free_path(&arm(), &from, &to, 0.05).expect_err("refused");
        assert!(e.contains("object 3") && e.contains("no detour"), "{e}");
    }

    #[test]
    fn the_carried_object_is_screened_with_the_hand_and_is_no_obstacle_itself() {
        let a = arm();
        let (from, to) = ends(0.15, 0.15, 0.4);
        // Held 15 cm below the tool (a long object hanging below the fingers).
        let grasp = a.forward(&from);
        let held = {
            let c = grasp.translation.vector - Vec3::new(0.0, 0.0, 0.25);
            block(5, c.x, c.y, [0.02, 0.02, 0.06])
        };
        let mut held = held;
        held.z = grasp.translation.z - 0.25;
        let m = midway(&from, &to);
        // A low neighbour the hand alone clears but the carried object does not.
        let top = m.z - 0.25 - 0.06 + 0.02;
        let neighbour = block(8, m.x, m.y, [0.04, 0.04, top / 2.0]);
        let mut s = screen(vec![held, neighbour]);
        s.carry(5, &grasp);
        let hit = s.first_hit(&a, &from, &to).expect("struck");
        assert_eq!((hit.part, hit.object), (CARRIED, 8), "{hit}");
        s.release();
        assert_eq!(s.first_hit(&a, &from, &to), None);
    }

    #[test]
    fn what_the_hand_is_near_at_the_start_does_not_stop_it_leaving() {
        let a = arm();
        let (_, at) = ends(0.0, 0.0, 0.25);
        let tool = a.forward(&at).translation.vector;
        // The fingers about an object, as at the end of an enclosure line.
        let target = block(2, tool.x, tool.y, [0.03, 0.03, (tool.z - 0.14) / 2.0]);
        let s = screen(vec![target]);
        assert!(!s.hits_at(&a, &at, &[], &[]).is_empty());
        let (_, up) = ends(0.0, 0.0, 0.45);
        assert_eq!(s.first_hit(&a, &at, &up), None);
    }

    #[test]
    fn a_move_may_end_near_what_it_was_sent_near_but_not_touch_it() {
        let a = arm();
        let (from, to) = ends(0.05, 0.05, 0.4);
        let tool = a.forward(&to).translation.vector;
        // The fingertips end 5 mm above the block's top (the start of a guarded line).
        let near = block(
            4,
            tool.x,
            tool.y,
            [0.03, 0.03, (tool.z - 0.19 - 0.005) / 2.0],
        );
        let s = screen(vec![near]);
        assert!(
            !s.hits_at(&a, &to, &[], &[]).is_empty(),
            "within the clearance at the end"
        );
        assert_eq!(s.first_hit(&a, &from, &to), None);
        // 5 mm into it at the end: touched on the way in, refused.
        let into = block(
            4,
            tool.x,
            tool.y,
            [0.03, 0.03, (tool.z - 0.19 + 0.005) / 2.0],
        );
        let s = screen(vec![into]);
        assert_eq!(s.first_hit(&a, &from, &to).map(|h| h.object), Some(4));
    }
}
