//! The canonical physical cases: what the physical world must do, each run
//! from a scene text and a scripted hand, with the measured quantity. The
//! unit tests assert each outcome; the `physics_cases` binary prints them as
//! JSON for the independent check against MuJoCo
//! (`tests/python/test_physics.py`, `tests/python/mujoco_cases.py`, the same
//! geometry in that engine).
//!
//! Geometry shared with the MuJoCo script: the table top at z = 0; the hand
//! pointing down (`tool_down`), its palm 0.10 m below the wrist, fingers
//! 0.09 m long, 0.015 m thick, 0.02 m wide; grip 5 N per finger, the thumb
//! against the others with their sum.

use retrieval_geometry::hand::HandModel;
use retrieval_geometry::puma560::tool_down;
use retrieval_geometry::{Iso3, Vec3};
use serde::Serialize;

use crate::hand_sim::Layout;
use crate::physics::{Physics, PhysicsParams, trapezoid_durations};
use crate::scene::SceneFile;

/// One case's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// Case name (the same in the MuJoCo script).
    pub name: &'static str,
    /// What must happen.
    pub expect: &'static str,
    /// Whether it did.
    pub outcome: bool,
    /// The measured quantity.
    pub value: f64,
    /// Its unit and meaning.
    pub measure: &'static str,
}

/// The world of the cases (and of the physics tests and bench): `scene` on
/// a 0.6 m square table, the default hand open at `tool`, default parameters.
pub fn world_of(scene: &SceneFile, tool: &Iso3) -> Result<Physics, String> {
    world_with(scene, tool, PhysicsParams::default())
}

/// [`world_of`] with the physical world's parameters `params`.
pub fn world_with(
    scene: &SceneFile,
    tool: &Iso3,
    params: PhysicsParams,
) -> Result<Physics, String> {
    let objects = scene.objects().map_err(|e| e.to_string())?;
    Physics::for_scene(
        scene,
        &objects,
        [-0.3, 0.3, -0.3, 0.3],
        HandModel::default(),
        tool,
        params,
    )
}

/// [`world_of`] the scene text `yaml`.
pub fn world(yaml: &str, tool: &Iso3) -> Result<Physics, String> {
    let scene = SceneFile::parse(yaml, "case").map_err(|e| e.to_string())?;
    world_of(&scene, tool)
}

/// The hand far above the table, out of everything's way.
pub fn far() -> Iso3 {
    tool_down(Vec3::new(0.0, -0.25, 0.6), 0.0)
}

fn pose_of(p: &Physics, id: u32) -> Result<Iso3, String> {
    p.poses()
        .into_iter()
        .find(|(i, _)| *i == id)
        .map(|(_, p)| p)
        .ok_or_else(|| format!("no object {id}"))
}

/// Angle between an object's z axis and the world's, radians.
pub fn tilt(p: &Iso3) -> f64 {
    (p.rotation * Vec3::z())
        .dot(&Vec3::z())
        .clamp(-1.0, 1.0)
        .acos()
}

/// A box (6 x 4 x 8 cm, yawed) left alone for 10 s: its drift, metres.
pub fn rest_drift() -> Result<f64, String> {
    let mut p = world(
        "objects:\n  - {name: b, shape: box, x: 0.05, y: 0.02, yaw: 0.3, size: [0.03, 0.02, 0.04]}\n",
        &far(),
    )?;
    let before = pose_of(&p, 1)?;
    let tool = p.tool();
    for _ in 0..10 {
        let _ = p.advance(&tool, 1.0);
    }
    let after = pose_of(&p, 1)?;
    Ok((after.translation.vector - before.translation.vector).norm())
}

/// A cylindrical grasp of a can (r 3 cm, 12 cm tall, 700 kg/m^3, mu 0.5):
/// lifted 20 cm and carried 40 cm at 0.2 m/s with 1 m/s^2 ramps. Returns
/// whether it was held throughout and the can's height at the end, metres.
pub fn can_transport() -> Result<(bool, f64), String> {
    let mut p = world(
        "objects:\n  - {name: can, shape: cylinder, x: 0.0, y: 0.0, size: [0.03, 0.03, 0.06]}\n",
        &far(),
    )?;
    p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.35), 0.0));
    p.set_layout(Layout::Cylindrical, 0.10);
    let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.235), 0.0), 1.4);
    let _ = p.close(5.0);
    let mut held = p.held() == Some(1);
    let lift = tool_down(Vec3::new(0.0, 0.0, 0.435), 0.0);
    let carry = tool_down(Vec3::new(0.4, 0.0, 0.435), 0.0);
    held &= lift_and_carry(&mut p, &[(lift, 0.2), (carry, 0.4)]);
    held &= p.held() == Some(1);
    Ok((held, pose_of(&p, 1)?.translation.z))
}

/// Moves the hand through `legs` (each its end pose and its length,
/// metres) in 50 steps each, at 0.2 m/s with 1 m/s^2 ramps from rest to
/// rest, as the coordinator's lift and carry; whether nothing held was lost.
pub fn lift_and_carry(p: &mut Physics, legs: &[(Iso3, f64)]) -> bool {
    let mut held = true;
    for (target, length) in legs {
        let from = p.tool();
        let steps = 50usize;
        #[allow(clippy::cast_precision_loss)]
        let d = trapezoid_durations(&vec![length / steps as f64; steps], 0.2, 1.0);
        for (k, dt) in d.iter().enumerate() {
            #[allow(clippy::cast_precision_loss)]
            let s = (k + 1) as f64 / steps as f64;
            let c = p.advance(&from.lerp_slerp(target, s), *dt);
            held &= c.lost.is_none();
        }
    }
    held
}

/// The forces of [`close_press`], newtons, and how far the close moved the box, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Press {
    /// The box on its neighbour before the close, and after it.
    pub neighbour: [f64; 2],
    /// The box on the table before the close, and after it.
    pub table: [f64; 2],
    /// How far the close moved the box, horizontally.
    pub moved: f64,
    /// The largest force of the carried box on its neighbour over the
    /// lift's first 5 mm (1 m/s^2 from rest).
    pub lifted: f64,
}

/// A 40 x 50 x 60 mm box (0.82 N) with its neighbour placed 0.1 mm into
/// its +x face, pinched across by a hand `offset` metres off its centre
/// along the closing direction, then lifted, in a world of `params`.
pub fn close_press(params: PhysicsParams, offset: f64) -> Result<Press, String> {
    let scene = SceneFile::parse(
        "objects:\n  - {name: t, shape: box, size: [0.02, 0.025, 0.03], x: 0.0, y: 0.0}\n  - {name: n, shape: box, size: [0.02, 0.025, 0.035], x: 0.0399, y: 0.0}\n",
        "close_press",
    )
    .map_err(|e| e.to_string())?;
    let on = |f: &[(u32, f64)], id: u32| {
        f.iter()
            .filter(|(i, _)| *i == id)
            .map(|(_, f)| *f)
            .sum::<f64>()
    };
    let mut p = world_with(&scene, &far(), params)?;
    let _ = p.advance(&far(), 0.5);
    let at = Vec3::new(0.0, offset, 0.2);
    p.teleport_hand(&tool_down(at + Vec3::z() * 0.08, 0.0));
    p.set_layout(Layout::Pinch, 0.07);
    let _ = p.advance(&tool_down(at, 0.0), 1.0);
    let start = pose_of(&p, 1)?.translation.vector;
    let before = p.contact_forces(1);
    let _ = p.close(5.0);
    if p.held() != Some(1) {
        return Err("the pinch did not hold the box".into());
    }
    let after = p.contact_forces(1);
    let moved = (pose_of(&p, 1)?.translation.vector - start).xy().norm();
    let mut lifted = 0.0f64;
    for k in 1..=25 {
        let t = f64::from(k) * 0.004;
        let c = p.advance(&tool_down(at + Vec3::z() * (0.5 * t * t), 0.0), 0.004);
        lifted = lifted.max(on(&c.carried, 2));
    }
    Ok(Press {
        neighbour: [on(&before, 2), on(&after, 2)],
        table: [on(&before, 0), on(&after, 0)],
        moved,
        lifted,
    })
}

/// A pinch on a heavy, slippery brick (4 x 4 x 10 cm, 2500 kg/m^3, mu 0.1:
/// 2 N of weight against 2 x 0.1 x 5 N of friction), the hand lifted 15 cm
/// in 1.5 s. Returns how far the brick rose, metres, and its mass, kg.
pub fn pinch_slip() -> Result<(f64, f64), String> {
    let mut p = world(
        "objects:\n  - {name: brick, shape: box, x: 0.0, y: 0.0, size: [0.02, 0.02, 0.05], density: 2500, friction: 0.1}\n",
        &far(),
    )?;
    p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.4), 0.0));
    p.set_layout(Layout::Pinch, 0.08);
    let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.25), 0.0), 1.0);
    let _ = p.close(5.0);
    let z0 = pose_of(&p, 1)?.translation.z;
    let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.40), 0.0), 1.5);
    let mass = p.mass(1).ok_or("no brick")?;
    Ok((pose_of(&p, 1)?.translation.z - z0, mass))
}

/// A lateral push of a tall thin rod (r 1.2 cm, 18 cm tall): the closed
/// pinch, fingertips 12 cm up, swept 20 cm along x in 2 s. Returns the
/// rod's tilt after 2 s, radians, and the peak force on it, newtons.
pub fn push_topple() -> Result<(f64, f64), String> {
    let mut p = world(
        "objects:\n  - {name: rod, shape: cylinder, x: 0.0, y: 0.0, size: [0.012, 0.012, 0.09]}\n",
        &far(),
    )?;
    p.teleport_hand(&tool_down(Vec3::new(-0.08, 0.0, 0.31), 0.0));
    p.set_layout(Layout::Pinch, 0.0);
    let _ = p.settle(0.3);
    let c = p.advance(&tool_down(Vec3::new(0.12, 0.0, 0.31), 0.0), 2.0);
    let _ = p.settle(2.0);
    Ok((tilt(&pose_of(&p, 1)?), c.peak_on(1)))
}

/// A finger opened 5 cm from the axis comes down 2 s onto the near edge of a
/// neighbour (4 x 4 x 6 cm, 7.5 cm from the target's centre). Returns the
/// neighbour's displacement (its centre's, or 3 cm times its tilt, whichever
/// is larger), metres, and the peak force on it, newtons.
pub fn edge_landing() -> Result<(f64, f64), String> {
    let mut p = world(
        "objects:\n  - {name: target, shape: box, x: 0.0, y: 0.0, size: [0.02, 0.02, 0.04]}\n  - {name: next, shape: box, x: 0.0, y: 0.075, size: [0.02, 0.02, 0.03]}\n",
        &far(),
    )?;
    let before = pose_of(&p, 2)?;
    p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.4), 0.0));
    p.set_layout(Layout::Pinch, 0.10);
    let c = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.2), 0.0), 2.0);
    let _ = p.settle(1.0);
    let after = pose_of(&p, 2)?;
    let moved = (after.translation.vector - before.translation.vector)
        .norm()
        .max(tilt(&after) * 0.03);
    Ok((moved, c.peak_on(2)))
}

/// Every case with its outcome.
pub fn run_all() -> Result<Vec<CaseResult>, String> {
    let drift = rest_drift()?;
    let (held, can_z) = can_transport()?;
    let (rise, _) = pinch_slip()?;
    let (rod_tilt, _) = push_topple()?;
    let (moved, _) = edge_landing()?;
    Ok(vec![
        CaseResult {
            name: "box_at_rest",
            expect: "a box left alone stays put (drift under 0.1 mm in 10 s)",
            outcome: drift < 1e-4,
            value: drift,
            measure: "drift in 10 s, m",
        },
        CaseResult {
            name: "can_cylindrical_transport",
            expect: "a cylindrical grasp of a can holds through lift and transport",
            outcome: held && can_z > 0.2,
            value: can_z,
            measure: "the can's centre height at the end, m",
        },
        CaseResult {
            name: "brick_pinch_slips",
            expect: "a pinch on a heavy slippery brick slips (it rises under 2 cm of the hand's 15)",
            outcome: rise < 0.02,
            value: rise,
            measure: "rise of the brick, m",
        },
        CaseResult {
            name: "rod_push_topples",
            expect: "a lateral push topples a tall thin rod (tilt above 1 rad)",
            outcome: rod_tilt > 1.0,
            value: rod_tilt,
            measure: "tilt after the push, rad",
        },
        CaseResult {
            name: "edge_landing_moves_neighbour",
            expect: "a finger landing on a neighbour's edge moves it (over 2 mm)",
            outcome: moved > 0.002,
            value: moved,
            measure: "displacement of the neighbour, m",
        },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_left_alone_stays_put() {
        let drift = rest_drift().expect("case");
        assert!(drift < 1e-4, "drift {drift} m in 10 s");
    }

    #[test]
    fn a_cylindrical_grasp_of_a_can_holds_through_transport() {
        let (held, z) = can_transport().expect("case");
        assert!(held && z > 0.2, "held {held}, the can at z {z}");
    }

    #[test]
    fn a_pinch_on_a_heavy_slippery_box_slips() {
        let (rise, mass) = pinch_slip().expect("case");
        // 2.5 kg/m^3 x 4 x 4 x 10 cm: the weight the case is about.
        assert!(mass > 0.19, "the brick weighs {mass} kg");
        assert!(rise < 0.02, "the brick rose {rise} m with the hand");
    }

    #[test]
    fn a_lateral_push_topples_a_tall_thin_cylinder() {
        let (tilt, force) = push_topple().expect("case");
        assert!(force > 0.3, "the push never pressed the rod: {force} N");
        assert!(tilt > 1.0, "tilt {tilt} rad");
    }

    #[test]
    fn a_finger_landing_on_a_neighbours_edge_moves_it() {
        let (moved, force) = edge_landing().expect("case");
        assert!(
            force > 0.3,
            "the finger never pressed the neighbour: {force} N"
        );
        assert!(moved > 0.002, "moved {moved} m");
    }

    #[test]
    fn every_case_reports_its_outcome() {
        let all = run_all().expect("cases");
        assert_eq!(all.len(), 5);
        assert!(all.iter().all(|c| c.outcome), "{all:#?}");
    }
}
