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

use retrieval_geometry::{Iso3, Vec3};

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

/// Splats `img` into `map`; returns the cells it touched.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
pub fn splat(map: &mut HeightMap, img: &RangeImage) -> usize {
    let map_from_image = map.world_from_map.inverse() * img.world_from_image;
    let image_from_map = map_from_image.inverse();
    let mut touched = 0;
    for v in 0..img.height {
        for u in 0..img.width {
            let h = img.data[v * img.width + u];
            if !h.is_finite() {
                continue;
            }
            // The footprint, a hair larger so that rounding never leaves a seam between pixels.
            const EPS: f64 = 1e-7;
            let (x0, x1) = (u as f64 * img.res_x - EPS, (u + 1) as f64 * img.res_x + EPS);
            let (y0, y1) = (
                (v as f64 - 0.5) * img.res_y - EPS,
                (v as f64 + 0.5) * img.res_y + EPS,
            );
            let centre = map_from_image
                .transform_point(&Vec3::new((x0 + x1) / 2.0, (y0 + y1) / 2.0, f64::from(h)).into());
            let z = centre.z as f32;
            let mut lo = (f64::INFINITY, f64::INFINITY);
            let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                let c = map_from_image.transform_point(&Vec3::new(x, y, 0.0).into());
                lo = (lo.0.min(c.x), lo.1.min(c.y));
                hi = (hi.0.max(c.x), hi.1.max(c.y));
            }
            let i0 = ((lo.0 / map.res_x - 0.5).ceil()).max(0.0) as usize;
            let i1 = ((hi.0 / map.res_x - 0.5).floor()).min(map.width as f64 - 1.0);
            let j0 = ((lo.1 / map.res_y - 0.5).ceil()).max(0.0) as usize;
            let j1 = ((hi.1 / map.res_y - 0.5).floor()).min(map.height as f64 - 1.0);
            if i1 < 0.0 || j1 < 0.0 {
                continue;
            }
            for j in j0..=(j1 as usize) {
                for i in i0..=(i1 as usize) {
                    let c = Vec3::new(
                        (i as f64 + 0.5) * map.res_x,
                        (j as f64 + 0.5) * map.res_y,
                        0.0,
                    );
                    let q = image_from_map.transform_point(&c.into());
                    if q.x < x0 || q.x >= x1 || q.y < y0 || q.y >= y1 {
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
