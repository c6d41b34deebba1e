//! Math shared by the nodes of the retrieval system.
//!
//! Frames are named by what they map: `world_from_object` takes object
//! coordinates to world coordinates. The world frame follows REP-103: x
//! forward, y left, z up, metres and radians.
//!
//! The superquadric orientation uses Z-Y-Z Euler angles as Solina & Bajcsy do:
//! `R = Rz(phi) * Ry(theta) * Rz(psi)`; the columns of `R` are the object's
//! axes in the world frame.
#![warn(missing_docs)]

pub mod hand;
pub mod joint_trajectory;
pub mod puma560;
pub mod rng;
pub mod scanner_head;
pub mod superquadric;

pub use rng::SplitMix64;
pub use superquadric::Superquadric;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use retrieval_msgs::geometry_msgs::{Point, Pose, Quaternion};
use retrieval_msgs::msg::SceneObject;

/// A rigid transform between two frames.
pub type Iso3 = Isometry3<f64>;
/// A 3-vector.
pub type Vec3 = Vector3<f64>;
/// A rotation matrix.
pub type Rot3 = Rotation3<f64>;

/// `Rz(phi) Ry(theta) Rz(psi)`.
pub fn rotation_zyz(phi: f64, theta: f64, psi: f64) -> Rot3 {
    Rot3::from_axis_angle(&Vec3::z_axis(), phi)
        * Rot3::from_axis_angle(&Vec3::y_axis(), theta)
        * Rot3::from_axis_angle(&Vec3::z_axis(), psi)
}

/// The Z-Y-Z Euler angles `(phi, theta, psi)` of `r`, theta in [0, pi].
/// At theta = 0 or pi (gimbal lock) psi is 0 and phi takes the whole yaw.
pub fn euler_zyz(r: &Rot3) -> (f64, f64, f64) {
    let m = r.matrix();
    // sin(theta) from the off-diagonal terms: acos of m22 near 1 turns
    // rounding noise of 1e-16 into an angle of 1e-8, whose phi and psi would
    // then be read from noise.
    let s = m[(0, 2)].hypot(m[(1, 2)]);
    let theta = s.atan2(m[(2, 2)]);
    if s < 1e-7 {
        let phi = if m[(2, 2)] > 0.0 {
            m[(1, 0)].atan2(m[(0, 0)])
        } else {
            -m[(1, 0)].atan2(-m[(0, 0)])
        };
        (phi, theta, 0.0)
    } else {
        let phi = m[(1, 2)].atan2(m[(0, 2)]);
        let psi = m[(2, 1)].atan2(-m[(2, 0)]);
        (phi, theta, psi)
    }
}

/// A pose message as an isometry (a zero quaternion becomes the identity).
pub fn iso_from_pose(p: &Pose) -> Iso3 {
    let q = nalgebra::Quaternion::new(
        p.orientation.w,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
    );
    let rot = if q.norm() > 1e-12 {
        UnitQuaternion::from_quaternion(q)
    } else {
        UnitQuaternion::identity()
    };
    Iso3::from_parts(
        Translation3::new(p.position.x, p.position.y, p.position.z),
        rot,
    )
}

/// An isometry as a pose message.
pub fn pose_from_iso(t: &Iso3) -> Pose {
    let q = t.rotation;
    Pose {
        position: Point {
            x: t.translation.x,
            y: t.translation.y,
            z: t.translation.z,
        },
        orientation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

/// A 2D point or vector in the plane of support.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Fails with `name = value is not a finite positive number` unless `value > 0`.
pub fn require_positive(name: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} = {value} is not a finite positive number"))
    }
}

/// A scene object message with the 11 superquadric parameters
/// `{x, y, z, phi, theta, psi, a1, a2, a3, e1, e2}`, a status and the world
/// bounding box; the fit statistics are left at zero for the caller.
pub fn scene_object(id: u32, status: u8, params: &[f64; 11], bbox: (Vec3, Vec3)) -> SceneObject {
    let point = |v: Vec3| Point {
        x: v.x,
        y: v.y,
        z: v.z,
    };
    let [x, y, z, phi, theta, psi, a1, a2, a3, e1, e2] = *params;
    SceneObject {
        id,
        status,
        x,
        y,
        z,
        phi,
        theta,
        psi,
        a1,
        a2,
        a3,
        e1,
        e2,
        bbox_min: point(bbox.0),
        bbox_max: point(bbox.1),
        ..Default::default()
    }
}

/// The 11 superquadric parameters of a scene object message.
pub fn scene_object_params(o: &SceneObject) -> [f64; 11] {
    [
        o.x, o.y, o.z, o.phi, o.theta, o.psi, o.a1, o.a2, o.a3, o.e1, o.e2,
    ]
}

/// The world bounding box (min, max) of a scene object message.
pub fn scene_object_bbox(o: &SceneObject) -> (Vec3, Vec3) {
    (
        Vec3::new(o.bbox_min.x, o.bbox_min.y, o.bbox_min.z),
        Vec3::new(o.bbox_max.x, o.bbox_max.y, o.bbox_max.z),
    )
}

/// Whether every number of a pose is finite.
pub fn pose_is_finite(p: &Pose) -> bool {
    [
        p.position.x,
        p.position.y,
        p.position.z,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
        p.orientation.w,
    ]
    .iter()
    .all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn zyz_hand_worked() {
        // theta = pi/2 about y turns the object's z axis onto world x.
        let r = rotation_zyz(0.0, FRAC_PI_2, 0.0);
        let z_col = r.matrix().column(2).into_owned();
        assert!((z_col - Vec3::x()).norm() < 1e-12);
        // phi = pi/2 then: onto world y.
        let r = rotation_zyz(FRAC_PI_2, FRAC_PI_2, 0.0);
        assert!((r.matrix().column(2).into_owned() - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn zyz_of_a_yaw_with_rounding_noise_keeps_the_yaw() {
        // A pure yaw through a float32 quaternion, as a message carries it.
        let q = UnitQuaternion::from_axis_angle(&Vec3::z_axis(), 0.35);
        let q32 = nalgebra::Quaternion::new(
            f64::from(q.w as f32),
            f64::from(q.i as f32),
            f64::from(q.j as f32),
            f64::from(q.k as f32),
        );
        let r = UnitQuaternion::from_quaternion(q32).to_rotation_matrix();
        let (p, t, s) = euler_zyz(&r);
        assert!(t.abs() < 1e-6, "{t}");
        assert!((p + s - 0.35).abs() < 1e-6, "{p} {s}");
        let back = rotation_zyz(p, t, s);
        assert!((back.matrix() - r.matrix()).norm() < 1e-6);
    }

    #[test]
    fn zyz_roundtrip() {
        for &(a, b, c) in &[
            (0.3, 0.7, -1.2),
            (-2.0, 2.5, 0.4),
            (1.0, 0.0, 0.0),
            (0.5, std::f64::consts::PI, 0.0),
        ] {
            let r = rotation_zyz(a, b, c);
            let (p, t, s) = euler_zyz(&r);
            let r2 = rotation_zyz(p, t, s);
            assert!((r.matrix() - r2.matrix()).norm() < 1e-9, "{a} {b} {c}");
        }
    }

    #[test]
    fn scene_object_roundtrip() {
        let p = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.01, 0.02, 0.03, 0.5, 0.7];
        let bbox = (Vec3::new(-1.0, -2.0, 0.0), Vec3::new(1.0, 2.0, 3.0));
        let o = scene_object(7, SceneObject::STATUS_UNIDENTIFIED, &p, bbox);
        assert_eq!((o.id, o.status), (7, SceneObject::STATUS_UNIDENTIFIED));
        assert_eq!(scene_object_params(&o), p);
        assert_eq!(scene_object_bbox(&o), bbox);
    }

    #[test]
    fn pose_roundtrip() {
        let t = Iso3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let back = iso_from_pose(&pose_from_iso(&t));
        assert!((back.to_homogeneous() - t.to_homogeneous()).norm() < 1e-12);
        assert!(pose_is_finite(&pose_from_iso(&t)));
        let mut p = pose_from_iso(&t);
        p.position.x = f64::NAN;
        assert!(!pose_is_finite(&p));
        assert_eq!(
            iso_from_pose(&Pose {
                orientation: Quaternion {
                    w: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            })
            .rotation,
            UnitQuaternion::identity()
        );
    }
}
