//! A height map on a regular grid in a frame: the unified range image of a
//! whole region. Cell `(i, j)` (column i along the frame's x, row j along y)
//! covers `[i res, (i + 1) res) x [j res, (j + 1) res)` from the origin
//! corner; its value is the height above the frame's x-y plane, NaN = no
//! return.

use retrieval_geometry::{Iso3, Vec3};

/// A height map.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    /// Pose of cell (0, 0)'s corner in the world.
    pub world_from_map: Iso3,
    /// Metres per cell along x.
    pub res_x: f64,
    /// Metres per cell along y.
    pub res_y: f64,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Heights, row-major.
    pub data: Vec<f32>,
}

impl HeightMap {
    /// An empty (all NaN) map.
    pub fn new(world_from_map: Iso3, res_x: f64, res_y: f64, width: usize, height: usize) -> Self {
        Self {
            world_from_map,
            res_x,
            res_y,
            width,
            height,
            data: vec![f32::NAN; width * height],
        }
    }

    /// The value at `(i, j)`.
    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.data[j * self.width + i]
    }

    /// The world point of cell `(i, j)`'s centre at its height.
    #[allow(clippy::cast_precision_loss)]
    pub fn world_point(&self, i: usize, j: usize) -> Vec3 {
        let h = f64::from(self.at(i, j));
        self.world_from_map
            .transform_point(
                &Vec3::new(
                    (i as f64 + 0.5) * self.res_x,
                    (j as f64 + 0.5) * self.res_y,
                    h,
                )
                .into(),
            )
            .coords
    }

    /// Fraction of cells with a value.
    #[allow(clippy::cast_precision_loss)]
    pub fn valid_fraction(&self) -> f64 {
        self.data.iter().filter(|v| v.is_finite()).count() as f64 / self.data.len().max(1) as f64
    }
}
