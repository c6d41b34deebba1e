//! Top grasps (paper sections 3.3 and 3.4): the grasp primitive from the
//! object's size against the hand, the wrist orientation from R_xup / R_yup
//! / R_zup, the two candidate orientations pi apart with the least wrist
//! rotation chosen, the approach pose backed off along the tool's -z, and a
//! stability rank.
//!
//! The paper post-multiplies the object rotation (after turning its vertical
//! axis up) by `R_up` of the vertical axis, so the hand's z points down and
//! its x lies along a horizontal object axis. Its printed `R_zup` repeats
//! `R_yup`, a misprint: `R_yup` with z up would give a tool z along the
//! object's -y, horizontal. The matrix that brings the tool z down with z up
//! is `R_zup = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]` (tool x = object y, tool
//! z = -object z), a proper rotation; the tests check all three.

use nalgebra::Matrix3;
use retrieval_geometry::{Rot3, Vec2, Vec3};

use crate::hand::HandModel;
use crate::object_frame::ObjectFrame;

/// The three grasp primitives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspType {
    /// Three fingers around a compact object.
    Spherical,
    /// Around the major axis, closing on the shorter minor axis.
    Cylindrical,
    /// Fingertips on a small object.
    Pinch,
}

impl GraspType {
    /// The message constant.
    pub fn code(self) -> u8 {
        match self {
            Self::Spherical => 1,
            Self::Cylindrical => 2,
            Self::Pinch => 3,
        }
    }

    /// Base stability: spherical > cylindrical > pinch.
    pub fn base_stability(self) -> f64 {
        match self {
            Self::Spherical => 3.0,
            Self::Cylindrical => 2.0,
            Self::Pinch => 1.0,
        }
    }
}

/// `R_up` for the vertical axis 0 (x up), 1 (y up), 2 (z up).
pub fn r_up(axis: usize) -> Rot3 {
    let m = match axis {
        0 => Matrix3::new(0.0, 0.0, -1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 0.0),
        1 => Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0),
        _ => Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
    };
    Rot3::from_matrix_unchecked(m)
}

/// The primitives that fit the object, most stable first, or why none does.
pub fn grasp_types(f: &ObjectFrame, hand: &HandModel) -> Result<Vec<GraspType>, String> {
    let (minor, major, _) = f.horizontal;
    let width = 2.0 * minor;
    let open = hand.max_aperture - 2.0 * hand.clearance;
    if width > open {
        return Err(format!(
            "too large for the hand: {:.0} mm across its narrowest horizontal side, the hand opens {:.0} mm",
            width * 1e3,
            open * 1e3
        ));
    }
    if width < hand.min_pinch_width {
        return Err(format!("too small to grasp: {:.1} mm wide", width * 1e3));
    }
    let mut out = Vec::new();
    if width >= hand.min_enclosure_width {
        // Three fingers at 120 degrees open past the footprint's farthest
        // reach (a box's corners), not just its major semi-axis.
        if major / minor <= hand.spherical_aspect && 2.0 * f.footprint_radius <= open {
            out.push(GraspType::Spherical);
        }
        out.push(GraspType::Cylindrical);
    }
    out.push(GraspType::Pinch);
    Ok(out)
}

/// The hand rotation for a top grasp and its twin turned by pi about the tool z.
pub fn top_orientations(f: &ObjectFrame) -> [Rot3; 2] {
    let mut r = f.world_rot * r_up(f.vertical_axis);
    // The tool x must lie along the object's major horizontal axis, so the
    // hand closes across the narrow side; turn by pi/2 about the tool z if not.
    let x = r.matrix().column(0).into_owned();
    let major = f.horizontal.2;
    if (x.x * major.x + x.y * major.y).abs() < std::f64::consts::FRAC_1_SQRT_2 {
        r *= Rot3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
    }
    [
        r,
        r * Rot3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI),
    ]
}

/// Of the candidate orientations, the one with the least rotation from `current`.
pub fn least_wrist_rotation(candidates: &[Rot3], current: &Rot3) -> Rot3 {
    *candidates
        .iter()
        .min_by(|a, b| current.angle_to(a).total_cmp(&current.angle_to(b)))
        .unwrap_or(&candidates[0])
}

/// Wrist positions of a top grasp: (pre-grasp, grasp). At the grasp the palm
/// is `clearance` above the top, so the fingers reach `min(height,
/// finger_length)` down the sides, but never lower than `clearance` above the
/// table; the approach backs off along the tool's -z (up) by the object's
/// extent along the tool z plus the palm-to-wrist distance.
pub fn top_poses(f: &ObjectFrame, hand: &HandModel, plane_z: f64) -> (Vec3, Vec3) {
    let palm = (f.top_z + hand.clearance).max(plane_z + hand.clearance + hand.finger_length);
    let grasp = Vec3::new(f.centre.x, f.centre.y, palm + hand.palm_to_wrist);
    let pre = grasp + Vec3::new(0.0, 0.0, f.height + hand.palm_to_wrist);
    (pre, grasp)
}

/// Stability of a grasp: the primitive's rank plus how much of the finger
/// length engages the object (0..1).
pub fn stability(t: GraspType, f: &ObjectFrame, hand: &HandModel) -> f64 {
    t.base_stability() + (f.height / hand.finger_length).min(1.0)
}

/// The spread of the coupled fingers for a primitive (radians).
pub fn spread(t: GraspType, hand: &HandModel) -> f64 {
    match t {
        GraspType::Spherical => {
            (2.0 * std::f64::consts::PI / 3.0).min(hand.max_spread + std::f64::consts::FRAC_PI_2)
                - std::f64::consts::FRAC_PI_2
        }
        GraspType::Cylindrical | GraspType::Pinch => 0.0,
    }
}

/// The horizontal unit vectors of a hand rotation: (tool x, tool y) in the plane.
pub fn plane_axes(r: &Rot3) -> (Vec2, Vec2) {
    let m = r.matrix();
    let x = Vec2::new(m[(0, 0)], m[(1, 0)]);
    let y = Vec2::new(m[(0, 1)], m[(1, 1)]);
    (
        x.try_normalize(1e-9).unwrap_or(Vec2::x()),
        y.try_normalize(1e-9).unwrap_or(Vec2::y()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::object_frame::object_frame;

    #[test]
    fn a_spherical_grasp_must_open_past_a_boxs_corners() {
        let hand = HandModel::default();
        // A square-ish box 10 x 9.6 cm across: its major side fits the
        // 11 cm opening, its corners (13.4 cm apart) do not.
        let boxy = object_frame(
            &[0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.05, 0.048, 0.03, 0.1, 0.1],
            0.05,
        )
        .expect("upright");
        let t = grasp_types(&boxy, &hand).expect("graspable");
        assert_eq!(t, vec![GraspType::Cylindrical, GraspType::Pinch]);
        // The cylinder of the same size takes it.
        let round = object_frame(
            &[0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.05, 0.05, 0.03, 0.1, 1.0],
            0.05,
        )
        .expect("upright");
        let t = grasp_types(&round, &hand).expect("graspable");
        assert_eq!(t[0], GraspType::Spherical);
    }

    #[test]
    fn r_up_matrices_are_rotations_that_point_the_tool_down() {
        for axis in 0..3 {
            let r = r_up(axis);
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
            assert!((r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-12);
            // With the object's `axis` up (the object frame a rotation taking that axis to world z),
            // the tool z must point down.
            let obj = match axis {
                0 => Rot3::from_axis_angle(&Vec3::y_axis(), -std::f64::consts::FRAC_PI_2),
                1 => Rot3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
                _ => Rot3::identity(),
            };
            assert!((obj.matrix().column(axis).into_owned() - Vec3::z()).norm() < 1e-12);
            let tool_z = (obj * r).matrix().column(2).into_owned();
            assert!((tool_z + Vec3::z()).norm() < 1e-12, "axis {axis}: {tool_z}");
        }
        // The printed z-up matrix (a copy of y-up) would point the tool sideways.
        let printed = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0);
        assert!(((printed).column(2).into_owned() + Vec3::z()).norm() > 1.0);
    }

    #[test]
    fn primitives_by_size() {
        let hand = HandModel::default();
        let frame = |a: [f64; 3]| {
            object_frame(
                &[0.0, 0.0, a[2], 0.0, 0.0, 0.0, a[0], a[1], a[2], 0.5, 0.5],
                0.05,
            )
            .expect("upright")
        };
        assert_eq!(
            grasp_types(&frame([0.025, 0.027, 0.03]), &hand),
            Ok(vec![
                GraspType::Spherical,
                GraspType::Cylindrical,
                GraspType::Pinch
            ])
        );
        assert_eq!(
            grasp_types(&frame([0.02, 0.05, 0.03]), &hand),
            Ok(vec![GraspType::Cylindrical, GraspType::Pinch])
        );
        assert_eq!(
            grasp_types(&frame([0.006, 0.03, 0.02]), &hand),
            Ok(vec![GraspType::Pinch])
        );
        assert!(
            grasp_types(&frame([0.08, 0.09, 0.04]), &hand)
                .expect_err("large")
                .contains("too large")
        );
        assert!(
            grasp_types(&frame([0.001, 0.03, 0.02]), &hand)
                .expect_err("tiny")
                .contains("too small")
        );
    }

    #[test]
    fn orientations_close_across_the_narrow_side_and_least_rotation_wins() {
        // A box long along world y (a2 = 0.05 along y at yaw 0).
        let f = object_frame(
            &[0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.02, 0.05, 0.03, 0.1, 0.1],
            0.05,
        )
        .expect("upright");
        let [r0, r1] = top_orientations(&f);
        for r in [r0, r1] {
            let (x, _) = plane_axes(&r);
            assert!(
                x.y.abs() > 0.999,
                "tool x along the major axis (world y): {x}"
            );
            assert!((r.matrix().column(2).into_owned() + Vec3::z()).norm() < 1e-9);
        }
        assert!((r0.angle_to(&r1) - std::f64::consts::PI).abs() < 1e-9);
        let current = r1 * Rot3::from_axis_angle(&Vec3::z_axis(), 0.2);
        assert_eq!(least_wrist_rotation(&[r0, r1], &current), r1);
        let (pre, grasp) = top_poses(&f, &HandModel::default(), 0.0);
        // 6 cm tall: the 9 cm fingers would touch the table, so the palm stays 10 cm up.
        assert!((grasp.z - (0.01 + 0.09 + 0.10)).abs() < 1e-12);
        let tall = object_frame(
            &[0.0, 0.0, 0.08, 0.0, 0.0, 0.0, 0.02, 0.05, 0.08, 0.1, 0.1],
            0.05,
        )
        .expect("upright");
        assert!(
            (top_poses(&tall, &HandModel::default(), 0.0).1.z - (0.16 + 0.01 + 0.10)).abs() < 1e-12
        );
        assert!((pre.z - grasp.z - (0.06 + 0.10)).abs() < 1e-12);
    }
}
