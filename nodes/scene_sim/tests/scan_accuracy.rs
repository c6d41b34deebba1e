//! The simulated scanner and GUS's assembly together, against the
//! simulator's ground truth: valid pixels lie on the true surface within the
//! resolution, no-return pixels appear where the geometry hides the surface,
//! opposite scans fill each other's holes, the Y resolution follows the
//! velocity, and the projection correction beats the orthographic assumption
//! on tall objects.

use gus::{Assembler, SubscanGeometry};
use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, SplitMix64, Vec3};
use scene_sim::scanner_arm::frames_for_line;
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::{SensorNoise, StripeRenderer, true_height};

fn scene(name: &str) -> Vec<WorldObject> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    SceneFile::load(&path)
        .expect("scene")
        .objects()
        .expect("objects")
}

/// One subscan along +y (dir = 1) or -y (dir = -1) centred on x = `cx`,
/// covering y in [-half, half]; returns the range image and its geometry.
fn subscan(
    objects: &[WorldObject],
    noise: SensorNoise,
    correction: bool,
    cx: f64,
    half: f64,
    dir: f64,
    velocity: f64,
) -> (Vec<f32>, SubscanGeometry) {
    let head = ScannerHead::default();
    let rate = 60.0;
    let length = 2.0 * half;
    let n = frames_for_line(length, velocity, rate);
    let rot = if dir > 0.0 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI)
    };
    // Image frame: x across (head x), y along the motion, origin at the start corner on the plane.
    let start_centre = Vec3::new(cx, -half * dir, 0.0);
    let world_from_image = Iso3::from_parts(Translation3::from(start_centre), rot)
        * Iso3::translation(-head.width / 2.0, 0.0, 0.0);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let geometry = SubscanGeometry {
        world_from_image,
        resolution_x: head.resolution_x(),
        resolution_y: velocity / rate,
        columns: head.columns as usize,
        rows: n as usize,
    };
    let renderer = StripeRenderer::new(head.clone(), noise);
    let mut asm = Assembler::new(geometry.clone(), head.clone(), correction, 40);
    let mut rng = SplitMix64::new(11);
    let cam = *renderer.camera();
    for k in 0..n {
        let centre =
            start_centre + rot * Vec3::new(0.0, f64::from(k) * velocity / rate, head.standoff);
        let world_from_head = Iso3::from_parts(Translation3::from(centre), rot);
        let img = renderer.render(objects, 0.0, &world_from_head, &mut rng);
        asm.add_frame(&img, cam.width, &world_from_head)
            .expect("frame fits");
    }
    (asm.data, geometry)
}

fn pixel_world(g: &SubscanGeometry, u: usize, v: usize) -> Vec3 {
    #[allow(clippy::cast_precision_loss)]
    let p = Vec3::new(
        (u as f64 + 0.5) * g.resolution_x,
        v as f64 * g.resolution_y,
        0.0,
    );
    g.world_from_image.transform_point(&p.into()).coords
}

/// Fraction of valid pixels whose height is within `tol` of the truth, away
/// from height edges (where a pixel straddles two surfaces), and the median error.
fn accuracy(
    objects: &[WorldObject],
    img: &[f32],
    g: &SubscanGeometry,
    tol: f64,
) -> (f64, f64, usize) {
    let mut errs = Vec::new();
    for v in 0..g.rows {
        for u in 0..g.columns {
            let h = img[v * g.columns + u];
            if !h.is_finite() {
                continue;
            }
            let p = pixel_world(g, u, v);
            let t = true_height(objects, 0.0, p.x, p.y);
            let near_edge = [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]
                .iter()
                .any(|(dx, dy)| {
                    (true_height(objects, 0.0, p.x + dx * 1e-3, p.y + dy * 1e-3) - t).abs() > 2e-3
                });
            if !near_edge {
                errs.push((f64::from(h) - t).abs());
            }
        }
    }
    errs.sort_by(f64::total_cmp);
    #[allow(clippy::cast_precision_loss)]
    let within = errs.iter().filter(|e| **e <= tol).count() as f64 / errs.len() as f64;
    (within, errs[errs.len() / 2], errs.len())
}

fn quiet() -> SensorNoise {
    SensorNoise {
        speckles_per_frame: 0.0,
        ..SensorNoise::default()
    }
}

#[test]
fn valid_pixels_lie_on_the_true_surface_within_the_resolution() {
    let objects = scene("three_separated");
    let (img, g) = subscan(&objects, quiet(), true, 0.07, 0.08, 1.0, 0.04);
    let (within, median, n) = accuracy(&objects, &img, &g, ScannerHead::default().resolution_z());
    println!(
        "three_separated +y: {n} pixels, {:.2} % within 0.672 mm, median error {:.3} mm",
        within * 100.0,
        median * 1000.0
    );
    assert!(n > 10_000);
    assert!(within > 0.98, "{within}");
    assert!(median < 0.2e-3, "{median}");
}

#[test]
fn projection_correction_beats_the_orthographic_assumption_on_a_tall_object() {
    let objects = scene("tall_thin");
    let top = |img: &[f32], g: &SubscanGeometry| {
        // error on the bottle's top (true height 0.15 m)
        let mut errs = Vec::new();
        for v in 0..g.rows {
            for u in 0..g.columns {
                let p = pixel_world(g, u, v);
                if (p.x.powi(2) + p.y.powi(2)).sqrt() < 0.012 && img[v * g.columns + u].is_finite()
                {
                    errs.push((f64::from(img[v * g.columns + u]) - 0.15).abs());
                }
            }
        }
        errs.sort_by(f64::total_cmp);
        (
            errs.len(),
            errs.get(errs.len() / 2).copied().unwrap_or(f64::INFINITY),
        )
    };
    let (img_c, g) = subscan(&objects, quiet(), true, 0.0, 0.08, 1.0, 0.04);
    let (img_o, _) = subscan(&objects, quiet(), false, 0.0, 0.08, 1.0, 0.04);
    let (nc, ec) = top(&img_c, &g);
    let (no, eo) = top(&img_o, &g);
    println!(
        "bottle top: corrected {nc} px median error {:.2} mm; orthographic {no} px {:.2} mm",
        ec * 1000.0,
        eo * 1000.0
    );
    assert!(nc > 100 && ec < 0.7e-3, "{nc} {ec}");
    assert!(eo > 5.0 * ec.max(1e-4), "{eo} vs {ec}");
}

#[test]
fn opposite_scans_fill_each_others_holes_and_holes_are_where_the_geometry_hides_the_surface() {
    let objects = scene("tall_thin");
    let (fwd, g) = subscan(&objects, quiet(), true, 0.0, 0.08, 1.0, 0.04);
    let (bwd, gb) = subscan(&objects, quiet(), true, 0.0, 0.08, -1.0, 0.04);
    // Sample a world grid around the bottle on which both views lie.
    let lookup = |img: &[f32], g: &SubscanGeometry, p: &Vec3| {
        let q = g.world_from_image.inverse_transform_point(&(*p).into());
        let (u, v) = (
            (q.x / g.resolution_x).floor(),
            (q.y / g.resolution_y).round(),
        );
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        if u >= 0.0 && v >= 0.0 && (u as usize) < g.columns && (v as usize) < g.rows {
            Some(img[v as usize * g.columns + u as usize])
        } else {
            None
        }
    };
    let (mut holes_f, mut holes_b, mut holes_both, mut total) = (0, 0, 0, 0);
    for i in -40..=40 {
        for j in -60..=60 {
            let p = Vec3::new(f64::from(i) * 1e-3, f64::from(j) * 1e-3, 0.0);
            let (Some(a), Some(b)) = (lookup(&fwd, &g, &p), lookup(&bwd, &gb, &p)) else {
                continue;
            };
            total += 1;
            holes_f += usize::from(a.is_nan());
            holes_b += usize::from(b.is_nan());
            holes_both += usize::from(a.is_nan() && b.is_nan());
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let frac = |n: usize| n as f64 / total as f64;
    println!(
        "tall_thin holes: forward {:.1} %, backward {:.1} %, both {:.1} % of {total}",
        frac(holes_f) * 100.0,
        frac(holes_b) * 100.0,
        frac(holes_both) * 100.0
    );
    assert!(
        frac(holes_f) > 0.05 && frac(holes_b) > 0.05,
        "a tall object must shadow"
    );
    assert!(frac(holes_both) < 0.4 * frac(holes_f).min(frac(holes_b)));
    // The holes of the forward view lie in the bottle's camera shadow: behind it, against the motion.
    let mut behind = 0;
    let mut holes = 0;
    for v in 0..g.rows {
        for u in 0..g.columns {
            if fwd[v * g.columns + u].is_nan() {
                let p = pixel_world(&g, u, v);
                holes += 1;
                if p.y > -0.02 && p.x.abs() < 0.04 {
                    behind += 1;
                }
            }
        }
    }
    assert!(
        holes > 0 && f64::from(behind) / f64::from(holes) > 0.6,
        "{behind} of {holes}"
    );
}

#[test]
fn y_resolution_follows_the_velocity() {
    let objects = scene("single");
    let (fine, gf) = subscan(&objects, quiet(), true, 0.0, 0.06, 1.0, 0.02);
    let (coarse, gc) = subscan(&objects, quiet(), true, 0.0, 0.06, 1.0, 0.08);
    assert_eq!(gf.rows, 361);
    assert_eq!(gc.rows, 91);
    assert!((gf.resolution_y - 0.02 / 60.0).abs() < 1e-12);
    // Both see the box top (0.06 m) over the same area within a few pixels' worth.
    let area = |img: &[f32], g: &SubscanGeometry| {
        #[allow(clippy::cast_precision_loss)]
        let n = img
            .iter()
            .filter(|h| h.is_finite() && (f64::from(**h) - 0.06).abs() < 1e-3)
            .count() as f64;
        n * g.resolution_x * g.resolution_y
    };
    let (af, ac) = (area(&fine, &gf), area(&coarse, &gc));
    let truth = 4.0 * 0.025 * 0.035;
    println!("box top area: fine {af:.6} m2, coarse {ac:.6} m2, true {truth:.6} m2");
    assert!(
        (af - truth).abs() < 0.1 * truth && (ac - truth).abs() < 0.15 * truth,
        "{af} {ac} {truth}"
    );
}
