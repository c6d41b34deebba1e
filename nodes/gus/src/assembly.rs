//! Range-image assembly: the frames of one subscan, between a START and a
//! STOP trigger, become one height map in the subscan's image frame.
//!
//! For every frame, each column's stripe row is triangulated to a point of
//! the laser plane (exactly, with the head's calibration: the projection
//! correction; or with the orthographic assumption when that is switched
//! off), moved into the world with the head's pose at exposure, and binned
//! into the image frame given by the trigger: column `floor(x / res_x)`, row
//! `round(y / res_y)`. The pixel keeps the highest point that falls in it;
//! pixels nothing fell in stay NaN (no return).

use retrieval_geometry::scanner_head::{Camera, ScannerHead};
use retrieval_geometry::{Iso3, Vec3};

use crate::stripe_detect::detect_stripe;

/// The geometry of one subscan, from its START trigger.
#[derive(Debug, Clone, PartialEq)]
pub struct SubscanGeometry {
    /// Pose of pixel (0, 0)'s corner; x along columns, y along rows, z up from the plane.
    pub world_from_image: Iso3,
    /// Metres per column.
    pub resolution_x: f64,
    /// Metres per row.
    pub resolution_y: f64,
    /// Image width.
    pub columns: usize,
    /// Image height (= frames expected).
    pub rows: usize,
}

/// Why a frame was not used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// The image does not match the head's camera.
    #[error("frame is {got_w} x {got_h} {encoding}, the camera is {want_w} x {want_h} mono8")]
    Size {
        /// Width received.
        got_w: u32,
        /// Height received.
        got_h: u32,
        /// Encoding received.
        encoding: String,
        /// Camera width.
        want_w: usize,
        /// Camera rows.
        want_h: usize,
    },
    /// Data shorter than step x height.
    #[error("frame data length {len} disagrees with step {step} x height {height}")]
    DataLength {
        /// Bytes.
        len: usize,
        /// Row stride.
        step: u32,
        /// Rows.
        height: u32,
    },
    /// The pose is not finite.
    #[error("frame pose is not finite")]
    Pose,
}

/// The assembler of one subscan.
#[derive(Debug, Clone)]
pub struct Assembler {
    geometry: SubscanGeometry,
    image_from_world: Iso3,
    head: ScannerHead,
    cam: Camera,
    correction: bool,
    min_peak: u8,
    /// Heights, row-major, NaN = no return.
    pub data: Vec<f32>,
    /// Frames used.
    pub frames_received: u32,
}

impl Assembler {
    /// A new, empty range image.
    pub fn new(
        geometry: SubscanGeometry,
        head: ScannerHead,
        correction: bool,
        min_peak: u8,
    ) -> Self {
        let cam = head.camera();
        Self {
            image_from_world: geometry.world_from_image.inverse(),
            data: vec![f32::NAN; geometry.columns * geometry.rows],
            geometry,
            head,
            cam,
            correction,
            min_peak,
            frames_received: 0,
        }
    }

    /// The subscan's geometry.
    pub fn geometry(&self) -> &SubscanGeometry {
        &self.geometry
    }

    /// Checks a frame's layout against the camera.
    pub fn check_frame(
        &self,
        width: u32,
        height: u32,
        step: u32,
        encoding: &str,
        len: usize,
    ) -> Result<(), FrameError> {
        if encoding != "mono8"
            || width as usize != self.cam.width
            || height as usize != self.cam.rows
        {
            return Err(FrameError::Size {
                got_w: width,
                got_h: height,
                encoding: encoding.into(),
                want_w: self.cam.width,
                want_h: self.cam.rows,
            });
        }
        if step < width || len as u64 != u64::from(step) * u64::from(height) {
            return Err(FrameError::DataLength { len, step, height });
        }
        Ok(())
    }

    /// Adds one frame (mono8, the camera's size, rows `step` bytes apart)
    /// taken with the head at `world_from_head`. Returns the returns it had.
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    pub fn add_frame(
        &mut self,
        image: &[u8],
        step: usize,
        world_from_head: &Iso3,
    ) -> Result<usize, FrameError> {
        if !world_from_head
            .to_homogeneous()
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(FrameError::Pose);
        }
        let rows = detect_stripe(image, self.cam.width, self.cam.rows, step, self.min_peak, 3);
        let image_from_head = self.image_from_world * world_from_head;
        let g = &self.geometry;
        let mut n = 0;
        for (c, row) in rows.iter().enumerate() {
            let Some(v) = row else { continue };
            let (x, h) = if self.correction {
                match self.head.triangulate(&self.cam, c as f64 + 0.5, *v) {
                    Some(p) => p,
                    None => continue,
                }
            } else {
                self.head.orthographic(c as f64 + 0.5, *v)
            };
            let p_head = Vec3::new(x, 0.0, h - self.head.standoff);
            let q = image_from_head.transform_point(&p_head.into());
            let (col, row) = (
                (q.x / g.resolution_x).floor(),
                (q.y / g.resolution_y).round(),
            );
            if col < 0.0 || row < 0.0 || col >= g.columns as f64 || row >= g.rows as f64 {
                continue;
            }
            let px = &mut self.data[row as usize * g.columns + col as usize];
            let z = q.z as f32;
            if px.is_nan() || z > *px {
                *px = z;
            }
            n += 1;
        }
        self.frames_received += 1;
        Ok(n)
    }
}
