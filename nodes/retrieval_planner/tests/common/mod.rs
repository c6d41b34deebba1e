//! What the planner's integration tests share: the shipped scenes as the
//! planner sees them, and the hand's resting wrist.

use retrieval_geometry::{Iso3, Vec3};
use retrieval_planner::PlannerObject;

/// A shipped scene's true objects as fitted superquadrics.
pub fn scene(name: &str) -> Vec<PlannerObject> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    let objects = scene_sim::scene::SceneFile::load(&path)
        .expect("scene")
        .objects()
        .expect("objects");
    objects
        .iter()
        .map(|o| PlannerObject {
            obstacle: None,
            top_only: false,
            id: o.id,
            fitted: true,
            params: o.sq.params(),
            bbox: o.sq.world_aabb(),
        })
        .collect()
}

/// An unidentified region (avoided by its bounding box, never pushed): the
/// box from `lo` to `hi` in the plane, from the table up to `top`.
#[allow(dead_code)]
pub fn unidentified(id: u32, lo: [f64; 2], hi: [f64; 2], top: f64) -> PlannerObject {
    PlannerObject {
        obstacle: None,
        top_only: false,
        id,
        fitted: false,
        params: [0.0; 11],
        bbox: (Vec3::new(lo[0], lo[1], 0.0), Vec3::new(hi[0], hi[1], top)),
    }
}

/// The hand's wrist at rest, tool down above the near edge of the table.
pub fn wrist() -> Iso3 {
    retrieval_geometry::puma560::tool_down(Vec3::new(0.0, -0.3, 0.4), 0.0)
}

/// The objects with `ids` moved by `by` (in the table's plane), as a push
/// moves them.
#[allow(dead_code)]
pub fn shifted(objects: &[PlannerObject], ids: &[u32], by: Vec3) -> Vec<PlannerObject> {
    objects
        .iter()
        .map(|o| {
            let mut o = o.clone();
            if ids.contains(&o.id) {
                o.params[0] += by.x;
                o.params[1] += by.y;
                o.bbox.0 += by;
                o.bbox.1 += by;
            }
            o
        })
        .collect()
}
