//! The merge of a set's subscans into one height map of the whole region
//! (paper section 2.2, fig. 9).
//!
//! The map lies in the region's frame, its origin at the region's corner
//! (less a margin), one cell per `resolution`. Every return of every subscan
//! is splatted over the map cells whose centres its pixel's footprint covers
//! (pixel `(u, v)` covers `[u rx, (u+1) rx) x [v ry - ry/2, v ry + ry/2)` in
//! its image frame), so a cell missing in one view is filled from another;
//! where views overlap the highest surface wins (after each subscan's
//! speckle rejection, the remaining differences are a fraction of a
//! millimetre, and a surface seen by only one view is still a surface).

use retrieval_geometry::Iso3;

use crate::height_map::HeightMap;

/// One subscan's range image, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeImage {
    /// Pose of pixel (0, 0)'s corner.
    pub world_from_image: Iso3,
    /// Metres per column.
    pub res_x: f64,
    /// Metres per row.
    pub res_y: f64,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Heights above the image plane, NaN = no return.
    pub data: Vec<f32>,
}

impl RangeImage {
    /// The image's geometry with no data (to pair with other data).
    #[must_use]
    pub fn clone_header(&self) -> Self {
        Self {
            data: Vec::new(),
            ..*self
        }
    }
}

/// The empty map of a region `length_x` x `length_y` centred on
/// `world_from_region`, with `margin` around it.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn region_map(
    world_from_region: &Iso3,
    length_x: f64,
    length_y: f64,
    margin: f64,
    resolution: f64,
) -> HeightMap {
    let (wx, wy) = (length_x + 2.0 * margin, length_y + 2.0 * margin);
    let origin = world_from_region * Iso3::translation(-wx / 2.0, -wy / 2.0, 0.0);
    HeightMap::new(
        origin,
        resolution,
        resolution,
        (wx / resolution).ceil() as usize,
        (wy / resolution).ceil() as usize,
    )
}

/// `floor` of a finite value in `i64` range, without a libm call (the
/// baseline x86-64 target has no rounding instruction).
#[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
fn floor_i(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from(x < t as f64)
}

/// `ceil` of a finite value in `i64` range.
#[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
fn ceil_i(x: f64) -> i64 {
    let t = x as i64;
    t + i64::from(x > t as f64)
}

/// Splats `img` into `map`; returns the cells it touched.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
pub fn splat(map: &mut HeightMap, img: &RangeImage) -> usize {
    let map_from_image = map.world_from_map.inverse() * img.world_from_image;
    // The rigid map as a matrix and a vector: c = t + x X + y Y + h Z.
    let rot = map_from_image.rotation.to_rotation_matrix().into_inner();
    let t = map_from_image.translation.vector;
    let (cx, cy, cz) = (
        rot.column(0).into_owned(),
        rot.column(1).into_owned(),
        rot.column(2).into_owned(),
    );
    // The footprint, a hair larger so that rounding never leaves a seam between pixels.
    const EPS: f64 = 1e-7;
    let (hx, hy) = (img.res_x / 2.0 + EPS, img.res_y / 2.0 + EPS);
    // Half extents of the footprint's bounding box in the map.
    let ex = rot[(0, 0)].abs() * hx + rot[(0, 1)].abs() * hy;
    let ey = rot[(1, 0)].abs() * hx + rot[(1, 1)].abs() * hy;
    let (wmax, hmax) = (map.width as f64 - 1.0, map.height as f64 - 1.0);
    let (inv_rx, inv_ry) = (1.0 / map.res_x, 1.0 / map.res_y);
    let mut touched = 0;
    for v in 0..img.height {
        let row = &img.data[v * img.width..(v + 1) * img.width];
        let yc = v as f64 * img.res_y;
        for (u, h) in row.iter().enumerate() {
            if !h.is_finite() {
                continue;
            }
            let xc = (u as f64 + 0.5) * img.res_x;
            // The footprint's centre on the image plane, and the return above it.
            let foot = t + cx * xc + cy * yc;
            let z = (foot.z + cz.z * f64::from(*h)) as f32;
            let i0 = ceil_i(((foot.x - ex) * inv_rx - 0.5).max(-1.0)).max(0);
            let i1 = floor_i(((foot.x + ex) * inv_rx - 0.5).min(wmax));
            let j0 = ceil_i(((foot.y - ey) * inv_ry - 0.5).max(-1.0)).max(0);
            let j1 = floor_i(((foot.y + ey) * inv_ry - 0.5).min(hmax));
            if i1 < i0 || j1 < j0 {
                continue;
            }
            for j in (j0 as usize)..=(j1 as usize) {
                let my = (j as f64 + 0.5) * map.res_y - foot.y;
                for i in (i0 as usize)..=(i1 as usize) {
                    let mx = (i as f64 + 0.5) * map.res_x - foot.x;
                    // The cell centre in the image frame, relative to the footprint's centre.
                    let (qx, qy) = (
                        cx.x * mx + cx.y * my - cx.z * foot.z,
                        cy.x * mx + cy.y * my - cy.z * foot.z,
                    );
                    if qx < -hx || qx >= hx || qy < -hy || qy >= hy {
                        continue;
                    }
                    let cell = &mut map.data[j * map.width + i];
                    if cell.is_nan() || z > *cell {
                        *cell = z;
                    }
                    touched += 1;
                }
            }
        }
    }
    touched
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::Vec3;

    #[test]
    fn integer_floor_and_ceil_match_the_float_ones() {
        for x in [-2.5, -2.0, -0.3, 0.0, 0.3, 1.0, 1.7, 1e9 + 0.5] {
            assert_eq!(floor_i(x) as f64, f64::floor(x), "{x}");
            assert_eq!(ceil_i(x) as f64, f64::ceil(x), "{x}");
        }
    }

    #[test]
    fn two_views_fill_each_others_holes() {
        let map0 = region_map(&Iso3::identity(), 0.01, 0.01, 0.0, 0.001);
        assert_eq!((map0.width, map0.height), (10, 10));
        // View A covers the left half, view B (turned by pi) the right half.
        let mut a = RangeImage {
            world_from_image: Iso3::translation(-0.005, -0.005, 0.0),
            res_x: 0.0005,
            res_y: 0.0005,
            width: 20,
            height: 21,
            data: vec![0.02; 20 * 21],
        };
        for v in 0..21 {
            for u in 10..20 {
                a.data[v * 20 + u] = f32::NAN;
            }
        }
        let mut b = a.clone();
        b.world_from_image = Iso3::from_parts(
            nalgebra::Translation3::new(0.005, 0.005, 0.0),
            nalgebra::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI),
        );
        b.data
            .iter_mut()
            .for_each(|h| *h = if h.is_nan() { f32::NAN } else { 0.03 });
        let mut map = map0.clone();
        splat(&mut map, &a);
        let left = map.valid_fraction();
        splat(&mut map, &b);
        assert!((left - 0.5).abs() < 0.11, "{left}");
        assert!(map.valid_fraction() > 0.95, "{}", map.valid_fraction());
        assert!((map.at(1, 5) - 0.02).abs() < 1e-6 && (map.at(8, 5) - 0.03).abs() < 1e-6);
    }
}
