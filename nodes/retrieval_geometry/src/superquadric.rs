//! Superquadrics (superellipsoids) after Solina & Bajcsy.
//!
//! In the object frame the inside-outside function is
//! `F(x, y, z) = ((x/a1)^(2/e2) + (y/a2)^(2/e2))^(e2/e1) + (z/a3)^(2/e1)`:
//! `F < 1` inside, `F = 1` on the surface, `F > 1` outside. `F` is
//! homogeneous, `F(s p) = s^(2/e1) F(p)`, so the surface point on the ray from
//! the centre through `p` is `p F(p)^(-e1/2)`: the radial distance used by
//! the fit's error measure is exact.

use crate::{Iso3, Vec3, rotation_zyz};
use nalgebra::{Point3, Translation3, UnitQuaternion};

/// A superquadric placed in the world: the paper's 11 parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Superquadric {
    /// Pose of the object frame in the world (centre and principal axes).
    pub world_from_object: Iso3,
    /// Semi-axes along the object's x, y, z, metres.
    pub a: [f64; 3],
    /// Squareness along z.
    pub e1: f64,
    /// Squareness in the x-y plane.
    pub e2: f64,
}

impl Superquadric {
    /// From the paper's 11 parameters (Z-Y-Z Euler angles).
    #[allow(clippy::too_many_arguments)]
    pub fn from_params(p: &[f64; 11]) -> Self {
        let r = rotation_zyz(p[3], p[4], p[5]);
        Self {
            world_from_object: Iso3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
            a: [p[6], p[7], p[8]],
            e1: p[9],
            e2: p[10],
        }
    }

    /// The 11 parameters `{x, y, z, phi, theta, psi, a1, a2, a3, e1, e2}`.
    pub fn params(&self) -> [f64; 11] {
        let t = self.world_from_object.translation.vector;
        let (phi, theta, psi) =
            crate::euler_zyz(&self.world_from_object.rotation.to_rotation_matrix());
        [
            t.x, t.y, t.z, phi, theta, psi, self.a[0], self.a[1], self.a[2], self.e1, self.e2,
        ]
    }

    /// `F` at a point given in the object frame.
    pub fn inside_outside_local(&self, p: &Vec3) -> f64 {
        inside_outside(p, self.a, self.e1, self.e2)
    }

    /// `F` at a world point.
    pub fn inside_outside(&self, world: &Vec3) -> f64 {
        let p = self
            .world_from_object
            .inverse_transform_point(&Point3::from(*world));
        self.inside_outside_local(&p.coords)
    }

    /// Radial distance of a world point to the surface, metres (along the ray
    /// from the centre; exact by homogeneity).
    pub fn radial_distance(&self, world: &Vec3) -> f64 {
        let p = self
            .world_from_object
            .inverse_transform_point(&Point3::from(*world))
            .coords;
        let f = self.inside_outside_local(&p);
        if !f.is_finite() || f <= 0.0 {
            return p.norm();
        }
        p.norm() * (1.0 - f.powf(-self.e1 / 2.0)).abs()
    }

    /// A point of the surface at the angles (eta in [-pi/2, pi/2], omega in
    /// [-pi, pi]), in the world frame.
    pub fn surface_point(&self, eta: f64, omega: f64) -> Vec3 {
        let local = surface_point_local(self.a, self.e1, self.e2, eta, omega);
        self.world_from_object
            .transform_point(&Point3::from(local))
            .coords
    }

    /// The world axis-aligned bounding box of the object's bounding box.
    pub fn world_aabb(&self) -> (Vec3, Vec3) {
        let r = self.world_from_object.rotation.to_rotation_matrix();
        let m = r.matrix();
        let c = self.world_from_object.translation.vector;
        let mut half = Vec3::zeros();
        for i in 0..3 {
            half[i] = (0..3).map(|j| m[(i, j)].abs() * self.a[j]).sum();
        }
        (c - half, c + half)
    }

    /// The first intersection `t` in `[t_min, t_max]` of the ray
    /// `origin + t * dir` (world frame, `dir` unit) with the surface.
    pub fn ray_intersect(&self, origin: &Vec3, dir: &Vec3, t_min: f64, t_max: f64) -> Option<f64> {
        let o = self
            .world_from_object
            .inverse_transform_point(&Point3::from(*origin))
            .coords;
        let d = self.world_from_object.inverse_transform_vector(dir);
        // Clip to the object's box (slabs), slightly inflated.
        let (mut t0, mut t1) = (t_min, t_max);
        for i in 0..3 {
            let h = self.a[i] * 1.0001;
            if d[i].abs() < 1e-15 {
                if o[i].abs() > h {
                    return None;
                }
                continue;
            }
            let (mut ta, mut tb) = ((-h - o[i]) / d[i], (h - o[i]) / d[i]);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
        let g = |t: f64| self.inside_outside_local(&(o + d * t)) - 1.0;
        if g(t0) <= 0.0 {
            return Some(t0);
        }
        if self.e1 <= 2.0
            && self.e2 <= 2.0
            && let Some(hit) = self.convex_first_root(&o, &d, t0, t1)
        {
            return hit;
        }
        self.march(&o, &d, t0, t1)
    }

    /// The first root of `F - 1` on `[t0, t1]` by stepping and bisection
    /// (any squareness; `F > 1` at `t0`).
    fn march(&self, o: &Vec3, d: &Vec3, t0: f64, t1: f64) -> Option<f64> {
        let g = |t: f64| self.inside_outside_local(&(o + d * t)) - 1.0;
        let steps = 48;
        #[allow(clippy::cast_precision_loss)]
        let dt = (t1 - t0) / steps as f64;
        let mut prev = t0;
        for k in 1..=steps {
            #[allow(clippy::cast_precision_loss)]
            let t = t0 + dt * k as f64;
            if g(t) <= 0.0 {
                let (mut lo, mut hi) = (prev, t);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    if g(mid) <= 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(hi);
            }
            prev = t;
        }
        None
    }

    /// Newton's method on the gauge `h(t) = F(o + t d)^(e1/2) - 1` of a
    /// convex superquadric (`e1, e2 <= 2`), from `t0` where `h > 0`: the
    /// gauge is convex along the ray, so the iterates rise monotonically to
    /// the first root, and a non-negative slope proves that the ray misses.
    /// `Some(answer)` when settled, `None` when it did not converge (the
    /// caller then marches).
    fn convex_first_root(&self, o: &Vec3, d: &Vec3, t0: f64, t1: f64) -> Option<Option<f64>> {
        let (q, r, s) = (2.0 / self.e2, 2.0 / self.e1, self.e2 / self.e1);
        let half_e1 = self.e1 / 2.0;
        let mut t = t0;
        for _ in 0..60 {
            let p = o + d * t;
            let x = (p.x / self.a[0]).abs().powf(q);
            let y = (p.y / self.a[1]).abs().powf(q);
            let z = (p.z / self.a[2]).abs().powf(r);
            let w = x + y;
            let ws = if w > 0.0 { w.powf(s) } else { 0.0 };
            let f = ws + z;
            if !f.is_finite() {
                return None;
            }
            let h = f.powf(half_e1) - 1.0;
            if h <= 1e-12 {
                return Some(Some(t));
            }
            let part = |v: f64, pv: f64, dv: f64, k: f64| {
                if pv == 0.0 { 0.0 } else { k * v * dv / pv }
            };
            let dw = part(x, p.x, d.x, q) + part(y, p.y, d.y, q);
            let dws = if w > 0.0 { s * ws / w * dw } else { 0.0 };
            let df = dws + part(z, p.z, d.z, r);
            let dh = half_e1 * (h + 1.0) * df / f;
            if !dh.is_finite() {
                return None;
            }
            if dh >= 0.0 {
                return Some(None); // at its lowest here, still outside
            }
            let step = -h / dh;
            t += step;
            if t > t1 {
                return Some(None);
            }
            if step < 1e-10 {
                return Some(Some(t));
            }
        }
        None
    }
}

/// `F` in the object frame for semi-axes `a` and squareness `e1`, `e2`.
pub fn inside_outside(p: &Vec3, a: [f64; 3], e1: f64, e2: f64) -> f64 {
    let x = (p.x / a[0]).abs();
    let y = (p.y / a[1]).abs();
    let z = (p.z / a[2]).abs();
    let xy = x.powf(2.0 / e2) + y.powf(2.0 / e2);
    xy.powf(e2 / e1) + z.powf(2.0 / e1)
}

fn signed_pow(v: f64, e: f64) -> f64 {
    v.signum() * v.abs().powf(e)
}

/// The surface point at (eta, omega) in the object frame.
pub fn surface_point_local(a: [f64; 3], e1: f64, e2: f64, eta: f64, omega: f64) -> Vec3 {
    let ce = signed_pow(eta.cos(), e1);
    let se = signed_pow(eta.sin(), e1);
    Vec3::new(
        a[0] * ce * signed_pow(omega.cos(), e2),
        a[1] * ce * signed_pow(omega.sin(), e2),
        a[2] * se,
    )
}

/// Volume of the superquadric (Jaklič, Leonardis & Solina):
/// `2 a1 a2 a3 e1 e2 B(e1/2 + 1, e1) B(e2/2, e2/2)`.
pub fn volume(a: [f64; 3], e1: f64, e2: f64) -> f64 {
    2.0 * a[0] * a[1] * a[2] * e1 * e2 * beta(e1 / 2.0 + 1.0, e1) * beta(e2 / 2.0, e2 / 2.0)
}

/// Mass and principal moments of inertia about the centre, along the
/// object's axes, of a solid superquadric of `density` (Jaklič, Leonardis &
/// Solina, *Segmentation and Recovery of Superquadrics*, 2000, §2.3):
/// with `k = density a1 a2 a3 e1 e2 / 2`, `P = B(3 e2/2, e2/2) B(e1/2, 2 e1 + 1)`
/// and `Q = 4 B(e2/2, e2/2 + 1) B(3 e1/2, e1 + 1)`,
/// `Ixx = k (a2² P + a3² Q)`, `Iyy = k (a1² P + a3² Q)`, `Izz = k (a1² + a2²) P`.
pub fn mass_properties(a: [f64; 3], e1: f64, e2: f64, density: f64) -> (f64, [f64; 3]) {
    let mass = density * volume(a, e1, e2);
    let k = density * a[0] * a[1] * a[2] * e1 * e2 / 2.0;
    let p = beta(1.5 * e2, e2 / 2.0) * beta(e1 / 2.0, 2.0 * e1 + 1.0);
    let q = 4.0 * beta(e2 / 2.0, e2 / 2.0 + 1.0) * beta(1.5 * e1, e1 + 1.0);
    let sq = |v: f64| v * v;
    (
        mass,
        [
            k * (sq(a[1]) * p + sq(a[2]) * q),
            k * (sq(a[0]) * p + sq(a[2]) * q),
            k * (sq(a[0]) + sq(a[1])) * p,
        ],
    )
}

fn beta(x: f64, y: f64) -> f64 {
    (ln_gamma(x) + ln_gamma(y) - ln_gamma(x + y)).exp()
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut acc = G[0];
    for (i, g) in G.iter().enumerate().skip(1) {
        #[allow(clippy::cast_precision_loss)]
        let fi = i as f64;
        acc += g / (x + fi);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + acc.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_properties_match_the_ellipsoid_and_the_box() {
        let (a, rho) = ([0.03, 0.02, 0.05], 700.0);
        let (m, i) = mass_properties(a, 1.0, 1.0, rho);
        let m_e = rho * 4.0 / 3.0 * std::f64::consts::PI * a[0] * a[1] * a[2];
        assert!((m - m_e).abs() < 1e-9 * m_e, "{m} {m_e}");
        let want = [
            m_e * (a[1] * a[1] + a[2] * a[2]) / 5.0,
            m_e * (a[0] * a[0] + a[2] * a[2]) / 5.0,
            m_e * (a[0] * a[0] + a[1] * a[1]) / 5.0,
        ];
        for (g, w) in i.iter().zip(want) {
            assert!((g - w).abs() < 1e-9 * w, "{g} {w}");
        }
        // Squareness towards 0: the box's 8 a1 a2 a3 and m (b^2 + c^2) / 3,
        // within the squareness's own rounding (about 1 % at 0.005).
        let (m, i) = mass_properties(a, 0.005, 0.005, rho);
        let m_b = rho * 8.0 * a[0] * a[1] * a[2];
        assert!((m - m_b).abs() < 0.01 * m_b, "{m} {m_b}");
        let want = [
            m_b * (a[1] * a[1] + a[2] * a[2]) / 3.0,
            m_b * (a[0] * a[0] + a[2] * a[2]) / 3.0,
            m_b * (a[0] * a[0] + a[1] * a[1]) / 3.0,
        ];
        for (g, w) in i.iter().zip(want) {
            assert!((g - w).abs() < 0.02 * w, "{g} {w}");
        }
        // A circular cylinder (e1 -> 0, e2 = 1): pi r^2 h, m (3 r^2 + h^2) / 12, m r^2 / 2.
        let (r, h) = (0.03, 0.1);
        let (m, i) = mass_properties([r, r, h / 2.0], 0.005, 1.0, rho);
        let m_c = rho * std::f64::consts::PI * r * r * h;
        assert!((m - m_c).abs() < 0.01 * m_c, "{m} {m_c}");
        assert!((i[0] - m_c * (3.0 * r * r + h * h) / 12.0).abs() < 0.02 * i[0]);
        assert!((i[2] - m_c * r * r / 2.0).abs() < 0.02 * i[2]);
    }

    fn unit_box() -> Superquadric {
        Superquadric::from_params(&[0.0, 0.0, 0.05, 0.3, 0.0, 0.0, 0.02, 0.03, 0.05, 0.1, 0.1])
    }

    #[test]
    fn surface_points_have_f_one_and_zero_radial_distance() {
        for e in [0.1, 0.5, 1.0, 1.7] {
            let s = Superquadric::from_params(&[
                0.1,
                -0.2,
                0.3,
                0.4,
                0.9,
                -1.3,
                0.02,
                0.04,
                0.07,
                e,
                1.2 - e / 2.0,
            ]);
            for (eta, om) in [(0.3, 0.2), (-1.2, 2.9), (0.0, -0.7), (1.1, 1.5)] {
                let p = s.surface_point(eta, om);
                assert!((s.inside_outside(&p) - 1.0).abs() < 1e-9, "e {e}");
                assert!(s.radial_distance(&p) < 1e-9);
            }
        }
    }

    #[test]
    fn ellipsoid_volume_and_box_volume() {
        let v = volume([1.0, 2.0, 3.0], 1.0, 1.0);
        assert!(
            (v - 4.0 / 3.0 * std::f64::consts::PI * 6.0).abs() < 1e-6,
            "{v}"
        );
        // e -> 0 tends to the box 8 a1 a2 a3.
        let b = volume([1.0, 1.0, 1.0], 0.02, 0.02);
        assert!((b - 8.0).abs() < 0.2, "{b}");
    }

    #[test]
    fn ray_hits_the_top_of_a_box_from_above() {
        let s = unit_box();
        let t = s
            .ray_intersect(
                &Vec3::new(0.0, 0.0, 0.5),
                &Vec3::new(0.0, 0.0, -1.0),
                0.0,
                1.0,
            )
            .expect("hit");
        assert!((t - 0.4).abs() < 1e-4, "{t}");
        assert!(
            s.ray_intersect(
                &Vec3::new(0.2, 0.0, 0.5),
                &Vec3::new(0.0, 0.0, -1.0),
                0.0,
                1.0
            )
            .is_none()
        );
    }

    #[test]
    fn newton_on_the_gauge_agrees_with_marching() {
        let mut rng = crate::SplitMix64::new(5);
        let mut hits = 0;
        for k in 0..400 {
            let e1 = [0.1, 0.4, 1.0, 1.9][k % 4];
            let e2 = [0.1, 1.0, 0.4, 2.0][(k / 4) % 4];
            let s = Superquadric::from_params(&[
                0.0,
                0.0,
                0.03,
                rng.range(-3.0, 3.0),
                rng.range(0.0, 1.5),
                rng.range(-3.0, 3.0),
                0.02,
                0.035,
                0.03,
                e1,
                e2,
            ]);
            let origin = Vec3::new(
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(0.15, 0.3),
            );
            let aim = Vec3::new(
                rng.range(-0.04, 0.04),
                rng.range(-0.04, 0.04),
                rng.range(0.0, 0.06),
            );
            let dir = (aim - origin).normalize();
            let o = s
                .world_from_object
                .inverse_transform_point(&Point3::from(origin))
                .coords;
            let d = s.world_from_object.inverse_transform_vector(&dir);
            let fast = s.ray_intersect(&origin, &dir, 0.0, 1.0);
            let slow = s.march(&o, &d, 0.0, 1.0);
            match (fast, slow) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!((a - b).abs() < 1e-7, "e {e1} {e2}: {a} vs {b}");
                    assert!((s.inside_outside(&(origin + dir * a)) - 1.0).abs() < 1e-6);
                }
                (None, None) => {}
                // Marching may step over a grazing hit; Newton must not
                // invent one.
                (Some(a), None) => assert!(
                    (s.inside_outside(&(origin + dir * a)) - 1.0).abs() < 1e-6,
                    "e {e1} {e2}: a hit at {a} that marching misses is off the surface"
                ),
                (None, Some(b)) => panic!("e {e1} {e2}: Newton misses the hit at {b}"),
            }
        }
        assert!(hits > 100, "{hits} hits");
    }

    #[test]
    fn params_roundtrip() {
        let p = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.01, 0.02, 0.03, 0.5, 0.7];
        let q = Superquadric::from_params(&p).params();
        let (a, b) = (Superquadric::from_params(&p), Superquadric::from_params(&q));
        assert!(
            (a.world_from_object.to_homogeneous() - b.world_from_object.to_homogeneous()).norm()
                < 1e-9
        );
    }
}
