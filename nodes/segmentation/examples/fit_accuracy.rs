//! Fit accuracy report of the free superquadric fit (`fit_general`) with the
//! node's own fit options, on seeded synthetic clouds after the protocol of
//! EMS (Liu et al., CVPR 2022), so that its figures and a run of EMS on
//! clouds of the same recipe can be put side by side.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p segmentation --example fit_accuracy [SHAPES] [SEED]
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
//! mean radial distance of the 2,000 noise-free points to the fit over the
//! mean semi-axis; a failure is an error above 0.05 (or no fit). Prints the
//! median, the 90th percentile, the failures and the median time per fit.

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

const CONDITIONS: [&str; 4] = [
    "clean",
    "noise",
    "20 % outliers + noise",
    "60 % partial + noise",
];

/// One shape of the protocol and its cloud under `condition`: (truth, noise-free points, cloud).
fn shape(rng: &mut SplitMix64, condition: &str) -> (Superquadric, Vec<Vec3>, Vec<Vec3>) {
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
            let mut c: Vec<Vec3> = s.iter().take(1200).map(|(p, _)| *p).collect();
            noise(&mut c, rng);
            c
        }
    };
    (truth, clean, cloud)
}

fn scaled(sq: &Superquadric, k: f64) -> Superquadric {
    let mut s = *sq;
    s.world_from_object.translation.vector *= k;
    s.a = s.a.map(|v| v * k);
    s
}

fn main() {
    let mut args = std::env::args().skip(1);
    let shapes: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(25);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(2026);
    let options = segmentation::Params::default().fit_options();

    println!(
        "# Free superquadric fit (fit_general, the node's options), {shapes} shapes per condition, seed {seed}\n"
    );
    println!("| scale | condition | error median | error p90 | failures | ms per fit (median) |");
    println!("|---|---|---|---|---|---|");
    for (scale_name, k) in [("unit (a 0.5-2.5)", 1.0), ("table (x 0.02)", 0.02)] {
        for (ci, condition) in CONDITIONS.iter().enumerate() {
            // The same clouds at both scales.
            let mut rng = SplitMix64::new(seed.wrapping_add(1000 * ci as u64));
            let (mut errs, mut times, mut failures) = (Vec::new(), Vec::new(), 0);
            for _ in 0..shapes {
                let (truth, clean, cloud) = shape(&mut rng, condition);
                let truth = scaled(&truth, k);
                let clean: Vec<Vec3> = clean.iter().map(|p| p * k).collect();
                let cloud: Vec<Vec3> = cloud.iter().map(|p| p * k).collect();
                let mean_a = truth.a.iter().sum::<f64>() / 3.0;
                let start = std::time::Instant::now();
                let fit = fit_general(&cloud, &options);
                times.push(start.elapsed().as_secs_f64() * 1e3);
                #[allow(clippy::cast_precision_loss)]
                let err = fit.map_or(f64::INFINITY, |f| {
                    clean.iter().map(|p| f.sq.radial_distance(p)).sum::<f64>()
                        / clean.len() as f64
                        / mean_a
                });
                if err.is_nan() || err > 0.05 {
                    eprintln!(
                        "failure, {scale_name}, {condition}: error {err:.4} for a = {:.3?}, e1 {:.2}, e2 {:.2}",
                        truth.a, truth.e1, truth.e2
                    );
                    failures += 1;
                }
                errs.push(err);
            }
            println!(
                "| {scale_name} | {condition} | {:.4} | {:.4} | {failures} of {shapes} | {:.1} |",
                percentile(&errs, 0.5),
                percentile(&errs, 0.9),
                percentile(&times, 0.5)
            );
        }
    }
}
