//! Pushes to singulate: when nothing is graspable, the planner's push, and
//! its refusals with the reason.

use retrieval_geometry::{Vec3, iso_from_pose};
use retrieval_planner::push::PushParams;
use retrieval_planner::{Params, PlannerObject, plan_next};

mod common;
use common::{scene, shifted, unidentified, wrist};

/// An upright fitted cylinder of radius `r` and height `h` at `(x, y)`.
fn cylinder(id: u32, x: f64, y: f64, r: f64, h: f64) -> PlannerObject {
    PlannerObject {
        obstacle: None,
        top_only: false,
        id,
        fitted: true,
        params: [x, y, h / 2.0, 0.0, 0.0, 0.0, r, r, h / 2.0, 0.1, 1.0],
        bbox: (Vec3::new(x - r, y - r, 0.0), Vec3::new(x + r, y + r, h)),
    }
}

/// An unidentified obstacle 50 mm high (avoided by its box, never pushed).
fn wall(id: u32, lo: [f64; 2], hi: [f64; 2]) -> PlannerObject {
    unidentified(id, lo, hi, 0.05)
}

/// A cylinder in the corner of two short walls touching its +x and +y
/// sides: no grasp clears both, and the walls (unidentified) cannot be
/// pushed.
fn cornered() -> Vec<PlannerObject> {
    vec![
        cylinder(1, 0.0, 0.0, 0.02, 0.05),
        wall(2, [0.0205, -0.02], [0.05, 0.02]),
        wall(3, [-0.02, 0.0205], [0.02, 0.05]),
    ]
}

#[test]
fn a_boxed_in_block_is_freed_by_pushing_a_crate_away_and_then_graspable() {
    // The shipped scene: the square block (1) boxed in by two crates too large for
    // the hand (2, 3), the corner between the crates' ends open.
    let p = Params::default();
    let objects = scene("boxed_in");
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    assert!(out.chosen.is_none(), "boxed in: {:?}", out.chosen);
    let push = out.push.clone().expect("pushes enabled").expect("a push");
    assert!(push.object_id == 2 || push.object_id == 3, "{push:?}");
    assert_eq!(push.enables, 1, "the block graspable next");
    assert!(p.push.distances.contains(&push.distance));
    assert!(push.expected_gap > 0.0);
    // Away from the block.
    let crate_at = objects[push.object_id as usize - 1].params;
    let away = nalgebra::Vector2::new(crate_at[0], crate_at[1]);
    assert!(push.direction.dot(&away) > 0.0, "{push:?}");
    // The hand points down, its fingertips low and behind the crate.
    let (start, end) = (push.start, push.end);
    assert!(((start.rotation * Vec3::z()) - (-Vec3::z())).norm() < 1e-9);
    let tip = start.translation.z - p.hand.palm_to_wrist - p.hand.finger_length;
    assert!((tip - p.push.tip_height).abs() < 1e-9, "tip {tip}");
    let along = (end.translation.vector - start.translation.vector).xy();
    assert!(
        (along.norm() - (push.distance + p.push.clearance)).abs() < 1e-9,
        "{along}"
    );
    assert!(push.lift.translation.z > end.translation.z);
    // The scene moved as the push says: the block is graspable.
    let by = Vec3::new(push.direction.x, push.direction.y, 0.0) * push.distance;
    let moved = shifted(&objects, &[push.object_id], by);
    let after = plan_next(&moved, 0.0, &wrist(), &p).expect("valid");
    assert_eq!(after.chosen.map(|c| c.object_id), Some(1));
    // And the message says so.
    let scene = retrieval_msgs::msg::SceneObjects::default();
    let msg = retrieval_planner::convert::plan_message(&out, &scene, "world");
    assert!(msg.push && !msg.graspable);
    assert_eq!(msg.object_id, push.object_id);
    assert!((msg.push_distance - push.distance).abs() < 1e-12);
    assert!(
        (iso_from_pose(&msg.pre_grasp_pose).translation.vector - start.translation.vector).norm()
            < 1e-9
    );
}

#[test]
fn a_corner_of_walls_leaves_no_push_and_says_why() {
    // Unidentified walls are never pushed, and the can cannot be pushed
    // out: the closed hand (60 mm wide) would sweep along the walls' ends.
    let out = plan_next(&cornered(), 0.0, &wrist(), &Params::default()).expect("valid");
    assert!(out.chosen.is_none());
    let why = out.push.expect("pushes enabled").expect_err("no push");
    assert!(why.contains("no push opens a grasp"), "{why}");
}

#[test]
fn a_push_that_would_tip_the_object_is_not_made() {
    // Tall and thin: pushed at mid-height it tips before it slides.
    let mut objects = cornered();
    objects[0] = cylinder(1, 0.0, 0.0, 0.013, 0.09);
    // Gripped by its top, above the 50 mm walls, it needs no push.
    let out = plan_next(&objects, 0.0, &wrist(), &Params::default()).expect("valid");
    assert_eq!(out.chosen.map(|c| c.object_id), Some(1));
    // Not gripped so: the push would tip it.
    let p = Params {
        raised_grasp_depth: 0.0,
        ..Params::default()
    };
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    assert!(out.chosen.is_none(), "{:?}", out.chosen);
    let why = out.push.expect("pushes enabled").expect_err("no push");
    assert!(why.contains("would tip it"), "{why}");
}

#[test]
fn nothing_is_pushed_off_the_extent_nor_with_pushes_disabled() {
    // The corner at the extent's edge: the way out leads off it.
    let corner = cornered();
    let ids: Vec<u32> = corner.iter().map(|o| o.id).collect();
    let objects = shifted(&corner, &ids, Vec3::new(-0.19, -0.19, 0.0));
    let p = Params::default();
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    if let Some(Ok(push)) = &out.push {
        // Any push found stays inside: not towards the corner of the extent.
        let end = (
            -0.19 + push.direction.x * push.distance,
            -0.19 + push.direction.y * push.distance,
        );
        assert!(
            end.0 - 0.02 >= p.push.extent[0] && end.1 - 0.02 >= p.push.extent[1],
            "{push:?}"
        );
    }
    let off = Params {
        push: PushParams {
            enabled: false,
            ..PushParams::default()
        },
        ..Params::default()
    };
    let out = plan_next(&cornered(), 0.0, &wrist(), &off).expect("valid");
    assert!(out.chosen.is_none() && out.push.is_none());
}

#[test]
fn a_lateral_approach_whose_open_hand_would_reach_a_neighbour_is_not_taken() {
    // A tall bottle, and a short can on the way from the arm, beyond the
    // approach cone's reach (d_a): the cone is free towards the arm, but the
    // open hand, coming in from its pre-grasp pose, would strike the can.
    let objects = vec![
        cylinder(1, 0.0, 0.0, 0.02, 0.16),
        cylinder(2, 0.0, -0.23, 0.015, 0.04),
    ];
    let out = plan_next(&objects, 0.0, &wrist(), &Params::default()).expect("valid");
    assert!(
        out.rejected.iter().any(|r| r.object_id == 1
            && r.reason
                .contains("open hand's sweep along the lateral approach reaches object 2")),
        "{:?}",
        out.rejected
    );
    if let Some(c) = &out.chosen {
        assert!(
            c.object_id != 1 || c.approach == retrieval_planner::Approach::Top,
            "{c:?}"
        );
    }
    // Without the neighbour, the bottle is taken from the side.
    let alone = plan_next(&objects[..1], 0.0, &wrist(), &Params::default()).expect("valid");
    let c = alone.chosen.expect("a plan");
    assert_eq!(c.approach, retrieval_planner::Approach::Lateral);
}

#[test]
fn a_square_of_four_is_opened_by_pushing_the_box_with_the_face_off_its_centre() {
    // The shipped scene: nothing graspable; the eggs (1, 2) roll and are
    // never pushed; the box (4) is pushed, the block (3) maybe along.
    let p = Params::default();
    let objects = scene("square_of_four");
    let out = plan_next(&objects, 0.0, &wrist(), &p).expect("valid");
    assert!(out.chosen.is_none(), "boxed in: {:?}", out.chosen);
    let push = out.push.clone().expect("pushes enabled").expect("a push");
    assert!(push.object_id == 3 || push.object_id == 4, "{push:?}");
    assert!(
        !push.along.contains(&1) && !push.along.contains(&2),
        "{push:?}"
    );
    // The face is off the pushed object's centre line.
    let o = &objects[push.object_id as usize - 1].params;
    let across = nalgebra::Vector2::new(-push.direction.y, push.direction.x);
    let offset =
        (push.start.translation.vector.xy() - nalgebra::Vector2::new(o[0], o[1])).dot(&across);
    assert!(offset.abs() > 0.005, "offset {offset}: {push:?}");
    // And the scene moved as the push says has a grasp.
    let by = Vec3::new(push.direction.x, push.direction.y, 0.0) * push.distance;
    let ids: Vec<u32> = std::iter::once(push.object_id)
        .chain(push.along.iter().copied())
        .collect();
    let moved = shifted(&objects, &ids, by);
    let after = plan_next(&moved, 0.0, &wrist(), &p).expect("valid");
    assert_eq!(after.chosen.map(|c| c.object_id), Some(push.enables));
}
