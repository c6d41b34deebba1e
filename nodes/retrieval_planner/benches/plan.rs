//! Planning the next action: `plan_next` on seeded random scenes of 5 to 200
//! upright objects on a 0.3 m x n/5 table (the cost's growth in n: the
//! n(n+1)/2 distance table, the hulls, the screening), and Graham's hull
//! alone on 50 to 5000 points.

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use retrieval_geometry::{SplitMix64, Vec2, Vec3};
use retrieval_planner::{Params, PlannerObject, convex_hull::graham_hull, plan_next};

fn scene(n: usize, seed: u64) -> Vec<PlannerObject> {
    let mut rng = SplitMix64::new(seed);
    #[allow(clippy::cast_precision_loss)]
    let side = 0.3 * (n as f64 / 5.0).sqrt();
    (0..n)
        .map(|i| {
            let a = [
                rng.range(0.012, 0.03),
                rng.range(0.012, 0.03),
                rng.range(0.01, 0.08),
            ];
            let (x, y) = (rng.range(-side, side), rng.range(-side, side));
            #[allow(clippy::cast_possible_truncation)]
            PlannerObject {
                obstacle: None,
                top_only: false,
                id: i as u32 + 1,
                fitted: true,
                params: [
                    x,
                    y,
                    a[2],
                    rng.range(-3.0, 3.0),
                    0.0,
                    0.0,
                    a[0],
                    a[1],
                    a[2],
                    rng.range(0.1, 1.0),
                    rng.range(0.1, 1.0),
                ],
                bbox: (
                    Vec3::new(x - 0.03, y - 0.03, 0.0),
                    Vec3::new(x + 0.03, y + 0.03, 2.0 * a[2]),
                ),
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let p = Params::default();
    let wrist = retrieval_geometry::puma560::tool_down(Vec3::new(0.0, -0.3, 0.4), 0.0);
    let mut g = c.benchmark_group("plan_next");
    for n in [5, 20, 50, 100, 200] {
        let s = scene(n, 42);
        g.bench_with_input(BenchmarkId::from_parameter(n), &s, |b, s| {
            b.iter(|| plan_next(black_box(s), 0.0, &wrist, &p))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("graham_hull");
    for n in [50, 500, 5000] {
        let mut rng = SplitMix64::new(7);
        let pts: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.uniform(), rng.uniform()))
            .collect();
        let idx: Vec<usize> = (0..n).collect();
        g.bench_with_input(BenchmarkId::from_parameter(n), &pts, |b, pts| {
            b.iter(|| graham_hull(black_box(pts), &idx))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
