//! The image front end of the paper's section 2.2 on a merged height map:
//! the height threshold, the mask erosion, 8-connected labelling and the
//! region statistics (area and subwindow), as one call for benchmarks and
//! for the comparison with OpenCV.

use crate::bitmask::BitMask;
use crate::region_growing::{Region, label_mask};

/// Thresholds `heights` (row-major, NaN = no return) at `threshold`, erodes
/// by `radius`, labels; returns the label image (0 = background) and the
/// regions.
pub fn front_end(
    heights: &[f32],
    width: usize,
    height: usize,
    threshold: f32,
    radius: usize,
) -> (Vec<u32>, Vec<Region>) {
    let mask = BitMask::above(heights, width, height, threshold).eroded(radius);
    label_mask(&mask)
}

/// A synthetic tabletop of `n` boxes and discs on a `w` x `h` grid (seeded).
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
pub fn synthetic_tabletop(w: usize, h: usize, n: usize, seed: u64) -> Vec<f32> {
    let mut rng = retrieval_geometry::SplitMix64::new(seed);
    let mut img = vec![0.0f32; w * h];
    for v in &mut img {
        *v = (rng.uniform() * 0.002) as f32;
    }
    for k in 0..n {
        let (cx, cy) = (rng.uniform() * w as f64, rng.uniform() * h as f64);
        let (rx, ry) = (
            rng.range(0.02, 0.06) * w as f64,
            rng.range(0.02, 0.06) * h as f64,
        );
        let top = rng.range(0.01, 0.15) as f32;
        let (x0, x1) = ((cx - rx).max(0.0) as usize, ((cx + rx) as usize).min(w - 1));
        let (y0, y1) = ((cy - ry).max(0.0) as usize, ((cy + ry) as usize).min(h - 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = ((x as f64 - cx) / rx, (y as f64 - cy) / ry);
                if k % 2 == 0 || dx * dx + dy * dy <= 1.0 {
                    img[y * w + x] = top;
                }
            }
        }
    }
    img
}
