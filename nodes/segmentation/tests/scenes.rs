//! Segmentation and fitting on the simulator's scenes, scanned in process
//! with the same code the nodes run (the image coordinator's decomposition,
//! the simulator's stripe renderer, GUS's assembly), against ground truth.

use gus::{Assembler, SubscanGeometry};
use image_coordinator::{Params as CoordParams, RegionRequest, decompose};
use retrieval_geometry::{Iso3, SplitMix64};
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::{SensorNoise, StripeRenderer};
use segmentation::Params;
use segmentation::merge::RangeImage;
use segmentation::pipeline::{Segmentation, segment};

fn scene(name: &str) -> Vec<WorldObject> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    SceneFile::load(&path)
        .expect("scene")
        .objects()
        .expect("objects")
}

fn scan_and_segment(objects: &[WorldObject], size: f64) -> Segmentation {
    let cp = CoordParams::default();
    let req = RegionRequest {
        world_from_region: Iso3::identity(),
        length_x: size,
        length_y: size,
        rows: 0,
        cols: 0,
        velocity: 0.04,
        directions: 2,
    };
    let plans = decompose(&req, &cp.scanner, &cp.limits()).expect("plans");
    let renderer = StripeRenderer::new(cp.scanner.clone(), SensorNoise::default());
    let mut rng = SplitMix64::new(3);
    let images: Vec<RangeImage> = plans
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
        .collect();
    segment(&images, &Iso3::identity(), size, size, &Params::default())
}

/// Nearest fitted object to each true one: (centroid error, size error, yaw error in degrees).
fn errors(seg: &Segmentation, truth: &[WorldObject]) -> Vec<(f64, f64, f64)> {
    truth
        .iter()
        .map(|t| {
            let tp = t.sq.params();
            let best = seg
                .objects
                .iter()
                .filter(|o| o.fitted)
                .min_by(|a, b| {
                    let d = |o: &segmentation::pipeline::SegObject| {
                        (o.sq.world_from_object.translation.vector
                            - t.sq.world_from_object.translation.vector)
                            .norm()
                    };
                    d(a).total_cmp(&d(b))
                })
                .expect("a fitted object");
            let bp = best.sq.params();
            let centre = (best.sq.world_from_object.translation.vector
                - t.sq.world_from_object.translation.vector)
                .norm();
            // Sizes compared as sorted semi-axes (the labelling of axes may differ).
            let mut a = [bp[6], bp[7], bp[8]];
            let mut b = [tp[6], tp[7], tp[8]];
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            let size = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            // Yaw of the major horizontal axis, modulo pi.
            let major = |sq: &retrieval_geometry::Superquadric| {
                let r = sq.world_from_object.rotation.to_rotation_matrix();
                let m = r.matrix();
                let k = (0..3)
                    .filter(|&k| m[(2, k)].abs() < 0.5)
                    .max_by(|&i, &j| sq.a[i].total_cmp(&sq.a[j]))
                    .unwrap_or(0);
                m[(1, k)].atan2(m[(0, k)])
            };
            let mut dy = (major(&best.sq) - major(&t.sq)).rem_euclid(std::f64::consts::PI);
            if dy > std::f64::consts::FRAC_PI_2 {
                dy = std::f64::consts::PI - dy;
            }
            (centre, size, dy.to_degrees())
        })
        .collect()
}

#[test]
fn three_separated_objects_are_found_and_fitted() {
    let truth = scene("three_separated");
    let seg = scan_and_segment(&truth, 0.26);
    let fitted = seg.objects.iter().filter(|o| o.fitted).count();
    println!(
        "three_separated: {} objects ({fitted} fitted), {} speckles rejected, {:?}",
        seg.objects.len(),
        seg.speckles,
        seg.timings
    );
    assert_eq!(seg.objects.len(), 3);
    assert_eq!(fitted, 3);
    for (i, (c, s, y)) in errors(&seg, &truth).iter().enumerate() {
        println!(
            "  object {}: centroid {:.2} mm, size {:.2} mm, yaw {:.2} deg",
            i + 1,
            c * 1e3,
            s * 1e3,
            y
        );
        assert!(*c < 3e-3 && *s < 3e-3, "object {}: {c} {s}", i + 1);
        // The cylinder (object 2) has no yaw.
        if i != 1 {
            assert!(*y < 3.0, "object {}: yaw {y}", i + 1);
        }
    }
}

#[test]
fn objects_in_contact_are_one_region_and_the_split_separates_them() {
    let truth = scene("contact_pair");
    let seg = scan_and_segment(&truth, 0.2);
    println!(
        "contact_pair: {:?}",
        seg.objects
            .iter()
            .map(|o| (o.id, o.fitted, o.quality, o.split_from))
            .collect::<Vec<_>>()
    );
    assert!(seg.regions_found >= 1);
    let fitted: Vec<_> = seg.objects.iter().filter(|o| o.fitted).collect();
    assert_eq!(fitted.len(), 2, "both boxes fitted after the split");
    assert!(
        fitted.iter().all(|o| o.split_from > 0),
        "they came from one region"
    );
    for (c, s, _) in errors(&seg, &truth) {
        assert!(c < 4e-3 && s < 4e-3, "{c} {s}");
    }
}

#[test]
fn the_demo_scene_with_a_lying_cylinder_is_fitted() {
    let truth = scene("demo");
    let seg = scan_and_segment(&truth, 0.3);
    println!(
        "demo: {:?}",
        seg.objects
            .iter()
            .map(|o| (o.id, o.fitted, o.quality, o.split_from))
            .collect::<Vec<_>>()
    );
    assert_eq!(seg.objects.iter().filter(|o| o.fitted).count(), 5);
    for (c, s, _) in errors(&seg, &truth) {
        assert!(c < 4e-3 && s < 4e-3, "{c} {s}");
    }
}
