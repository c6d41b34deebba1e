//! Pictures like the paper's figures 9 and 10: the merged range image (grey
//! levels by height, no-return cells dark red) and the fitted superquadrics
//! seen from above (each object's true-to-fit height map, one hue per
//! object, unidentified obstacles as grey boxes).

use std::path::Path;

use crate::height_map::HeightMap;
use crate::pipeline::SegObject;

/// Writes an RGB image as PNG.
pub fn write_png(path: &Path, width: usize, height: usize, rgb: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(file),
        u32::try_from(width).unwrap_or(0),
        u32::try_from(height).unwrap_or(0),
    );
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(rgb).map_err(|e| e.to_string())
}

/// Row-major RGB of a height map, image row 0 at the map's far y edge (so +y is up).
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn merged_range_image(map: &HeightMap, max_height: f32) -> Vec<u8> {
    let mut rgb = vec![0u8; map.width * map.height * 3];
    for j in 0..map.height {
        for i in 0..map.width {
            let h = map.at(i, j);
            let o = ((map.height - 1 - j) * map.width + i) * 3;
            if h.is_finite() {
                let g = (40.0 + 215.0 * (h / max_height).clamp(0.0, 1.0)) as u8;
                rgb[o..o + 3].copy_from_slice(&[g, g, g]);
            } else {
                rgb[o..o + 3].copy_from_slice(&[90, 0, 0]);
            }
        }
    }
    rgb
}

fn hue(k: usize) -> [f32; 3] {
    const P: [[f32; 3]; 6] = [
        [0.9, 0.3, 0.2],
        [0.2, 0.6, 0.9],
        [0.3, 0.8, 0.3],
        [0.9, 0.7, 0.1],
        [0.7, 0.4, 0.9],
        [0.2, 0.8, 0.8],
    ];
    P[k % P.len()]
}

/// Row-major RGB of the fitted objects seen from above on the map's grid.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
pub fn superquadrics_from_above(
    map: &HeightMap,
    objects: &[SegObject],
    max_height: f32,
) -> Vec<u8> {
    let mut rgb = vec![245u8; map.width * map.height * 3];
    let down = retrieval_geometry::Vec3::new(0.0, 0.0, -1.0);
    for j in 0..map.height {
        for i in 0..map.width {
            let c = map
                .world_from_map
                .transform_point(
                    &retrieval_geometry::Vec3::new(
                        (i as f64 + 0.5) * map.res_x,
                        (j as f64 + 0.5) * map.res_y,
                        1.0,
                    )
                    .into(),
                )
                .coords;
            let o = ((map.height - 1 - j) * map.width + i) * 3;
            let mut best: Option<(f64, usize, bool)> = None;
            for (k, ob) in objects.iter().enumerate() {
                let top = if ob.fitted {
                    ob.sq.ray_intersect(&c, &down, 0.0, 2.0).map(|t| c.z - t)
                } else {
                    let (lo, hi) = ob.bbox;
                    (c.x >= lo.x && c.x <= hi.x && c.y >= lo.y && c.y <= hi.y).then_some(hi.z)
                };
                if let Some(z) = top
                    && best.is_none_or(|(bz, _, _)| z > bz)
                {
                    best = Some((z, k, ob.fitted));
                }
            }
            if let Some((z, k, fitted)) = best {
                let shade = 0.45
                    + 0.55
                        * ((z - map.world_from_map.translation.z) as f32 / max_height)
                            .clamp(0.0, 1.0);
                let col = if fitted { hue(k) } else { [0.55, 0.55, 0.55] };
                for ch in 0..3 {
                    rgb[o + ch] = (255.0 * col[ch] * shade) as u8;
                }
            }
        }
    }
    rgb
}
