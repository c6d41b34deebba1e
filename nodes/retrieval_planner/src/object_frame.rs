//! The object frame (paper section 3.1, eq. 1): from the 11 parameters the
//! homogeneous transform; the axis whose column has an inner product with
//! world z of +-(1 +- epsilon) is the vertical one; the frame is turned so
//! that axis points up; height = 2 a of that axis; a_x <= a_y <= a_z.

use retrieval_geometry::{Rot3, Vec2, Vec3, rotation_zyz};

/// An object as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerObject {
    /// Id from segmentation.
    pub id: u32,
    /// A fitted superquadric (true) or an unidentified obstacle (false).
    pub fitted: bool,
    /// `{x, y, z, phi, theta, psi, a1, a2, a3, e1, e2}`.
    pub params: [f64; 11],
    /// World bounding box (min, max) of the region's points.
    pub bbox: (Vec3, Vec3),
    /// Not to be targeted, and why (the caller's word, e.g. out of the arm's
    /// reach): avoided by its bounding box like an unidentified obstacle.
    pub obstacle: Option<String>,
    /// Its lateral approaches are excluded (e.g. found out of reach): top grasps only.
    pub top_only: bool,
}

/// The object frame and sizes the planner works with.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectFrame {
    /// Rotation with the vertical axis turned to +z (columns: object axes in the world).
    pub world_rot: Rot3,
    /// Centroid.
    pub centre: Vec3,
    /// Which of the superquadric's axes (0, 1, 2) is vertical.
    pub vertical_axis: usize,
    /// Height above the plane of support: 2 a of the vertical axis.
    pub height: f64,
    /// Top of the object, world z.
    pub top_z: f64,
    /// The semi-axes sorted: a_x <= a_y <= a_z.
    pub a_sorted: [f64; 3],
    /// Semi-axis of the vertical axis.
    pub a_vertical: f64,
    /// Horizontal semi-axes (minor, major) and the unit world direction of the major one.
    pub horizontal: (f64, f64, Vec2),
    /// The farthest the footprint (the horizontal mid-section) reaches from
    /// the vertical axis: the major semi-axis for a round section, up to
    /// the half-diagonal for a square one, where a box's corners stand.
    pub footprint_radius: f64,
    /// Squareness of that mid-section (`|x/a|^(2/e) + |y/b|^(2/e) = 1`):
    /// near 0 a rectangle, 1 an ellipse.
    pub footprint_e: f64,
}

impl ObjectFrame {
    /// Whether the vertical axis carries the largest semi-axis (a_z is vertical).
    pub fn vertical_axis_is_largest(&self) -> bool {
        (self.a_vertical - self.a_sorted[2]).abs() < 1e-12
    }
}

/// Builds the object frame; `None` when no axis is vertical within `eps`.
pub fn object_frame(p: &[f64; 11], eps: f64) -> Option<ObjectFrame> {
    let r = rotation_zyz(p[3], p[4], p[5]);
    let m = r.matrix();
    let a = [p[6], p[7], p[8]];
    let (k, dot) = (0..3)
        .map(|k| (k, m[(2, k)]))
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))?;
    if dot.abs() < 1.0 - eps {
        return None;
    }
    // Turn the frame so the vertical axis points up: a half turn about one horizontal axis.
    let mut cols = [
        m.column(0).into_owned(),
        m.column(1).into_owned(),
        m.column(2).into_owned(),
    ];
    if dot < 0.0 {
        let other = (k + 1) % 3;
        cols[k] = -cols[k];
        let third = 3 - k - other;
        cols[third] = -cols[third];
    }
    let world_rot = Rot3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&cols));
    let (h1, h2) = ((k + 1) % 3, (k + 2) % 3);
    let (minor, major, major_axis) = if a[h1] <= a[h2] {
        (a[h1], a[h2], h2)
    } else {
        (a[h2], a[h1], h1)
    };
    let dir = Vec2::new(cols[major_axis].x, cols[major_axis].y);
    let dir = if dir.norm() > 1e-12 {
        dir.normalize()
    } else {
        Vec2::x()
    };
    let mut sorted = a;
    sorted.sort_by(f64::total_cmp);
    // The mid-section across the vertical axis k: the xy section (k = 2)
    // is a superellipse of squareness e2, a section through z (a lying
    // object) one of squareness e1.
    let e = if k == 2 { p[10] } else { p[9] };
    Some(ObjectFrame {
        world_rot,
        centre: Vec3::new(p[0], p[1], p[2]),
        vertical_axis: k,
        height: 2.0 * a[k],
        top_z: p[2] + a[k],
        a_sorted: sorted,
        a_vertical: a[k],
        horizontal: (minor, major, dir),
        footprint_radius: superellipse_radius(a[h1], a[h2], e),
        footprint_e: e,
    })
}

/// The largest distance from the centre of the superellipse
/// `|x/a|^(2/e) + |y/b|^(2/e) = 1`, in closed form: on `(a cos^e t, b sin^e t)`
/// the squared distance is stationary where `tan t = (b/a)^(1/(1-e))`, its
/// maximum for `e < 1` (squarer than an ellipse); for `e >= 1` the farthest
/// points are the larger semi-axis's ends.
pub fn superellipse_radius(a: f64, b: f64, e: f64) -> f64 {
    let e = e.clamp(1e-3, 2.0);
    let axes = a.max(b);
    if e >= 1.0 {
        return axes;
    }
    // With T = tan t = exp(l): cos t = (1 + T^2)^(-1/2), sin t = T cos t, so
    // x = a (1 + T^2)^(-e/2) and y = b T^e (1 + T^2)^(-e/2), taken in logs
    // (ln(1 + T^2) = softplus(2 l), kept finite for e near 1, where l is
    // large): five exponentials and logarithms instead of an arctangent, a
    // sine, a cosine and two powers.
    let l = (b / a).ln() / (1.0 - e);
    let lp = if 2.0 * l > 40.0 {
        2.0 * l
    } else {
        (2.0 * l).exp().ln_1p()
    };
    let (x, y) = (a * (-0.5 * e * lp).exp(), b * (e * l - 0.5 * e * lp).exp());
    x.hypot(y).max(axes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_superellipse_radius_is_the_farthest_of_its_points() {
        // Against a dense sampling of the parametrisation (a naive reference).
        for (a, b) in [(0.03, 0.02), (0.02, 0.03), (0.025, 0.025)] {
            for e in [0.05, 0.1, 0.4, 0.9, 0.999, 1.0, 1.5, 2.0] {
                let sampled = (0..=20_000)
                    .map(|k| {
                        let t = f64::from(k) / 20_000.0 * std::f64::consts::FRAC_PI_2;
                        (a * t.cos().powf(e)).hypot(b * t.sin().powf(e))
                    })
                    .fold(0.0, f64::max);
                let r = superellipse_radius(a, b, e);
                assert!(
                    r >= sampled - 1e-12 && r - sampled < 1e-8,
                    "{a} {b} {e}: {r} {sampled}"
                );
            }
        }
    }

    #[test]
    fn the_footprint_reaches_a_boxs_corners_and_a_cylinders_side() {
        // An upright box (e2 = 0.1): nearly the half-diagonal.
        let f = object_frame(
            &[
                0.0, 0.0, 0.04, 0.3, 0.0, 0.0, 0.0293, 0.0279, 0.0411, 0.1, 0.1,
            ],
            0.05,
        )
        .expect("upright");
        let diagonal = 0.0293f64.hypot(0.0279);
        assert!(f.footprint_radius > 0.95 * diagonal && f.footprint_radius <= diagonal);
        // An upright circular cylinder: its radius.
        let f = object_frame(
            &[0.0, 0.0, 0.04, 0.0, 0.0, 0.0, 0.03, 0.03, 0.04, 0.1, 1.0],
            0.05,
        )
        .expect("upright");
        assert!((f.footprint_radius - 0.03).abs() < 1e-9);
        // A cylinder lying along x (e1 = 0.1 squares the x-z section, the
        // horizontal one): the corner of its 2 a3 by 2 r side view.
        let f = object_frame(
            &[
                0.0,
                0.0,
                0.03,
                0.0,
                std::f64::consts::FRAC_PI_2,
                0.0,
                0.03,
                0.03,
                0.08,
                0.1,
                1.0,
            ],
            0.05,
        )
        .expect("lying");
        assert!(
            f.footprint_radius > 0.95 * 0.03f64.hypot(0.08),
            "{}",
            f.footprint_radius
        );
    }

    #[test]
    fn upright_lying_and_upside_down_frames() {
        // Upright box, a3 vertical.
        let f = object_frame(
            &[0.0, 0.0, 0.05, 0.3, 0.0, 0.0, 0.02, 0.03, 0.05, 0.1, 0.1],
            0.05,
        )
        .expect("vertical");
        assert_eq!(f.vertical_axis, 2);
        assert!((f.height - 0.1).abs() < 1e-12 && (f.top_z - 0.1).abs() < 1e-12);
        assert_eq!(f.a_sorted, [0.02, 0.03, 0.05]);
        assert!((f.horizontal.1 - 0.03).abs() < 1e-12);
        // Lying cylinder: theta = pi/2 puts z along world x; x points down -> vertical axis 0, turned up.
        let f = object_frame(
            &[
                0.0,
                0.0,
                0.02,
                0.0,
                std::f64::consts::FRAC_PI_2,
                0.0,
                0.02,
                0.02,
                0.06,
                0.1,
                1.0,
            ],
            0.05,
        )
        .expect("vertical");
        assert_eq!(f.vertical_axis, 0);
        assert!(f.world_rot.matrix()[(2, 0)] > 0.99);
        assert!((f.world_rot.matrix().determinant() - 1.0).abs() < 1e-9);
        assert!(
            (f.horizontal.2.x.abs() - 1.0).abs() < 1e-9,
            "major axis along world x"
        );
        // Upside down (theta = pi): z points down, turned up; still a rotation.
        let f = object_frame(
            &[
                0.0,
                0.0,
                0.05,
                0.0,
                std::f64::consts::PI,
                0.0,
                0.02,
                0.03,
                0.05,
                0.1,
                0.1,
            ],
            0.05,
        )
        .expect("vertical");
        assert!(
            f.world_rot.matrix()[(2, 2)] > 0.99
                && (f.world_rot.matrix().determinant() - 1.0).abs() < 1e-9
        );
        // Tilted 30 degrees: no vertical axis.
        assert!(
            object_frame(
                &[0.0, 0.0, 0.05, 0.0, 0.52, 0.0, 0.02, 0.03, 0.05, 0.1, 0.1],
                0.05
            )
            .is_none()
        );
    }
}
