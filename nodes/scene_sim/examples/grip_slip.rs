//! How well grips hold in the physical world, at the solver's warm start
//! of rapier's default (1), the simulator's (`physics.warmstart`) and
//! less: nine objects (cans, boxes, rounded blocks, an ellipsoid) each
//! gripped by the three layouts at three turns of the hand, lifted 20 cm,
//! turned 178.5 degrees about the vertical (1 rad/s, 4 rad/s^2) and carried
//! 40 cm (0.2 m/s, 1 m/s^2 ramps). For each warm start: the grips the close
//! made, how many were lost, and how far the held object moved in the hand
//! (mean and largest).
//!
//! `cargo run --release -p scene_sim --example grip_slip`

use retrieval_geometry::Vec3;
use retrieval_geometry::puma560::tool_down;
use scene_sim::canonical::{far, lift_and_carry, world_with};
use scene_sim::hand_sim::Layout;
use scene_sim::physics::{PhysicsParams, trapezoid_durations};
use scene_sim::scene::SceneFile;

fn main() {
    // (shape, semi-axes), metres.
    let objects: [(&str, [f64; 3]); 9] = [
        ("cylinder", [0.025, 0.025, 0.04]),
        ("cylinder", [0.020, 0.020, 0.03]),
        ("cylinder", [0.030, 0.030, 0.05]),
        ("box", [0.020, 0.025, 0.03]),
        ("box", [0.025, 0.030, 0.04]),
        ("box", [0.018, 0.030, 0.045]),
        ("rounded_block", [0.0235, 0.020, 0.0434]),
        ("ellipsoid", [0.025, 0.022, 0.03]),
        ("rounded_block", [0.028, 0.018, 0.019]),
    ];
    println!("| warm start | gripped | lost | moved in the hand, mean mm | largest mm |");
    println!("|---|---|---|---|---|");
    for warmstart in [1.0, PhysicsParams::default().warmstart, 0.98, 0.95] {
        let params = PhysicsParams {
            warmstart,
            ..PhysicsParams::default()
        };
        let (mut gripped, mut lost, mut sum, mut most) = (0u32, 0u32, 0.0, 0.0f64);
        for (shape, [a, b, c]) in objects {
            for layout in [Layout::Cylindrical, Layout::Pinch, Layout::Spherical] {
                for yaw in [0.0, 0.7, 1.57] {
                    let scene = SceneFile::parse(
                        &format!(
                            "objects:\n  - {{name: o, shape: {shape}, size: [{a}, {b}, {c}], x: 0.0, y: 0.0}}\n"
                        ),
                        "grip_slip",
                    )
                    .expect("scene");
                    let mut p = world_with(&scene, &far(), params.clone()).expect("world");
                    // As deep as the tests' 60 mm box is gripped at 0.2 m.
                    let z = 0.2 + (2.0 * c - 0.06);
                    p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, z + 0.1), yaw));
                    p.set_layout(layout, (2.0 * a.max(b) + 0.03).min(0.12));
                    let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, z), yaw), 1.0);
                    let _ = p.close(5.0);
                    if p.held() != Some(1) {
                        continue;
                    }
                    gripped += 1;
                    let before = p.tool().inverse() * p.poses()[0].1;
                    let up = z + 0.2;
                    let mut held =
                        lift_and_carry(&mut p, &[(tool_down(Vec3::new(0.0, 0.0, up), yaw), 0.2)]);
                    let turn = 178.5f64.to_radians();
                    let d = trapezoid_durations(&[turn / 50.0; 50], 1.0, 4.0);
                    for (k, dt) in (1u32..).zip(&d) {
                        let to = yaw + turn * f64::from(k) / 50.0;
                        let c = p.advance(&tool_down(Vec3::new(0.0, 0.0, up), to), *dt);
                        held &= c.lost.is_none();
                    }
                    let carry = tool_down(Vec3::new(0.4, 0.0, up), yaw + turn);
                    held &= lift_and_carry(&mut p, &[(carry, 0.4)]);
                    held &= p.held() == Some(1);
                    if held {
                        let after = p.tool().inverse() * p.poses()[0].1;
                        let moved =
                            (after.translation.vector - before.translation.vector).norm() * 1e3;
                        sum += moved;
                        most = most.max(moved);
                    } else {
                        lost += 1;
                    }
                }
            }
        }
        println!(
            "| {warmstart} | {gripped} | {lost} | {:.2} | {most:.1} |",
            sum / f64::from((gripped - lost).max(1))
        );
    }
}
