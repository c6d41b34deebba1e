//! Pictures like the paper's figures 9 and 10, in the world frame over the
//! run's figure extent: the merged range image (height above the table on a
//! colour bar in millimetres, cells without a return dark grey) and the
//! fitted superquadrics seen from above (one hue per object, shaded by
//! height, unidentified obstacles grey, each labelled with its id), both with
//! the scanned area's outline and the regions too small to grasp marked.

use std::path::Path;

use retrieval_figures::{Extent, Figure, Key, Rgb, Shape, Side, shade, viridis};
use retrieval_geometry::Vec3;

use crate::height_map::HeightMap;
use crate::pipeline::Segmentation;

/// Top of the colour bar and of the shading, metres above the table.
pub const MAX_HEIGHT: f64 = 0.18;
const NO_RETURN: Rgb = (70, 70, 70);
const OBSTACLE: Rgb = (150, 150, 150);
const OUTLINE: Rgb = (30, 30, 30);
const CULLED: Rgb = (220, 0, 120);

fn hue(k: usize) -> Rgb {
    const P: [Rgb; 8] = [
        (230, 76, 51),
        (51, 153, 230),
        (76, 204, 76),
        (230, 178, 25),
        (178, 102, 230),
        (51, 204, 204),
        (240, 120, 180),
        (140, 110, 60),
    ];
    P[k % P.len()]
}

/// The height-map cell under a world point (x, y), if inside the map.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
fn cell(map: &HeightMap, x: f64, y: f64) -> Option<(usize, usize)> {
    let p = map
        .world_from_map
        .inverse_transform_point(&Vec3::new(x, y, map.world_from_map.translation.z).into());
    let (i, j) = (p.x / map.res_x, p.y / map.res_y);
    (i >= 0.0 && j >= 0.0 && (i as usize) < map.width && (j as usize) < map.height)
        .then_some((i as usize, j as usize))
}

/// The scanned area's outline (the map's edges), world x-y.
#[allow(clippy::cast_precision_loss)]
fn outline(map: &HeightMap) -> Shape {
    let (w, h) = (map.width as f64 * map.res_x, map.height as f64 * map.res_y);
    let points = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        .iter()
        .map(|&(u, v)| {
            let p = map
                .world_from_map
                .transform_point(&Vec3::new(u, v, 0.0).into());
            (p.x, p.y)
        })
        .collect();
    Shape::Line {
        points,
        colour: OUTLINE,
        width: 1,
        closed: true,
    }
}

fn culled_marks(seg: &Segmentation) -> Vec<Shape> {
    seg.culled
        .iter()
        .map(|c| Shape::Cross {
            at: (c.centroid.x, c.centroid.y),
            colour: CULLED,
            size: 6,
        })
        .collect()
}

fn labels(seg: &Segmentation) -> Vec<Shape> {
    seg.objects
        .iter()
        .map(|o| {
            let c = o.sq.world_from_object.translation.vector;
            let (x, y) = if o.fitted {
                (c.x, c.y)
            } else {
                (
                    0.5 * (o.bbox.0.x + o.bbox.1.x),
                    0.5 * (o.bbox.0.y + o.bbox.1.y),
                )
            };
            Shape::Label {
                at: (x, y),
                text: format!("#{}", o.id),
                colour: (0, 0, 0),
            }
        })
        .collect()
}

fn common_keys(seg: &Segmentation) -> Vec<Key> {
    let mut keys = vec![Key::Line(OUTLINE, "scanned area".into())];
    if !seg.culled.is_empty() {
        keys.push(Key::Line(
            CULLED,
            format!("{} region(s) too small", seg.culled.len()),
        ));
    }
    keys
}

/// The merged range image (figure 9).
pub fn merged_range_image<'a>(
    seg: &'a Segmentation,
    title: &str,
    extent: Extent,
) -> FigureData<'a> {
    let map = &seg.map;
    let raster = move |x: f64, y: f64| {
        cell(map, x, y).map(|(i, j)| {
            let h = map.at(i, j);
            if h.is_finite() {
                viridis(1e3 * f64::from(h), 1e3 * MAX_HEIGHT)
            } else {
                NO_RETURN
            }
        })
    };
    let mut shapes = vec![outline(map)];
    shapes.extend(culled_marks(seg));
    shapes.extend(labels(seg));
    let mut keys = vec![Key::Fill(NO_RETURN, "no return".into())];
    keys.extend(common_keys(seg));
    FigureData {
        title: title.to_string(),
        extent,
        raster: Box::new(raster),
        shapes,
        side: Side::ColourBar {
            label: "height above the table (mm)".into(),
            max: 1e3 * MAX_HEIGHT,
            keys,
        },
    }
}

/// The fitted superquadrics seen from above (figure 10).
pub fn superquadrics_from_above<'a>(
    seg: &'a Segmentation,
    title: &str,
    extent: Extent,
) -> FigureData<'a> {
    let plane = seg.map.world_from_map.translation.z;
    let down = Vec3::new(0.0, 0.0, -1.0);
    let objects = &seg.objects;
    let raster = move |x: f64, y: f64| {
        let c = Vec3::new(x, y, plane + 1.0);
        let mut best: Option<(f64, usize, bool)> = None;
        for (k, ob) in objects.iter().enumerate() {
            let (lo, hi) = ob.bbox;
            let top = if ob.fitted {
                ob.sq.ray_intersect(&c, &down, 0.0, 2.0).map(|t| c.z - t)
            } else {
                (x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y).then_some(hi.z)
            };
            if let Some(z) = top
                && best.is_none_or(|(bz, _, _)| z > bz)
            {
                best = Some((z, k, ob.fitted));
            }
        }
        best.map(|(z, k, fitted)| {
            let col = if fitted { hue(k) } else { OBSTACLE };
            shade(
                col,
                0.45 + 0.55 * ((z - plane) / MAX_HEIGHT).clamp(0.0, 1.0),
            )
        })
    };
    let mut shapes = vec![outline(&seg.map)];
    shapes.extend(culled_marks(seg));
    shapes.extend(labels(seg));
    let mut keys: Vec<Key> = seg
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let [.., a1, a2, a3, e1, e2] = o.sq.params();
            if o.fitted {
                Key::Fill(
                    hue(k),
                    format!(
                        "#{}: {:.0}x{:.0}x{:.0} mm, e {:.1}/{:.1}",
                        o.id,
                        2e3 * a1,
                        2e3 * a2,
                        2e3 * a3,
                        e1,
                        e2
                    ),
                )
            } else {
                Key::Fill(OBSTACLE, format!("#{}: unidentified", o.id))
            }
        })
        .collect();
    keys.push(Key::Note("brighter: higher".into()));
    keys.extend(common_keys(seg));
    FigureData {
        title: title.to_string(),
        extent,
        raster: Box::new(raster),
        shapes,
        side: Side::Legend(keys),
    }
}

/// A figure with its raster owned (the nodes keep it for one write).
pub struct FigureData<'a> {
    title: String,
    extent: Extent,
    raster: Box<dyn Fn(f64, f64) -> Option<Rgb> + 'a>,
    shapes: Vec<Shape>,
    side: Side,
}

impl std::fmt::Debug for FigureData<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FigureData")
            .field("title", &self.title)
            .finish_non_exhaustive()
    }
}

impl FigureData<'_> {
    /// Writes it as PNG.
    pub fn write(self, path: &Path) -> Result<(), String> {
        retrieval_figures::write_png(
            path,
            &Figure {
                title: self.title,
                extent: self.extent,
                raster: Some(&*self.raster),
                shapes: self.shapes,
                side: self.side,
            },
        )
    }
}
