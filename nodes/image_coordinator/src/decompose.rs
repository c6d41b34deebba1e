//! Decomposition of a scan region into n x m subscans from one or more
//! directions (the paper's section 2.1).
//!
//! The region is a rectangle `length_x` x `length_y` centred on
//! `world_from_region` (its z axis is "up" for the scanner). Direction `d`
//! scans along the region's +y (d = 0), -y (1), +x (2), -x (3): the scan
//! frame is the region frame turned by 0, pi, pi/2, 3 pi/2 about z. In the
//! scan frame the stripes run along y; the region is cut across x into `n`
//! strips, each at most the stripe width at `coverage_height` wide (the fan
//! narrows with height, so strips overlapping only at the plane would leave
//! gaps on object tops), and along y into `m` pieces of at most the imaging
//! length. Each subscan is a straight line of the laser source at the
//! standoff above the region, at the scan velocity; its range image has one
//! column per 0.23 mm and one row per frame (velocity / frame rate).
//!
//! A request may ask for tops up to `imaging_height` to be covered (the
//! default is `coverage_height`). Up to the scanner's imaging volume (172 mm)
//! that only narrows the strips. Above it, a surface is too close to the
//! camera to image at all, so a second layer of subscans flies higher by the
//! excess: its volume reaches `imaging_height`, and its strips overlap up to
//! its volume's top. The first layer then covers at least up to the second
//! one's plane, so no height in `[0, imaging_height]` falls in a gap; the
//! merge keeps the highest surface.

use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::scanner_head::{ScannerHead, frames_for_line};
use retrieval_geometry::{Iso3, Vec3};

/// One subscan of a region.
#[derive(Debug, Clone, PartialEq)]
pub struct SubscanPlan {
    /// Index in the set, in scan order: layer, then direction, then the
    /// grid row-major.
    pub index: u32,
    /// Grid row (across the stripes).
    pub grid_row: u32,
    /// Grid column (along the stripes).
    pub grid_col: u32,
    /// Direction index.
    pub direction_index: u32,
    /// Pose of the range image's pixel (0, 0) corner on the region's plane.
    pub world_from_image: Iso3,
    /// Head pose at the start of the line (laser source).
    pub start_head: Iso3,
    /// Head pose at the end of the line.
    pub end_head: Iso3,
    /// Unit scan direction, world frame.
    pub scan_direction: Vec3,
    /// Range image columns.
    pub columns: u32,
    /// Camera frames the line produces (range image rows).
    pub frames_expected: u32,
    /// Metres per column.
    pub resolution_x: f64,
    /// Metres per row.
    pub resolution_y: f64,
    /// Length of the line, metres.
    pub length: f64,
}

/// A scan request, with the node's defaults already applied.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionRequest {
    /// Centre and orientation of the rectangle.
    pub world_from_region: Iso3,
    /// Extent along the region's x, metres.
    pub length_x: f64,
    /// Extent along the region's y, metres.
    pub length_y: f64,
    /// Strips across the stripes (0 = computed).
    pub rows: u32,
    /// Pieces along the stripes (0 = computed).
    pub cols: u32,
    /// Scan velocity, m/s.
    pub velocity: f64,
    /// 1, 2 or 4 directions.
    pub directions: u32,
    /// Tops up to this height above the plane must fall in no gap between
    /// the stripes, metres (0 = `coverage_height`).
    pub imaging_height: f64,
}

/// The heights a set images: its layers and what they cover.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Tops up to this height above the plane fall in no gap, metres.
    pub covered_height: f64,
    /// The highest surface the set images, metres above the plane.
    pub imaging_top: f64,
    /// Each layer's raise of the head above the standoff and the height
    /// above the layer's own plane up to which its strips overlap, metres.
    pub layers: Vec<(f64, f64)>,
}

/// The layers a request needs; fails for a height no two layers can image.
pub fn coverage(
    req: &RegionRequest,
    head: &ScannerHead,
    limits: &Limits,
) -> Result<Coverage, String> {
    let want = if req.imaging_height == 0.0 {
        limits.coverage_height.min(head.height)
    } else {
        req.imaging_height
    };
    if !(want.is_finite() && want > 0.0 && want <= 2.0 * head.height) {
        return Err(format!(
            "imaging_height = {} m must lie in (0, {:.3}] (two imaging volumes of {:.3} m)",
            req.imaging_height,
            2.0 * head.height,
            head.height
        ));
    }
    Ok(if want <= head.height {
        Coverage {
            covered_height: want,
            imaging_top: head.height,
            layers: vec![(0.0, want)],
        }
    } else {
        let raise = want - head.height;
        Coverage {
            covered_height: want,
            imaging_top: want,
            layers: vec![
                (0.0, limits.coverage_height.max(raise).min(head.height)),
                (raise, head.height),
            ],
        }
    })
}

/// Limits of the decomposition.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Longest subscan, metres (the paper's 164 mm).
    pub imaging_length: f64,
    /// Height up to which neighbouring stripes must overlap, metres.
    pub coverage_height: f64,
    /// Camera frame rate, Hz.
    pub frame_rate: f64,
    /// Largest region side, metres.
    pub max_length: f64,
    /// Fastest scan, m/s.
    pub max_velocity: f64,
    /// Most subscans in one set.
    pub max_subscans: u32,
}

/// Decomposes a region; fails with the reason for an impossible request.
pub fn decompose(
    req: &RegionRequest,
    head: &ScannerHead,
    limits: &Limits,
) -> Result<Vec<SubscanPlan>, String> {
    if !req
        .world_from_region
        .to_homogeneous()
        .iter()
        .all(|v| v.is_finite())
    {
        return Err("world_from_region is not a finite pose".into());
    }
    for (name, v) in [("length_x", req.length_x), ("length_y", req.length_y)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v} must be a finite positive size"));
        }
        if v > limits.max_length {
            return Err(format!(
                "{name} = {v} m exceeds the largest region side {} m",
                limits.max_length
            ));
        }
    }
    if !(req.velocity.is_finite() && req.velocity > 0.0 && req.velocity <= limits.max_velocity) {
        return Err(format!(
            "scan velocity {} m/s must lie in (0, {}]",
            req.velocity, limits.max_velocity
        ));
    }
    let angles: &[f64] = match req.directions {
        1 => &[0.0],
        2 => &[0.0, std::f64::consts::PI],
        4 => &[
            0.0,
            std::f64::consts::PI,
            std::f64::consts::FRAC_PI_2,
            3.0 * std::f64::consts::FRAC_PI_2,
        ],
        d => return Err(format!("directions = {d}: 1, 2 or 4 are supported")),
    };
    let layers = coverage(req, head, limits)?.layers;
    let mut out = Vec::new();
    for (layer, &(raise, cover)) in layers.iter().enumerate() {
        let strip = head.width * (head.standoff - cover) / head.standoff;
        for (d, angle) in angles.iter().enumerate() {
            let quarter = d >= 2;
            let (lx, ly) = if quarter {
                (req.length_y, req.length_x)
            } else {
                (req.length_x, req.length_y)
            };
            // Rows/cols given by the goal refer to the first layer's first
            // direction's grid.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let n = if req.rows > 0 && !quarter && layer == 0 {
                req.rows
            } else {
                (lx / strip).ceil().max(1.0) as u32
            };
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let m = if req.cols > 0 && !quarter && layer == 0 {
                req.cols
            } else {
                (ly / limits.imaging_length).ceil().max(1.0) as u32
            };
            if f64::from(n) * strip < lx - 1e-9 {
                return Err(format!(
                    "{n} strips of {:.1} mm cannot cover {:.1} mm",
                    strip * 1e3,
                    lx * 1e3
                ));
            }
            let piece = ly / f64::from(m);
            if piece > limits.imaging_length + 1e-9 {
                return Err(format!(
                    "{m} pieces of {:.1} mm exceed the imaging length {:.1} mm",
                    piece * 1e3,
                    limits.imaging_length * 1e3
                ));
            }
            let world_from_scan = req.world_from_region
                * Iso3::from_parts(
                    Translation3::new(0.0, 0.0, raise),
                    UnitQuaternion::from_axis_angle(&Vec3::z_axis(), *angle),
                );
            for i in 0..n {
                let xc = if n == 1 {
                    0.0
                } else {
                    -lx / 2.0 + strip / 2.0 + f64::from(i) * (lx - strip) / f64::from(n - 1)
                };
                for j in 0..m {
                    let y0 = -ly / 2.0 + f64::from(j) * piece;
                    let frames = frames_for_line(piece, req.velocity, limits.frame_rate);
                    let index = u32::try_from(out.len()).unwrap_or(u32::MAX);
                    let head_at =
                        |y: f64| world_from_scan * Iso3::translation(xc, y, head.standoff);
                    out.push(SubscanPlan {
                        index,
                        grid_row: i,
                        grid_col: j,
                        #[allow(clippy::cast_possible_truncation)]
                        direction_index: d as u32,
                        world_from_image: world_from_scan
                            * Iso3::translation(xc - head.width / 2.0, y0, 0.0),
                        start_head: head_at(y0),
                        end_head: head_at(
                            y0 + f64::from(frames - 1) * req.velocity / limits.frame_rate,
                        ),
                        scan_direction: world_from_scan.rotation * Vec3::y(),
                        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                        columns: head.columns as u32,
                        frames_expected: frames,
                        resolution_x: head.resolution_x(),
                        resolution_y: req.velocity / limits.frame_rate,
                        length: piece,
                    });
                    if out.len() > limits.max_subscans as usize {
                        return Err(format!(
                            "the region needs more than {} subscans",
                            limits.max_subscans
                        ));
                    }
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            imaging_length: 0.164,
            coverage_height: 0.06,
            frame_rate: 60.0,
            max_length: 1.0,
            max_velocity: 0.5,
            max_subscans: 64,
        }
    }

    fn req(lx: f64, ly: f64, dirs: u32) -> RegionRequest {
        RegionRequest {
            world_from_region: Iso3::identity(),
            length_x: lx,
            length_y: ly,
            rows: 0,
            cols: 0,
            velocity: 0.04,
            directions: dirs,
            imaging_height: 0.0,
        }
    }

    #[test]
    fn a_30_cm_square_from_two_directions_is_3_by_2_twice() {
        let head = ScannerHead::default();
        let plans = decompose(&req(0.3, 0.3, 2), &head, &limits()).expect("valid");
        assert_eq!(plans.len(), 12);
        // strip at 6 cm: 135 * 34 / 40 = 114.75 mm -> 3 strips; 300 / 164 -> 2 pieces of 150 mm.
        assert!(plans.iter().all(|p| (p.length - 0.15).abs() < 1e-12));
        assert_eq!(plans[0].frames_expected, 226);
        let back = &plans[6];
        assert_eq!(back.direction_index, 1);
        assert!((back.scan_direction - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        // The stripes of one direction cover the region's width at the coverage height.
        let first = plans[0].start_head.translation.x;
        let last = plans[4].start_head.translation.x;
        assert!(
            (first - (-0.15 + 0.114_75 / 2.0)).abs() < 1e-9
                && (last - (0.15 - 0.114_75 / 2.0)).abs() < 1e-9
        );
        // The image origin is the start corner, on the plane.
        let p = &plans[0];
        let corner = p.world_from_image.translation.vector;
        assert!((corner - Vec3::new(first - 0.0675, -0.15, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn taller_tops_narrow_the_strips_and_above_the_volume_a_raised_layer_is_added() {
        let head = ScannerHead::default();
        let l = limits();
        // 15 cm: strips of 135 * 25 / 40 = 84.4 mm -> 4 across 30 cm, one layer.
        let mut r = req(0.3, 0.3, 2);
        r.imaging_height = 0.15;
        let c = coverage(&r, &head, &l).expect("valid");
        assert_eq!(c.layers, vec![(0.0, 0.15)]);
        assert!((c.imaging_top - 0.172).abs() < 1e-12 && (c.covered_height - 0.15).abs() < 1e-12);
        let plans = decompose(&r, &head, &l).expect("valid");
        assert_eq!(plans.len(), 2 * 4 * 2);
        assert!(
            plans
                .iter()
                .all(|p| p.start_head.translation.z.abs() - 0.40 < 1e-12)
        );
        // 22 cm: the first layer as by default (coverage 6 cm: 3 strips), a
        // second 48 mm higher covering its whole volume (77 mm: 4 strips).
        r.imaging_height = 0.22;
        let c = coverage(&r, &head, &l).expect("valid");
        assert_eq!(c.layers.len(), 2);
        assert!((c.layers[1].0 - 0.048).abs() < 1e-12 && (c.imaging_top - 0.22).abs() < 1e-12);
        let plans = decompose(&r, &head, &l).expect("valid");
        assert_eq!(plans.len(), 12 + 16);
        let (low, high): (Vec<_>, Vec<_>) = plans.iter().partition(|p| p.index < 12);
        assert!(
            low.iter()
                .all(|p| (p.start_head.translation.z - 0.40).abs() < 1e-12)
        );
        assert!(
            high.iter()
                .all(|p| (p.start_head.translation.z - 0.448).abs() < 1e-12)
        );
        // The raised images lie on the raised plane (GUS's heights are above it).
        assert!(
            high.iter()
                .all(|p| (p.world_from_image.translation.z - 0.048).abs() < 1e-12)
        );
        assert!(plans.iter().enumerate().all(|(k, p)| p.index as usize == k));
        // A raise of more than the first layer's default coverage widens its
        // overlap to the raised plane: no height between falls in a gap.
        r.imaging_height = 0.28;
        let c = coverage(&r, &head, &l).expect("valid");
        assert!((c.layers[0].1 - 0.108).abs() < 1e-12, "{:?}", c.layers);
        for bad in [-0.01, f64::NAN, 0.35] {
            r.imaging_height = bad;
            assert!(
                decompose(&r, &head, &l)
                    .expect_err("height")
                    .contains("imaging_height")
            );
        }
    }

    #[test]
    fn four_directions_add_the_perpendicular_grid_and_velocity_sets_y_resolution() {
        let head = ScannerHead::default();
        let plans = decompose(&req(0.2, 0.1, 4), &head, &limits()).expect("valid");
        let perpendicular = plans.iter().filter(|p| p.direction_index == 2).count();
        // along x now: 0.1 wide -> 1 strip, 0.2 long -> 2 pieces
        assert_eq!(perpendicular, 2);
        let mut fast = req(0.2, 0.1, 1);
        fast.velocity = 0.12;
        let f = decompose(&fast, &head, &limits()).expect("valid");
        assert!((f[0].resolution_y - 0.002).abs() < 1e-12);
    }

    #[test]
    fn impossible_requests_are_refused_with_reasons() {
        let head = ScannerHead::default();
        let l = limits();
        assert!(
            decompose(&req(-0.1, 0.1, 1), &head, &l)
                .expect_err("neg")
                .contains("length_x")
        );
        assert!(
            decompose(&req(0.1, f64::NAN, 1), &head, &l)
                .expect_err("nan")
                .contains("length_y")
        );
        assert!(
            decompose(&req(0.1, 0.1, 3), &head, &l)
                .expect_err("dirs")
                .contains("directions")
        );
        let mut slow = req(0.1, 0.1, 1);
        slow.velocity = 0.0;
        assert!(
            decompose(&slow, &head, &l)
                .expect_err("v")
                .contains("velocity")
        );
        assert!(
            decompose(&req(0.99, 0.99, 4), &head, &l)
                .expect_err("many")
                .contains("subscans")
        );
        let mut few = req(0.3, 0.3, 1);
        few.rows = 1;
        assert!(
            decompose(&few, &head, &l)
                .expect_err("rows")
                .contains("cannot cover")
        );
        let mut bad = req(0.1, 0.1, 1);
        bad.world_from_region = Iso3::translation(f64::NAN, 0.0, 0.0);
        assert!(
            decompose(&bad, &head, &l)
                .expect_err("pose")
                .contains("finite")
        );
    }
}
