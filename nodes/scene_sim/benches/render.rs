//! Simulator speed: one camera frame of the laser stripe over the 12-object
//! cluster scene (the stripe across the middle of the cluster, where most
//! rays meet an object), and over an empty table. A subscan of the paper's
//! 15 cm at 4 cm/s is 225 frames; at time scale 16 the simulator has about
//! 1 ms per frame.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, SplitMix64, Vec3};
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::{SensorNoise, StripeRenderer};

fn scene(name: &str) -> Vec<WorldObject> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    SceneFile::load(&path)
        .expect("scene")
        .objects()
        .expect("objects")
}

fn bench(c: &mut Criterion) {
    let head = ScannerHead::default();
    let renderer = StripeRenderer::new(head.clone(), SensorNoise::default());
    let objects = scene("cluster");
    let mut rng = SplitMix64::new(3);
    let mut group = c.benchmark_group("render");
    for (name, objs) in [("cluster", objects.as_slice()), ("empty", &[][..])] {
        group.bench_function(name, |b| {
            let mut k = 0u32;
            b.iter(|| {
                // Sweep y over the scene so every part of it is rendered.
                let y = -0.12 + f64::from(k % 240) * 0.001;
                k += 1;
                let pose = Iso3::from_parts(
                    Translation3::from(Vec3::new(0.0, y, head.standoff)),
                    UnitQuaternion::identity(),
                );
                black_box(renderer.render(black_box(objs), 0.0, &pose, &mut rng))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
