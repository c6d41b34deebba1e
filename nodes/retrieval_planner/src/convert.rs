//! Conversions between the messages and the planner's domain types.

use retrieval_geometry::{Iso3, Vec3, pose_from_iso};
use retrieval_msgs::geometry_msgs::{Point, Pose, Vector3};
use retrieval_msgs::msg::{GraspPlan, HandPreshape, RejectedCandidate, SceneObject, SceneObjects};
use retrieval_msgs::srv::PlanGraspRequest;
use retrieval_msgs::std_msgs::{ColorRGBA, Header};
use retrieval_msgs::visualization_msgs::{Marker, MarkerArray};

use crate::PlannerObject;
use crate::plan::PlanOutcome;

/// The planner's view of a plan request: its scene, with the caller's
/// obstacles (ids and reasons, paired in order; a missing reason reads
/// "excluded by the caller") and the objects to be taken from the top only.
pub fn planner_objects(req: &PlanGraspRequest) -> Vec<PlannerObject> {
    let (obstacle_ids, obstacle_reasons) = (&req.obstacle_ids, &req.obstacle_reasons);
    let mut objects: Vec<PlannerObject> = req
        .scene
        .objects
        .iter()
        .map(|o: &SceneObject| PlannerObject {
            obstacle: None,
            top_only: false,
            id: o.id,
            fitted: o.status == SceneObject::STATUS_FITTED,
            params: retrieval_geometry::scene_object_params(o),
            bbox: retrieval_geometry::scene_object_bbox(o),
        })
        .collect();
    for o in &mut objects {
        if let Some(k) = obstacle_ids.iter().position(|id| *id == o.id) {
            o.obstacle = Some(
                obstacle_reasons
                    .get(k)
                    .filter(|r| !r.is_empty())
                    .cloned()
                    .unwrap_or_else(|| "excluded by the caller".into()),
            );
        }
        o.top_only = req.top_only_ids.contains(&o.id);
    }
    objects
}

/// A header with the scene's stamp: a plan and its markers carry the time
/// of the data they were made from (REP-118), so a reader pairs them with it.
fn stamped(scene: &SceneObjects, frame: &str) -> Header {
    Header {
        stamp: scene.header.stamp.clone(),
        frame_id: frame.to_string(),
    }
}

/// The plan message of an outcome.
pub fn plan_message(out: &PlanOutcome, scene: &SceneObjects, frame: &str) -> GraspPlan {
    let rejected = out
        .rejected
        .iter()
        .map(|r| RejectedCandidate {
            object_id: r.object_id,
            grasp_type: r.grasp.map_or(0, |g| g.code()),
            approach: r.approach.code(),
            reason: r.reason.clone(),
        })
        .collect();
    let mut msg = GraspPlan {
        header: stamped(scene, frame),
        set_id: scene.set_id,
        rejected,
        ..Default::default()
    };
    if let Some(c) = &out.chosen {
        msg.graspable = true;
        msg.object_id = c.object_id;
        msg.grasp_type = c.grasp.code();
        msg.approach = c.approach.code();
        msg.pre_grasp_pose = pose_from_iso(&c.pre_grasp);
        msg.grasp_pose = pose_from_iso(&c.grasp_pose);
        msg.lift_pose = pose_from_iso(&c.lift);
        msg.preshape = HandPreshape {
            spread: c.spread,
            aperture: c.aperture,
            closing_width: c.closing_width,
        };
        msg.transport_height = c.transport_height;
        msg.stability = c.stability;
        msg.stratum = c.stratum;
        msg.group = c.group;
        msg.hull_layer = c.hull_layer;
        msg.hull_angle = c.hull_angle;
    } else if let Some(Ok(push)) = &out.push {
        msg.push = true;
        msg.object_id = push.object_id;
        msg.grasp_type = GraspPlan::GRASP_PINCH;
        msg.approach = GraspPlan::APPROACH_TOP;
        msg.pre_grasp_pose = pose_from_iso(&push.start);
        msg.grasp_pose = pose_from_iso(&push.end);
        msg.lift_pose = pose_from_iso(&push.lift);
        msg.preshape = HandPreshape {
            spread: 0.0,
            aperture: push.aperture,
            closing_width: 0.0,
        };
        msg.transport_height = push.lift.translation.z;
        msg.push_along_ids.clone_from(&push.along);
        msg.push_distance = push.distance;
        msg.expected_gap = push.expected_gap;
    }
    msg
}

fn point(x: f64, y: f64, z: f64) -> Point {
    Point { x, y, z }
}

/// RViz markers: the hull of every group (one colour per stratum), the
/// chosen grasp's finger boxes and its approach arrow.
pub fn markers(out: &PlanOutcome, scene: &SceneObjects, frame: &str) -> MarkerArray {
    let centre = |id: u32| {
        scene
            .objects
            .iter()
            .find(|o| o.id == id)
            .map(|o| (o.x, o.y, o.z))
    };
    let palette = [
        (1.0, 0.3, 0.2),
        (1.0, 0.8, 0.1),
        (0.3, 0.8, 0.3),
        (0.2, 0.6, 1.0),
        (0.7, 0.4, 1.0),
    ];
    let mut markers = vec![Marker {
        header: stamped(scene, frame),
        ns: "plan".into(),
        action: Marker::DELETEALL,
        ..Default::default()
    }];
    let mut id = 0;
    let base = |ns: &str, id: i32, t: i32, color: (f32, f32, f32)| Marker {
        header: stamped(scene, frame),
        ns: ns.into(),
        id,
        r#type: t,
        action: Marker::ADD,
        pose: Pose {
            orientation: retrieval_msgs::geometry_msgs::Quaternion {
                w: 1.0,
                ..Default::default()
            },
            ..Default::default()
        },
        scale: Vector3 {
            x: 0.003,
            y: 0.003,
            z: 0.003,
        },
        color: ColorRGBA::rgba(color.0, color.1, color.2, 1.0),
        ..Default::default()
    };
    for (si, groups) in out.hulls.iter().enumerate() {
        let (r, g, b) = palette[si % palette.len()];
        for layers in groups {
            for hull in layers {
                let mut m = base("hulls", id, Marker::LINE_STRIP, (r, g, b));
                id += 1;
                m.points = hull
                    .iter()
                    .chain(hull.first())
                    .filter_map(|&i| centre(i))
                    .map(|(x, y, _)| point(x, y, scene.support_plane_z + 0.002))
                    .collect();
                if m.points.len() >= 2 {
                    markers.push(m);
                }
            }
        }
    }
    if let Some(c) = &out.chosen {
        for b in &c.finger_boxes {
            let mut m = base("fingers", id, Marker::LINE_STRIP, (0.1, 0.1, 0.1));
            id += 1;
            let corners = b.corners();
            m.points = corners
                .iter()
                .chain(corners.first())
                .map(|p| point(p.x, p.y, b.z.1))
                .collect();
            markers.push(m);
        }
        let mut arrow = base("approach", id, Marker::ARROW, (0.9, 0.1, 0.9));
        arrow.scale = Vector3 {
            x: 0.005,
            y: 0.01,
            z: 0.01,
        };
        let (a, g) = (
            c.pre_grasp.translation.vector,
            c.grasp_pose.translation.vector,
        );
        arrow.points = vec![point(a.x, a.y, a.z), point(g.x, g.y, g.z)];
        markers.push(arrow);
    } else if let Some(Ok(push)) = &out.push {
        for b in &push.sweep {
            let mut m = base("push_sweep", id, Marker::LINE_STRIP, (0.1, 0.1, 0.1));
            id += 1;
            let corners = b.corners();
            m.points = corners
                .iter()
                .chain(corners.first())
                .map(|p| point(p.x, p.y, b.z.0))
                .collect();
            markers.push(m);
        }
        if let Some((x, y, z)) = centre(push.object_id) {
            let mut arrow = base("push", id, Marker::ARROW, (0.9, 0.1, 0.9));
            arrow.scale = Vector3 {
                x: 0.005,
                y: 0.01,
                z: 0.01,
            };
            let d = push.direction * push.distance;
            arrow.points = vec![point(x, y, z), point(x + d.x, y + d.y, z)];
            markers.push(arrow);
        }
    }
    MarkerArray { markers }
}

/// A wrist pose from a message, or the hand arm's resting pose (tool down
/// above the near edge of the table) when it is not finite.
pub fn wrist_from(p: &Pose) -> Iso3 {
    if retrieval_geometry::pose_is_finite(p)
        && (p.orientation.w != 0.0
            || p.orientation.x != 0.0
            || p.orientation.y != 0.0
            || p.orientation.z != 0.0)
    {
        retrieval_geometry::iso_from_pose(p)
    } else {
        retrieval_geometry::puma560::tool_down(Vec3::new(0.0, -0.3, 0.4), 0.0)
    }
}
