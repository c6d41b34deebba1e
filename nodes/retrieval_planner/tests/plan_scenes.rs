//! The planner on the simulator's shipped scenes (true objects as fitted
//! superquadrics) and on bad input.

use retrieval_geometry::Vec3;
use retrieval_planner::grasp::GraspType;
use retrieval_planner::{Approach, Params, PlannerObject, plan_next};

mod common;
use common::{scene, unidentified, wrist};

#[test]
fn the_tall_thin_bottle_goes_first_from_the_side() {
    let p = Params::default();
    let out = plan_next(&scene("tall_thin"), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a plan");
    assert_eq!(c.object_id, 1, "the bottle");
    assert_eq!(c.approach, Approach::Lateral);
    assert_eq!(c.grasp, GraspType::Cylindrical);
    assert_eq!(c.stratum, 0);
    // The wrist comes in horizontally, from away from the block at (0.09, 0.06).
    let z = c.grasp_pose.rotation * Vec3::z();
    assert!(z.z.abs() < 1e-9);
    let from = c.pre_grasp.translation.vector - c.grasp_pose.translation.vector;
    assert!(from.x * 0.09 + from.y * 0.06 < 0.0, "{from}");
    // Transport height: stratum top 0.15 + object 0.15 + palm-to-wrist 0.10 + clearance 0.01.
    assert!(
        (c.transport_height - 0.41).abs() < 1e-9,
        "{}",
        c.transport_height
    );
    assert_eq!(out.strata, vec![vec![1], vec![2]]);
}

#[test]
fn a_crate_too_large_for_the_hand_is_left_with_the_reason_and_the_small_box_taken() {
    let out = plan_next(&scene("too_large"), 0.0, &wrist(), &Params::default()).expect("valid");
    let c = out.chosen.expect("the small box");
    assert_eq!(c.object_id, 2);
    assert_eq!(c.approach, Approach::Top);
    assert!(
        out.rejected
            .iter()
            .any(|r| r.object_id == 1 && r.reason.contains("too large")),
        "{:?}",
        out.rejected
    );
}

#[test]
fn in_the_cluster_hull_objects_of_the_tallest_stratum_go_first_and_collisions_are_screened() {
    let p = Params::default();
    let objects = scene("cluster");
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a plan");
    assert_eq!(c.hull_layer, 0);
    let top = &out.strata[0];
    assert!(
        top.contains(&c.object_id),
        "{:?} {}",
        out.strata,
        c.object_id
    );
    // The tallest stratum holds the 12 cm cylinder (c10) and the 10 cm ones.
    assert!(top.contains(&10));
    // Its finger boxes touch no neighbour.
    for o in objects.iter().filter(|o| o.id != c.object_id) {
        let f = retrieval_planner::object_frame::object_frame(&o.params, p.vertical_epsilon)
            .expect("upright");
        let fp = retrieval_planner::collision::footprint(&f, 0.0);
        assert!(
            !c.finger_boxes.iter().any(|b| b.overlaps(&fp)),
            "collides with {}",
            o.id
        );
    }
    // Plans made after the chosen object leaves still find the next one, until the table is clear.
    let mut left = objects.clone();
    let mut removed = 0;
    while let Some(c) = plan_next(&left, 0.0, &wrist(), &p).expect("valid").chosen {
        left.retain(|o| o.id != c.object_id);
        removed += 1;
        assert!(removed <= 12);
    }
    assert_eq!(
        removed,
        12,
        "every object of the cluster is graspable in turn; left {:?}",
        left.iter().map(|o| o.id).collect::<Vec<_>>()
    );
}

#[test]
fn bad_objects_are_rejected_with_reasons_and_nothing_graspable_is_an_answer() {
    let p = Params::default();
    let good = scene("single")[0].clone();
    let mut nan = good.clone();
    nan.id = 2;
    nan.params[6] = f64::NAN;
    nan.bbox.0.x += 0.3;
    nan.bbox.1.x += 0.3;
    let mut neg = good.clone();
    neg.id = 3;
    neg.params[7] = -0.01;
    let mut e = good.clone();
    e.id = 4;
    e.params[9] = 3.0;
    let mut below = good.clone();
    below.id = 5;
    below.params[2] = -0.2;
    let mut tilted = good.clone();
    tilted.id = 6;
    tilted.params[4] = 0.6;
    let out = plan_next(&[nan, neg, e, below, tilted], 0.0, &wrist(), &p).expect("valid request");
    assert!(out.chosen.is_none());
    let reasons: Vec<&str> = out.rejected.iter().map(|r| r.reason.as_str()).collect();
    for (id, what) in [
        (2, "non-finite"),
        (3, "positive"),
        (4, "squareness"),
        (5, "below the table"),
        (6, "vertical"),
    ] {
        assert!(
            out.rejected
                .iter()
                .any(|r| r.object_id == id && r.reason.contains(what)),
            "{id}: {reasons:?}"
        );
    }
    let empty = plan_next(&[], 0.0, &wrist(), &p).expect("valid");
    assert!(empty.chosen.is_none() && empty.rejected.is_empty());
    let dup = plan_next(&[good.clone(), good], 0.0, &wrist(), &p);
    assert!(dup.is_err());
}

#[test]
fn the_plan_figure_is_written() {
    let p = Params::default();
    let objects = scene("cluster");
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    let path = std::env::temp_dir().join(format!("plan_figure_test_{}.png", std::process::id()));
    let extent = retrieval_figures::Extent::from_corners(&p.figure_extent).expect("default extent");
    retrieval_planner::figure::write_plan_figure(
        &path,
        &objects,
        &out,
        p.vertical_epsilon,
        "cluster, plan 1",
        extent,
    )
    .expect("written");
    let bytes = std::fs::read(&path).expect("file");
    assert!(bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"));
    if std::env::var("KEEP_FIGURE").is_err() {
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn an_object_marked_top_only_gets_a_top_grasp_in_the_same_plan() {
    // The coordinator marks an object top-only when the hand arm cannot reach
    // its lateral approach; the planner then offers its top grasps instead.
    let p = Params::default();
    let objects = scene("tall_thin");
    let lateral = plan_next(&objects, 0.0, &wrist(), &p)
        .expect("valid")
        .chosen
        .expect("a plan");
    assert_eq!(lateral.approach, Approach::Lateral);
    let objects: Vec<_> = objects
        .into_iter()
        .map(|mut o| {
            o.top_only = o.id == lateral.object_id;
            o
        })
        .collect();
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    assert!(
        !out.rejected
            .iter()
            .any(|r| r.object_id == lateral.object_id && r.approach == Approach::Lateral),
        "no lateral candidate is even tried: {:?}",
        out.rejected
    );
    let c = out.chosen.expect("a plan");
    assert_eq!(
        (c.object_id, c.approach),
        (lateral.object_id, Approach::Top)
    );
}

#[test]
fn the_ablations_switch_off_the_lateral_approach_the_screening_and_the_order() {
    // Without lateral approaches the bottle is taken from the top.
    let p = Params {
        lateral_approaches: false,
        ..Params::default()
    };
    let out = plan_next(&scene("tall_thin"), 0.0, &wrist(), &p).expect("valid");
    assert_eq!(out.chosen.expect("a plan").approach, Approach::Top);
    // Without collision screening no grasp is ever rejected for its finger boxes.
    let objects = scene("cluster");
    let p = Params {
        collision_screening: false,
        ..Params::default()
    };
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    assert!(out.chosen.is_some());
    assert!(!out.rejected.iter().any(|r| r.reason.contains("collide")));
    // The random order is seeded: the same seed, the same choice; over seeds,
    // objects other than the paper's first are chosen.
    let paper = plan_next(&objects, 0.0, &wrist(), &Params::default())
        .expect("valid")
        .chosen
        .expect("a plan")
        .object_id;
    let random = |seed| {
        let p = Params {
            ordering: "random".into(),
            order_seed: seed,
            ..Params::default()
        };
        plan_next(&objects, 0.0, &wrist(), &p)
            .expect("valid")
            .chosen
            .expect("a plan")
            .object_id
    };
    assert_eq!(random(3), random(3));
    let chosen: std::collections::HashSet<u32> = (0..20).map(random).collect();
    assert!(
        chosen.len() > 3 && chosen.iter().any(|&id| id != paper),
        "{chosen:?}"
    );
    // Only the two words are orderings.
    let bad = Params {
        ordering: "alphabetical".into(),
        ..Params::default()
    };
    assert!(retrieval_kit::params::check_all(&bad).is_err());
}

#[test]
fn a_carried_object_clears_everything_left_on_the_table() {
    // Through the whole cluster and a generated packed scene's kind of mix:
    // the lift raises the object's bottom (on the plane at the grasp) above
    // the top of every object still standing.
    let p = Params::default();
    let mut left = scene("cluster");
    let top_of = |objs: &[PlannerObject]| objs.iter().map(|o| o.bbox.1.z).fold(0.0, f64::max);
    while let Some(c) = plan_next(&left, 0.0, &wrist(), &p).expect("valid").chosen {
        let raised = c.transport_height - c.grasp_pose.translation.z;
        assert!(
            raised >= top_of(&left) + p.hand.clearance - 1e-9,
            "object {}: raised {raised:.3} m, table top {:.3} m",
            c.object_id,
            top_of(&left)
        );
        left.retain(|o| o.id != c.object_id);
    }
    assert!(left.is_empty());
}

#[test]
fn a_tall_object_with_no_lateral_cone_is_taken_from_the_top_when_nothing_else_is_graspable() {
    // The bottle of tall_thin ringed by four unidentified obstacles (nothing
    // else to take) that leave no approach cone but clear the fingers.
    let mut bottle: Vec<PlannerObject> = scene("tall_thin")
        .into_iter()
        .filter(|o| o.id == 1)
        .collect();
    for (k, (x, y)) in [(0.075, 0.0), (-0.075, 0.0), (0.0, 0.075), (0.0, -0.075)]
        .into_iter()
        .enumerate()
    {
        bottle.push(unidentified(
            10 + k as u32,
            [x - 0.015, y - 0.015],
            [x + 0.015, y + 0.015],
            0.04,
        ));
    }
    let p = Params::default();
    let out = plan_next(&bottle, 0.0, &wrist(), &p).expect("valid");
    let c = out
        .chosen
        .expect("a top grasp after the lateral pass found no cone");
    assert_eq!((c.object_id, c.approach), (1, Approach::Top));
    assert!(
        out.rejected
            .iter()
            .any(|r| r.approach == Approach::Lateral && r.reason.contains("later pass")),
        "{:?}",
        out.rejected
    );
}

/// A box boxed in: neighbours touching its narrow sides, and 21 mm gaps off
/// its wide ones, too narrow for a 15 mm finger opened the nominal 10 mm off
/// the side but not for one opened 4 mm off it.
fn boxed_in() -> Vec<PlannerObject> {
    let target = PlannerObject {
        obstacle: None,
        top_only: false,
        id: 1,
        fitted: true,
        params: [
            0.0, 0.0, 0.025, 0.0, 0.0, 0.0, 0.016, 0.022, 0.025, 0.2, 0.2,
        ],
        bbox: (
            Vec3::new(-0.016, -0.022, 0.0),
            Vec3::new(0.016, 0.022, 0.05),
        ),
    };
    let obstacle = |id: u32, lo: [f64; 2], hi: [f64; 2]| unidentified(id, lo, hi, 0.05);
    vec![
        target,
        obstacle(2, [0.0165, -0.03], [0.05, 0.03]),
        obstacle(3, [-0.05, -0.03], [-0.0165, 0.03]),
        obstacle(4, [-0.03, 0.043], [0.03, 0.07]),
        obstacle(5, [-0.03, -0.07], [0.03, -0.043]),
    ]
}

#[test]
fn a_boxed_in_object_is_pinched_with_the_tight_opening_only() {
    let p = Params::default();
    let out = plan_next(&boxed_in(), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a tight grasp");
    assert_eq!(c.object_id, 1);
    assert_eq!(c.raised_depth, None, "at the usual depth");
    assert_eq!(
        c.grasp,
        GraspType::Pinch,
        "the coupled fingers meet the touching neighbours"
    );
    // Closing across the wide side (44 mm), opened 4 mm beyond each side.
    assert!(
        (c.closing_width - 0.044).abs() < 1e-9,
        "{}",
        c.closing_width
    );
    assert!(
        (c.aperture - (0.044 + 2.0 * p.tight_clearance)).abs() < 1e-9,
        "{}",
        c.aperture
    );
    let closing = c.grasp_pose.rotation * Vec3::y();
    assert!(
        closing.y.abs() > 0.999,
        "fingers close along world y: {closing}"
    );
    // Without the tight opening nothing is collision free.
    let nominal = Params {
        tight_clearance: 0.0,
        ..Params::default()
    };
    let out = plan_next(&boxed_in(), 0.0, &wrist(), &nominal).expect("valid");
    assert!(out.chosen.is_none());
    assert!(
        out.rejected
            .iter()
            .any(|r| r.object_id == 1 && r.reason.contains("finger boxes collide")),
        "{:?}",
        out.rejected
    );
}

/// A tall box with a low square neighbour 2.5 mm beyond the band its
/// fingers sweep at the nominal opening; `measured_radius` is the half
/// width of the neighbour's measured silhouette (its points' bounding box).
fn beside_a_low_neighbour(measured_radius: f64) -> Vec<PlannerObject> {
    let target = PlannerObject {
        obstacle: None,
        top_only: false,
        id: 1,
        fitted: true,
        params: [0.0, 0.0, 0.035, 0.0, 0.0, 0.0, 0.016, 0.03, 0.035, 0.1, 0.1],
        bbox: (Vec3::new(-0.016, -0.03, 0.0), Vec3::new(0.016, 0.03, 0.07)),
    };
    // Fitted half width 20 mm, its side at x = 0.016 + 0.010 + 0.015 + 0.0025.
    let (cx, r) = (0.0435 + 0.02, 0.02);
    let m = measured_radius;
    let neighbour = PlannerObject {
        obstacle: None,
        top_only: false,
        id: 2,
        fitted: true,
        params: [cx, 0.0, 0.015, 0.0, 0.0, 0.0, r, r, 0.015, 0.1, 0.1],
        bbox: (Vec3::new(cx - m, -m, 0.0), Vec3::new(cx + m, m, 0.03)),
    };
    vec![target, neighbour]
}

#[test]
fn a_neighbour_whose_silhouette_is_wider_than_its_fit_is_kept_further_off() {
    let p = Params::default();
    // The fit and the silhouette agree: the 2 mm margin leaves the nominal opening free.
    let out = plan_next(&beside_a_low_neighbour(0.02), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a grasp");
    assert_eq!(c.object_id, 1);
    assert!(
        (c.aperture - (0.032 + 2.0 * p.hand.clearance)).abs() < 1e-9,
        "{}",
        c.aperture
    );
    // The silhouette reaches 2 mm further than the fit (as a round
    // object's unseen equator can): the band beside it would come within
    // 0.5 mm, so the hand turns a quarter and closes across the long side.
    let out = plan_next(&beside_a_low_neighbour(0.022), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a grasp");
    assert_eq!(c.object_id, 1);
    assert!(
        (c.aperture - (0.06 + 2.0 * p.hand.clearance)).abs() < 1e-9,
        "{}",
        c.aperture
    );
    let closing = c.grasp_pose.rotation * Vec3::y();
    assert!(closing.y.abs() > 0.999, "{closing}");
    // With the quarter turn ruled out (the hand opens only 7 cm), the tight opening is taken.
    let narrow = Params {
        hand: retrieval_planner::HandModel {
            max_aperture: 0.07,
            ..p.hand.clone()
        },
        ..p.clone()
    };
    let out = plan_next(&beside_a_low_neighbour(0.022), 0.0, &wrist(), &narrow).expect("valid");
    let c = out.chosen.expect("a tight grasp");
    assert!(
        (c.aperture - (0.032 + 2.0 * p.tight_clearance)).abs() < 1e-9,
        "{}",
        c.aperture
    );
}

/// A box (32 x 44 mm) with a fitted neighbour of its shape `gap` off one
/// narrow side: 0.5 mm as the packed scenes and a push leave them, more as
/// the fits of touching objects come out.
fn beside(gap: f64) -> Vec<PlannerObject> {
    let fitted = |id: u32, x: f64| PlannerObject {
        obstacle: None,
        top_only: false,
        id,
        fitted: true,
        params: [x, 0.0, 0.025, 0.0, 0.0, 0.0, 0.016, 0.022, 0.025, 0.2, 0.2],
        bbox: (
            Vec3::new(x - 0.016, -0.022, 0.0),
            Vec3::new(x + 0.016, 0.022, 0.05),
        ),
    };
    vec![fitted(1, 0.0), fitted(2, 0.032 + gap)]
}

#[test]
fn a_box_touching_a_neighbour_is_drawn_away_from_it_as_it_leaves_the_table() {
    let p = Params::default();
    let offset = |objects: &[PlannerObject]| {
        let out = plan_next(objects, 0.0, &wrist(), &p).expect("valid");
        let c = out.chosen.expect("a grasp");
        let at = objects
            .iter()
            .find(|o| o.id == c.object_id)
            .expect("planned")
            .params[0];
        (
            at,
            (c.lift.translation.vector - c.grasp_pose.translation.vector).xy(),
        )
    };
    // The box planned is drawn 2 mm away from the other, along the axis
    // that separates them (x).
    for gap in [0.0005, 0.004] {
        let (at, away) = offset(&beside(gap));
        let from_other = if at > 0.01 { 1.0 } else { -1.0 };
        assert!(
            (away - retrieval_geometry::Vec2::new(0.002 * from_other, 0.0)).norm() < 1e-9,
            "gap {gap}, the box at {at}: {away}"
        );
    }
    // 8 mm off, nothing touches it: straight up.
    let (_, free) = offset(&beside(0.008));
    assert!(free.norm() < 1e-12, "{free}");
    let objects = beside(0.0005);
    // Alone, straight up.
    let (_, alone) = offset(&objects[..1]);
    assert!(alone.norm() < 1e-12, "{alone}");
    // Touched on both narrow sides, no way is away from both: straight up.
    let (_, both) = offset(&boxed_in());
    assert!(both.norm() < 1e-12, "{both}");
    // Without the screening the planner knows no neighbours: straight up.
    let unscreened = Params {
        collision_screening: false,
        ..Params::default()
    };
    let out = plan_next(&beside(0.0005), 0.0, &wrist(), &unscreened).expect("valid");
    let c = out.chosen.expect("a grasp");
    assert!(
        (c.lift.translation.vector - c.grasp_pose.translation.vector)
            .xy()
            .norm()
            < 1e-12
    );
}

#[test]
fn a_lift_is_not_drawn_towards_a_neighbour_just_beyond_touching() {
    // A 90 mm tall box (the first taken: the highest stratum) touching a
    // 50 mm one on +x (0.5 mm apart), and a third 8 mm off its -x side: in
    // the fits not touching it, but the fit of a curved flank comes out
    // short of the truth by that much (packed seed 8962).
    let p = Params::default();
    let mut objects = beside(0.0005);
    objects[0].params[2] = 0.045;
    objects[0].params[8] = 0.045;
    objects[0].bbox.1.z = 0.09;
    let mut third = objects[1].clone();
    third.id = 3;
    third.params[0] = -0.032 - 0.008;
    third.bbox.0.x = third.params[0] - 0.016;
    third.bbox.1.x = third.params[0] + 0.016;
    let away = |objects: &[PlannerObject]| {
        let out = plan_next(objects, 0.0, &wrist(), &p).expect("valid");
        let c = out.chosen.expect("a grasp");
        assert_eq!(c.object_id, 1, "the tallest first");
        (c.lift.translation.vector - c.grasp_pose.translation.vector).xy()
    };
    // Without the third, drawn 2 mm away from the one it touches.
    let two = away(&objects);
    assert!(
        (two - retrieval_geometry::Vec2::new(-0.002, 0.0)).norm() < 1e-9,
        "{two}"
    );
    // With it, towards the third: straight up.
    objects.push(third);
    let three = away(&objects);
    assert!(three.norm() < 1e-12, "{three}");
}

/// A fitted upright object: centre (`x`, `y`), half sizes `a`, squareness
/// (`e1`, `e2`), standing on the table.
fn upright(id: u32, x: f64, y: f64, a: [f64; 3], e: [f64; 2]) -> PlannerObject {
    PlannerObject {
        obstacle: None,
        top_only: false,
        id,
        fitted: true,
        params: [x, y, a[2], 0.0, 0.0, 0.0, a[0], a[1], a[2], e[0], e[1]],
        bbox: (
            Vec3::new(x - a[0], y - a[1], 0.0),
            Vec3::new(x + a[0], y + a[1], 2.0 * a[2]),
        ),
    }
}

#[test]
fn a_round_object_is_grasped_between_neighbours_its_fitted_axes_point_at() {
    // A 48 mm round object (100 mm tall, the highest stratum) with a 30 mm
    // box 8 mm off it on each of its fitted axes: every closing direction
    // along those axes meets a box. A box-like cross-section (e2 0.5) has
    // no other; a round one (e2 1) may be closed on at any turn.
    let p = Params::default();
    let scene = |e2: f64| {
        let mut objects = vec![upright(1, 0.0, 0.0, [0.024, 0.024, 0.05], [0.7, e2])];
        let d = 0.024 + 0.008 + 0.015;
        for (k, (x, y)) in [(d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d)]
            .into_iter()
            .enumerate()
        {
            let id = u32::try_from(k).expect("small") + 2;
            objects.push(upright(id, x, y, [0.015, 0.015, 0.025], [0.1, 0.1]));
        }
        objects
    };
    let square = plan_next(&scene(0.5), 0.0, &wrist(), &p).expect("valid");
    assert!(
        square.chosen.as_ref().is_none_or(|c| c.object_id != 1),
        "{:?}",
        square.chosen
    );
    let round = plan_next(&scene(1.0), 0.0, &wrist(), &p).expect("valid");
    let c = round
        .chosen
        .unwrap_or_else(|| panic!("{:?}", round.rejected));
    assert_eq!(c.object_id, 1);
    // The hand turned off the axes: its x not along x or y.
    let x = c.grasp_pose.rotation * Vec3::x();
    let off = x.x.abs().min(x.y.abs());
    assert!(off > 0.2, "tool x {x}");
}

/// A tall can (36 mm across, 87 mm tall) among four unidentified
/// neighbours (avoided by their boxes) of height `h` standing 10 mm off its
/// sides on both horizontal axes: too close for a 15 mm finger at any
/// opening at the usual depth. `target_e1`: the can's vertical squareness.
fn tall_among(h: f64, target_e1: f64) -> Vec<PlannerObject> {
    let r = 0.018;
    let target = PlannerObject {
        obstacle: None,
        top_only: false,
        id: 1,
        fitted: true,
        params: [
            0.0, 0.0, 0.0435, 0.0, 0.0, 0.0, r, r, 0.0435, target_e1, 1.0,
        ],
        bbox: (Vec3::new(-r, -r, 0.0), Vec3::new(r, r, 0.087)),
    };
    let wall = |id: u32, lo: [f64; 2], hi: [f64; 2]| unidentified(id, lo, hi, h);
    let (near, far) = (r + 0.010, 0.08);
    vec![
        target,
        wall(2, [near, -far], [far, far]),
        wall(3, [-far, -far], [-near, far]),
        wall(4, [-near, near], [near, far]),
        wall(5, [-near, -far], [near, -near]),
    ]
}

#[test]
fn a_tall_can_among_short_neighbours_is_gripped_by_its_top_above_them() {
    let p = Params::default();
    let out = plan_next(&tall_among(0.04, 0.1), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a raised grasp");
    assert_eq!(c.object_id, 1);
    assert_eq!(c.approach, Approach::Top);
    // The fingertips 5 mm above the neighbours' 40 mm tops: the palm 90 mm
    // above them, the wrist 100 mm above the palm; 42 mm of the side gripped.
    let wrist_z = 0.04 + p.raised_grasp_clearance + p.hand.finger_length + p.hand.palm_to_wrist;
    assert!(
        (c.grasp_pose.translation.z - wrist_z).abs() < 1e-9,
        "{}",
        c.grasp_pose.translation.z
    );
    assert!(c.finger_boxes.iter().all(|b| b.z.0 >= 0.045 - 1e-9));
    let depth = c.raised_depth.expect("raised");
    assert!((depth - 0.042).abs() < 1e-9, "{depth}");
    // Lifted so that the can's bottom, 45 mm below the fingertips, clears
    // the neighbours; approached from above.
    assert!(c.transport_height >= wrist_z + p.hand.clearance);
    assert!(c.pre_grasp.translation.z > c.grasp_pose.translation.z);
    // 61 mm neighbours leave 21 mm of its side above them: raised too.
    let no_push = |p: Params| Params {
        push: retrieval_planner::push::PushParams {
            enabled: false,
            ..p.push.clone()
        },
        ..p
    };
    let out = plan_next(
        &tall_among(0.061, 0.1),
        0.0,
        &wrist(),
        &no_push(Params::default()),
    )
    .expect("valid");
    assert_eq!(out.chosen.map(|c| c.object_id), Some(1));
    // Never raised, or the neighbours too tall to leave 20 mm, or a
    // round-topped target (an ellipsoid's flank turns in): boxed in.
    for (objects, params) in [
        (
            tall_among(0.04, 0.1),
            no_push(Params {
                raised_grasp_depth: 0.0,
                ..Params::default()
            }),
        ),
        (tall_among(0.063, 0.1), no_push(Params::default())),
        (tall_among(0.04, 1.0), no_push(Params::default())),
    ] {
        let out = plan_next(&objects, 0.0, &wrist(), &params).expect("valid");
        assert!(
            out.chosen.is_none(),
            "{:?}",
            out.chosen.map(|c| c.grasp_pose)
        );
        assert!(
            out.rejected
                .iter()
                .any(|r| r.object_id == 1 && r.reason.contains("finger boxes collide")),
            "{:?}",
            out.rejected
        );
    }
}

/// A near-round ellipsoid (44 x 45.4 mm, 60 mm tall) with a fitted box
/// (32 x 44 mm, 30 mm tall) `gap` off one side.
fn ellipsoid_beside(gap: f64) -> Vec<PlannerObject> {
    let (a, b) = (0.022, 0.0227);
    let x = a + gap + 0.016;
    vec![
        PlannerObject {
            obstacle: None,
            top_only: false,
            id: 1,
            fitted: true,
            params: [0.0, 0.0, 0.03, 0.0, 0.0, 0.0, a, b, 0.03, 1.0, 1.0],
            bbox: (Vec3::new(-a, -b, 0.0), Vec3::new(a, b, 0.06)),
        },
        PlannerObject {
            obstacle: None,
            top_only: false,
            id: 2,
            fitted: true,
            params: [x, 0.0, 0.015, 0.0, 0.0, 0.0, 0.016, 0.022, 0.015, 0.2, 0.2],
            bbox: (
                Vec3::new(x - 0.016, -0.022, 0.0),
                Vec3::new(x + 0.016, 0.022, 0.03),
            ),
        },
    ]
}

#[test]
fn an_ellipsoid_touching_a_neighbour_is_not_closed_on_by_three_fingers() {
    let p = Params::default();
    // 20 mm off: the three fingers take it.
    let out = plan_next(&ellipsoid_beside(0.02), 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a grasp");
    assert_eq!((c.object_id, c.grasp), (1, GraspType::Spherical));
    // Touching (0.5 mm as the packed scenes stand, 4 mm as their fits come
    // out): two fingers across it, and the reason the three were not used.
    for gap in [0.0005, 0.004] {
        let out = plan_next(&ellipsoid_beside(gap), 0.0, &wrist(), &p).expect("valid");
        let c = out.chosen.expect("a grasp");
        assert_eq!(c.object_id, 1);
        assert_ne!(c.grasp, GraspType::Spherical, "gap {gap}");
        assert!(
            out.rejected.iter().any(|r| r.object_id == 1
                && r.grasp == Some(GraspType::Spherical)
                && r.reason
                    .contains("its flank is curved and it touches a neighbour")),
            "gap {gap}: {:?}",
            out.rejected
        );
    }
}

#[test]
fn a_raised_grasp_does_not_close_towards_a_neighbour_the_can_touches() {
    let p = Params::default();
    let mut objects = tall_among(0.04, 0.1);
    // The +x wall moved in to 1 mm off the can: raised, the fingers close
    // along y, not into it.
    let r = 0.018;
    objects[1] = unidentified(2, [r + 0.001, -0.08], [0.08, 0.08], 0.04);
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    let c = out.chosen.expect("a raised grasp");
    assert_eq!(c.object_id, 1);
    assert!(c.raised_depth.is_some());
    let m = c.grasp_pose.rotation.to_rotation_matrix();
    let ty = m.matrix().column(1);
    assert!(ty.x.abs() < 0.1, "closing along {ty:?}");
    // Touched along both axes: no raised grasp.
    objects[4] = unidentified(5, [-r - 0.010, -0.08], [r + 0.010, -r - 0.001], 0.04);
    let no_push = Params {
        push: retrieval_planner::push::PushParams {
            enabled: false,
            ..p.push.clone()
        },
        ..Params::default()
    };
    let out = plan_next(&objects, 0.0, &wrist(), &no_push).expect("valid");
    assert!(
        out.chosen.is_none(),
        "{:?}",
        out.chosen.map(|c| c.grasp_pose)
    );
}
