//! Validation of incoming `sensor_msgs/Image`, before any kernel sees it.
//!
//! A height map must be 32FC1 (REP-118: metres, NaN = no return), with
//! `step >= 4 * width`, `data.len() == step * height`, and a size the node is
//! willing to hold. The checked view copies the pixels into row-major `f32`.

use retrieval_msgs::sensor_msgs::Image;
use thiserror::Error;

/// Why an image was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum ImageError {
    /// The encoding is not the one required.
    #[error("encoding {got:?} is not {want}")]
    Encoding {
        /// What was received.
        got: String,
        /// What is required.
        want: &'static str,
    },
    /// Zero width or height.
    #[error("empty image ({width} x {height})")]
    Empty {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// More pixels than allowed.
    #[error("image of {width} x {height} exceeds the limit of {limit} pixels")]
    TooLarge {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// The limit.
        limit: u64,
    },
    /// The row stride is shorter than a row.
    #[error("step {step} is shorter than width {width} x {bytes_per_pixel} bytes")]
    Step {
        /// Row stride in bytes.
        step: u32,
        /// Width.
        width: u32,
        /// Bytes per pixel.
        bytes_per_pixel: u32,
    },
    /// The data length disagrees with step x height.
    #[error("data length {len} disagrees with step {step} x height {height} = {expected}")]
    DataLength {
        /// Bytes received.
        len: usize,
        /// Row stride.
        step: u32,
        /// Rows.
        height: u32,
        /// Bytes expected.
        expected: u64,
    },
}

/// Pixels allowed in one image by default (64 Mpx).
pub const DEFAULT_MAX_PIXELS: u64 = 64 * 1024 * 1024;

/// A validated 32FC1 image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width * height` values, metres; NaN = no return.
    pub data: Vec<f32>,
}

impl HeightImage {
    /// The value at column `u`, row `v`.
    pub fn at(&self, u: usize, v: usize) -> f32 {
        self.data[v * self.width + u]
    }
    /// Fraction of pixels with a return (finite values).
    pub fn valid_fraction(&self) -> f64 {
        if self.data.is_empty() {
            return 0.0;
        }
        #[allow(clippy::cast_precision_loss)]
        let f = self.data.iter().filter(|v| v.is_finite()).count() as f64 / self.data.len() as f64;
        f
    }
}

/// Checks the geometry of an image of `bytes_per_pixel` in `encoding`.
pub fn check_layout(
    img: &Image,
    encoding: &'static str,
    bytes_per_pixel: u32,
    max_pixels: u64,
) -> Result<(), ImageError> {
    if img.encoding != encoding {
        return Err(ImageError::Encoding {
            got: img.encoding.clone(),
            want: encoding,
        });
    }
    if img.width == 0 || img.height == 0 {
        return Err(ImageError::Empty {
            width: img.width,
            height: img.height,
        });
    }
    if u64::from(img.width) * u64::from(img.height) > max_pixels {
        return Err(ImageError::TooLarge {
            width: img.width,
            height: img.height,
            limit: max_pixels,
        });
    }
    if u64::from(img.step) < u64::from(img.width) * u64::from(bytes_per_pixel) {
        return Err(ImageError::Step {
            step: img.step,
            width: img.width,
            bytes_per_pixel,
        });
    }
    let expected = u64::from(img.step) * u64::from(img.height);
    if img.data.len() as u64 != expected {
        return Err(ImageError::DataLength {
            len: img.data.len(),
            step: img.step,
            height: img.height,
            expected,
        });
    }
    Ok(())
}

/// Validates a 32FC1 height map and copies it out.
pub fn height_image(img: &Image, max_pixels: u64) -> Result<HeightImage, ImageError> {
    check_layout(img, "32FC1", 4, max_pixels)?;
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    let mut data = Vec::with_capacity(w * h);
    for row in img.data.chunks_exact(step).take(h) {
        for px in row[..4 * w].chunks_exact(4) {
            let b = [px[0], px[1], px[2], px[3]];
            data.push(if img.is_bigendian != 0 {
                f32::from_be_bytes(b)
            } else {
                f32::from_le_bytes(b)
            });
        }
    }
    Ok(HeightImage {
        width: w,
        height: h,
        data,
    })
}

/// Encodes row-major metres as a 32FC1 image (little endian).
pub fn to_image(
    header: retrieval_msgs::std_msgs::Header,
    width: u32,
    height: u32,
    data: &[f32],
) -> Image {
    let mut bytes = Vec::with_capacity(data.len() * 4);
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    Image {
        header,
        height,
        width,
        encoding: "32FC1".into(),
        is_bigendian: 0,
        step: width * 4,
        data: bytes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, vals: &[f32]) -> Image {
        to_image(Default::default(), w, h, vals)
    }

    #[test]
    fn roundtrip_and_nan() {
        let i = img(2, 2, &[0.0, f32::NAN, 0.25, 1.5]);
        let h = height_image(&i, DEFAULT_MAX_PIXELS).expect("valid");
        assert_eq!(h.at(0, 1), 0.25);
        assert!(h.at(1, 0).is_nan());
        assert_eq!(h.valid_fraction(), 0.75);
    }

    #[test]
    fn padded_rows_and_big_endian() {
        let mut i = img(1, 2, &[1.0, 2.0]);
        i.step = 8;
        i.is_bigendian = 1;
        i.data = [1.0f32.to_be_bytes(), [0; 4], 2.0f32.to_be_bytes(), [0; 4]].concat();
        assert_eq!(
            height_image(&i, DEFAULT_MAX_PIXELS).expect("valid").data,
            vec![1.0, 2.0]
        );
    }

    #[test]
    fn malformed_images_are_rejected() {
        let mut i = img(2, 2, &[0.0; 4]);
        i.data.pop();
        assert!(matches!(
            height_image(&i, DEFAULT_MAX_PIXELS),
            Err(ImageError::DataLength { len: 15, .. })
        ));
        let mut i = img(2, 2, &[0.0; 4]);
        i.encoding = "16UC1".into();
        assert!(matches!(
            height_image(&i, DEFAULT_MAX_PIXELS),
            Err(ImageError::Encoding { .. })
        ));
        let mut i = img(2, 2, &[0.0; 4]);
        i.step = 4;
        assert!(matches!(
            height_image(&i, DEFAULT_MAX_PIXELS),
            Err(ImageError::Step { .. })
        ));
        assert!(matches!(
            height_image(&img(0, 0, &[]), DEFAULT_MAX_PIXELS),
            Err(ImageError::Empty { .. })
        ));
        assert!(matches!(
            height_image(&img(2, 2, &[0.0; 4]), 3),
            Err(ImageError::TooLarge { .. })
        ));
    }
}
