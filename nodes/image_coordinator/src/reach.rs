//! The reach check: every subscan line must be within the scanner arm's
//! reach (joint limits, no wrist singularity) before the arm moves.

use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, Vec3};

use crate::SubscanPlan;

/// The scanner arm model from the node's parameters.
pub fn scanner_arm(base: &[f64], tool_length: f64) -> Puma560 {
    let world_from_base = Iso3::from_parts(
        Translation3::new(base[0], base[1], base[2]),
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), base[3]),
    );
    Puma560::new(world_from_base, tool_length)
}

/// The tool pose for a head pose.
pub fn tool_pose(world_from_head: &Iso3) -> Iso3 {
    world_from_head * ScannerHead::tool_from_head().inverse()
}

/// Checks the start, middle and end of every line; the reason names the first
/// subscan out of reach.
pub fn check_reach(arm: &Puma560, plans: &[SubscanPlan], wrist_margin: f64) -> Result<(), String> {
    let mut q: Joints = [0.0, 0.8, -0.8, 0.0, 0.8, 0.0];
    for p in plans {
        let mid = Iso3::from_parts(
            Translation3::from(
                (p.start_head.translation.vector + p.end_head.translation.vector) / 2.0,
            ),
            p.start_head.rotation,
        );
        for (what, pose) in [
            ("start", p.start_head),
            ("middle", mid),
            ("end", p.end_head),
        ] {
            q = arm
                .inverse(&tool_pose(&pose), &q, wrist_margin)
                .map_err(|e| {
                    format!(
                        "subscan {} (row {}, col {}, direction {}): its {what} is {e}",
                        p.index, p.grid_row, p.grid_col, p.direction_index
                    )
                })?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Params, RegionRequest, decompose};

    #[test]
    fn the_demo_region_is_reachable_and_a_far_one_is_not() {
        let p = Params::default();
        let arm = scanner_arm(&p.scanner_arm_base, p.scanner_tool_length);
        let mut req = RegionRequest {
            world_from_region: Iso3::identity(),
            length_x: 0.3,
            length_y: 0.3,
            rows: 0,
            cols: 0,
            velocity: 0.04,
            directions: 2,
            imaging_height: 0.0,
        };
        let plans = decompose(&req, &p.scanner, &p.limits()).expect("valid");
        check_reach(&arm, &plans, p.wrist_margin).expect("reachable");
        // Also with the head raised to image tops of 22 cm.
        req.imaging_height = 0.22;
        let plans = decompose(&req, &p.scanner, &p.limits()).expect("valid");
        check_reach(&arm, &plans, p.wrist_margin).expect("reachable raised");
        req.imaging_height = 0.0;
        req.world_from_region = Iso3::translation(1.2, 0.0, 0.0);
        let plans = decompose(&req, &p.scanner, &p.limits()).expect("valid");
        let err = check_reach(&arm, &plans, p.wrist_margin).expect_err("too far");
        assert!(err.contains("out of reach"), "{err}");
    }
}
