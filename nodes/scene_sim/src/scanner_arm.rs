//! The scanner arm: a PUMA 560 carrying the scanner head, driven along
//! straight fixed-velocity lines (the subscan trajectories) and to its safe
//! position.

use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::{Iso3, Vec3};

/// One sample of a straight-line motion: the tool pose and the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSample {
    /// Tool pose in the world.
    pub world_from_tool: Iso3,
    /// Joint vector.
    pub joints: Joints,
}

pub use retrieval_geometry::scanner_head::frames_for_line;

/// The arm and its state.
#[derive(Debug, Clone)]
pub struct ScannerArm {
    /// Kinematics.
    pub arm: Puma560,
    /// Current joints.
    pub joints: Joints,
    /// Joints of the safe position.
    pub safe_joints: Joints,
    /// Smallest |q5| accepted.
    pub wrist_margin: f64,
}

impl ScannerArm {
    /// An arm at `base` = [x, y, z, yaw] with the tool `tool_length` from the
    /// flange, starting at its safe position above `safe` (tool pointing down).
    pub fn new(
        base: [f64; 4],
        tool_length: f64,
        safe: Vec3,
        wrist_margin: f64,
    ) -> Result<Self, String> {
        let world_from_base = Iso3::from_parts(
            Translation3::new(base[0], base[1], base[2]),
            UnitQuaternion::from_axis_angle(&Vec3::z_axis(), base[3]),
        );
        let arm = Puma560::new(world_from_base, tool_length);
        let safe_joints = arm
            .safe_joints(safe, wrist_margin)
            .map_err(|e| format!("the scanner's safe position {safe:?} is {e}"))?;
        Ok(Self {
            arm,
            joints: safe_joints,
            safe_joints,
            wrist_margin,
        })
    }

    /// The current tool pose.
    pub fn tool_pose(&self) -> Iso3 {
        self.arm.forward(&self.joints)
    }

    /// Plans the straight line from `start` to `end` (tool poses, same
    /// orientation) at `velocity`, one sample per camera frame at `rate` Hz,
    /// with the joints of each sample; fails with the reason if a pose is out
    /// of reach or the line would cross the wrist singularity.
    pub fn plan_line(
        &self,
        start: &Iso3,
        end: &Iso3,
        velocity: f64,
        rate: f64,
    ) -> Result<Vec<LineSample>, String> {
        if !(velocity.is_finite() && velocity > 0.0) {
            return Err(format!("velocity {velocity} must be > 0"));
        }
        let delta = end.translation.vector - start.translation.vector;
        let length = delta.norm();
        if start.rotation.angle_to(&end.rotation) > 1e-3 {
            return Err(
                "start and end orientations differ: a subscan line keeps the tool orientation"
                    .into(),
            );
        }
        let n = frames_for_line(length, velocity, rate);
        if n > 100_000 {
            return Err(format!("{n} frames is too long a line"));
        }
        let step = if length > 0.0 {
            delta / length * (velocity / rate)
        } else {
            Vec3::zeros()
        };
        let mut q = self
            .arm
            .inverse(start, &self.joints, self.wrist_margin)
            .map_err(|e| format!("start of the line is {e}"))?;
        let mut out = Vec::with_capacity(n as usize);
        for k in 0..n {
            let pose = Iso3::from_parts(
                Translation3::from(start.translation.vector + step * f64::from(k)),
                start.rotation,
            );
            q = self
                .arm
                .track(&pose, &q, self.wrist_margin)
                .map_err(|e| format!("pose {k} of {n} on the line is {e}"))?;
            out.push(LineSample {
                world_from_tool: pose,
                joints: q,
            });
        }
        Ok(out)
    }

    /// Joint-interpolated waypoints from the current joints to `target`,
    /// at most `max_step` radians apart.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    pub fn joint_path(&self, target: &Joints, max_step: f64) -> Vec<Joints> {
        let d = self
            .joints
            .iter()
            .zip(target)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let n = ((d / max_step).ceil() as usize).max(1);
        (1..=n)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let s = i as f64 / n as f64;
                let mut q = self.joints;
                for j in 0..6 {
                    q[j] += (target[j] - q[j]) * s;
                }
                q
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_count_follows_velocity() {
        // 164 mm at 4 cm/s and 60 Hz: one frame per 0.667 mm.
        assert_eq!(frames_for_line(0.164, 0.04, 60.0), 247);
        assert_eq!(frames_for_line(0.164, 0.08, 60.0), 124);
        assert_eq!(frames_for_line(0.0, 0.04, 60.0), 1);
    }

    #[test]
    fn a_subscan_line_is_planned_and_an_unreachable_one_refused() {
        let d = crate::Params::default();
        let base = [
            d.scanner_arm_base[0],
            d.scanner_arm_base[1],
            d.scanner_arm_base[2],
            d.scanner_arm_base[3],
        ];
        let safe = Vec3::new(
            d.scanner_safe_position[0],
            d.scanner_safe_position[1],
            d.scanner_safe_position[2],
        );
        let arm = ScannerArm::new(base, d.scanner_tool_length, safe, d.wrist_margin)
            .expect("safe pose reachable");
        let start = retrieval_geometry::puma560::tool_down(Vec3::new(-0.1, -0.08, 0.4), 0.0);
        let end = retrieval_geometry::puma560::tool_down(Vec3::new(-0.1, 0.08, 0.4), 0.0);
        let line = arm.plan_line(&start, &end, 0.04, 60.0).expect("reachable");
        assert_eq!(line.len(), 241);
        for s in &line {
            let fk = arm.arm.forward(&s.joints);
            assert!((fk.translation.vector - s.world_from_tool.translation.vector).norm() < 2e-4);
        }
        let far = retrieval_geometry::puma560::tool_down(Vec3::new(1.5, 0.0, 0.4), 0.0);
        let far2 = retrieval_geometry::puma560::tool_down(Vec3::new(1.5, 0.1, 0.4), 0.0);
        let err = arm
            .plan_line(&far, &far2, 0.04, 60.0)
            .expect_err("out of reach");
        assert!(err.contains("out of reach"), "{err}");
    }
}
