//! Simulator speed: one camera frame of the laser stripe over the 12-object
//! cluster scene (the stripe across the middle of the cluster, where most
//! rays meet an object), and over an empty table. A subscan of the paper's
//! 15 cm at 4 cm/s is 225 frames; at time scale 16 the simulator has about
//! 1 ms per frame.
//!
//! The physical world's speed (`physics.enabled`): one 4 ms step of the
//! cluster scene with every object at rest and the hand far away, one step
//! with the hand's fingers pressing a can (contacts and joints active), and
//! the whole canonical can transport (1.4 s down, a close, a 20 cm lift and
//! a 40 cm carry: about 1,300 steps, 5 simulated seconds).

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::puma560::tool_down;
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, SplitMix64, Vec3};
use scene_sim::canonical;
use scene_sim::hand_sim::Layout;
use scene_sim::physics::PhysicsParams;
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::{SensorNoise, StripeRenderer};

fn scene_file(name: &str) -> SceneFile {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../config/scenes/{name}.yaml"));
    SceneFile::load(&path).expect("scene")
}

fn scene(name: &str) -> Vec<WorldObject> {
    scene_file(name).objects().expect("objects")
}

fn physics(c: &mut Criterion) {
    let step = PhysicsParams::default().step;
    let mut group = c.benchmark_group("physics");
    let far = canonical::far();
    let mut world = canonical::world_of(&scene_file("cluster"), &far).expect("world");
    world.settle(2.0);
    group.bench_function("step_cluster_at_rest", |b| {
        b.iter(|| black_box(world.advance(&far, step)));
    });
    let mut gripping = canonical::world(
        "objects:\n  - {name: can, shape: cylinder, x: 0.0, y: 0.0, size: [0.03, 0.03, 0.06]}\n",
        &far,
    )
    .expect("world");
    let at = tool_down(Vec3::new(0.0, 0.0, 0.235), 0.0);
    gripping.teleport_hand(&at);
    gripping.set_layout(Layout::Cylindrical, 0.10);
    let _ = gripping.close(5.0);
    assert_eq!(gripping.held(), Some(1), "the can is not held");
    group.bench_function("step_gripping_can", |b| {
        b.iter(|| black_box(gripping.advance(&at, step)));
    });
    group.sample_size(10);
    group.bench_function("can_transport", |b| {
        b.iter(|| black_box(canonical::can_transport().expect("case")));
    });
    group.finish();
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

criterion_group!(benches, bench, physics);
criterion_main!(benches);
