//! Segmentation and fitting on the simulator's scenes, scanned in process
//! with the same code the nodes run (the image coordinator's decomposition,
//! the simulator's stripe renderer, GUS's assembly), against ground truth.

#[path = "support/scan.rs"]
mod support;

use retrieval_geometry::Iso3;
use scene_sim::scene::WorldObject;
use segmentation::Params;
use segmentation::pipeline::{Segmentation, segment};
use support::scene;

fn scan_and_segment(objects: &[WorldObject], size: f64) -> Segmentation {
    let images = support::scan(objects, size);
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

/// Scans `name` (two objects in contact, one region after thresholding) and
/// checks that the split gives both objects, fitted, within 4 mm.
fn assert_split_into_two(name: &str) {
    let truth = scene(name);
    let seg = scan_and_segment(&truth, 0.2);
    println!(
        "{name}: {:?}",
        seg.objects
            .iter()
            .map(|o| (o.id, o.fitted, o.quality, o.split_from))
            .collect::<Vec<_>>()
    );
    assert!(seg.regions_found >= 1);
    let fitted: Vec<_> = seg.objects.iter().filter(|o| o.fitted).collect();
    assert_eq!(fitted.len(), 2, "both objects fitted after the split");
    assert!(
        fitted.iter().all(|o| o.split_from > 0),
        "they came from one region"
    );
    for (c, s, _) in errors(&seg, &truth) {
        assert!(c < 4e-3 && s < 4e-3, "{c} {s}");
    }
}

#[test]
fn objects_in_contact_are_one_region_and_the_split_separates_them() {
    // Different heights: split at the height edge.
    assert_split_into_two("contact_pair");
}

#[test]
fn touching_objects_of_the_same_height_are_split_at_the_waist() {
    // Same height, different widths: split at the silhouette's step.
    assert_split_into_two("contact_equal");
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

/// Scene "above_the_volume": a bottle 178 mm tall (above the 172 mm imaging
/// volume), a rod 164 mm tall at the seam of two default strips, a box.
/// The default scan misses the bottle's top and splits the rod's, yet its
/// highest surface reaches the volume's top (what makes the motion
/// coordinator look higher); the scan covering 222 mm (a second layer 50 mm
/// up) fits both whole.
#[test]
fn tops_above_the_volume_are_missed_by_default_and_seen_whole_from_a_raised_layer() {
    let truth = scene("above_the_volume");
    let describe = |seg: &Segmentation| {
        seg.objects
            .iter()
            .map(|o| {
                let c = o.sq.world_from_object.translation.vector;
                format!(
                    "#{} {} ({:.3}, {:.3}) top {:.1} mm",
                    o.id,
                    if o.fitted { "fitted" } else { "unidentified" },
                    c.x,
                    c.y,
                    o.bbox.1.z * 1e3
                )
            })
            .collect::<Vec<_>>()
    };
    let near = |seg: &Segmentation, x: f64, y: f64| -> Vec<(bool, f64)> {
        seg.objects
            .iter()
            .filter(|o| {
                let c = o.sq.world_from_object.translation.vector;
                (c.x - x).hypot(c.y - y) < 0.03
            })
            .map(|o| (o.fitted, o.bbox.1.z))
            .collect()
    };
    let low = segment(
        &support::scan(&truth, 0.3),
        &Iso3::identity(),
        0.3,
        0.3,
        &Params::default(),
    );
    println!(
        "default: highest surface {:.1} mm; {:?}",
        low.highest_surface * 1e3,
        describe(&low)
    );
    assert!(
        low.highest_surface > 0.160 && low.highest_surface < 0.176,
        "{}",
        low.highest_surface
    );
    assert!(
        near(&low, -0.06, -0.03).iter().all(|(_, top)| *top < 0.175),
        "the bottle's top is beyond the volume"
    );
    let high = segment(
        &support::scan_covering(&truth, 0.3, 0.222),
        &Iso3::identity(),
        0.3,
        0.3,
        &Params::default(),
    );
    println!(
        "covering 222 mm: highest surface {:.1} mm; {:?}",
        high.highest_surface * 1e3,
        describe(&high)
    );
    assert!(
        (high.highest_surface - 0.178).abs() < 3e-3,
        "{}",
        high.highest_surface
    );
    for (x, y, top) in [
        (-0.06, -0.03, 0.178),
        (0.05, -0.055, 0.164),
        (0.04, 0.06, 0.04),
    ] {
        let found = near(&high, x, y);
        assert!(
            found.len() == 1 && found[0].0 && (found[0].1 - top).abs() < 4e-3,
            "at ({x}, {y}): {found:?}"
        );
    }
    assert_eq!(high.objects.len(), 3);
}
