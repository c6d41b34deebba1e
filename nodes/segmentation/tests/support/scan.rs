//! Scanning a shipped scene in process with the code the nodes run: the
//! image coordinator's decomposition, the simulator's stripe renderer and
//! GUS's assembly. Shared by the scene tests and the speed benchmark.

use gus::{Assembler, SubscanGeometry};
use image_coordinator::{Params as CoordParams, RegionRequest, decompose};
use retrieval_geometry::{Iso3, SplitMix64};
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::{SensorNoise, StripeRenderer};
use segmentation::merge::RangeImage;

/// The objects of `config/scenes/<name>.yaml`.
pub fn scene(name: &str) -> Vec<WorldObject> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    SceneFile::load(&path)
        .expect("scene")
        .objects()
        .expect("objects")
}

/// The range images of a `size` x `size` region around the origin scanned from two directions.
pub fn scan(objects: &[WorldObject], size: f64) -> Vec<RangeImage> {
    scan_covering(objects, size, 0.0)
}

/// The same with tops covered up to `imaging_height` (0: the default).
pub fn scan_covering(objects: &[WorldObject], size: f64, imaging_height: f64) -> Vec<RangeImage> {
    let cp = CoordParams::default();
    let req = RegionRequest {
        world_from_region: Iso3::identity(),
        length_x: size,
        length_y: size,
        rows: 0,
        cols: 0,
        velocity: 0.04,
        directions: 2,
        imaging_height,
    };
    let plans = decompose(&req, &cp.scanner, &cp.limits()).expect("plans");
    let renderer = StripeRenderer::new(cp.scanner.clone(), SensorNoise::default());
    let mut rng = SplitMix64::new(3);
    plans
        .iter()
        .map(|p| {
            let g = SubscanGeometry {
                world_from_image: p.world_from_image,
                resolution_x: p.resolution_x,
                resolution_y: p.resolution_y,
                columns: p.columns as usize,
                rows: p.frames_expected as usize,
            };
            let mut asm = Assembler::new(g.clone(), cp.scanner.clone(), true, 40);
            for k in 0..p.frames_expected {
                let t = p.start_head.translation.vector
                    + p.scan_direction * (f64::from(k) * p.resolution_y);
                let pose = Iso3::from_parts(t.into(), p.start_head.rotation);
                let img = renderer.render(objects, 0.0, &pose, &mut rng);
                asm.add_frame(&img, renderer.camera().width, &pose)
                    .expect("frame");
            }
            RangeImage {
                world_from_image: g.world_from_image,
                res_x: g.resolution_x,
                res_y: g.resolution_y,
                width: g.columns,
                height: g.rows,
                data: asm.data,
            }
        })
        .collect()
}
