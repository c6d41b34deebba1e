//! The whole segmentation of one subscan set: speckle rejection per
//! subscan, merge into the region's height map, the height threshold, mask
//! erosion, 8-connected region growing, the area cut, a resting superquadric
//! fit per region, and for a poorly fitted region the split at height edges
//! (kept only when the parts are explained better); what stays poor is an
//! unidentified obstacle with its bounding box.

use std::time::Instant;

use retrieval_geometry::{Iso3, Superquadric, Vec3};

use crate::Params;
use crate::bitmask::BitMask;
use crate::erosion::reject_speckles;
use crate::height_map::HeightMap;
use crate::merge::{RangeImage, region_map, splat};
use crate::region_growing::label_mask;
use crate::superquadric_fit::{Fit, FitOptions, fit_resting_with_walls};
use rayon::prelude::*;

/// One object of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SegObject {
    /// 1-based id within the scene.
    pub id: u32,
    /// Fitted (true) or an unidentified obstacle.
    pub fitted: bool,
    /// The superquadric (for an obstacle, the best attempt).
    pub sq: Superquadric,
    /// RMS radial distance, metres.
    pub rms: f64,
    /// Inlier fraction in [0, 1].
    pub quality: f64,
    /// World bounding box of the region's points.
    pub bbox: (Vec3, Vec3),
    /// Area in map cells.
    pub area: usize,
    /// Points used.
    pub num_points: usize,
    /// Id of the region it was split from (0 = none).
    pub split_from: u32,
    /// Its points reach the edge of the scanned area: the object may extend beyond it.
    pub touches_border: bool,
}

/// A region dropped by the area cut (too small to grasp), reported.
#[derive(Debug, Clone, PartialEq)]
pub struct Culled {
    /// Mean position of its cells in the world; z its highest point.
    pub centroid: Vec3,
    /// Area in map cells.
    pub area: usize,
    /// Area in square metres.
    pub area_m2: f64,
}

impl SegObject {
    /// An object from a fit of a region's points.
    fn from_fit(
        id: u32,
        fitted: bool,
        fit: &crate::superquadric_fit::Fit,
        pts: &[Vec3],
        plane_z: f64,
        area: usize,
        split_from: u32,
    ) -> Self {
        Self {
            id,
            fitted,
            sq: fit.sq,
            rms: fit.rms,
            quality: fit.inlier_fraction,
            bbox: bbox(pts, plane_z),
            area,
            num_points: pts.len(),
            split_from,
            touches_border: false,
        }
    }
}

/// Time spent per step, seconds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings {
    /// Speckle rejection and merge.
    pub merge: f64,
    /// Threshold, erosion, labelling.
    pub regions: f64,
    /// Fits and splits.
    pub fitting: f64,
}

/// The result.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The merged height map (heights above the plane).
    pub map: HeightMap,
    /// The objects.
    pub objects: Vec<SegObject>,
    /// The region label of each map cell (0 = none), after the area cut.
    pub labels: Vec<u32>,
    /// Regions found before the area cut.
    pub regions_found: usize,
    /// Regions the area cut dropped, from `min_reported_area` on.
    pub culled: Vec<Culled>,
    /// Spurious returns rejected.
    pub speckles: usize,
    /// Height above the plane of the map's highest surface: the lowest of
    /// its [`HIGHEST_SURFACE_CELLS`] highest cells (a stray return alone
    /// does not count), metres; 0 when the map has fewer returns.
    pub highest_surface: f64,
    /// Timings.
    pub timings: Timings,
}

/// Cells that must reach a height for it to count as the map's highest
/// surface (a patch of 2.5 x 2.5 mm at the default 0.5 mm merge resolution).
pub const HIGHEST_SURFACE_CELLS: usize = 25;

/// The lowest of the `k` highest finite heights, 0 when there are fewer.
fn kth_highest(data: &[f32], k: usize) -> f64 {
    let mut finite: Vec<f32> = data.iter().copied().filter(|h| h.is_finite()).collect();
    if k == 0 || finite.len() < k {
        return 0.0;
    }
    let (_, kth, _) = finite.select_nth_unstable_by(k - 1, |a, b| b.total_cmp(a));
    f64::from(*kth).max(0.0)
}

/// The region's surface points, and points on its silhouette's walls: an
/// object resting on the plane fills the space under its outline down to the
/// plane, and a height map alone (few side returns) would let a flat slab of
/// any width explain the top just as well.
fn points_of(map: &HeightMap, cells: &[usize]) -> (Vec<Vec3>, Vec<Vec3>) {
    let (w, h) = (map.width, map.height);
    let inside: std::collections::HashSet<usize> = cells.iter().copied().collect();
    let pts: Vec<Vec3> = cells
        .iter()
        .map(|&c| map.world_point(c % w, c / w))
        .collect();
    let base = map.world_from_map.translation.z;
    let mut walls = Vec::new();
    for &c in cells {
        let (u, v) = (c % w, c / w);
        let boundary = u == 0
            || v == 0
            || u + 1 >= w
            || v + 1 >= h
            || [c - 1, c + 1, c - w, c + w]
                .iter()
                .any(|n| !inside.contains(n));
        if boundary {
            let top = map.world_point(u, v);
            for f in [0.2, 0.45, 0.7] {
                walls.push(Vec3::new(top.x, top.y, base + f * (top.z - base)));
            }
        }
    }
    (pts, walls)
}

fn bbox(points: &[Vec3], plane_z: f64) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    lo.z = plane_z;
    (lo, hi)
}

/// Splits a region's cells at height edges: cells with a 4-neighbour in the
/// region more than `edge` higher or lower are removed and the rest relabelled.
fn split_at_edges(
    map: &HeightMap,
    cells: &[usize],
    edge: f32,
    min_area: usize,
    radius: usize,
) -> Vec<Vec<usize>> {
    let (w, h) = (map.width, map.height);
    let mut inside = vec![false; w * h];
    for &c in cells {
        inside[c] = true;
    }
    let mut keep = inside.clone();
    for &c in cells {
        let (u, v) = (c % w, c / w);
        let hc = map.data[c];
        let neighbours = [
            (u.wrapping_sub(1), v),
            (u + 1, v),
            (u, v.wrapping_sub(1)),
            (u, v + 1),
        ];
        if neighbours.iter().any(|&(x, y)| {
            x < w && y < h && inside[y * w + x] && (map.data[y * w + x] - hc).abs() > edge
        }) {
            keep[c] = false;
        }
    }
    let (labels, regions) = label_mask(&BitMask::from_bools(&keep, w, h).eroded(radius));
    let mut parts: Vec<Vec<usize>> = vec![Vec::new(); regions.len()];
    for (c, l) in labels.iter().enumerate() {
        if *l > 0 {
            parts[*l as usize - 1].push(c);
        }
    }
    parts.retain(|p| p.len() >= min_area);
    parts
}

/// Candidate splits of a region across its major axis, at its silhouette's
/// waist or its largest step in width, where two touching objects of the
/// same height meet; each candidate is two parts.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
fn split_at_waist(map: &HeightMap, cells: &[usize], min_area: usize) -> Vec<Vec<Vec<usize>>> {
    let w = map.width;
    let n = cells.len() as f64;
    if cells.len() < 2 * min_area.max(1) {
        return Vec::new();
    }
    let xy: Vec<(f64, f64)> = cells
        .iter()
        .map(|&c| ((c % w) as f64, (c / w) as f64))
        .collect();
    let (mx, my) = xy
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (x, y) in &xy {
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
        sxy += (x - mx) * (y - my);
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (angle.cos(), angle.sin());
    let along: Vec<f64> = xy
        .iter()
        .map(|(x, y)| (x - mx) * c + (y - my) * s)
        .collect();
    let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bins = (hi - lo).ceil() as usize + 1;
    if bins < 10 {
        return Vec::new();
    }
    let mut width = vec![0usize; bins];
    for a in &along {
        width[(a - lo) as usize] += 1;
    }
    // Candidate cuts in the middle 60 %: the narrowest bin when it is clearly
    // narrower than both sides (a waist), and the largest step in width (two
    // objects of different widths face to face).
    let (from, to) = (bins / 5, bins - bins / 5);
    let mut cuts = Vec::new();
    if let Some(cut) = (from..to).min_by_key(|&b| width[b]) {
        let left = width[..cut].iter().copied().max().unwrap_or(0);
        let right = width[cut + 1..].iter().copied().max().unwrap_or(0);
        if (width[cut] as f64) <= WAIST_RATIO * left.min(right) as f64 {
            cuts.push(cut);
        }
    }
    let step = |b: usize| width[b + 1].abs_diff(width[b.saturating_sub(1)]);
    if let Some(cut) = (from.max(1)..to.min(bins - 1)).max_by_key(|&b| step(b))
        && (step(cut) as f64) >= STEP_RATIO * width[cut].max(1) as f64
        && !cuts.contains(&cut)
    {
        cuts.push(cut);
    }
    cuts.into_iter()
        .filter_map(|cut| {
            let cut_at = lo + cut as f64 + 0.5;
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for (c, x) in cells.iter().zip(&along) {
                if *x < cut_at { a.push(*c) } else { b.push(*c) }
            }
            let parts: Vec<Vec<usize>> =
                [a, b].into_iter().filter(|p| p.len() >= min_area).collect();
            (parts.len() == 2).then_some(parts)
        })
        .collect()
}

/// A step is a change of width of at least this share between neighbouring bins.
const STEP_RATIO: f64 = 0.2;

/// A waist is a cut whose width is below this share of the narrower side's widest.
const WAIST_RATIO: f64 = 0.8;

/// One fitted part of a region: the whole region, or one side of a split.
struct Part {
    fit: Fit,
    points: Vec<Vec3>,
    cells: usize,
    good: bool,
}

/// Fits one region; a poor fit is split at height edges, the split kept only
/// when it explains more. Empty when no fit is possible.
fn fit_region(
    map: &HeightMap,
    region_cells: &[usize],
    plane_z: f64,
    min_area: usize,
    options: &FitOptions,
    p: &Params,
) -> Vec<Part> {
    let (pts, walls) = points_of(map, region_cells);
    let Ok(fit) = fit_resting_with_walls(&pts, &walls, plane_z, options) else {
        return Vec::new();
    };
    let whole = |fit: Fit, good: bool, points: Vec<Vec3>| {
        vec![Part {
            fit,
            points,
            cells: region_cells.len(),
            good,
        }]
    };
    let good = fit.inlier_fraction >= p.min_fit_quality;
    if fit.inlier_fraction >= p.split_below_quality || !p.split_touching {
        return whole(fit, good, pts);
    }
    // Candidate partitions: at height edges, else at the silhouette's waist or step.
    let edges = split_at_edges(
        map,
        region_cells,
        p.split_edge_height as f32,
        min_area / 2,
        1,
    );
    let candidates = if edges.len() >= 2 {
        vec![edges]
    } else {
        split_at_waist(map, region_cells, min_area / 2)
    };
    let mut best: Option<(f64, Vec<Part>)> = None;
    for parts in candidates {
        let mut split = Vec::new();
        for part in &parts {
            let (pp, pw) = points_of(map, part);
            if let Ok(f) = fit_resting_with_walls(&pp, &pw, plane_z, options) {
                let good = f.inlier_fraction >= p.min_fit_quality;
                split.push(Part {
                    fit: f,
                    points: pp,
                    cells: part.len(),
                    good,
                });
            }
        }
        let total: usize = split.iter().map(|s| s.cells).sum();
        #[allow(clippy::cast_precision_loss)]
        let quality = split
            .iter()
            .map(|s| s.fit.inlier_fraction * s.cells as f64)
            .sum::<f64>()
            / total.max(1) as f64;
        if split.len() >= 2 && best.as_ref().is_none_or(|(q, _)| quality > *q) {
            best = Some((quality, split));
        }
    }
    let (split_quality, split) = best.unwrap_or((0.0, Vec::new()));
    if split.len() >= 2 && split_quality > fit.inlier_fraction + 0.05 {
        split
    } else {
        whole(fit, good, pts)
    }
}

/// A culled region's report.
#[allow(clippy::cast_precision_loss)]
fn culled_region(map: &HeightMap, cells: &[usize]) -> Culled {
    let mut sum = Vec3::zeros();
    let mut top = f64::NEG_INFINITY;
    for &c in cells {
        let q = map.world_point(c % map.width, c / map.width);
        sum += q;
        top = top.max(q.z);
    }
    let n = cells.len().max(1) as f64;
    let mut centroid = sum / n;
    centroid.z = top;
    Culled {
        centroid,
        area: cells.len(),
        area_m2: cells.len() as f64 * map.res_x * map.res_y,
    }
}

/// Segments the subscans of a region.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::too_many_lines
)]
pub fn segment(
    images: &[RangeImage],
    world_from_region: &Iso3,
    length_x: f64,
    length_y: f64,
    p: &Params,
) -> Segmentation {
    let t0 = Instant::now();
    let plane_z = world_from_region.translation.z;
    let mut map = region_map(
        world_from_region,
        length_x,
        length_y,
        p.map_margin,
        p.merge_resolution,
    );
    // Speckle rejection and splatting per subscan, in parallel: each worker
    // splats into its own copy of the map, the copies are merged by the same
    // rule (highest surface wins), so the result does not depend on the order.
    let workers = rayon::current_num_threads().clamp(1, images.len().max(1));
    let (merged, speckles) = images
        .par_chunks(images.len().div_ceil(workers).max(1))
        .map(|chunk| {
            let mut m = map.clone();
            let mut dropped = 0;
            for img in chunk {
                let mut data = img.data.clone();
                dropped += reject_speckles(
                    &mut data,
                    img.width,
                    img.height,
                    p.speckle_tolerance as f32,
                    p.speckle_support as usize,
                );
                splat(
                    &mut m,
                    &RangeImage {
                        data,
                        ..img.clone_header()
                    },
                );
            }
            (m, dropped)
        })
        .reduce_with(|(mut a, na), (b, nb)| {
            for (x, y) in a.data.iter_mut().zip(&b.data) {
                if x.is_nan() || *y > *x {
                    *x = *y;
                }
            }
            (a, na + nb)
        })
        .unwrap_or_else(|| (map.clone(), 0));
    map = merged;
    let t1 = Instant::now();
    let (w, h) = (map.width, map.height);
    let thr = p.height_threshold as f32;
    let (mut labels, regions) =
        crate::front_end::front_end(&map.data, w, h, thr, p.erosion_radius as usize);
    let min_area = p.min_region_area as usize;
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); regions.len()];
    for (c, l) in labels.iter().enumerate() {
        if *l > 0 {
            cells[*l as usize - 1].push(c);
        }
    }
    for l in labels.iter_mut() {
        if *l > 0 && cells[*l as usize - 1].len() < min_area {
            *l = 0;
        }
    }
    let culled: Vec<Culled> = cells
        .iter()
        .filter(|c| c.len() < min_area && c.len() >= p.min_reported_area.max(1) as usize)
        .map(|c| culled_region(&map, c))
        .collect();
    let t2 = Instant::now();
    let options = p.fit_options();
    // Regions are independent: fitted in parallel, numbered in order after.
    let outcomes: Vec<Vec<Part>> = cells
        .par_iter()
        .filter(|c| c.len() >= min_area)
        .map(|region_cells| fit_region(&map, region_cells, plane_z, min_area, &options, p))
        .collect();
    let mut objects = Vec::new();
    let mut next_id = 1u32;
    let region_from_world = world_from_region.inverse();
    let (edge_x, edge_y) = (
        length_x / 2.0 - p.border_tolerance,
        length_y / 2.0 - p.border_tolerance,
    );
    for parts in outcomes {
        let region_id = if parts.len() >= 2 { next_id } else { 0 };
        for part in parts {
            let mut o = SegObject::from_fit(
                next_id,
                part.good,
                &part.fit,
                &part.points,
                plane_z,
                part.cells,
                region_id,
            );
            o.touches_border = part.points.iter().any(|q| {
                let r = region_from_world * nalgebra::Point3::from(*q);
                r.x.abs() >= edge_x || r.y.abs() >= edge_y
            });
            objects.push(o);
            next_id += 1;
        }
    }
    let t3 = Instant::now();
    Segmentation {
        highest_surface: kth_highest(&map.data, HIGHEST_SURFACE_CELLS),
        map,
        objects,
        labels,
        regions_found: regions.len(),
        culled,
        speckles,
        timings: Timings {
            merge: (t1 - t0).as_secs_f64(),
            regions: (t2 - t1).as_secs_f64(),
            fitting: (t3 - t2).as_secs_f64(),
        },
    }
}
