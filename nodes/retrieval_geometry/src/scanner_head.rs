//! The laser-stripe scanner head (the paper's LOOKER): a laser fan and a
//! camera at a triangulation angle, and the exact triangulation GUS uses.
//!
//! Head frame `H` (metres): x across the stripe, y along the scan motion, z
//! up. The laser is a point source at the origin fanning out in the plane
//! `y = 0`, downwards; the support plane is at `z = -standoff`. The camera
//! trails the laser at `(0, -baseline, camera_height)` and looks at the middle
//! of the imaging volume. Its image has `columns` columns (one per 0.23 mm at
//! the plane across the 135 mm fan) and `levels + 2 * margin` rows; a stripe
//! point on the plane images at row `margin`, one at the top of the imaging
//! volume (172 mm) at row `margin + levels`.
//!
//! The mapping from a stripe pixel to a height is not linear (perspective):
//! [`ScannerHead::triangulate`] intersects the camera ray with the laser
//! plane (GUS's projection correction), [`ScannerHead::orthographic`] is the
//! linear mapping the orthographic assumption makes.

use crate::{Iso3, Vec3};
use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

/// Geometry of the scanner head; the same values in the simulator and in GUS
/// (a hardware calibration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScannerHead {
    /// Distance from the laser source down to the support plane, metres.
    pub standoff: f64,
    /// Camera offset behind the laser plane along -y, metres.
    pub baseline: f64,
    /// Camera height above the laser source, metres.
    pub camera_height: f64,
    /// Stripe width at the support plane, metres (the paper's 135 mm).
    pub width: f64,
    /// Height of the imaging volume, metres (the paper's 172 mm).
    pub height: f64,
    /// Camera columns across the stripe (135 mm / 0.23 mm).
    pub columns: i64,
    /// Height levels over the imaging volume (172 mm / 0.672 mm).
    pub levels: i64,
    /// Rows of margin below the plane and above the volume.
    pub margin: i64,
}

impl Default for ScannerHead {
    fn default() -> Self {
        Self {
            standoff: 0.40,
            baseline: 0.25,
            camera_height: 0.05,
            width: 0.135,
            height: 0.172,
            columns: 587,
            levels: 256,
            margin: 8,
        }
    }
}

/// The head's camera: a pinhole derived from [`ScannerHead`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Centre in the head frame.
    pub centre: Vec3,
    /// Image x axis (columns) in the head frame.
    pub x_axis: Vec3,
    /// Image y axis (rows).
    pub y_axis: Vec3,
    /// Optical axis.
    pub z_axis: Vec3,
    /// Focal lengths and principal point, pixels.
    pub fx: f64,
    /// Focal length along rows.
    pub fy: f64,
    /// Principal point column.
    pub cx: f64,
    /// Principal point row.
    pub cy: f64,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub rows: usize,
}

impl ScannerHead {
    /// Checks the geometry.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.standoff > self.height && self.height > 0.0) {
            return Err("scanner standoff must exceed the imaging height > 0".into());
        }
        if !(self.baseline > 0.0 && self.width > 0.0 && self.camera_height.is_finite()) {
            return Err("scanner baseline and width must be > 0".into());
        }
        if !(self.columns >= 16 && self.levels >= 16 && self.margin >= 0) {
            return Err("scanner columns and levels must be >= 16, margin >= 0".into());
        }
        Ok(())
    }

    /// Metres per column at the support plane.
    #[allow(clippy::cast_precision_loss)]
    pub fn resolution_x(&self) -> f64 {
        self.width / self.columns as f64
    }

    /// Metres per height level (orthographic).
    #[allow(clippy::cast_precision_loss)]
    pub fn resolution_z(&self) -> f64 {
        self.height / self.levels as f64
    }

    /// The camera model.
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_sign_loss,
        clippy::cast_possible_truncation
    )]
    pub fn camera(&self) -> Camera {
        let centre = Vec3::new(0.0, -self.baseline, self.camera_height);
        let target = Vec3::new(0.0, 0.0, -self.standoff + self.height / 2.0);
        let z_axis = (target - centre).normalize();
        let x_axis = Vec3::x();
        let y_axis = z_axis.cross(&x_axis);
        let plane_point = Vec3::new(0.0, 0.0, -self.standoff);
        let depth0 = (plane_point - centre).dot(&z_axis);
        let fx = self.columns as f64 * depth0 / self.width;
        let norm_v = |h: f64| {
            let p = Vec3::new(0.0, 0.0, -self.standoff + h) - centre;
            p.dot(&y_axis) / p.dot(&z_axis)
        };
        let (v0, vh) = (norm_v(0.0), norm_v(self.height));
        let fy = self.levels as f64 / (vh - v0);
        let cy = self.margin as f64 - fy * v0;
        Camera {
            centre,
            x_axis,
            y_axis,
            z_axis,
            fx,
            fy,
            cx: self.columns as f64 / 2.0,
            cy,
            width: self.columns as usize,
            rows: (self.levels + 2 * self.margin) as usize,
        }
    }

    /// Where a head-frame point images, `(column, row)` (continuous; pixel
    /// centres at integer + 0.5), or `None` behind the camera.
    pub fn project(&self, cam: &Camera, p: &Vec3) -> Option<(f64, f64)> {
        let d = p - cam.centre;
        let z = d.dot(&cam.z_axis);
        if z <= 1e-9 {
            return None;
        }
        Some((
            cam.fx * d.dot(&cam.x_axis) / z + cam.cx,
            cam.fy * d.dot(&cam.y_axis) / z + cam.cy,
        ))
    }

    /// Exact triangulation: the head-frame point on the laser plane that
    /// images at `(column, row)`. Returns `(x, height above the plane)`.
    pub fn triangulate(&self, cam: &Camera, column: f64, row: f64) -> Option<(f64, f64)> {
        let d = cam.x_axis * ((column - cam.cx) / cam.fx)
            + cam.y_axis * ((row - cam.cy) / cam.fy)
            + cam.z_axis;
        if d.y.abs() < 1e-12 {
            return None;
        }
        let t = -cam.centre.y / d.y;
        if t <= 0.0 {
            return None;
        }
        let p = cam.centre + d * t;
        Some((p.x, p.z + self.standoff))
    }

    /// The orthographic assumption: column linear in x, row linear in height.
    #[allow(clippy::cast_precision_loss)]
    pub fn orthographic(&self, column: f64, row: f64) -> (f64, f64) {
        (
            (column - self.columns as f64 / 2.0) * self.resolution_x(),
            (row - self.margin as f64) * self.resolution_z(),
        )
    }

    /// The head frame in the tool frame of an arm whose tool z points along
    /// the laser (down) and whose tool -y is the scan direction.
    pub fn tool_from_head() -> Iso3 {
        Iso3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI),
        )
    }
}

/// The number of camera frames a straight line of `length` at `velocity`
/// produces at `rate` Hz: one at the start and one per `velocity / rate`
/// metres (the Y resolution).
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn frames_for_line(length: f64, velocity: f64, rate: f64) -> u32 {
    ((length / (velocity / rate)) + 1e-6).floor() as u32 + 1
}

/// The head pose that scans along `scan_direction` (unit, horizontal) with
/// its laser source at `position`: head y along the motion, z up, x across.
pub fn head_pose(position: Vec3, scan_direction: Vec3) -> Iso3 {
    let y = Vec3::new(scan_direction.x, scan_direction.y, 0.0).normalize();
    let yaw = y.y.atan2(y.x) - std::f64::consts::FRAC_PI_2;
    Iso3::from_parts(
        nalgebra::Translation3::from(position),
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), yaw),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_and_top_image_at_the_margin_rows() {
        let h = ScannerHead::default();
        let cam = h.camera();
        let (u0, v0) = h
            .project(&cam, &Vec3::new(0.0, 0.0, -h.standoff))
            .expect("visible");
        assert!(
            (u0 - 293.5).abs() < 1e-9 && (v0 - 8.0).abs() < 1e-9,
            "{u0} {v0}"
        );
        let (_, vh) = h
            .project(&cam, &Vec3::new(0.0, 0.0, -h.standoff + h.height))
            .expect("visible");
        assert!((vh - 264.0).abs() < 1e-9, "{vh}");
        // The stripe edge at the plane images at the image edge.
        let (ue, _) = h
            .project(&cam, &Vec3::new(h.width / 2.0, 0.0, -h.standoff))
            .expect("visible");
        assert!((ue - 587.0).abs() < 1e-6, "{ue}");
    }

    #[test]
    fn triangulation_inverts_projection_and_orthographic_errs_on_tall_points() {
        let h = ScannerHead::default();
        let cam = h.camera();
        for &(x, z) in &[(0.0, 0.0), (0.03, 0.05), (-0.02, 0.15), (0.05, 0.01)] {
            let (u, v) = h
                .project(&cam, &Vec3::new(x, 0.0, -h.standoff + z))
                .expect("visible");
            let (xt, zt) = h.triangulate(&cam, u, v).expect("on plane");
            assert!((xt - x).abs() < 1e-9 && (zt - z).abs() < 1e-9);
        }
        let (u, v) = h
            .project(&cam, &Vec3::new(0.03, 0.0, -h.standoff + 0.15))
            .expect("visible");
        let (xo, zo) = h.orthographic(u, v);
        assert!(
            (xo - 0.03).abs() > 0.005 || (zo - 0.15).abs() > 0.005,
            "{xo} {zo}"
        );
    }
}
