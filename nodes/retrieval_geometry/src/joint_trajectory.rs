//! Joint trajectories of the PUMA 560s, as a `joint_trajectory_controller`
//! follows them and as the coordinators send them.
//!
//! - [`sample`]: the controller's interpolation from the arm's state at rest
//!   through the points (linear between points with positions only, cubic
//!   Hermite where both ends give velocities, quintic where both give
//!   accelerations too);
//! - [`joint_move`]: a free move, every joint on one trapezoidal velocity
//!   profile (all start and stop together);
//! - [`line`]: the tool along a straight line at a fixed speed (a subscan,
//!   an approach), with or without acceleration ramps: a point per period,
//!   positions from the inverse kinematics and velocities through the
//!   Jacobian, so the cubic splines between points keep the tool's speed.

use crate::puma560::{Joints, Puma560};
use crate::{Iso3, Vec3};
use nalgebra::{Matrix6, Translation3, Vector6};

/// One point of a joint trajectory, in the arm's joint order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Seconds after the start.
    pub t: f64,
    /// Positions, rad.
    pub q: Joints,
    /// Velocities, rad/s, when given.
    pub v: Option<Joints>,
    /// Accelerations, rad/s^2, when given.
    pub a: Option<Joints>,
}

/// The state (positions, velocities, accelerations) at `t` seconds after
/// the start, the arm having been at rest at `start` then; after the last
/// point, its position at rest.
pub fn sample(points: &[Point], start: &Joints, t: f64) -> (Joints, Joints, Joints) {
    let first = Point {
        t: 0.0,
        q: *start,
        v: Some([0.0; 6]),
        a: Some([0.0; 6]),
    };
    let Some(last) = points.last() else {
        return (*start, [0.0; 6], [0.0; 6]);
    };
    if t >= last.t {
        return (last.q, [0.0; 6], [0.0; 6]);
    }
    let mut before = &first;
    for p in points {
        if t < p.t {
            return segment(before, p, t);
        }
        before = p;
    }
    (last.q, [0.0; 6], [0.0; 6])
}

/// The state at `t` between points `p0` and `p1`.
fn segment(p0: &Point, p1: &Point, t: f64) -> (Joints, Joints, Joints) {
    let h = p1.t - p0.t;
    let s = ((t - p0.t) / h).clamp(0.0, 1.0);
    let mut q = [0.0; 6];
    let mut v = [0.0; 6];
    let mut a = [0.0; 6];
    for j in 0..6 {
        let (x0, x1) = (p0.q[j], p1.q[j]);
        match (p0.v, p1.v, p0.a, p1.a) {
            (Some(v0), Some(v1), Some(a0), Some(a1)) => {
                // Quintic: positions, velocities and accelerations at both ends.
                let (v0, v1) = (v0[j] * h, v1[j] * h);
                let (a0, a1) = (a0[j] * h * h, a1[j] * h * h);
                let c3 = 10.0 * (x1 - x0) - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
                let c4 = -15.0 * (x1 - x0) + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
                let c5 = 6.0 * (x1 - x0) - 3.0 * (v0 + v1) - 0.5 * a0 + 0.5 * a1;
                let c2 = 0.5 * a0;
                q[j] = x0 + v0 * s + c2 * s * s + c3 * s.powi(3) + c4 * s.powi(4) + c5 * s.powi(5);
                v[j] = (v0
                    + 2.0 * c2 * s
                    + 3.0 * c3 * s * s
                    + 4.0 * c4 * s.powi(3)
                    + 5.0 * c5 * s.powi(4))
                    / h;
                a[j] =
                    (2.0 * c2 + 6.0 * c3 * s + 12.0 * c4 * s * s + 20.0 * c5 * s.powi(3)) / (h * h);
            }
            (Some(v0), Some(v1), ..) => {
                // Cubic Hermite: positions and velocities at both ends.
                let (v0, v1) = (v0[j] * h, v1[j] * h);
                let c2 = 3.0 * (x1 - x0) - 2.0 * v0 - v1;
                let c3 = -2.0 * (x1 - x0) + v0 + v1;
                q[j] = x0 + v0 * s + c2 * s * s + c3 * s.powi(3);
                v[j] = (v0 + 2.0 * c2 * s + 3.0 * c3 * s * s) / h;
                a[j] = (2.0 * c2 + 6.0 * c3 * s) / (h * h);
            }
            _ => {
                q[j] = x0 + (x1 - x0) * s;
                v[j] = (x1 - x0) / h;
            }
        }
    }
    (q, v, a)
}

/// Time (from the start), distance, speed and acceleration of a trapezoidal
/// (or triangular, when too short to reach `speed`) profile over `length`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    length: f64,
    speed: f64,
    acceleration: f64,
    ramp: f64,
    duration: f64,
}

impl Trapezoid {
    /// A profile over `length` (>= 0) at most `speed` (> 0) with ramps of
    /// `acceleration` (> 0; infinite: no ramps).
    pub fn new(length: f64, speed: f64, acceleration: f64) -> Self {
        let length = length.max(0.0);
        let (speed, ramp) = if acceleration.is_infinite() {
            (speed, 0.0)
        } else if length >= speed * speed / acceleration {
            (speed, speed / acceleration)
        } else {
            let ramp = (length / acceleration).sqrt();
            (acceleration * ramp, ramp)
        };
        let cruise = if speed > 0.0 {
            (length - speed * ramp) / speed
        } else {
            0.0
        };
        Self {
            length,
            speed,
            acceleration,
            ramp,
            duration: 2.0 * ramp + cruise.max(0.0),
        }
    }

    /// Seconds from rest to rest.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Distance and speed at `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let t = t.clamp(0.0, self.duration);
        if self.ramp == 0.0 {
            return ((self.speed * t).min(self.length), self.speed);
        }
        let a = self.acceleration;
        if t < self.ramp {
            (0.5 * a * t * t, a * t)
        } else if t > self.duration - self.ramp {
            let r = self.duration - t;
            (self.length - 0.5 * a * r * r, a * r)
        } else {
            (
                0.5 * a * self.ramp * self.ramp + self.speed * (t - self.ramp),
                self.speed,
            )
        }
    }
}

/// The sample times of a motion of `duration` seconds, every `period`
/// (the last one at the end); none for a motion of no duration.
fn times(duration: f64, period: f64) -> Vec<f64> {
    if duration <= 0.0 {
        return Vec::new();
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = ((duration / period) - 1e-9).ceil().max(1.0) as usize;
    (1..=n)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 * period;
            t.min(duration)
        })
        .collect()
}

/// A free move from `from` to `to`: every joint on one trapezoidal profile
/// (the joint with the farthest to go at `max_velocity` rad/s and
/// `max_acceleration` rad/s^2), a point (positions and velocities) every
/// `period` seconds. Moving nowhere is one point at time 0.
pub fn joint_move(
    from: &Joints,
    to: &Joints,
    max_velocity: f64,
    max_acceleration: f64,
    period: f64,
) -> Vec<Point> {
    let d = from
        .iter()
        .zip(to)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max);
    if d < 1e-12 {
        return vec![Point {
            t: 0.0,
            q: *to,
            v: Some([0.0; 6]),
            a: None,
        }];
    }
    let profile = Trapezoid::new(d, max_velocity, max_acceleration);
    times(profile.duration(), period)
        .into_iter()
        .map(|t| {
            let (s, ds) = profile.at(t);
            let last = (t - profile.duration()).abs() < 1e-12;
            Point {
                t,
                q: std::array::from_fn(|j| {
                    if last {
                        to[j]
                    } else {
                        from[j] + (to[j] - from[j]) * s / d
                    }
                }),
                v: Some(std::array::from_fn(|j| (to[j] - from[j]) * ds / d)),
                a: None,
            }
        })
        .collect()
}

/// How a straight line is timed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LineTiming {
    /// At `speed` from the first point to the last, one point per `period`
    /// at distances `k * speed * period` (the last within one step of the
    /// end): a subscan, whose camera takes a frame at each point.
    Constant,
    /// From rest to rest with ramps of this acceleration, m/s^2.
    Ramped(f64),
}

/// The tool along the straight line from `start` to `end` (same
/// orientation) at `speed` m/s, a point every `period` s: the first at time
/// 0 on `start`, with the joints tracked from `seed` by the inverse
/// kinematics (limits, |q5| >= `wrist_margin`) and the joint velocities
/// `J(q)^-1` times the tool's. Fails with the reason when a pose is out of
/// reach.
#[allow(clippy::too_many_arguments)]
pub fn line(
    arm: &Puma560,
    seed: &Joints,
    start: &Iso3,
    end: &Iso3,
    speed: f64,
    timing: LineTiming,
    period: f64,
    wrist_margin: f64,
) -> Result<Vec<Point>, String> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(format!("speed {speed} m/s must be > 0"));
    }
    if !(period.is_finite() && period > 0.0) {
        return Err(format!("period {period} s must be > 0"));
    }
    if start.rotation.angle_to(&end.rotation) > 1e-3 {
        return Err("start and end orientations differ: a line keeps the tool orientation".into());
    }
    let delta = end.translation.vector - start.translation.vector;
    let length = delta.norm();
    let dir = if length > 0.0 {
        delta / length
    } else {
        Vec3::zeros()
    };
    let samples: Vec<(f64, f64, f64)> = match timing {
        LineTiming::Constant => {
            let n = crate::scanner_head::frames_for_line(length, speed, 1.0 / period);
            if n > 100_000 {
                return Err(format!("{n} points is too long a line"));
            }
            (0..n)
                .map(|k| {
                    let t = f64::from(k) * period;
                    (t, speed * t, speed)
                })
                .collect()
        }
        LineTiming::Ramped(acceleration) => {
            if acceleration.is_nan() || acceleration <= 0.0 {
                return Err(format!("acceleration {acceleration} m/s^2 must be > 0"));
            }
            let profile = Trapezoid::new(length, speed, acceleration);
            if profile.duration() / period > 100_000.0 {
                return Err("too long a line".into());
            }
            std::iter::once(0.0)
                .chain(times(profile.duration(), period))
                .map(|t| {
                    let (s, ds) = profile.at(t);
                    (t, s, ds)
                })
                .collect()
        }
    };
    let n = samples.len();
    let mut q = arm
        .inverse(start, seed, wrist_margin)
        .map_err(|e| format!("the start of the line is {e}"))?;
    let mut out = Vec::with_capacity(n);
    for (k, (t, s, ds)) in samples.into_iter().enumerate() {
        let pose = Iso3::from_parts(
            Translation3::from(start.translation.vector + dir * s),
            start.rotation,
        );
        q = arm
            .track(&pose, &q, wrist_margin)
            .map_err(|e| format!("pose {k} of {n} on the line is {e}"))?;
        let twist = Vector6::new(dir.x * ds, dir.y * ds, dir.z * ds, 0.0, 0.0, 0.0);
        let v = jacobian(arm, &q)
            .try_inverse()
            .map(|inv| inv * twist)
            .ok_or_else(|| format!("pose {k} of {n} on the line is singular"))?;
        out.push(Point {
            t,
            q,
            v: Some(std::array::from_fn(|j| v[j])),
            a: None,
        });
    }
    Ok(out)
}

/// The tool's Jacobian at `q`: the world linear velocity and angular
/// velocity (rows) per joint rate (columns), by central differences of the
/// forward kinematics.
pub fn jacobian(arm: &Puma560, q: &Joints) -> Matrix6<f64> {
    let h = 1e-6;
    let mut j = Matrix6::zeros();
    for k in 0..6 {
        let (mut qp, mut qm) = (*q, *q);
        qp[k] += h;
        qm[k] -= h;
        let (tp, tm) = (arm.forward(&qp), arm.forward(&qm));
        let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let dr = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        j.set_column(k, &Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z));
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::puma560::tool_down;
    use nalgebra::UnitQuaternion;

    fn arm() -> Puma560 {
        // The scanner arm of the shipped configuration.
        Puma560::new(
            Iso3::from_parts(
                Translation3::new(0.0, 0.55, 0.35),
                UnitQuaternion::identity(),
            ),
            0.10,
        )
    }

    #[test]
    fn a_trapezoid_reaches_its_length_at_rest_and_keeps_its_limits() {
        for (length, speed, acc) in [
            (1.0, 0.5, 2.0),
            (0.01, 0.5, 2.0),
            (0.3, 0.05, f64::INFINITY),
        ] {
            let p = Trapezoid::new(length, speed, acc);
            let (s, _) = p.at(p.duration());
            assert!((s - length).abs() < 1e-12, "{length}: {s}");
            let mut prev = (0.0, 0.0);
            for k in 1..=1000 {
                let t = p.duration() * f64::from(k) / 1000.0;
                let (s, v) = p.at(t);
                assert!(v <= speed + 1e-12 && s + 1e-12 >= prev.0);
                if acc.is_finite() {
                    let dt = p.duration() / 1000.0;
                    assert!((v - prev.1).abs() <= acc * dt + 1e-9, "acceleration at {t}");
                }
                prev = (s, v);
            }
        }
    }

    #[test]
    fn a_joint_move_ends_on_its_target_and_every_joint_moves_in_step() {
        let from = [0.0, 0.8, -0.8, 0.0, 0.8, 0.0];
        let to = [0.5, 0.6, -1.2, 0.3, 1.0, -0.4];
        let points = joint_move(&from, &to, 1.0, 2.0, 0.02);
        let last = points.last().expect("points");
        assert_eq!(last.q, to);
        assert_eq!(last.v, Some([0.0; 6]));
        for p in &points {
            let s = (p.q[0] - from[0]) / (to[0] - from[0]);
            for j in 1..6 {
                let sj = (p.q[j] - from[j]) / (to[j] - from[j]);
                assert!((s - sj).abs() < 1e-9, "joint {j} at {}", p.t);
            }
            let v = p.v.expect("velocities");
            assert!(v.iter().all(|x| x.abs() <= 1.0 + 1e-9));
        }
        // Followed by the controller: no joint faster than the limit between points.
        for k in 0..200 {
            let t = last.t * f64::from(k) / 200.0;
            let (_, v, _) = sample(&points, &from, t);
            assert!(v.iter().all(|x| x.abs() <= 1.0 + 1e-3), "{t}: {v:?}");
        }
        assert_eq!(joint_move(&to, &to, 1.0, 2.0, 0.02).len(), 1);
    }

    /// Samples the controller's spline through `points` finely and returns the
    /// tool's speeds and its largest distance from the line.
    fn followed(arm: &Puma560, points: &[Point], start: &Iso3, end: &Iso3) -> (Vec<f64>, f64) {
        let from = points[0].q;
        let dir = (end.translation.vector - start.translation.vector).normalize();
        let last = points.last().expect("points").t;
        let dt = 1e-3;
        let mut speeds = Vec::new();
        let mut off: f64 = 0.0;
        let mut t = 0.0;
        let mut prev = arm.forward(&from).translation.vector;
        while t + dt <= last {
            t += dt;
            let (q, _, _) = sample(points, &from, t);
            let p = arm.forward(&q).translation.vector;
            speeds.push((p - prev).norm() / dt);
            let rel = p - start.translation.vector;
            off = off.max((rel - dir * rel.dot(&dir)).norm());
            prev = p;
        }
        (speeds, off)
    }

    #[test]
    fn a_constant_speed_line_holds_its_speed_between_the_points() {
        let arm = arm();
        let seed = [0.0, 0.8, -0.8, 0.0, 0.8, 0.0];
        let start = tool_down(Vec3::new(-0.1, -0.08, 0.4), 0.0);
        let end = tool_down(Vec3::new(-0.1, 0.08, 0.4), 0.0);
        let points = line(
            &arm,
            &seed,
            &start,
            &end,
            0.04,
            LineTiming::Constant,
            1.0 / 60.0,
            0.05,
        )
        .expect("reachable");
        // The camera's frames: one per point, as frames_for_line counts them.
        assert_eq!(points.len(), 241);
        assert_eq!(points[0].t, 0.0);
        // The controller reaches the first point at once (time 0) and moves on at speed.
        let (speeds, off) = followed(&arm, &points, &start, &end);
        let worst = speeds
            .iter()
            .map(|v| (v - 0.04).abs() / 0.04)
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "speed off by {:.2} %", worst * 100.0);
        assert!(off < 1e-4, "{off} m off the line");
    }

    #[test]
    fn a_ramped_line_starts_and_ends_at_rest_on_its_ends() {
        let arm = Puma560::new(
            Iso3::from_parts(
                Translation3::new(0.0, -0.65, 0.35),
                UnitQuaternion::identity(),
            ),
            0.0,
        );
        let seed = [0.0, 0.8, -0.8, 0.0, 0.8, 0.0];
        let start = tool_down(Vec3::new(0.05, -0.05, 0.35), 0.3);
        let end = tool_down(Vec3::new(0.05, -0.05, 0.15), 0.3);
        let points = line(
            &arm,
            &seed,
            &start,
            &end,
            0.05,
            LineTiming::Ramped(0.5),
            0.02,
            0.05,
        )
        .expect("reachable");
        let last = points.last().expect("points");
        let at_end = arm.forward(&last.q);
        assert!((at_end.translation.vector - end.translation.vector).norm() < 2e-4);
        assert!(last.v.expect("v").iter().all(|v| v.abs() < 1e-9));
        let (speeds, off) = followed(&arm, &points, &start, &end);
        assert!(
            speeds.iter().all(|v| *v <= 0.05 * 1.01),
            "never faster than asked"
        );
        assert!(off < 1e-4, "{off} m off the line");
        // A line of no length is its start, at rest.
        let here = line(
            &arm,
            &seed,
            &start,
            &start,
            0.05,
            LineTiming::Ramped(0.5),
            0.02,
            0.05,
        )
        .expect("reachable");
        assert_eq!(here.len(), 1);
        assert_eq!(here[0].t, 0.0);
        let err = line(
            &arm,
            &seed,
            &start,
            &tool_down(Vec3::new(1.5, 0.0, 0.2), 0.3),
            0.05,
            LineTiming::Ramped(0.5),
            0.02,
            0.05,
        );
        assert!(err.is_err());
    }
}
