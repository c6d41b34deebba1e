//! Kinematics of the PUMA 560 with the standard Denavit–Hartenberg
//! parameters (Corke, *Robotics, Vision and Control*, `mdl_puma560`).
//!
//! | joint | a (m) | d (m) | alpha | limits (deg) |
//! |---|---|---|---|---|
//! | 1 | 0 | 0 | pi/2 | -160 .. 160 |
//! | 2 | 0.4318 | 0 | 0 | -45 .. 225 |
//! | 3 | 0.0203 | 0.15005 | -pi/2 | -225 .. 45 |
//! | 4 | 0 | 0.4318 | pi/2 | -110 .. 170 |
//! | 5 | 0 | 0 | -pi/2 | -100 .. 100 |
//! | 6 | 0 | 0 | 0 | -266 .. 266 |
//!
//! The inverse kinematics is numerical (damped least squares from several
//! seeds, then joint-limit and wrist-singularity checks); of the solutions it
//! returns the one nearest to the current configuration.

use crate::{Iso3, Vec3};
use nalgebra::{Matrix6, Translation3, UnitQuaternion, Vector6};

/// Joint vector, radians.
pub type Joints = [f64; 6];

const A: [f64; 6] = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0];
const D: [f64; 6] = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0];
const ALPHA: [f64; 6] = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];
const LIMITS_DEG: [(f64, f64); 6] = [
    (-160.0, 160.0),
    (-45.0, 225.0),
    (-225.0, 45.0),
    (-110.0, 170.0),
    (-100.0, 100.0),
    (-266.0, 266.0),
];

/// Why a pose cannot be reached.
#[derive(Debug, Clone, PartialEq)]
pub enum IkError {
    /// No joint vector within the limits reaches the pose.
    Unreachable {
        /// Remaining position error of the best attempt, metres.
        position_error: f64,
    },
    /// The only solutions pass within `margin` of the wrist singularity (q5 = 0).
    WristSingular,
}

impl std::fmt::Display for IkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Unreachable { position_error } => write!(
                f,
                "out of reach within the joint limits (best attempt misses by {:.1} mm)",
                position_error * 1000.0
            ),
            Self::WristSingular => write!(f, "only reachable through the wrist singularity"),
        }
    }
}

/// A PUMA 560 placed in the world, carrying a tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Puma560 {
    /// Pose of the base (joint 1 frame) in the world.
    pub world_from_base: Iso3,
    /// Pose of the tool (scanner or hand) in the flange frame.
    pub flange_from_tool: Iso3,
}

fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Iso3 {
    Iso3::from_parts(
        Translation3::new(0.0, 0.0, d),
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), theta),
    ) * Iso3::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vec3::x_axis(), alpha),
    )
}

impl Puma560 {
    /// An arm at `world_from_base` with a tool `tool_length` metres along the flange's z.
    pub fn new(world_from_base: Iso3, tool_length: f64) -> Self {
        Self {
            world_from_base,
            flange_from_tool: Iso3::translation(0.0, 0.0, tool_length),
        }
    }

    /// The constant part of joint `i`'s Denavit–Hartenberg transform (0-based):
    /// link frame `i` in the frame that joint `i` turns about its z by
    /// `q[i]`, so that link `i` = link `i - 1` * `Rz(q[i])` * `link_offset(i)`.
    /// A robot description (URDF) carries it as a fixed joint after the
    /// revolute one.
    pub fn link_offset(i: usize) -> Iso3 {
        dh(0.0, D[i], A[i], ALPHA[i])
    }

    /// The world poses of the six link frames (the last one is the flange).
    pub fn link_poses(&self, q: &Joints) -> [Iso3; 6] {
        let mut t = self.world_from_base;
        let mut out = [Iso3::identity(); 6];
        for i in 0..6 {
            t *= dh(q[i], D[i], A[i], ALPHA[i]);
            out[i] = t;
        }
        out
    }

    /// Forward kinematics: the tool pose in the world.
    pub fn forward(&self, q: &Joints) -> Iso3 {
        self.link_poses(q)[5] * self.flange_from_tool
    }

    /// Joint limits, radians.
    pub fn limits() -> [(f64, f64); 6] {
        LIMITS_DEG.map(|(lo, hi)| (lo.to_radians(), hi.to_radians()))
    }

    /// Whether `q` is within the joint limits.
    pub fn within_limits(q: &Joints) -> bool {
        Self::limits()
            .iter()
            .zip(q)
            .all(|((lo, hi), v)| *v >= *lo - 1e-9 && *v <= *hi + 1e-9)
    }

    /// Inverse kinematics near `current`: a joint vector within the limits,
    /// away from the wrist singularity (|q5| >= `wrist_margin`), reaching
    /// `world_from_tool` within 0.1 mm and 1 mrad.
    pub fn inverse(
        &self,
        world_from_tool: &Iso3,
        current: &Joints,
        wrist_margin: f64,
    ) -> Result<Joints, IkError> {
        let mut seeds: Vec<Joints> = vec![*current];
        // Seeds aimed at the target: shoulder turned towards it, elbow up, both wrist flips.
        let target_base = self.world_from_base.inverse() * world_from_tool.translation.vector;
        let yaw = target_base.y.atan2(target_base.x);
        for q1 in [yaw, yaw - 0.2, yaw + 0.2] {
            for (q4, q5, q6) in [
                (0.0, 0.8, 0.0),
                (std::f64::consts::PI, -0.8, 0.0),
                (0.0, -0.8, 0.0),
                (1.5, 0.8, 0.0),
            ] {
                seeds.push([q1, 0.3, -0.3, q4, q5, q6]);
                seeds.push([q1, 1.0, -2.4, q4, q5, q6]);
            }
        }
        let mut best: Option<(f64, Joints)> = None;
        let mut best_err = f64::INFINITY;
        let mut singular = false;
        for seed in seeds {
            let (q, pos_err, rot_err) = self.solve_dls(world_from_tool, seed);
            best_err = best_err.min(pos_err);
            if pos_err > 1e-4 || rot_err > 1e-3 {
                continue;
            }
            let q = normalise_turns(q, current);
            if !Self::within_limits(&q) {
                continue;
            }
            if q[4].abs() < wrist_margin {
                singular = true;
                continue;
            }
            let dist: f64 = q.iter().zip(current).map(|(a, b)| (a - b).powi(2)).sum();
            if best.as_ref().is_none_or(|(d, _)| dist < *d) {
                best = Some((dist, q));
            }
        }
        match best {
            Some((_, q)) => Ok(q),
            None if singular => Err(IkError::WristSingular),
            None => Err(IkError::Unreachable {
                position_error: best_err,
            }),
        }
    }

    /// The joints of a safe position: the tool pointing down at `position`,
    /// solved from one fixed seed, so the simulator's driver and the
    /// coordinators (whose interlock compares joints) get the same ones.
    pub fn safe_joints(&self, position: Vec3, wrist_margin: f64) -> Result<Joints, IkError> {
        self.inverse(
            &tool_down(position, 0.0),
            &[0.0, 0.8, -0.8, 0.0, 0.8, 0.0],
            wrist_margin,
        )
    }

    /// Follows a slowly moving target from the previous solution `q_prev`
    /// (one damped-least-squares solve; for trajectories sampled finely).
    /// Falls back to [`Puma560::inverse`] when that does not converge.
    pub fn track(
        &self,
        world_from_tool: &Iso3,
        q_prev: &Joints,
        wrist_margin: f64,
    ) -> Result<Joints, IkError> {
        let (q, pos_err, rot_err) = self.solve_dls(world_from_tool, *q_prev);
        let jump = q
            .iter()
            .zip(q_prev)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if pos_err < 1e-4
            && rot_err < 1e-3
            && Self::within_limits(&q)
            && q[4].abs() >= wrist_margin
            && jump < 0.3
        {
            return Ok(q);
        }
        self.inverse(world_from_tool, q_prev, wrist_margin)
    }

    fn pose_error(&self, target: &Iso3, q: &Joints) -> Vector6<f64> {
        let t = self.forward(q);
        let dp = target.translation.vector - t.translation.vector;
        let dr = (target.rotation * t.rotation.inverse()).scaled_axis();
        Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
    }

    fn solve_dls(&self, target: &Iso3, mut q: Joints) -> (Joints, f64, f64) {
        let lambda2 = 1e-4;
        for _ in 0..100 {
            let e = self.pose_error(target, &q);
            if e.fixed_rows::<3>(0).norm() < 1e-6 && e.fixed_rows::<3>(3).norm() < 1e-6 {
                break;
            }
            let mut j = Matrix6::zeros();
            let h = 1e-6;
            for k in 0..6 {
                let mut qk = q;
                qk[k] += h;
                let ek = self.pose_error(target, &qk);
                j.set_column(k, &((e - ek) / h));
            }
            let jjt = j * j.transpose() + Matrix6::identity() * lambda2;
            let Some(inv) = jjt.try_inverse() else { break };
            let dq = j.transpose() * inv * e;
            let scale = (0.5 / dq.amax()).min(1.0);
            for k in 0..6 {
                q[k] += dq[k] * scale;
            }
        }
        let e = self.pose_error(target, &q);
        (q, e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
    }
}

/// Brings each joint to the turn (2 pi multiple) nearest to `near`.
fn normalise_turns(mut q: Joints, near: &Joints) -> Joints {
    let tau = std::f64::consts::TAU;
    for i in 0..6 {
        q[i] -= tau * ((q[i] - near[i]) / tau).round();
        // and into the limits if another turn fits
        let (lo, hi) = Puma560::limits()[i];
        if q[i] > hi {
            q[i] -= tau;
        } else if q[i] < lo {
            q[i] += tau;
        }
    }
    q
}

/// A pose whose tool z points straight down (`-z` world) at `position`, with
/// the tool x axis at `yaw` about the world z.
pub fn tool_down(position: Vec3, yaw: f64) -> Iso3 {
    let down = UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
    Iso3::from_parts(
        Translation3::from(position),
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), yaw) * down,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_pose_matches_corke() {
        // Corke's p560 at qz: T = [1 0 0 0.4521; 0 1 0 -0.1500; 0 0 1 0.4318] (no tool).
        let arm = Puma560::new(Iso3::identity(), 0.0);
        let t = arm.forward(&[0.0; 6]);
        let p = t.translation.vector;
        assert!(
            (p - Vec3::new(0.4521, -0.15005, 0.4318)).norm() < 1e-4,
            "{p}"
        );
    }

    #[test]
    fn inverse_reaches_a_downward_pose_and_respects_limits() {
        let arm = Puma560::new(Iso3::translation(0.0, 0.6, 0.3), 0.1);
        let target = tool_down(Vec3::new(0.05, 0.05, 0.4), 0.3);
        let q = arm.inverse(&target, &[0.0; 6], 0.05).expect("reachable");
        assert!(Puma560::within_limits(&q));
        let got = arm.forward(&q);
        assert!((got.translation.vector - target.translation.vector).norm() < 1e-4);
        assert!(got.rotation.angle_to(&target.rotation) < 1e-3);
        // Two metres away is out of reach.
        let far = tool_down(Vec3::new(2.0, 0.0, 0.4), 0.0);
        assert!(matches!(
            arm.inverse(&far, &q, 0.05),
            Err(IkError::Unreachable { .. })
        ));
    }
}
