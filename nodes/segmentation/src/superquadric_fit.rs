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
    /// Scale of the robust weights (0 = no weights): Cauchy weights on the
    /// residuals with this many median residuals as scale, or, with
    /// `mixture_weights`, the inlier probability of a Gaussian inlier /
    /// uniform outlier mixture on the radial distances, 1/2 at this many sigmas.
    pub robust_scale: f64,
    /// Use the mixture weights (EM-like, EMS's model) instead of Cauchy's.
    pub mixture_weights: bool,
    /// The solver stops when a step lowers the cost by less than this share.
    pub tolerance: f64,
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
            mixture_weights: false,
            tolerance: 1e-4,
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
    /// The points span no usable size: all coincide (or their spread
    /// overflows).
    #[error("the {0} points span no usable size (they coincide)")]
    Degenerate(usize),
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
    /// The parameter vector of `model` at the solution (a start for refits).
    pub parameters: Vec<f64>,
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

/// Residual of one local point and its derivatives: `(r, dr/dq, dr/da,
/// dr/de1, dr/de2, radial distance)` with `r = sqrt(a1 a2 a3) (F^e1 - 1)`.
#[allow(clippy::many_single_char_names)]
fn local_residual(q: &Vec3, a: [f64; 3], e1: f64, e2: f64) -> (f64, Vec3, [f64; 3], f64, f64, f64) {
    let k = (a[0] * a[1] * a[2]).sqrt();
    let (ex, ez) = (2.0 / e2, 2.0 / e1);
    // u = |x/a1|^(2/e2) with its log base; zero coordinates contribute nothing.
    let term = |c: f64, ai: f64, p: f64| -> (f64, f64) {
        let t = c.abs() / ai;
        if t > 0.0 {
            let l = t.ln();
            ((p * l).exp(), l)
        } else {
            (0.0, 0.0)
        }
    };
    let (u, lx) = term(q.x, a[0], ex);
    let (v, ly) = term(q.y, a[1], ex);
    let (w, lz) = term(q.z, a[2], ez);
    let s = u + v;
    let (g, ls) = if s > 0.0 {
        let ls = s.ln();
        ((e2 / e1 * ls).exp(), ls)
    } else {
        (0.0, 0.0)
    };
    let f = g + w;
    if f <= 0.0 || !f.is_finite() {
        let r = -k;
        return (
            r,
            Vec3::zeros(),
            [r / (2.0 * a[0]), r / (2.0 * a[1]), r / (2.0 * a[2])],
            0.0,
            0.0,
            q.norm(),
        );
    }
    let lf = f.ln();
    let fe = (e1 * lf).exp();
    let r = k * (fe - 1.0);
    let dr_df = k * e1 * fe / f;
    let gs = if s > 0.0 { g / s } else { 0.0 };
    let over = |t: f64, c: f64| if c == 0.0 { 0.0 } else { t / c };
    let dq = Vec3::new(
        dr_df * ez * gs * over(u, q.x),
        dr_df * ez * gs * over(v, q.y),
        dr_df * ez * over(w, q.z),
    );
    let da = [
        r / (2.0 * a[0]) - dr_df * ez * gs * u / a[0],
        r / (2.0 * a[1]) - dr_df * ez * gs * v / a[1],
        r / (2.0 * a[2]) - dr_df * ez * w / a[2],
    ];
    let df_de2 = if s > 0.0 {
        g / e1 * (ls - ex * (u * lx + v * ly) / s)
    } else {
        0.0
    };
    let df_de1 = -g * ls * e2 / (e1 * e1) - w * lz * ez / e1;
    let de1 = k * fe * lf + dr_df * df_de1;
    let de2 = dr_df * df_de2;
    let dist = q.norm() * (1.0 - (-0.5 * e1 * lf).exp()).abs();
    (r, dq, da, de1, de2, dist)
}

impl Model {
    /// Keeps the semi-axes and squarenesses of `t` within their bounds.
    fn project(self, t: &mut [f64], o: &FitOptions) {
        let (a0, e0) = match self {
            Self::Upright { .. } | Self::Lying { .. } => (3, 6),
            Self::General { .. } => (6, 9),
        };
        for v in &mut t[a0..a0 + 3] {
            *v = clamp(*v, o.a_min, o.a_max);
        }
        for v in &mut t[e0..e0 + 2] {
            *v = clamp(*v, o.e_min, o.e_max);
        }
    }

    /// Folds the rotation vector of a general model into its base, so that
    /// the Jacobian's rotation columns are exact at `t`.
    fn rebase(&mut self, t: &mut [f64]) {
        if let Self::General { base } = self {
            let r = Vec3::new(t[3], t[4], t[5]);
            if r.norm_squared() > 0.0 {
                *base *= Rot3::new(r);
                t[3..6].fill(0.0);
            }
        }
    }
}

/// Residuals and radial distances of `pts` for the parameters `t` and, when
/// `jac` is given, the analytic Jacobian (row-major, one row per point; the
/// rotation columns of a general model are exact only after [`Model::rebase`]).
fn evaluate(
    model: Model,
    t: &[f64],
    o: &FitOptions,
    pts: &[Vec3],
    r: &mut [f64],
    dist: &mut [f64],
    mut jac: Option<&mut [f64]>,
) {
    let sq = model.superquadric(t, o);
    let rot = sq.world_from_object.rotation.to_rotation_matrix();
    let c = sq.world_from_object.translation.vector;
    let m = model.size();
    for (i, p) in pts.iter().enumerate() {
        let d = p - c;
        let q = rot.inverse() * d;
        let (ri, dq, da, de1, de2, di) = local_residual(&q, sq.a, sq.e1, sq.e2);
        r[i] = ri;
        dist[i] = di;
        let Some(j) = jac.as_deref_mut() else {
            continue;
        };
        let row = &mut j[i * m..(i + 1) * m];
        let gw = rot * dq;
        match model {
            Model::Upright { .. } | Model::Lying { .. } => {
                let lying = matches!(model, Model::Lying { .. });
                row[0] = -gw.x;
                row[1] = -gw.y;
                row[2] = gw.x * d.y - gw.y * d.x;
                row[3] = da[0] - if lying { gw.z } else { 0.0 };
                row[4] = da[1];
                row[5] = da[2] - if lying { 0.0 } else { gw.z };
                row[6] = de1;
                row[7] = de2;
            }
            Model::General { .. } => {
                let dr = dq.cross(&q);
                row[..3].copy_from_slice(&[-gw.x, -gw.y, -gw.z]);
                row[3..6].copy_from_slice(&[dr.x, dr.y, dr.z]);
                row[6..9].copy_from_slice(&da);
                row[9] = de1;
                row[10] = de2;
            }
        }
    }
}

/// Radial distance statistics of `pts` to `sq`: (rms, mean, inlier fraction).
#[allow(clippy::cast_precision_loss)]
pub fn goodness(sq: &Superquadric, pts: &[Vec3], inlier: f64) -> (f64, f64, f64) {
    let d: Vec<f64> = pts.iter().map(|p| sq.radial_distance(p)).collect();
    distance_stats(&d, inlier)
}

/// (rms, mean, fraction within `inlier`) of radial distances.
#[allow(clippy::cast_precision_loss)]
fn distance_stats(d: &[f64], inlier: f64) -> (f64, f64, f64) {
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
    let mut model = model;
    let mut t: Vec<f64> = init.to_vec();
    model.project(&mut t, o);
    let mut r = vec![0.0; n];
    let mut dist = vec![0.0; n];
    let mut w = vec![1.0; n];
    let mut jac = vec![0.0; n * m];
    let (mut rc, mut dc) = (vec![0.0; n], vec![0.0; n]);
    let weighted = |r: &[f64], w: &[f64]| r.iter().zip(w).map(|(x, w)| w * x * x).sum::<f64>();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    // Weight 1/2 at robust_scale sigmas: a Gaussian inlier / uniform outlier mixture.
    let tau = (-0.5 * o.robust_scale * o.robust_scale).exp();
    let mut sorted = vec![0.0; measured];
    for it in 0..o.max_iterations {
        iterations = it + 1;
        model.rebase(&mut t);
        evaluate(model, &t, o, &pts, &mut r, &mut dist, Some(&mut jac));
        if o.robust_scale > 0.0 && it >= 3 {
            if o.mixture_weights {
                // E step: each measured point's probability of being an
                // inlier, from its radial distance (sigma from the median).
                sorted.copy_from_slice(&dist[..measured]);
                let mid = measured / 2;
                let med = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
                let sigma = (1.4826 * med).max(1e-9);
                for (wi, di) in w.iter_mut().zip(&dist).take(measured) {
                    let phi = (-0.5 * (di / sigma).powi(2)).exp();
                    *wi = phi / (phi + tau);
                }
            } else {
                // Cauchy weights on the residuals, scaled by their median.
                sorted.clear();
                sorted.extend(r[..measured].iter().map(|x| x.abs()));
                let mid = measured / 2;
                let med = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
                let scale = (o.robust_scale * med).max(1e-12);
                for (wi, ri) in w.iter_mut().zip(&r).take(measured) {
                    *wi = 1.0 / (1.0 + (ri / scale).powi(2));
                }
            }
            // Walls keep weight 1.
        }
        let c = weighted(&r, &w);
        let mut jtj = DMatrix::<f64>::zeros(m, m);
        let mut g = DVector::<f64>::zeros(m);
        for i in 0..n {
            let row = &jac[i * m..(i + 1) * m];
            let wi = w[i];
            if wi == 0.0 {
                continue;
            }
            for a in 0..m {
                let wa = wi * row[a];
                g[a] += wa * r[i];
                for b in a..m {
                    jtj[(a, b)] += wa * row[b];
                }
            }
        }
        for a in 0..m {
            for b in 0..a {
                jtj[(a, b)] = jtj[(b, a)];
            }
        }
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
            let mut cand: Vec<f64> = t.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            model.project(&mut cand, o);
            evaluate(model, &cand, o, &pts, &mut rc, &mut dc, None);
            let cc = weighted(&rc, &w);
            if cc.is_finite() && cc < c {
                let rel = (c - cc) / c.max(1e-300);
                t = cand;
                lambda = (lambda / 3.0).max(1e-9);
                improved = rel > o.tolerance;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let mut sq = model.superquadric(&t, o);
    let mut parameters = t.clone();
    let mut trimmed = false;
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
                trimmed = true;
                model = f.model;
                parameters = f.parameters;
            }
        }
    }
    let (rms, mean_distance, inlier_fraction) = if trimmed {
        goodness(&sq, points, o.inlier_distance)
    } else {
        // The solver's deterministic subsample of the measured points stands
        // for them all.
        evaluate(
            model,
            &t,
            o,
            &pts[..measured],
            &mut r[..measured],
            &mut dist[..measured],
            None,
        );
        distance_stats(&dist[..measured], o.inlier_distance)
    };
    Ok(Fit {
        sq,
        rms,
        mean_distance,
        inlier_fraction,
        model,
        iterations,
        parameters,
    })
}

/// A free (11-parameter) fit with no prior on the pose: see
/// [`crate::free_fit::fit_free`] (scale-free, EMS's outlier model, scouted
/// starts).
pub fn fit_general(points: &[Vec3], o: &FitOptions) -> Result<Fit, FitError> {
    crate::free_fit::fit_free(points, o)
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

/// How far (as a share of the smaller half-width) the half-height of a region
/// may differ from it for the lying hypothesis to be tried.
const LYING_TOLERANCE: f64 = 0.35;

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
    // A lying object's cross-section is round or square, so its height is
    // about its smaller width; otherwise the lying hypothesis is not tried
    // (an object lying on a flat face is an upright box to the fit).
    let (half_h, half_w) = (up[5], up[3].min(up[4]));
    if (half_h - half_w).abs() > LYING_TOLERANCE * half_w {
        return fit_with_walls(Model::Upright { plane_z }, &up, points, walls, o);
    }
    // The two hypotheses are independent: fitted side by side.
    let (a, b) = rayon::join(
        || fit_with_walls(Model::Upright { plane_z }, &up, points, walls, o),
        || fit_with_walls(Model::Lying { plane_z }, &lying, points, walls, o),
    );
    let (a, b) = (a?, b?);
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
    fn analytic_jacobian_matches_finite_differences() {
        let o = FitOptions::default();
        let mut rng = retrieval_geometry::SplitMix64::new(7);
        let pts: Vec<Vec3> = (0..40)
            .map(|_| {
                Vec3::new(
                    rng.range(-0.08, 0.08),
                    rng.range(-0.08, 0.08),
                    rng.range(0.0, 0.1),
                )
            })
            .collect();
        let models = [
            (
                Model::Upright { plane_z: 0.0 },
                vec![0.01, -0.02, 0.4, 0.03, 0.05, 0.04, 0.6, 0.4],
            ),
            (
                Model::Lying { plane_z: 0.0 },
                vec![0.01, -0.02, -0.7, 0.03, 0.05, 0.06, 0.3, 0.8],
            ),
            (
                Model::General {
                    base: Rot3::from_euler_angles(0.3, -0.2, 1.1),
                },
                vec![0.01, -0.02, 0.04, 0.0, 0.0, 0.0, 0.03, 0.05, 0.04, 0.7, 0.5],
            ),
        ];
        for (model, t) in models {
            let (n, m) = (pts.len(), model.size());
            let (mut r, mut d, mut j) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * m]);
            evaluate(model, &t, &o, &pts, &mut r, &mut d, Some(&mut j));
            for k in 0..m {
                let h = 1e-7;
                let (mut tp, mut tm) = (t.clone(), t.clone());
                tp[k] += h;
                tm[k] -= h;
                let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
                evaluate(model, &tp, &o, &pts, &mut rp, &mut d, None);
                evaluate(model, &tm, &o, &pts, &mut rm, &mut d, None);
                for i in 0..n {
                    let fd = (rp[i] - rm[i]) / (2.0 * h);
                    let an = j[i * m + k];
                    assert!(
                        (fd - an).abs() <= 1e-5 * (1.0 + fd.abs()),
                        "{model:?} column {k} point {i}: analytic {an} vs numeric {fd}"
                    );
                }
            }
            // The radial distances are the exact ones.
            evaluate(model, &t, &o, &pts, &mut r, &mut d, None);
            let sq = model.superquadric(&t, &o);
            for (p, di) in pts.iter().zip(&d) {
                assert!((sq.radial_distance(p) - di).abs() < 1e-9);
            }
        }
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
