//! Segmentation speed: one upright fit, the resting fit (upright and lying
//! hypotheses), the free fit (`fit_general`) and one general-model solve of 2,000 points (run with
//! `RAYON_NUM_THREADS=1` for one core); the
//! front end (threshold + erosion + labelling + region statistics) on a
//! 2-Mpixel synthetic tabletop; the whole segmentation of the 12-object
//! cluster scene (scanned in process once, from two directions).

#[path = "../tests/support/scan.rs"]
mod support;

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use retrieval_geometry::{Iso3, SplitMix64, Superquadric, Vec3};
use segmentation::front_end::{front_end, synthetic_tabletop};
use segmentation::merge::RangeImage;
use segmentation::superquadric_fit::{FitOptions, Model, fit, fit_resting};

fn box_points() -> Vec<Vec3> {
    let sq =
        Superquadric::from_params(&[0.0, 0.0, 0.03, 0.4, 0.0, 0.0, 0.02, 0.035, 0.03, 0.2, 0.2]);
    let mut rng = SplitMix64::new(1);
    (0..2000)
        .map(|_| {
            sq.surface_point(
                rng.range(0.0, std::f64::consts::FRAC_PI_2),
                rng.range(-std::f64::consts::PI, std::f64::consts::PI),
            )
        })
        .collect()
}

fn cluster_images() -> Vec<RangeImage> {
    support::scan(&support::scene("cluster"), 0.3)
}

fn bench(c: &mut Criterion) {
    let pts = box_points();
    let o = FitOptions::default();
    let (up, _) = segmentation::superquadric_fit::resting_initial(&pts, 0.0);
    c.bench_function("fit_upright_2000_points", |b| {
        b.iter(|| fit(Model::Upright { plane_z: 0.0 }, &up, black_box(&pts), &o))
    });
    c.bench_function("fit_resting_2000_points", |b| {
        b.iter(|| fit_resting(black_box(&pts), 0.0, &o))
    });
    // The free fit (scale-free, six scouted starts, EMS's outlier model) with
    // the node's options, on the same 2,000 points.
    let node_options = segmentation::Params::default().fit_options();
    c.bench_function("fit_free_2000_points", |b| {
        b.iter(|| segmentation::superquadric_fit::fit_general(black_box(&pts), &node_options))
    });
    let init = [0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.03, 0.03, 0.03, 0.5, 0.5];
    c.bench_function("fit_general_2000_points", |b| {
        b.iter(|| {
            fit(
                Model::General {
                    base: retrieval_geometry::Rot3::identity(),
                },
                &init,
                black_box(&pts),
                &o,
            )
        })
    });
    let (w, h) = (1448, 1448);
    let img = synthetic_tabletop(w, h, 20, 5);
    c.bench_function("front_end_2mpx", |b| {
        b.iter(|| front_end(black_box(&img), w, h, 0.005, 1))
    });
    let images = cluster_images();
    let p = segmentation::Params::default();
    let once = segmentation::pipeline::segment(&images, &Iso3::identity(), 0.3, 0.3, &p);
    let pixels: usize = images.iter().map(|i| i.width * i.height).sum();
    println!(
        "cluster scene: {} subscans, {pixels} pixels, {} objects; one run: {:?}",
        images.len(),
        once.objects.len(),
        once.timings
    );
    let mut g = c.benchmark_group("segment_scene");
    g.sample_size(10);
    g.bench_function("cluster_12_objects", |b| {
        b.iter(|| {
            segmentation::pipeline::segment(black_box(&images), &Iso3::identity(), 0.3, 0.3, &p)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
