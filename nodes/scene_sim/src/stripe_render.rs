//! The physical laser-stripe scanner: renders the camera's view of the
//! stripe for one scanner pose.
//!
//! The laser is a point source: each fan ray runs from the source through a
//! point of the stripe on the support plane and stops at the first surface it
//! meets (objects or the plane), so whatever lies behind a tall object along
//! the fan is in laser shadow. A lit point is seen only if the segment from it
//! to the camera's centre meets no surface (camera line-of-sight occlusion,
//! including the object's own far side). A visible point images through the
//! pinhole camera of [`ScannerHead`] as a Gaussian stripe profile across a few
//! rows; the perspective of that projection is what the orthographic
//! assumption ignores. Sensor noise is added to every pixel, and spurious
//! bright speckles (stray reflections) appear at random.

use retrieval_geometry::scanner_head::{Camera, ScannerHead};
use retrieval_geometry::{Iso3, SplitMix64, Vec3};
use serde::{Deserialize, Serialize};

use crate::scene::WorldObject;

/// Sensor imperfections of the simulated camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Standard deviation of the pixel noise, grey levels.
    pub pixel_noise: f64,
    /// Peak brightness of the stripe, grey levels (0..255).
    pub stripe_peak: f64,
    /// Standard deviation of the stripe's profile across rows, pixels.
    pub stripe_sigma: f64,
    /// Mean number of spurious speckles per frame.
    pub speckles_per_frame: f64,
    /// Probability that a frame is lost on the way (tests the no-silent-hole rule).
    pub frame_drop_probability: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            pixel_noise: 3.0,
            stripe_peak: 200.0,
            stripe_sigma: 1.2,
            speckles_per_frame: 0.5,
            frame_drop_probability: 0.0,
        }
    }
}

impl SensorNoise {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.pixel_noise >= 0.0
            && self.stripe_peak > 0.0
            && self.stripe_peak <= 255.0
            && self.stripe_sigma > 0.0
            && self.speckles_per_frame >= 0.0
            && (0.0..=1.0).contains(&self.frame_drop_probability))
        {
            return Err("noise: pixel_noise >= 0, stripe_peak in (0, 255], stripe_sigma > 0, speckles >= 0, drop probability in [0, 1]".into());
        }
        Ok(())
    }
}

/// First surface met by the ray `origin + t dir`, `t` in `(0, t_max]`: the
/// ray parameter and the id of the object (0 = the support plane).
pub fn first_hit(
    objects: &[WorldObject],
    plane_z: f64,
    origin: &Vec3,
    dir: &Vec3,
    t_max: f64,
) -> Option<(f64, u32)> {
    first_hit_among(objects, plane_z, origin, dir, t_max)
}

/// [`first_hit`] among some of the objects.
fn first_hit_among<'a>(
    objects: impl IntoIterator<Item = &'a WorldObject>,
    plane_z: f64,
    origin: &Vec3,
    dir: &Vec3,
    t_max: f64,
) -> Option<(f64, u32)> {
    let mut best: Option<(f64, u32)> = None;
    if dir.z < -1e-12 {
        let t = (plane_z - origin.z) / dir.z;
        if t > 0.0 && t <= t_max {
            best = Some((t, 0));
        }
    }
    for o in objects {
        let limit = best.map_or(t_max, |(t, _)| t);
        if let Some(t) = o.sq.ray_intersect(origin, dir, 1e-9, limit)
            && best.is_none_or(|(bt, _)| t < bt)
        {
            best = Some((t, o.id));
        }
    }
    best
}

/// Renders camera frames of the stripe.
#[derive(Debug, Clone)]
pub struct StripeRenderer {
    head: ScannerHead,
    cam: Camera,
    noise: SensorNoise,
    /// The noisy value of an unlit pixel for each pair of noise bytes.
    dark: Box<[u8; 1 << 16]>,
}

/// A pixel of brightness `s` with the noise of the byte pair `pair`.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
fn noisy_pixel(s: f32, pair: usize, scale: f32) -> u8 {
    #[allow(clippy::cast_precision_loss)]
    let (b1, b2) = ((pair & 0xff) as f32, (pair >> 8) as f32);
    let v = s + (b1 + b2 - 255.0) * scale;
    v.clamp(0.0, 255.0) as u8
}

impl StripeRenderer {
    /// A renderer for a head and its noise.
    pub fn new(head: ScannerHead, noise: SensorNoise) -> Self {
        let cam = head.camera();
        let mut r = Self {
            head,
            cam,
            noise,
            dark: Box::new([0; 1 << 16]),
        };
        let scale = r.noise_scale();
        for (pair, v) in r.dark.iter_mut().enumerate() {
            *v = noisy_pixel(0.0, pair, scale);
        }
        r
    }

    #[allow(clippy::cast_possible_truncation)]
    fn noise_scale(&self) -> f32 {
        (self.noise.pixel_noise / 104.5) as f32
    }

    /// The camera model.
    pub fn camera(&self) -> &Camera {
        &self.cam
    }

    /// The mono8 image (row-major, `cam.width` x `cam.rows`) the camera sees
    /// with the head at `world_from_head`.
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    pub fn render(
        &self,
        objects: &[WorldObject],
        plane_z: f64,
        world_from_head: &Iso3,
        rng: &mut SplitMix64,
    ) -> Vec<u8> {
        let (w, h) = (self.cam.width, self.cam.rows);
        let mut stripe = vec![0f32; w * h];
        let source = world_from_head.translation.vector;
        let cam_world = world_from_head
            .transform_point(&self.cam.centre.into())
            .coords;
        // Only objects whose bounding sphere reaches the laser plane
        // (head y = 0) can be lit, and only those reaching the slab between
        // it and the camera can hide a lit point from the camera.
        let cam_y = self.cam.centre.y;
        let (lo, hi) = (cam_y.min(0.0), cam_y.max(0.0));
        let mut lit = Vec::new();
        let mut blocking = Vec::new();
        for o in objects {
            let c = world_from_head
                .inverse_transform_point(&o.sq.world_from_object.translation.vector.into());
            let radius = Vec3::from(o.sq.a).norm() * 1.001;
            if c.y.abs() <= radius {
                lit.push(o);
            }
            if c.y >= lo - radius && c.y <= hi + radius {
                blocking.push(o);
            }
        }
        let samples = 2 * w;
        let sigma = self.noise.stripe_sigma;
        let reach = (4.0 * sigma).ceil() as i64;
        for s in 0..samples {
            let xp = ((s as f64 + 0.5) / samples as f64 - 0.5) * self.head.width;
            let dir_head = Vec3::new(xp, 0.0, -self.head.standoff).normalize();
            let dir = world_from_head.rotation * dir_head;
            let Some((t, _id)) = first_hit_among(lit.iter().copied(), plane_z, &source, &dir, 10.0)
            else {
                continue;
            };
            let p = source + dir * t;
            let to_cam = cam_world - p;
            let dist = to_cam.norm();
            let dc = to_cam / dist;
            let start = p + dc * 2e-4;
            if blocking
                .iter()
                .any(|o| o.sq.ray_intersect(&start, &dc, 0.0, dist).is_some())
            {
                continue; // camera line of sight blocked
            }
            let p_head = world_from_head.inverse_transform_point(&p.into()).coords;
            let Some((u, v)) = self.head.project(&self.cam, &p_head) else {
                continue;
            };
            if u < 0.0 || u >= w as f64 {
                continue;
            }
            let col = u as usize;
            let r0 = v.floor() as i64;
            for r in (r0 - reach)..=(r0 + reach) {
                if r < 0 || r >= h as i64 {
                    continue;
                }
                let d = (r as f64 + 0.5) - v;
                let val = (self.noise.stripe_peak * (-d * d / (2.0 * sigma * sigma)).exp()) as f32;
                let px = &mut stripe[r as usize * w + col];
                *px = px.max(val);
            }
        }
        // Speckles: stray bright reflections.
        let whole = self.noise.speckles_per_frame.floor();
        let n = whole as usize + usize::from(rng.uniform() < self.noise.speckles_per_frame - whole);
        for _ in 0..n {
            let c = (rng.uniform() * w as f64) as usize % w;
            let r = (rng.uniform() * h as f64) as usize % h;
            let len = 1 + (rng.next_u64() % 3) as usize;
            for k in 0..len {
                if r + k < h {
                    stripe[(r + k) * w + c] = 255.0;
                }
            }
        }
        // Pixel noise: triangular from two uniform bytes, scaled to the std;
        // dark pixels (nearly all) read their value from the table.
        let scale = self.noise_scale();
        let mut out = vec![0u8; w * h];
        for (o4, s4) in out.chunks_mut(4).zip(stripe.chunks(4)) {
            let mut bits = rng.next_u64();
            for (o, s) in o4.iter_mut().zip(s4) {
                let pair = bits as u16;
                bits >>= 16;
                *o = if *s == 0.0 {
                    self.dark[usize::from(pair)]
                } else {
                    noisy_pixel(*s, usize::from(pair), scale)
                };
            }
        }
        out
    }
}

/// The true height above the plane at world `(x, y)`: a vertical ray from high above.
pub fn true_height(objects: &[WorldObject], plane_z: f64, x: f64, y: f64) -> f64 {
    let origin = Vec3::new(x, y, plane_z + 10.0);
    match first_hit(objects, plane_z, &origin, &Vec3::new(0.0, 0.0, -1.0), 20.0) {
        Some((t, _)) => origin.z - t - plane_z,
        None => 0.0,
    }
}
