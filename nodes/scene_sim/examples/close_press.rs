//! The contact forces a close leaves between a box and the neighbour it
//! touches face to face, in the physical world: a pinch closed on the box
//! centred on it, and off its centre along the closing direction (as a
//! fit's error puts the hand), each with the box's force on its neighbour
//! and on the table before and after the close, how far the close moved
//! the box, and the largest force between the carried box and its
//! neighbour over the first 5 mm of a lift that starts at 1 m/s^2. Each
//! with the solver's warm start at rapier's default (1) and at the
//! simulator's (`physics.warmstart`).
//!
//! `cargo run --release -p scene_sim --example close_press`

use retrieval_geometry::Vec3;
use retrieval_geometry::puma560::tool_down;
use scene_sim::canonical::{far, world_with};
use scene_sim::hand_sim::Layout;
use scene_sim::physics::PhysicsParams;
use scene_sim::scene::SceneFile;

fn main() {
    // A 40 x 50 x 60 mm box (0.82 N) at the origin; its neighbour touching
    // its +x face, placed 0.1 mm into it.
    let scene = SceneFile::parse(
        "objects:\n  - {name: t, shape: box, size: [0.02, 0.025, 0.03], x: 0.0, y: 0.0}\n  - {name: n, shape: box, size: [0.02, 0.025, 0.035], x: 0.0399, y: 0.0}\n",
        "close_press",
    )
    .expect("scene");
    let force = |f: &[(u32, f64)], id: u32| {
        f.iter()
            .filter(|(i, _)| *i == id)
            .map(|(_, f)| *f)
            .sum::<f64>()
    };
    println!(
        "| warm start | hand off the box's centre, mm | on the neighbour before, N | after, N | on the table before, N | after, N | box moved, mm | lifted, on the neighbour, N |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for warmstart in [1.0, PhysicsParams::default().warmstart, 0.95] {
        let params = PhysicsParams {
            warmstart,
            ..PhysicsParams::default()
        };
        for e in [0.0, 0.002] {
            let mut p = world_with(&scene, &far(), params.clone()).expect("world");
            let _ = p.advance(&far(), 0.5);
            let at = Vec3::new(0.0, e, 0.2);
            p.teleport_hand(&tool_down(at + Vec3::z() * 0.08, 0.0));
            p.set_layout(Layout::Pinch, 0.07);
            let _ = p.advance(&tool_down(at, 0.0), 1.0);
            let start = p.poses()[0].1.translation.vector;
            let before = p.contact_forces(1);
            let _ = p.close(5.0);
            let after = p.contact_forces(1);
            let moved = (p.poses()[0].1.translation.vector - start).xy().norm();
            let mut lifted = 0.0f64;
            for k in 1..=25 {
                let t = f64::from(k) * 0.004;
                let c = p.advance(&tool_down(at + Vec3::z() * (0.5 * t * t), 0.0), 0.004);
                lifted = lifted.max(force(&c.carried, 2));
            }
            println!(
                "| {warmstart} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} |",
                e * 1e3,
                force(&before, 2),
                force(&after, 2),
                force(&before, 0),
                force(&after, 0),
                moved * 1e3,
                lifted
            );
        }
    }
}
