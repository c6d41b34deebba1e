//! Fit accuracy report of the free superquadric fit (`fit_general`) with the
//! node's own fit options, on seeded synthetic clouds after the protocol of
//! EMS (Liu et al., CVPR 2022), so that its figures and a run of EMS on
//! clouds of the same recipe can be put side by side.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p segmentation --example fit_accuracy [SHAPES] [SEED] [SEEDS]
//! ```
//!
//! Per condition `SHAPES` (default 25) random convex superquadrics: e1, e2 ~
//! U[0.1, 1]; semi-axes ~ U[0.5, 2.5]; a uniformly random rotation;
//! translation ~ U[-1, 1]^3; 2,000 surface points uniform in the angles
//! (eta, omega). Conditions: clean; noise (Gaussian on each coordinate,
//! sigma = 0.02 x the smallest semi-axis); 20 % outliers + noise (500 more
//! points uniform in the noisy cloud's bounding box grown by half the mean
//! semi-axis on every side); 60 % partial + noise (the 1,200 points whose
//! outward normals face one random direction most, then the noise). Table
//! scale: the same clouds and shapes x 0.02 (semi-axes 1-5 cm). Error: the
//! mean radial distance of the cloud's noise-free points (for the partial
//! view its 1,200 seen points; "whole surface": all 2,000, the unseen side
//! too) to the fit over the mean semi-axis; a failure is an error above 0.05
//! (or no fit), each printed to stderr. Prints the median, the 90th
//! percentile, the failures and the median time per fit; with `SEEDS` > 1,
//! the seeds `SEED`.. in turn and the median of each figure over them.

use nalgebra::UnitQuaternion;
use retrieval_geometry::{Iso3, Rot3, SplitMix64, Superquadric, Vec3};
use segmentation::superquadric_fit::fit_general;

fn random_rotation(rng: &mut SplitMix64) -> Rot3 {
    // Uniform quaternion (Shoemake).
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = std::f64::consts::TAU;
    let q = nalgebra::Quaternion::new(
        (u1).sqrt() * (tau * u3).cos(),
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        (u1).sqrt() * (tau * u3).sin(),
    );
    UnitQuaternion::from_quaternion(q).to_rotation_matrix()
}

/// `sign(x) |x|^p`.
fn spow(x: f64, p: f64) -> f64 {
    x.signum() * x.abs().powf(p)
}

/// A surface point and its outward normal (world frame) at (eta, omega).
fn surface_point_and_normal(sq: &Superquadric, eta: f64, omega: f64) -> (Vec3, Vec3) {
    let [a1, a2, a3] = sq.a;
    let (ce, se, cw, sw) = (eta.cos(), eta.sin(), omega.cos(), omega.sin());
    let n = Vec3::new(
        spow(ce, 2.0 - sq.e1) * spow(cw, 2.0 - sq.e2) / a1,
        spow(ce, 2.0 - sq.e1) * spow(sw, 2.0 - sq.e2) / a2,
        spow(se, 2.0 - sq.e1) / a3,
    );
    let world_n = sq.world_from_object.rotation * n;
    (
        sq.surface_point(eta, omega),
        world_n.try_normalize(1e-300).unwrap_or(world_n),
    )
}

fn percentile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    let k = ((v.len() as f64 - 1.0) * q).round() as usize;
    v[k]
}

/// An error above this is a failure.
const FAILURE: f64 = 0.05;

const CONDITIONS: [&str; 4] = [
    "clean",
    "noise",
    "20 % outliers + noise",
    "60 % partial + noise",
];

/// One shape of the protocol and its cloud under `condition`.
struct Case {
    truth: Superquadric,
    /// The 2,000 noise-free surface points.
    surface: Vec<Vec3>,
    /// The noise-free points of the cloud (the surface, or its seen part).
    seen: Vec<Vec3>,
    cloud: Vec<Vec3>,
}

fn shape(rng: &mut SplitMix64, condition: &str) -> Case {
    let a = [
        rng.range(0.5, 2.5),
        rng.range(0.5, 2.5),
        rng.range(0.5, 2.5),
    ];
    let (e1, e2) = (rng.range(0.1, 1.0), rng.range(0.1, 1.0));
    let t = Vec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    let truth = Superquadric {
        world_from_object: Iso3::from_parts(
            t.into(),
            UnitQuaternion::from_rotation_matrix(&random_rotation(rng)),
        ),
        a,
        e1,
        e2,
    };
    let samples: Vec<(Vec3, Vec3)> = (0..2000)
        .map(|_| {
            let eta = rng.range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
            let omega = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
            surface_point_and_normal(&truth, eta, omega)
        })
        .collect();
    let clean: Vec<Vec3> = samples.iter().map(|(p, _)| *p).collect();
    let sigma = 0.02 * a.iter().copied().fold(f64::INFINITY, f64::min);
    let noise = |pts: &mut Vec<Vec3>, rng: &mut SplitMix64| {
        for p in pts.iter_mut() {
            *p += Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * sigma;
        }
    };
    let mut seen = clean.clone();
    let cloud = match condition {
        "clean" => clean.clone(),
        "noise" => {
            let mut c = clean.clone();
            noise(&mut c, rng);
            c
        }
        "20 % outliers + noise" => {
            let mut c = clean.clone();
            noise(&mut c, rng);
            let grow = 0.5 * (a[0] + a[1] + a[2]) / 3.0;
            let (lo, hi) = c.iter().fold(
                (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            let (lo, hi) = (lo - Vec3::repeat(grow), hi + Vec3::repeat(grow));
            for _ in 0..500 {
                c.push(Vec3::new(
                    rng.range(lo.x, hi.x),
                    rng.range(lo.y, hi.y),
                    rng.range(lo.z, hi.z),
                ));
            }
            c
        }
        _ => {
            let view = Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()).normalize();
            let mut s = samples.clone();
            s.sort_by(|(_, n), (_, m)| m.dot(&view).total_cmp(&n.dot(&view)));
            seen = s.iter().take(1200).map(|(p, _)| *p).collect();
            let mut c = seen.clone();
            noise(&mut c, rng);
            c
        }
    };
    Case {
        truth,
        surface: clean,
        seen,
        cloud,
    }
}

fn scaled(sq: &Superquadric, k: f64) -> Superquadric {
    let mut s = *sq;
    s.world_from_object.translation.vector *= k;
    s.a = s.a.map(|v| v * k);
    s
}

/// One condition's figures for one seed.
#[derive(Clone, Copy)]
struct Row {
    median: f64,
    p90: f64,
    failures: usize,
    whole_median: f64,
    whole_p90: f64,
    whole_failures: usize,
    ms: f64,
}

/// Fits `shapes` clouds of `condition` at scale `k` from `seed`.
fn run(condition: &str, ci: usize, k: f64, scale_name: &str, shapes: usize, seed: u64) -> Row {
    let options = segmentation::Params::default().fit_options();
    // The same clouds at both scales.
    let mut rng = SplitMix64::new(seed.wrapping_add(1000 * ci as u64));
    let (mut errs, mut whole, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..shapes {
        let case = shape(&mut rng, condition);
        let truth = scaled(&case.truth, k);
        let at = |pts: &[Vec3]| -> Vec<Vec3> { pts.iter().map(|p| p * k).collect() };
        let (surface, seen, cloud) = (at(&case.surface), at(&case.seen), at(&case.cloud));
        let mean_a = truth.a.iter().sum::<f64>() / 3.0;
        let start = std::time::Instant::now();
        let fit = fit_general(&cloud, &options);
        times.push(start.elapsed().as_secs_f64() * 1e3);
        #[allow(clippy::cast_precision_loss)]
        let error = |pts: &[Vec3]| {
            fit.as_ref().map_or(f64::INFINITY, |f| {
                pts.iter().map(|p| f.sq.radial_distance(p)).sum::<f64>() / pts.len() as f64 / mean_a
            })
        };
        let (err, err_whole) = (error(&seen), error(&surface));
        if err.is_nan() || err > FAILURE || err_whole.is_nan() || err_whole > FAILURE {
            eprintln!(
                "failure, seed {seed}, {scale_name}, {condition}: error {err:.4} (whole surface {err_whole:.4}) for a = {:.3?}, e1 {:.2}, e2 {:.2}",
                truth.a, truth.e1, truth.e2
            );
        }
        errs.push(err);
        whole.push(err_whole);
    }
    let failed = |v: &[f64]| v.iter().filter(|e| e.is_nan() || **e > FAILURE).count();
    Row {
        median: percentile(&errs, 0.5),
        p90: percentile(&errs, 0.9),
        failures: failed(&errs),
        whole_median: percentile(&whole, 0.5),
        whole_p90: percentile(&whole, 0.9),
        whole_failures: failed(&whole),
        ms: percentile(&times, 0.5),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let shapes: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(25);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(2026);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    if seeds == 1 {
        println!(
            "# Free superquadric fit (fit_general, the node's options), {shapes} shapes per condition, seed {seed}\n"
        );
    } else {
        println!(
            "# Free superquadric fit (fit_general, the node's options), {shapes} shapes per condition, seeds {seed}-{}: the median over the seeds of each figure (its range), the failures summed\n",
            seed + seeds - 1
        );
    }
    println!(
        "| scale | condition | error median | error p90 | failures | whole surface: median | p90 | failures | ms per fit (median) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (scale_name, k) in [("unit (a 0.5-2.5)", 1.0), ("table (x 0.02)", 0.02)] {
        for (ci, condition) in CONDITIONS.iter().enumerate() {
            let rows: Vec<Row> = (seed..seed + seeds)
                .map(|s| run(condition, ci, k, scale_name, shapes, s))
                .collect();
            let fig = |f: fn(&Row) -> f64| {
                let v: Vec<f64> = rows.iter().map(f).collect();
                if seeds == 1 {
                    format!("{:.4}", v[0])
                } else {
                    let (lo, hi) = (percentile(&v, 0.0), percentile(&v, 1.0));
                    format!("{:.4} ({lo:.4}-{hi:.4})", percentile(&v, 0.5))
                }
            };
            let total = |f: fn(&Row) -> usize| rows.iter().map(f).sum::<usize>();
            #[allow(clippy::cast_possible_truncation)]
            let all = shapes * seeds as usize;
            println!(
                "| {scale_name} | {condition} | {} | {} | {} of {all} | {} | {} | {} of {all} | {:.1} |",
                fig(|r| r.median),
                fig(|r| r.p90),
                total(|r| r.failures),
                fig(|r| r.whole_median),
                fig(|r| r.whole_p90),
                total(|r| r.whole_failures),
                percentile(&rows.iter().map(|r| r.ms).collect::<Vec<_>>(), 0.5),
            );
        }
    }
}
