//! The free (11-parameter) superquadric fit, for clouds with no prior on the
//! pose: outliers, noise and partial views at any scale.
//!
//! - **Scale-free**: the cloud is centred and scaled to unit size first (its
//!   RMS radius); the semi-axis bounds are relative to that size, so a 2 cm
//!   and a 2 m object are the same problem.
//! - **Residual**: the radial distance `|q| (1 - F(q)^(-e1/2))` of each point
//!   to the surface (the measure the accuracy is judged by, and EMS's), with
//!   its analytic Jacobian; Levenberg–Marquardt on the weighted squares.
//! - **Outliers**: the probabilistic model of EMS (Liu et al., CVPR 2022), a
//!   Gaussian of the radial distance on the surface mixed with a uniform
//!   outlier density over the cloud's bounding box; each iteration's E step
//!   gives every point its inlier probability as weight, the M step
//!   re-estimates the noise sigma and the outlier share. The starts come
//!   from the dense part of the cloud (scattered points dropped, see
//!   [`crate::sparse_filter`]), so that outliers do not tilt the moments.
//! - **Starts**: the moments' principal axes, each of the three taken as the
//!   superquadric's z axis (e1 acts along z, e2 around it), with a round and a
//!   square start; each is scouted on a 200-point subsample, the best (and
//!   any scouting about as well: another axis as z with the squarenesses
//!   traded is nearly the same shape) refined on the solver's subsample
//!   (`max_points`), then one Gauss–Newton step on every point.
//!
//! Written by hand, not with a general least-squares crate, because it must
//! be many times faster than EMS per fit on one core: the residuals and the
//! Jacobian are computed for the points as arrays by one branch-free kernel
//! with its own `exp` and `ln` (so the compiler vectorises it; with AVX2 and
//! FMA, detected at run time, four points at a time), and the 11 x 11
//! normal equations are fixed-size.

use nalgebra::{Matrix3, SMatrix, SVector, Translation3, UnitQuaternion};
use retrieval_geometry::{Iso3, Rot3, Superquadric, Vec3};

use crate::superquadric_fit::{Fit, FitError, FitOptions, Model};

type M11 = SMatrix<f64, 11, 11>;
type V11 = SVector<f64, 11>;

/// Semi-axis bounds relative to the cloud's RMS radius.
const A_MIN_RELATIVE: f64 = 0.005;
const A_MAX_RELATIVE: f64 = 20.0;
/// Points of the scouting subsample.
const SCOUT_POINTS: usize = 200;
/// Points the starts' moments and sparse-point test use.
const START_POINTS: usize = 600;
/// Iterations of each scout.
const SCOUT_ITERATIONS: usize = 16;
/// Starts scoring within this factor of the best are all refined (at most
/// [`REFINED_STARTS`]).
const AMBIGUOUS: f64 = 1.5;
const REFINED_STARTS: usize = 3;
/// A step moving no parameter by more than this (in the unit frame: a share
/// of the object's size) has converged.
const STEP_TOLERANCE: f64 = 1e-6;

/// A superquadric in the solver's (unit) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shape {
    centre: Vec3,
    /// World from object.
    rot: Rot3,
    a: [f64; 3],
    e1: f64,
    e2: f64,
}

#[derive(Debug, Clone, Copy)]
struct Bounds {
    a_min: f64,
    a_max: f64,
    e_min: f64,
    e_max: f64,
}

impl Shape {
    /// The shape moved by the step `x`: centre, rotation vector (applied in
    /// the object frame), semi-axes, squarenesses; bounds applied.
    fn stepped(&self, x: &V11, b: &Bounds) -> Self {
        let r = Vec3::new(x[3], x[4], x[5]);
        Self {
            centre: self.centre + Vec3::new(x[0], x[1], x[2]),
            rot: self.rot * Rot3::new(r),
            a: [0, 1, 2].map(|k| (self.a[k] + x[6 + k]).clamp(b.a_min, b.a_max)),
            e1: (self.e1 + x[9]).clamp(b.e_min, b.e_max),
            e2: (self.e2 + x[10]).clamp(b.e_min, b.e_max),
        }
    }

    /// Approximate surface area (the ellipsoid's, Knud Thomsen's formula):
    /// the support of the inlier density.
    fn area(&self) -> f64 {
        let [a, b, c] = self.a;
        let p = 1.6075;
        let m = ((a * b).powf(p) + (a * c).powf(p) + (b * c).powf(p)) / 3.0;
        4.0 * std::f64::consts::PI * m.powf(1.0 / p)
    }
}

/// Points as three coordinate arrays (what the kernel vectorises over).
#[derive(Debug, Clone, Default)]
struct Cloud {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Cloud {
    fn of(points: &[Vec3]) -> Self {
        Self {
            x: points.iter().map(|p| p.x).collect(),
            y: points.iter().map(|p| p.y).collect(),
            z: points.iter().map(|p| p.z).collect(),
        }
    }

    fn len(&self) -> usize {
        self.x.len()
    }
}

/// The Jacobian as 11 columns (centre, rotation vector in the object frame,
/// semi-axes, squarenesses), one entry per point.
type Jacobian = [Vec<f64>; 11];

fn jacobian(n: usize) -> Jacobian {
    std::array::from_fn(|_| vec![0.0; n])
}

/// `exp` and `ln` that the compiler can vectorise (no calls, no branches),
/// accurate to about 1e-15 relative; `FMA` selects fused multiply-adds.
mod math {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    /// 1.5 x 2^52: adding and subtracting it rounds to an integer.
    const SHIFT: f64 = 6_755_399_441_055_744.0;

    #[inline(always)]
    pub fn fma<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
        if FMA { a.mul_add(b, c) } else { a * b + c }
    }

    /// `e^x`, the argument clamped to [-708, 709].
    #[inline(always)]
    pub fn exp<const FMA: bool>(x: f64) -> f64 {
        let x = x.clamp(-708.0, 709.0);
        let t = fma::<FMA>(x, std::f64::consts::LOG2_E, SHIFT);
        let k = t - SHIFT;
        let r = fma::<FMA>(-k, LN2_HI, x);
        let r = fma::<FMA>(-k, LN2_LO, r);
        // Taylor to r^11 on |r| <= ln 2 / 2 (error below 1e-14 relative).
        const C: [f64; 12] = [
            1.0 / 39_916_800.0,
            1.0 / 3_628_800.0,
            1.0 / 362_880.0,
            1.0 / 40_320.0,
            1.0 / 5_040.0,
            1.0 / 720.0,
            1.0 / 120.0,
            1.0 / 24.0,
            1.0 / 6.0,
            1.0 / 2.0,
            1.0,
            1.0,
        ];
        let mut p = C[0];
        for c in &C[1..] {
            p = fma::<FMA>(p, r, *c);
        }
        // 2^k from k in the low bits of t.
        let k_bits = t.to_bits().wrapping_sub(SHIFT.to_bits());
        p * f64::from_bits(k_bits.wrapping_add(1023) << 52)
    }

    /// `ln x` for normal positive `x` (and `+inf` gives about 709.8).
    #[inline(always)]
    pub fn ln<const FMA: bool>(x: f64) -> f64 {
        let bits = x.to_bits();
        let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
        let big = m > std::f64::consts::SQRT_2;
        let m = if big { 0.5 * m } else { m };
        // The biased exponent as a float without an integer conversion.
        let biased = f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_370_496.0;
        let e = biased - 1023.0 + if big { 1.0 } else { 0.0 };
        // ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172.
        let s = (m - 1.0) / (m + 1.0);
        let z = s * s;
        const C: [f64; 9] = [
            1.0 / 17.0,
            1.0 / 15.0,
            1.0 / 13.0,
            1.0 / 11.0,
            1.0 / 9.0,
            1.0 / 7.0,
            1.0 / 5.0,
            1.0 / 3.0,
            1.0,
        ];
        let mut p = C[0];
        for c in &C[1..] {
            p = fma::<FMA>(p, z, *c);
        }
        fma::<FMA>(e, LN2_HI, fma::<FMA>(2.0 * s, p, e * LN2_LO))
    }
}

/// Smallest magnitudes the kernel lets through (keeps logarithms finite).
const TINY: f64 = 1e-300;

/// The per-shape constants of the kernel.
#[derive(Clone, Copy)]
struct Consts {
    m: [[f64; 3]; 3],
    c: [f64; 3],
    inv_a: [f64; 3],
    ex: f64,
    ez: f64,
    ratio: f64,
    half_e1: f64,
    inv_e1: f64,
    e2_over_e1_sq: f64,
}

impl Consts {
    fn of(s: &Shape) -> Self {
        let r = s.rot.matrix();
        let (e1, e2) = (s.e1, s.e2);
        Self {
            m: [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)])),
            c: [s.centre.x, s.centre.y, s.centre.z],
            inv_a: s.a.map(|v| 1.0 / v),
            ex: 2.0 / e2,
            ez: 2.0 / e1,
            ratio: e2 / e1,
            half_e1: 0.5 * e1,
            inv_e1: 1.0 / e1,
            e2_over_e1_sq: e2 / (e1 * e1),
        }
    }
}

/// One point: the local coordinates and the pieces of the residual.
struct Point {
    q: [f64; 3],
    abs: [f64; 3],
    l: [f64; 3],
    uvw: [f64; 3],
    sum: f64,
    ls: f64,
    g: f64,
    f: f64,
    norm: f64,
    lf: f64,
    h: f64,
    d: f64,
}

#[inline(always)]
fn point<const FMA: bool>(k: &Consts, x: f64, y: f64, z: f64) -> Point {
    use math::{exp, fma, ln};
    let m = &k.m;
    let (dx, dy, dz) = (x - k.c[0], y - k.c[1], z - k.c[2]);
    // q = R^T (p - c).
    let q = [
        m[0][0] * dx + m[1][0] * dy + m[2][0] * dz,
        m[0][1] * dx + m[1][1] * dy + m[2][1] * dz,
        m[0][2] * dx + m[1][2] * dy + m[2][2] * dz,
    ];
    let abs = q.map(|v| v.abs().max(TINY));
    let l = [
        ln::<FMA>(abs[0] * k.inv_a[0]),
        ln::<FMA>(abs[1] * k.inv_a[1]),
        ln::<FMA>(abs[2] * k.inv_a[2]),
    ];
    let uvw = [
        exp::<FMA>(k.ex * l[0]),
        exp::<FMA>(k.ex * l[1]),
        exp::<FMA>(k.ez * l[2]),
    ];
    let sum = (uvw[0] + uvw[1]).max(TINY);
    let ls = ln::<FMA>(sum);
    let g = exp::<FMA>(k.ratio * ls);
    let f = (g + uvw[2]).max(TINY);
    let norm = fma::<FMA>(q[0], q[0], fma::<FMA>(q[1], q[1], q[2] * q[2])).sqrt();
    let lf = ln::<FMA>(f);
    let h = exp::<FMA>(-k.half_e1 * lf);
    // A point at the centre has no radial direction: no residual.
    let d = if norm > 1e-12 { norm * (1.0 - h) } else { 0.0 };
    Point {
        q,
        abs,
        l,
        uvw,
        sum,
        ls,
        g,
        f,
        norm,
        lf,
        h,
        d,
    }
}

/// Radial distances of the cloud's points to `s`, and their Jacobian when
/// `jac` is given. Branch-free per point and free of bounds checks: the
/// compiler vectorises the loops.
#[inline(always)]
#[allow(clippy::many_single_char_names, clippy::similar_names)]
fn kernel_body<const FMA: bool>(s: &Shape, c: &Cloud, d: &mut [f64], jac: Option<&mut Jacobian>) {
    use math::fma;
    let k = Consts::of(s);
    let n = c.len();
    let (xs, ys, zs, d) = (&c.x[..n], &c.y[..n], &c.z[..n], &mut d[..n]);
    let Some(jac) = jac else {
        for i in 0..n {
            d[i] = point::<FMA>(&k, xs[i], ys[i], zs[i]).d;
        }
        return;
    };
    let [j0, j1, j2, j3, j4, j5, j6, j7, j8, j9, j10] = jac;
    let (j0, j1, j2, j3) = (&mut j0[..n], &mut j1[..n], &mut j2[..n], &mut j3[..n]);
    let (j4, j5, j6, j7) = (&mut j4[..n], &mut j5[..n], &mut j6[..n], &mut j7[..n]);
    let (j8, j9, j10) = (&mut j8[..n], &mut j9[..n], &mut j10[..n]);
    let m = &k.m;
    let (ex, ez) = (k.ex, k.ez);
    for i in 0..n {
        let p = point::<FMA>(&k, xs[i], ys[i], zs[i]);
        d[i] = p.d;
        let [qx, qy, qz] = p.q;
        let [u, v, w] = p.uvw;
        let [lx, ly, lz] = p.l;
        let valid = if p.norm > 1e-12 { 1.0 } else { 0.0 };
        // d = n (1 - F^(-e1/2)): dd/dF = n e1 h / (2 F), dd/de1 (explicit) = n h lnF / 2.
        let kk = valid * p.norm * k.half_e1 * p.h / p.f;
        let gs = p.g / p.sum;
        // u / x with the sign of x (zero coordinates contribute nothing).
        let (sx, sy, sz) = (
            p.abs[0].copysign(qx),
            p.abs[1].copysign(qy),
            p.abs[2].copysign(qz),
        );
        let dfx = ez * gs * u / sx;
        let dfy = ez * gs * v / sy;
        let dfz = ez * w / sz;
        let radial = valid * (1.0 - p.h) / p.norm.max(1e-12);
        let dqx = fma::<FMA>(qx, radial, dfx * kk);
        let dqy = fma::<FMA>(qy, radial, dfy * kk);
        let dqz = fma::<FMA>(qz, radial, dfz * kk);
        let kez = kk * ez;
        j6[i] = -kez * gs * u * k.inv_a[0];
        j7[i] = -kez * gs * v * k.inv_a[1];
        j8[i] = -kez * w * k.inv_a[2];
        let df_de2 = p.g * k.inv_e1 * (p.ls - ex * fma::<FMA>(u, lx, v * ly) / p.sum);
        let df_de1 = -p.g * p.ls * k.e2_over_e1_sq - w * lz * ez * k.inv_e1;
        j9[i] = fma::<FMA>(valid * 0.5 * p.norm * p.h, p.lf, kk * df_de1);
        j10[i] = kk * df_de2;
        // Centre: dd/dc = -R dd/dq; rotation vector: dd/dr = dq x q.
        j0[i] = -(m[0][0] * dqx + m[0][1] * dqy + m[0][2] * dqz);
        j1[i] = -(m[1][0] * dqx + m[1][1] * dqy + m[1][2] * dqz);
        j2[i] = -(m[2][0] * dqx + m[2][1] * dqy + m[2][2] * dqz);
        j3[i] = dqy * qz - dqz * qy;
        j4[i] = dqz * qx - dqx * qz;
        j5[i] = dqx * qy - dqy * qx;
    }
}

fn kernel_generic(s: &Shape, c: &Cloud, d: &mut [f64], jac: Option<&mut Jacobian>) {
    kernel_body::<false>(s, c, d, jac);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn kernel_avx2(s: &Shape, c: &Cloud, d: &mut [f64], jac: Option<&mut Jacobian>) {
    kernel_body::<true>(s, c, d, jac);
}

/// Radial distances of the cloud's points to `s` and, with `jac`, their
/// Jacobian.
fn evaluate(s: &Shape, c: &Cloud, d: &mut [f64], jac: Option<&mut Jacobian>) {
    assert!(d.len() == c.len() && c.y.len() == c.len() && c.z.len() == c.len());
    if let Some(j) = jac.as_deref() {
        assert!(j.iter().all(|col| col.len() == c.len()));
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has just been found to support AVX2 and FMA, the
        // only requirement of `kernel_avx2`.
        #[allow(unsafe_code)]
        unsafe {
            kernel_avx2(s, c, d, jac);
        }
        return;
    }
    kernel_generic(s, c, d, jac);
}

/// Sum of `a[i] b[i]` in four lanes (vectorised, unlike a plain float sum).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The normal equations `J^T W J`, `J^T W d`.
fn normal_equations(jac: &Jacobian, d: &[f64], w: &[f64]) -> (M11, V11) {
    let weighted: Vec<Vec<f64>> = jac
        .iter()
        .map(|col| col.iter().zip(w).map(|(j, w)| j * w).collect())
        .collect();
    let mut m = M11::zeros();
    let mut g = V11::zeros();
    for a in 0..11 {
        g[a] = dot(&weighted[a], d);
        for b in a..11 {
            let v = dot(&weighted[a], &jac[b]);
            m[(a, b)] = v;
            m[(b, a)] = v;
        }
    }
    (m, g)
}

/// The mixture of EMS: inlier radial distances ~ N(0, sigma^2) over the
/// surface, outliers uniform over the cloud's bounding box of `volume`.
#[derive(Debug, Clone, Copy)]
struct Mixture {
    sigma: f64,
    outlier_share: f64,
    volume: f64,
}

impl Mixture {
    const SIGMA_MIN: f64 = 1e-6;

    /// A start: sigma from the median distance, a tenth outliers.
    fn start(d: &[f64], volume: f64) -> Self {
        let mut abs: Vec<f64> = d.iter().map(|v| v.abs()).collect();
        let mid = abs.len() / 2;
        let median = *abs.select_nth_unstable_by(mid, f64::total_cmp).1;
        Self {
            sigma: (1.4826 * median).max(Self::SIGMA_MIN),
            outlier_share: 0.1,
            volume,
        }
    }

    /// E step: the inlier probabilities of distances `d` for shape `s`.
    fn weights(&self, s: &Shape, d: &[f64], w: &mut [f64]) {
        let w0 = self.outlier_share;
        // The outlier density over the inlier density's normaliser.
        let tau =
            w0 / (1.0 - w0) * (std::f64::consts::TAU).sqrt() * self.sigma * s.area() / self.volume;
        let k = -0.5 / (self.sigma * self.sigma);
        for (wi, di) in w.iter_mut().zip(d) {
            let phi = math::exp::<false>(k * di * di);
            *wi = phi / (phi + tau);
        }
    }

    /// M step for the noise and the outlier share.
    #[allow(clippy::cast_precision_loss)]
    fn update(&mut self, d: &[f64], w: &[f64]) {
        let sw: f64 = w.iter().sum();
        if sw <= 0.0 {
            return;
        }
        let s2 = d.iter().zip(w).map(|(d, w)| w * d * d).sum::<f64>() / sw;
        self.sigma = s2.sqrt().max(Self::SIGMA_MIN);
        self.outlier_share = (1.0 - sw / d.len() as f64).clamp(1e-3, 0.9);
    }
}

/// Levenberg–Marquardt with EM weights from `s`, at most `iterations`
/// iterations on `c`; returns the shape, the mixture and the radial
/// distances of the points to the shape.
fn solve(
    mut s: Shape,
    c: &Cloud,
    b: &Bounds,
    mut mix: Mixture,
    iterations: usize,
) -> (Shape, Mixture, Vec<f64>) {
    let n = c.len();
    let (mut d, mut dc, mut w) = (vec![0.0; n], vec![0.0; n], vec![1.0; n]);
    let (mut jac, mut jac_c) = (jacobian(n), jacobian(n));
    evaluate(&s, c, &mut d, Some(&mut jac));
    let mut lambda = 1e-3;
    for it in 0..iterations {
        // E step; the noise and outlier share for the next one.
        mix.weights(&s, &d, &mut w);
        mix.update(&d, &w);
        let cost = |d: &[f64]| d.iter().zip(&w).map(|(d, w)| w * d * d).sum::<f64>();
        let current = cost(&d);
        let (jtj, g) = normal_equations(&jac, &d, &w);
        // The Jacobian at a candidate is needed only if another iteration follows.
        let last = it + 1 == iterations;
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for k in 0..11 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol.solve(&(-g));
            if step.amax() < STEP_TOLERANCE {
                break;
            }
            let cand = s.stepped(&step, b);
            evaluate(&cand, c, &mut dc, (!last).then_some(&mut jac_c));
            let cc = cost(&dc);
            if cc.is_finite() && cc < current {
                improved = true;
                s = cand;
                std::mem::swap(&mut d, &mut dc);
                std::mem::swap(&mut jac, &mut jac_c);
                lambda = (lambda / 3.0).max(1e-9);
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (s, mix, d)
}

/// Mean of the smallest `keep` share of the absolute distances `d` (those
/// [`solve`] returns for its shape).
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
fn trimmed_mean(d: &[f64], keep: f64) -> f64 {
    let mut d: Vec<f64> = d.iter().map(|v| v.abs()).collect();
    let k = ((d.len() as f64 * keep) as usize).clamp(1, d.len());
    d.select_nth_unstable_by(k - 1, f64::total_cmp);
    d[..k].iter().sum::<f64>() / k as f64
}

/// Every `len / want`-th point (all when fewer).
fn subsample(pts: &[Vec3], want: usize) -> Vec<Vec3> {
    let stride = pts.len().div_ceil(want.max(1)).max(1);
    pts.iter().step_by(stride).copied().collect()
}

/// Principal axes (a right-handed rotation, columns), the centre of the
/// box between the 5th and 95th percentiles along them (stray points left by
/// the sparse-point test do not inflate it) and its half extents.
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
fn moments(pts: &[Vec3]) -> (Rot3, Vec3, Vec3) {
    let n = pts.len() as f64;
    let c = pts.iter().sum::<Vec3>() / n;
    let mut cov = Matrix3::zeros();
    for p in pts {
        let d = p - c;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let r = Rot3::from_matrix_unchecked(axes);
    let local: Vec<Vec3> = pts.iter().map(|p| r.inverse() * (p - c)).collect();
    let (mut lo, mut hi) = (Vec3::zeros(), Vec3::zeros());
    let mut col: Vec<f64> = Vec::with_capacity(local.len());
    for k in 0..3 {
        col.clear();
        col.extend(local.iter().map(|v| v[k]));
        let mut at = |f: f64| {
            let i = ((col.len() - 1) as f64 * f).round() as usize;
            *col.select_nth_unstable_by(i, f64::total_cmp).1
        };
        lo[k] = at(0.05);
        hi[k] = at(0.95);
    }
    (r, r * ((lo + hi) / 2.0) + c, (hi - lo) / 2.0)
}

/// The free fit of `points` (see the module's documentation). The options'
/// absolute semi-axis bounds do not apply (the bounds are relative to the
/// cloud); `e_min`/`e_max` bound the squarenesses, `max_points` the
/// solver's subsample before the step on every point, `max_iterations` its
/// iterations, and `inlier_distance` the reported inlier fraction.
#[allow(clippy::cast_precision_loss)]
pub fn fit_free(points: &[Vec3], o: &FitOptions) -> Result<Fit, FitError> {
    let need = 15;
    if points.len() < need {
        return Err(FitError::TooFewPoints {
            got: points.len(),
            need,
        });
    }
    if !points.iter().all(|p| p.iter().all(|v| v.is_finite())) {
        return Err(FitError::NonFinite);
    }
    // The unit frame: centred on the centroid, scaled by the RMS radius.
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vec3>() / n;
    let scale = (points
        .iter()
        .map(|p| (p - centroid).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    if !scale.is_normal() {
        return Err(FitError::Degenerate(points.len()));
    }
    let unit: Vec<Vec3> = points.iter().map(|p| (p - centroid) / scale).collect();
    let bounds = Bounds {
        a_min: A_MIN_RELATIVE,
        a_max: A_MAX_RELATIVE,
        e_min: o.e_min,
        e_max: o.e_max,
    };
    let (lo, hi) = unit.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let volume = (hi - lo).iter().map(|v| v.max(1e-3)).product::<f64>();
    let all = Cloud::of(&unit);
    let main = Cloud::of(&subsample(&unit, o.max_points.max(SCOUT_POINTS)));
    // Starts from the dense part of a subsample.
    let sample = subsample(&unit, START_POINTS);
    let dense = crate::sparse_filter::drop_sparse_points(&sample, 8, 3.0);
    let start_pts = if dense.len() >= need { dense } else { sample };
    let scout = Cloud::of(&subsample(&start_pts, SCOUT_POINTS));
    let (axes, mid, half) = moments(&start_pts);
    let mut scouted: Vec<(f64, Shape, Mixture)> = Vec::with_capacity(6);
    let mut d = vec![0.0; scout.len()];
    for perm in 0..3 {
        // Cyclic relabelling of the axes: a proper rotation.
        let cols: Vec<Vec3> = (0..3)
            .map(|k| axes.matrix().column((k + perm) % 3).into_owned())
            .collect();
        let rot = Rot3::from_matrix_unchecked(Matrix3::from_columns(&cols));
        let a = [0, 1, 2].map(|k| half[(k + perm) % 3].clamp(bounds.a_min, bounds.a_max));
        for e0 in [0.3, 0.9] {
            let start = Shape {
                centre: mid,
                rot,
                a,
                e1: e0,
                e2: e0,
            };
            evaluate(&start, &scout, &mut d, None);
            let mix = Mixture::start(&d, volume);
            let (s, mix, at_s) = solve(start, &scout, &bounds, mix, SCOUT_ITERATIONS);
            scouted.push((trimmed_mean(&at_s, 0.75), s, mix));
        }
    }
    scouted.sort_by(|x, y| x.0.total_cmp(&y.0));
    let top = scouted[0].0;
    let mut best: Option<(f64, Shape, Mixture)> = None;
    for (score, s, mix) in scouted.into_iter().take(REFINED_STARTS) {
        if best.is_some() && score > AMBIGUOUS * top {
            break;
        }
        let (s, mix, at_s) = solve(s, &main, &bounds, mix, o.max_iterations);
        let score = trimmed_mean(&at_s, 0.75);
        if best.as_ref().is_none_or(|(b, ..)| score < *b) {
            best = Some((score, s, mix));
        }
    }
    let (_, s, mix) = best.expect("six starts");
    let (s, _, unit_d) = solve(s, &all, &bounds, mix, 1);
    // Back to the world frame; the last distances are every point's.
    let sq = Superquadric {
        world_from_object: Iso3::from_parts(
            Translation3::from(centroid + s.centre * scale),
            UnitQuaternion::from_rotation_matrix(&s.rot),
        ),
        a: s.a.map(|v| v * scale),
        e1: s.e1,
        e2: s.e2,
    };
    let (mut sum, mut sum2, mut inside) = (0.0, 0.0, 0usize);
    for v in &unit_d {
        let m = v.abs() * scale;
        sum += m;
        sum2 += m * m;
        inside += usize::from(m <= o.inlier_distance);
    }
    let p = sq.params();
    // The general model's vector with an identity base: the rotation as a
    // rotation vector.
    let r = sq.world_from_object.rotation.scaled_axis();
    Ok(Fit {
        rms: (sum2 / n).sqrt(),
        mean_distance: sum / n,
        inlier_fraction: inside as f64 / n,
        model: Model::General {
            base: Rot3::identity(),
        },
        iterations: 0,
        parameters: vec![
            p[0], p[1], p[2], r.x, r.y, r.z, sq.a[0], sq.a[1], sq.a[2], sq.e1, sq.e2,
        ],
        sq,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::SplitMix64;

    #[test]
    fn exp_and_ln_match_the_standard_library() {
        let mut rng = SplitMix64::new(5);
        for _ in 0..100_000 {
            let x = rng.range(-700.0, 700.0);
            let y = 10f64.powf(rng.range(-300.0, 300.0));
            for (a, b) in [
                (math::exp::<false>(x), x.exp()),
                (math::exp::<true>(x), x.exp()),
            ] {
                assert!((a - b).abs() <= 1e-14 * b, "exp({x}) = {a}, not {b}");
            }
            for a in [math::ln::<false>(y), math::ln::<true>(y)] {
                let b = y.ln();
                assert!(
                    (a - b).abs() <= 1e-14 * b.abs().max(1.0),
                    "ln({y}) = {a}, not {b}"
                );
            }
        }
        assert_eq!(math::ln::<false>(1.0), 0.0);
        assert_eq!(math::exp::<false>(0.0), 1.0);
        assert!((math::ln::<false>(f64::INFINITY) - 709.78).abs() < 0.01);
    }

    fn shape() -> Shape {
        Shape {
            centre: Vec3::new(0.1, -0.2, 0.05),
            rot: Rot3::from_euler_angles(0.3, -0.7, 1.1),
            a: [0.9, 1.3, 0.6],
            e1: 0.4,
            e2: 0.7,
        }
    }

    fn random_cloud(n: usize, seed: u64) -> Cloud {
        let mut rng = SplitMix64::new(seed);
        let pts: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                )
            })
            .collect();
        Cloud::of(&pts)
    }

    #[test]
    fn distances_are_the_exact_radial_ones_on_both_kernels() {
        let s = shape();
        let c = random_cloud(103, 1);
        let sq = Superquadric {
            world_from_object: Iso3::from_parts(
                Translation3::from(s.centre),
                UnitQuaternion::from_rotation_matrix(&s.rot),
            ),
            a: s.a,
            e1: s.e1,
            e2: s.e2,
        };
        let mut d = vec![0.0; c.len()];
        let mut dg = vec![0.0; c.len()];
        evaluate(&s, &c, &mut d, None);
        kernel_generic(&s, &c, &mut dg, None);
        for i in 0..c.len() {
            let p = Vec3::new(c.x[i], c.y[i], c.z[i]);
            let want = sq.radial_distance(&p);
            assert!(
                (d[i].abs() - want).abs() < 1e-9 * (1.0 + want),
                "{} vs {want}",
                d[i]
            );
            assert!((dg[i] - d[i]).abs() < 1e-12 * (1.0 + want));
            // Signed: negative inside.
            assert_eq!(d[i] < 0.0, sq.inside_outside(&p) < 1.0);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = shape();
        let c = random_cloud(64, 2);
        let n = c.len();
        let b = Bounds {
            a_min: 1e-3,
            a_max: 1e3,
            e_min: 0.01,
            e_max: 2.0,
        };
        let mut d = vec![0.0; n];
        let mut j = jacobian(n);
        evaluate(&s, &c, &mut d, Some(&mut j));
        for k in 0..11 {
            let h = 1e-7;
            let mut step = V11::zeros();
            step[k] = h;
            let (mut dp, mut dm) = (vec![0.0; n], vec![0.0; n]);
            evaluate(&s.stepped(&step, &b), &c, &mut dp, None);
            evaluate(&s.stepped(&(-step), &b), &c, &mut dm, None);
            for i in 0..n {
                let fd = (dp[i] - dm[i]) / (2.0 * h);
                assert!(
                    (fd - j[k][i]).abs() <= 1e-5 * (1.0 + fd.abs()),
                    "column {k} point {i}: analytic {} vs numeric {fd}",
                    j[k][i]
                );
            }
        }
    }

    #[test]
    fn a_cloud_and_its_scaled_copy_give_the_same_shape() {
        let truth =
            Superquadric::from_params(&[0.3, -0.1, 0.2, 0.4, -0.3, 1.0, 1.2, 0.7, 1.9, 0.3, 0.8]);
        let mut rng = SplitMix64::new(9);
        let pts: Vec<Vec3> = (0..1500)
            .map(|_| {
                truth.surface_point(
                    rng.range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
                    rng.range(-std::f64::consts::PI, std::f64::consts::PI),
                )
            })
            .collect();
        let o = FitOptions::default();
        let big = fit_free(&pts, &o).expect("fits");
        let small: Vec<Vec3> = pts.iter().map(|p| p * 0.02).collect();
        let little = fit_free(&small, &o).expect("fits");
        for (x, y) in big.sq.a.iter().zip(little.sq.a) {
            assert!(
                (x * 0.02 - y).abs() < 1e-9,
                "{:?} {:?}",
                big.sq.a,
                little.sq.a
            );
        }
        // Clean points: recovered exactly, whatever the axis order.
        let mut a = big.sq.a;
        a.sort_by(f64::total_cmp);
        assert!(
            (a[0] - 0.7).abs() < 1e-4 && (a[2] - 1.9).abs() < 1e-4,
            "{a:?}"
        );
        assert!(big.mean_distance < 1e-6, "{}", big.mean_distance);
        assert!(little.inlier_fraction > 0.999);
    }

    #[test]
    fn refuses_degenerate_input() {
        let o = FitOptions::default();
        assert!(matches!(
            fit_free(&[Vec3::zeros(); 5], &o),
            Err(FitError::TooFewPoints { got: 5, .. })
        ));
        assert!(matches!(
            fit_free(&[Vec3::new(1.0, 2.0, 3.0); 50], &o),
            Err(FitError::Degenerate(50))
        ));
        let mut pts = vec![Vec3::new(0.0, 0.0, 0.01); 50];
        pts[3].y = f64::INFINITY;
        assert_eq!(fit_free(&pts, &o), Err(FitError::NonFinite));
    }
}
