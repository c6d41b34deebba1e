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

use scene_sim::canonical::close_press;
use scene_sim::physics::PhysicsParams;

fn main() {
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
            let r = close_press(params.clone(), e).expect("close_press");
            println!(
                "| {warmstart} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} |",
                e * 1e3,
                r.neighbour[0],
                r.neighbour[1],
                r.table[0],
                r.table[1],
                r.moved * 1e3,
                r.lifted
            );
        }
    }
}
