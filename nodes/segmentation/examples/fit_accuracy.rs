//! Fit accuracy report (seeded): synthetic superquadric clouds after the
//! EMS protocol (Liu et al. 2022) adapted to convex shapes, and the
//! simulator's scenes scanned in process.
//!
//! ```text
//! cargo run --release -p segmentation --example fit_accuracy [shapes-per-condition]
//! ```
//!
//! Shapes: e1, e2 ~ U[0.1, 1] (the fit's convex bounds), a ~ U[0.5, 2.5],
//! a uniformly random rotation, translation ~ U[-0.1, 0.1]; 2,000 points at
//! random surface angles. Conditions: clean; 2 % noise (radial, uniform of
//! width 4 % of the mean semi-axis, i.e. up to +-2 %); 20 % outliers (drawn
//! from N(t, 2 I)); 60 % partial view (the 60 % of points nearest a random
//! viewing direction). Error: mean radial distance of noise-free true points
//! to the fitted surface over the mean semi-axis (median, 90th percentile),
//! and the symmetric Chamfer distance between sampled true and fitted
//! surfaces over the mean semi-axis, next to its floor (two independent
//! samples of the true surface).

use nalgebra::UnitQuaternion;
use retrieval_geometry::{Iso3, Rot3, SplitMix64, Superquadric, Vec3};
use segmentation::superquadric_fit::{FitOptions, fit_general};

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

fn sample_surface(sq: &Superquadric, n: usize, rng: &mut SplitMix64) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            sq.surface_point(
                rng.range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
                rng.range(-std::f64::consts::PI, std::f64::consts::PI),
            )
        })
        .collect()
}

fn chamfer(a: &[Vec3], b: &[Vec3]) -> f64 {
    let nn = |x: &[Vec3], y: &[Vec3]| {
        x.iter()
            .map(|p| {
                y.iter()
                    .map(|q| (p - q).norm_squared())
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .sum::<f64>()
            / x.len() as f64
    };
    0.5 * (nn(a, b) + nn(b, a))
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = ((v.len() as f64 - 1.0) * q).round() as usize;
    v[k]
}

fn main() {
    let shapes: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let options = FitOptions {
        a_min: 0.05,
        a_max: 10.0,
        max_points: 800,
        inlier_distance: 0.05,
        max_iterations: 80,
        sparse_ratio: 3.0,
        mixture_weights: true,
        ..FitOptions::default()
    };
    println!("# Superquadric fit accuracy ({shapes} seeded shapes per condition)\n");
    println!(
        "| condition | error median | error p90 | Chamfer median | Chamfer p90 | Chamfer floor | fit time median (ms) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for condition in ["clean", "2 % noise", "20 % outliers", "60 % partial view"] {
        let mut rng = SplitMix64::new(2024);
        let (mut errs, mut chs, mut times, mut floors) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..shapes {
            let a = [
                rng.range(0.5, 2.5),
                rng.range(0.5, 2.5),
                rng.range(0.5, 2.5),
            ];
            let (e1, e2) = (rng.range(0.1, 1.0), rng.range(0.1, 1.0));
            let t = Vec3::new(
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
            );
            let truth = Superquadric {
                world_from_object: Iso3::from_parts(
                    t.into(),
                    UnitQuaternion::from_rotation_matrix(&random_rotation(&mut rng)),
                ),
                a,
                e1,
                e2,
            };
            let mean_a = (a[0] + a[1] + a[2]) / 3.0;
            let clean = sample_surface(&truth, 2000, &mut rng);
            let mut pts = clean.clone();
            match condition {
                "2 % noise" => {
                    for p in &mut pts {
                        let d = *p - t;
                        let n = d.norm().max(1e-12);
                        *p += d / n * (rng.range(-0.02, 0.02) * mean_a);
                    }
                }
                "20 % outliers" => {
                    for p in pts.iter_mut().take(400) {
                        *p = t + Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian())
                            * 2f64.sqrt();
                    }
                }
                "60 % partial view" => {
                    let view =
                        Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()).normalize();
                    pts.sort_by(|p, q| (q - t).dot(&view).total_cmp(&(p - t).dot(&view)));
                    pts.truncate(1200);
                }
                _ => {}
            }
            let start = std::time::Instant::now();
            let best = fit_general(&pts, &options).ok();
            times.push(start.elapsed().as_secs_f64() * 1e3);
            let Some(f) = best else { continue };
            let err = clean.iter().map(|p| f.sq.radial_distance(p)).sum::<f64>()
                / clean.len() as f64
                / mean_a;
            errs.push(err);
            let ta = sample_surface(&truth, 600, &mut rng);
            let fa = sample_surface(&f.sq, 600, &mut rng);
            let tb = sample_surface(&truth, 600, &mut rng);
            chs.push(chamfer(&ta, &fa) / mean_a);
            floors.push(chamfer(&ta, &tb) / mean_a);
        }
        println!(
            "| {condition} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.1} |",
            percentile(&mut errs.clone(), 0.5),
            percentile(&mut errs, 0.9),
            percentile(&mut chs.clone(), 0.5),
            percentile(&mut chs, 0.9),
            percentile(&mut floors, 0.5),
            percentile(&mut times, 0.5)
        );
    }
}
