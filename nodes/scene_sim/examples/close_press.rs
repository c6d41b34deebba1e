//! The contact forces a close leaves between a box and the neighbour it
//! touches face to face, in the physical world: a pinch closed on the box
//! centred on it, and off its centre along the closing direction (as a
//! fit's error puts the hand), each with the box's force on its neighbour
//! and on the table before and after the close, and how far the close moved
//! the box.
//!
//! `cargo run --release -p scene_sim --example close_press`

use retrieval_geometry::Vec3;
use retrieval_geometry::puma560::tool_down;
use scene_sim::canonical::{far, world};
use scene_sim::hand_sim::Layout;

fn main() {
    // A 40 x 50 x 60 mm box at the origin; its neighbour touching its +x face.
    let scene = "objects:\n  - {name: t, shape: box, size: [0.02, 0.025, 0.03], x: 0.0, y: 0.0}\n  - {name: n, shape: box, size: [0.02, 0.025, 0.035], x: 0.0399, y: 0.0}\n";
    let force = |f: &[(u32, f64)], id: u32| {
        f.iter()
            .filter(|(i, _)| *i == id)
            .map(|(_, f)| *f)
            .sum::<f64>()
    };
    println!(
        "| hand off the box's centre, mm | on the neighbour before, N | after, N | on the table before, N | after, N | box moved, mm |"
    );
    println!("|---|---|---|---|---|---|");
    for e in [0.0, 0.002] {
        let mut p = world(scene, &far()).expect("world");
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
        println!(
            "| {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} |",
            e * 1e3,
            force(&before, 2),
            force(&after, 2),
            force(&before, 0),
            force(&after, 0),
            moved * 1e3
        );
    }
}
