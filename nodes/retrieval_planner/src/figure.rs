//! A picture like the paper's figure 11, seen from above: every object's
//! footprint coloured by its height stratum (unidentified obstacles grey),
//! the hull of every group as a polyline, the chosen grasp's finger boxes in
//! black and its approach as a magenta line.

use std::path::Path;

use retrieval_geometry::Vec2;

use crate::PlannerObject;
use crate::collision::Box2;
use crate::object_frame::object_frame;
use crate::plan::PlanOutcome;

const STRATA: [[u8; 3]; 5] = [
    [220, 70, 50],
    [240, 180, 30],
    [70, 170, 70],
    [50, 130, 220],
    [160, 90, 220],
];

struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
    origin: Vec2,
    scale: f64,
}

impl Canvas {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    fn px(&self, p: Vec2) -> (i64, i64) {
        let q = (p - self.origin) * self.scale;
        (
            q.x.round() as i64,
            (self.h as f64 - 1.0 - q.y).round() as i64,
        )
    }
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
            let o = (y as usize * self.w + x as usize) * 3;
            self.rgb[o..o + 3].copy_from_slice(&c);
        }
    }
    fn line(&mut self, a: Vec2, b: Vec2, c: [u8; 3], thick: i64) {
        let (p, q) = (self.px(a), self.px(b));
        let n = (q.0 - p.0).abs().max((q.1 - p.1).abs()).max(1);
        for k in 0..=n {
            #[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation)]
            let (x, y) = (p.0 + (q.0 - p.0) * k / n, p.1 + (q.1 - p.1) * k / n);
            for dx in -thick..=thick {
                for dy in -thick..=thick {
                    self.put(x + dx, y + dy, c);
                }
            }
        }
    }
    /// Fills the points `p` of the picture for which `inside(world point)` holds, within a box.
    #[allow(clippy::cast_precision_loss)]
    fn fill(&mut self, lo: Vec2, hi: Vec2, c: [u8; 3], inside: impl Fn(Vec2) -> bool) {
        let (a, b) = (self.px(lo), self.px(hi));
        for y in b.1.min(a.1)..=b.1.max(a.1) {
            for x in a.0.min(b.0)..=a.0.max(b.0) {
                let w =
                    self.origin + Vec2::new(x as f64, self.h as f64 - 1.0 - y as f64) / self.scale;
                if inside(w) {
                    self.put(x, y, c);
                }
            }
        }
    }
    fn boxed(&mut self, b: &Box2, c: [u8; 3]) {
        let k = b.corners();
        for i in 0..4 {
            self.line(k[i], k[(i + 1) % 4], c, 0);
        }
    }
}

/// Writes the picture of `out` for `objects` to `path` (PNG, `size` pixels square).
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
pub fn write_plan_figure(
    path: &Path,
    objects: &[PlannerObject],
    out: &PlanOutcome,
    eps: f64,
    size: usize,
) -> Result<(), String> {
    let mut lo = Vec2::repeat(f64::INFINITY);
    let mut hi = Vec2::repeat(f64::NEG_INFINITY);
    for o in objects {
        lo = lo.inf(&Vec2::new(o.bbox.0.x, o.bbox.0.y));
        hi = hi.sup(&Vec2::new(o.bbox.1.x, o.bbox.1.y));
    }
    if !lo.x.is_finite() {
        lo = Vec2::repeat(-0.15);
        hi = Vec2::repeat(0.15);
    }
    let margin = 0.06;
    let span = (hi - lo).max() + 2.0 * margin;
    let mut cv = Canvas {
        w: size,
        h: size,
        rgb: vec![250; size * size * 3],
        origin: lo - Vec2::repeat(margin),
        scale: size as f64 / span,
    };
    let stratum_of = |id: u32| out.strata.iter().position(|s| s.contains(&id));
    for o in objects {
        let colour = stratum_of(o.id).map_or([150, 150, 150], |s| STRATA[s % STRATA.len()]);
        let (l, h) = (
            Vec2::new(o.bbox.0.x, o.bbox.0.y),
            Vec2::new(o.bbox.1.x, o.bbox.1.y),
        );
        match object_frame(&o.params, eps).filter(|_| o.fitted) {
            Some(f) => {
                let sq = retrieval_geometry::Superquadric::from_params(&o.params);
                let z = f.centre.z;
                cv.fill(l, h, colour, |p| {
                    sq.inside_outside(&retrieval_geometry::Vec3::new(p.x, p.y, z)) <= 1.0
                });
            }
            None => cv.fill(l, h, colour, |_| true),
        }
    }
    let centre = |id: u32| {
        objects
            .iter()
            .find(|o| o.id == id)
            .map(|o| Vec2::new(o.params[0], o.params[1]))
    };
    for (si, groups) in out.hulls.iter().enumerate() {
        let c = STRATA[si % STRATA.len()].map(|v| v / 2);
        for layers in groups {
            for hull in layers {
                let pts: Vec<Vec2> = hull.iter().filter_map(|&id| centre(id)).collect();
                for k in 0..pts.len() {
                    if pts.len() > 1 {
                        cv.line(
                            pts[k],
                            pts[(k + 1) % pts.len()],
                            c,
                            if si == 0 { 1 } else { 0 },
                        );
                    }
                }
            }
        }
    }
    if let Some(c) = &out.chosen {
        for b in &c.finger_boxes {
            cv.boxed(b, [0, 0, 0]);
        }
        let (a, g) = (
            c.pre_grasp.translation.vector,
            c.grasp_pose.translation.vector,
        );
        cv.line(Vec2::new(a.x, a.y), Vec2::new(g.x, g.y), [200, 0, 200], 1);
        if let Some(p) = centre(c.object_id) {
            let (x, y) = cv.px(p);
            for d in -4..=4 {
                cv.put(x + d, y, [0, 0, 0]);
                cv.put(x, y + d, [0, 0, 0]);
            }
        }
    }
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), size as u32, size as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&cv.rgb).map_err(|e| e.to_string())
}
