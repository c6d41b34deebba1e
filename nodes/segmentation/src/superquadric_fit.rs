//! Superquadric recovery after Solina & Bajcsy (1990): Levenberg–Marquardt
//! on `sum_i w_i [sqrt(a1 a2 a3) (F(p_i)^e1 - 1)]^2`, the volume factor
//! favouring the smallest superquadric that explains the points; e1, e2 kept
//! in `[e_min, e_max]`, semi-axes in `[a_min, a_max]`. Robust (Cauchy) weights
//! are recomputed each iteration so that outliers lose their pull.
//!
//! Three parameterisations share the solver:
//! - [`Model::Upright`]: the object rests on the known support plane with its
//!   z axis vertical: `(x, y, yaw, a1, a2, a3, e1, e2)`, centre z = plane + a3;
//! - [`Model::Lying`]: resting with its z axis horizontal along yaw (R =
//!   Rz(yaw) Ry(pi/2)), centre z = plane + a1;
//! - [`Model::General`]: all 11 parameters, the rotation as a rotation vector
//!   applied to the initial one.
//!
//! The goodness of fit is measured by the exact radial distance of each point
//! to the surface (F is homogeneous): the RMS and the inlier fraction.

use nalgebra::{DMatrix, DVector, Translation3, UnitQuaternion};
use retrieval_geometry::{Iso3, Rot3, Superquadric, Vec3};

/// Which parameterisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// Resting upright on the plane at this z.
    Upright {
        /// Support plane height.
        plane_z: f64,
    },
    /// Resting on its side on the plane at this z.
    Lying {
        /// Support plane height.
        plane_z: f64,
    },
    /// Free pose; the rotation is the initial one times `exp(r)`.
    General {
        /// The initial rotation.
        base: Rot3,
    },
}

/// Bounds and iteration limits.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Smallest semi-axis, metres.
    pub a_min: f64,
    /// Largest semi-axis, metres.
    pub a_max: f64,
    /// Squareness range.
    pub e_min: f64,
    /// Largest squareness.
    pub e_max: f64,
    /// Iterations.
    pub max_iterations: usize,
    /// Points used by the solver (a deterministic subsample).
    pub max_points: usize,
    /// Cauchy scale of the robust weights, relative to the median residual (0 = no weights).
    pub robust_scale: f64,
    /// Radial distance under which a point counts as explained, metres.
    pub inlier_distance: f64,
    /// After the fit, points beyond this many median radial distances are
    /// dropped and the fit repeated once (0 = no trimmed pass).
    pub trim_factor: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            a_min: 0.002,
            a_max: 0.5,
            e_min: 0.1,
            e_max: 1.0,
            max_iterations: 60,
            max_points: 800,
            robust_scale: 3.0,
            inlier_distance: 0.002,
            trim_factor: 0.0,
        }
    }
}

/// Why no fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Too few points.
    #[error("{got} points are too few for a fit (need {need})")]
    TooFewPoints {
        /// Points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
    /// A point is not finite.
    #[error("non-finite point in the region")]
    NonFinite,
}

/// A fitted superquadric and its goodness.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The superquadric.
    pub sq: Superquadric,
    /// RMS radial distance of all points, metres.
    pub rms: f64,
    /// Mean radial distance, metres.
    pub mean_distance: f64,
    /// Fraction of points within the inlier distance.
    pub inlier_fraction: f64,
    /// The model it was fitted with.
    pub model: Model,
    /// Iterations run.
    pub iterations: usize,
}

fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    v.max(lo).min(hi)
}

impl Model {
    fn size(self) -> usize {
        match self {
            Self::Upright { .. } | Self::Lying { .. } => 8,
            Self::General { .. } => 11,
        }
    }

    /// The superquadric of a parameter vector (bounds applied).
    pub fn superquadric(self, t: &[f64], o: &FitOptions) -> Superquadric {
        let a = |k: usize| clamp(t[k], o.a_min, o.a_max);
        let e = |k: usize| clamp(t[k], o.e_min, o.e_max);
        match self {
            Self::Upright { plane_z } => {
                let (a1, a2, a3) = (a(3), a(4), a(5));
                Superquadric {
                    world_from_object: Iso3::from_parts(
                        Translation3::new(t[0], t[1], plane_z + a3),
                        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), t[2]),
                    ),
                    a: [a1, a2, a3],
                    e1: e(6),
                    e2: e(7),
                }
            }
            Self::Lying { plane_z } => {
                let (a1, a2, a3) = (a(3), a(4), a(5));
                let r = UnitQuaternion::from_axis_angle(&Vec3::z_axis(), t[2])
                    * UnitQuaternion::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2);
                Superquadric {
                    world_from_object: Iso3::from_parts(
                        Translation3::new(t[0], t[1], plane_z + a1),
                        r,
                    ),
                    a: [a1, a2, a3],
                    e1: e(6),
                    e2: e(7),
                }
            }
            Self::General { base } => {
                let r = base * Rot3::new(Vec3::new(t[3], t[4], t[5]));
                Superquadric {
                    world_from_object: Iso3::from_parts(
                        Translation3::new(t[0], t[1], t[2]),
                        UnitQuaternion::from_rotation_matrix(&r),
                    ),
                    a: [a(6), a(7), a(8)],
                    e1: e(9),
                    e2: e(10),
                }
            }
        }
    }
}

fn residuals(sq: &Superquadric, pts: &[Vec3], out: &mut [f64]) {
    let scale = (sq.a[0] * sq.a[1] * sq.a[2]).sqrt();
    let inv = sq.world_from_object.inverse();
    for (r, p) in out.iter_mut().zip(pts) {
        let q = inv.transform_point(&(*p).into()).coords;
        let f = sq.inside_outside_local(&q);
        *r = scale * (f.powf(sq.e1) - 1.0);
    }
}

/// Radial distance statistics of `pts` to `sq`: (rms, mean, inlier fraction).
#[allow(clippy::cast_precision_loss)]
pub fn goodness(sq: &Superquadric, pts: &[Vec3], inlier: f64) -> (f64, f64, f64) {
    let d: Vec<f64> = pts.iter().map(|p| sq.radial_distance(p)).collect();
    let n = d.len().max(1) as f64;
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let mean = d.iter().sum::<f64>() / n;
    let inl = d.iter().filter(|x| **x <= inlier).count() as f64 / n;
    (rms, mean, inl)
}

/// Fits `model` to `points` from the initial parameters `init`.
pub fn fit(model: Model, init: &[f64], points: &[Vec3], o: &FitOptions) -> Result<Fit, FitError> {
    fit_with_walls(model, init, points, &[], o)
}

/// Fits `model` to the measured `points` and to `walls`, points implied by
/// the scene (the silhouette's walls down to the support plane): walls are
/// never down-weighted as outliers, and the goodness is measured on the
/// measured points alone.
pub fn fit_with_walls(
    model: Model,
    init: &[f64],
    points: &[Vec3],
    walls: &[Vec3],
    o: &FitOptions,
) -> Result<Fit, FitError> {
    let need = model.size() + 4;
    if points.len() < need {
        return Err(FitError::TooFewPoints {
            got: points.len(),
            need,
        });
    }
    if !points
        .iter()
        .chain(walls)
        .all(|p| p.iter().all(|v| v.is_finite()))
    {
        return Err(FitError::NonFinite);
    }
    let total = points.len() + walls.len();
    let stride = total.div_ceil(o.max_points).max(1);
    let mut pts: Vec<Vec3> = points.iter().step_by(stride).copied().collect();
    let measured = pts.len();
    pts.extend(walls.iter().step_by(stride).copied());
    let (n, m) = (pts.len(), model.size());
    let mut t: Vec<f64> = init.to_vec();
    let mut r = vec![0.0; n];
    let mut w = vec![1.0; n];
    let cost = |t: &[f64], w: &[f64], r: &mut [f64]| {
        residuals(&model.superquadric(t, o), &pts, r);
        r.iter().zip(w).map(|(x, w)| w * x * x).sum::<f64>()
    };
    let mut c = cost(&t, &w, &mut r);
    let mut lambda = 1e-3;
    let mut j = DMatrix::<f64>::zeros(n, m);
    let mut rk = vec![0.0; n];
    let mut iterations = 0;
    for it in 0..o.max_iterations {
        iterations = it + 1;
        if o.robust_scale > 0.0 && it >= 3 {
            let mut abs: Vec<f64> = r[..measured].iter().map(|x| x.abs()).collect();
            abs.sort_by(f64::total_cmp);
            let s = (o.robust_scale * abs[measured / 2]).max(1e-12);
            for (wi, ri) in w.iter_mut().zip(&r).take(measured) {
                *wi = 1.0 / (1.0 + (ri / s).powi(2));
            }
            c = r.iter().zip(&w).map(|(x, w)| w * x * x).sum();
        }
        for k in 0..m {
            let h = 1e-6 * t[k].abs().max(1e-2);
            let mut tk = t.clone();
            tk[k] += h;
            residuals(&model.superquadric(&tk, o), &pts, &mut rk);
            for i in 0..n {
                j[(i, k)] = (rk[i] - r[i]) / h;
            }
        }
        let wv = DVector::from_vec(w.clone());
        let jw = DMatrix::from_fn(n, m, |i, k| j[(i, k)] * wv[i]);
        let jtj = j.transpose() * &jw;
        let g = jw.transpose() * DVector::from_vec(r.clone());
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for k in 0..m {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let cand: Vec<f64> = t.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let mut rc = vec![0.0; n];
            let cc = cost(&cand, &w, &mut rc);
            if cc.is_finite() && cc < c {
                let rel = (c - cc) / c.max(1e-300);
                t = cand;
                r = rc;
                c = cc;
                lambda = (lambda / 3.0).max(1e-9);
                improved = rel > 1e-9;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let mut sq = model.superquadric(&t, o);
    if o.robust_scale > 0.0 && o.trim_factor > 0.0 {
        // One trimmed pass: points far beyond the typical radial distance are
        // outliers; refit from here without them.
        let mut d: Vec<f64> = points.iter().map(|p| sq.radial_distance(p)).collect();
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let cut = (o.trim_factor * sorted[sorted.len() / 2]).max(o.inlier_distance);
        let kept: Vec<Vec3> = points
            .iter()
            .zip(d.iter_mut())
            .filter(|(_, d)| **d <= cut)
            .map(|(p, _)| *p)
            .collect();
        if kept.len() < points.len() && kept.len() >= need {
            let inner = FitOptions {
                trim_factor: 0.0,
                ..o.clone()
            };
            if let Ok(f) = fit_with_walls(model, &t, &kept, walls, &inner) {
                sq = f.sq;
            }
        }
    }
    let (rms, mean_distance, inlier_fraction) = goodness(&sq, points, o.inlier_distance);
    Ok(Fit {
        sq,
        rms,
        mean_distance,
        inlier_fraction,
        model,
        iterations,
    })
}

/// Moment-based initial guesses for the two resting hypotheses: from the
/// points' horizontal principal axes and extents and their highest point.
#[allow(clippy::cast_precision_loss)]
pub fn resting_initial(points: &[Vec3], plane_z: f64) -> ([f64; 8], [f64; 8]) {
    let n = points.len().max(1) as f64;
    let (mx, my) = (
        points.iter().map(|p| p.x).sum::<f64>() / n,
        points.iter().map(|p| p.y).sum::<f64>() / n,
    );
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.x - mx, p.y - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let yaw = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (yaw.cos(), yaw.sin());
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let mut top: f64 = plane_z;
    for p in points {
        let (u, v) = (
            (p.x - mx) * c + (p.y - my) * s,
            -(p.x - mx) * s + (p.y - my) * c,
        );
        lo = (lo.0.min(u), lo.1.min(v));
        hi = (hi.0.max(u), hi.1.max(v));
        top = top.max(p.z);
    }
    let (uc, vc) = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
    let (cx, cy) = (mx + uc * c - vc * s, my + uc * s + vc * c);
    let (au, av) = (
        ((hi.0 - lo.0) / 2.0).max(0.003),
        ((hi.1 - lo.1) / 2.0).max(0.003),
    );
    let half_h = ((top - plane_z) / 2.0).max(0.003);
    let upright = [cx, cy, yaw, au, av, half_h, 0.5, 0.5];
    // Lying: object z along the major horizontal axis (u), object x vertical.
    let lying = [cx, cy, yaw, half_h, av, au, 0.5, 0.5];
    (upright, lying)
}

/// The better of the upright and lying fits of a resting object.
pub fn fit_resting(points: &[Vec3], plane_z: f64, o: &FitOptions) -> Result<Fit, FitError> {
    fit_resting_with_walls(points, &[], plane_z, o)
}

/// [`fit_resting`] with silhouette wall points (see [`fit_with_walls`]).
pub fn fit_resting_with_walls(
    points: &[Vec3],
    walls: &[Vec3],
    plane_z: f64,
    o: &FitOptions,
) -> Result<Fit, FitError> {
    let (up, lying) = resting_initial(points, plane_z);
    let a = fit_with_walls(Model::Upright { plane_z }, &up, points, walls, o)?;
    let b = fit_with_walls(Model::Lying { plane_z }, &lying, points, walls, o)?;
    Ok(if b.mean_distance < a.mean_distance * 0.9 {
        b
    } else {
        a
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface_points(sq: &Superquadric, n: usize, visible: impl Fn(&Vec3) -> bool) -> Vec<Vec3> {
        let mut out = Vec::new();
        let k = (n as f64).sqrt() as usize;
        for i in 0..k {
            for j in 0..k {
                let eta = -std::f64::consts::FRAC_PI_2
                    + std::f64::consts::PI * (i as f64 + 0.5) / k as f64;
                let om = -std::f64::consts::PI
                    + 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / k as f64;
                let p = sq.surface_point(eta, om);
                if visible(&p) {
                    out.push(p);
                }
            }
        }
        out
    }

    #[test]
    fn upright_box_seen_from_above_is_recovered() {
        let truth = Superquadric::from_params(&[
            0.01, -0.02, 0.03, 0.4, 0.0, 0.0, 0.02, 0.035, 0.03, 0.2, 0.2,
        ]);
        // Only the top and the sides are seen: nothing below 2 mm.
        let pts = surface_points(&truth, 3000, |p| p.z > 0.002);
        let f = fit_resting(&pts, 0.0, &FitOptions::default()).expect("fits");
        let p = f.sq.params();
        assert!(
            (p[0] - 0.01).abs() < 1e-3 && (p[1] + 0.02).abs() < 1e-3,
            "{p:?}"
        );
        assert!((p[8] - 0.03).abs() < 1e-3, "height {p:?}");
        let mut sizes = [p[6], p[7]];
        sizes.sort_by(f64::total_cmp);
        assert!(
            (sizes[0] - 0.02).abs() < 1.5e-3 && (sizes[1] - 0.035).abs() < 1.5e-3,
            "{sizes:?}"
        );
        assert!(
            f.inlier_fraction > 0.95 && f.rms < 1e-3,
            "{} {}",
            f.inlier_fraction,
            f.rms
        );
    }

    #[test]
    fn lying_cylinder_prefers_the_lying_model() {
        let truth = Superquadric::from_params(&[
            0.0,
            0.0,
            0.018,
            0.3,
            std::f64::consts::FRAC_PI_2,
            0.0,
            0.018,
            0.018,
            0.05,
            0.1,
            1.0,
        ]);
        let pts = surface_points(&truth, 3000, |p| p.z > 0.002);
        let f = fit_resting(&pts, 0.0, &FitOptions::default()).expect("fits");
        assert!(matches!(f.model, Model::Lying { .. }), "{:?}", f.model);
        assert!(f.inlier_fraction > 0.9, "{}", f.inlier_fraction);
        assert!((f.sq.a[2] - 0.05).abs() < 3e-3, "{:?}", f.sq.a);
    }

    #[test]
    fn too_few_and_non_finite_points_are_refused() {
        let o = FitOptions::default();
        assert!(matches!(
            fit_resting(&[Vec3::zeros(); 5], 0.0, &o),
            Err(FitError::TooFewPoints { got: 5, .. })
        ));
        let mut pts = vec![Vec3::new(0.0, 0.0, 0.01); 50];
        pts[3].x = f64::NAN;
        assert_eq!(fit_resting(&pts, 0.0, &o), Err(FitError::NonFinite));
    }
}
