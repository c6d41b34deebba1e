//! Following a `control_msgs/action/FollowJointTrajectory` goal, as a
//! position-controlled arm's driver does (ros2_control's
//! `joint_trajectory_controller` interpolates the same way): the goal is
//! checked, then sampled in time from the arm's current state through every
//! point with the controller's splines
//! ([`retrieval_geometry::joint_trajectory::sample`]).

use retrieval_geometry::joint_trajectory::{self, Point};
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_msgs::control_msgs::{FollowJointTrajectoryGoal, FollowJointTrajectoryResult};

/// A checked trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The points, times strictly increasing.
    pub points: Vec<Point>,
}

/// Why a goal cannot be followed: the result's error code and text.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// `FollowJointTrajectory_Result.error_code`.
    pub code: i32,
    /// What is wrong, for `error_string`.
    pub reason: String,
}

fn refuse(code: i32, reason: String) -> Refusal {
    Refusal { code, reason }
}

/// Checks `goal` against the arm's joint names `names` and limits, and puts
/// its points in the arm's joint order. `elapsed` is how long ago the
/// trajectory started (its header stamp against the clock; 0 for a zero
/// stamp or one still to come): points already past are dropped, and a
/// trajectory entirely past is refused as an old header timestamp. A point
/// at time 0 of a trajectory that starts now is reached at once.
pub fn check(
    goal: &FollowJointTrajectoryGoal,
    names: &[String; 6],
    elapsed: f64,
) -> Result<Plan, Refusal> {
    const BAD_GOAL: i32 = FollowJointTrajectoryResult::INVALID_GOAL;
    let tr = &goal.trajectory;
    if !goal.multi_dof_trajectory.points.is_empty()
        || !goal.multi_dof_trajectory.joint_names.is_empty()
    {
        return Err(refuse(
            BAD_GOAL,
            "multi-DOF trajectories are not supported: the arm has six revolute joints".into(),
        ));
    }
    // Where each of the arm's joints is in the goal.
    let mut order = [0usize; 6];
    for (k, name) in names.iter().enumerate() {
        let found: Vec<usize> = tr
            .joint_names
            .iter()
            .enumerate()
            .filter(|(_, n)| *n == name)
            .map(|(i, _)| i)
            .collect();
        match found.as_slice() {
            [i] => order[k] = *i,
            [] => {
                return Err(refuse(
                    FollowJointTrajectoryResult::INVALID_JOINTS,
                    format!(
                        "joint {name} missing from joint_names {:?} (the arm's joints: {names:?})",
                        tr.joint_names
                    ),
                ));
            }
            _ => {
                return Err(refuse(
                    FollowJointTrajectoryResult::INVALID_JOINTS,
                    format!("joint {name} named twice in joint_names"),
                ));
            }
        }
    }
    if let Some(other) = tr.joint_names.iter().find(|n| !names.contains(n)) {
        return Err(refuse(
            FollowJointTrajectoryResult::INVALID_JOINTS,
            format!("joint {other} is not one of the arm's joints {names:?}"),
        ));
    }
    if tr.points.is_empty() {
        return Err(refuse(BAD_GOAL, "the trajectory has no points".into()));
    }
    for tol in goal.path_tolerance.iter().chain(&goal.goal_tolerance) {
        if !names.contains(&tol.name) {
            return Err(refuse(
                FollowJointTrajectoryResult::INVALID_JOINTS,
                format!("a tolerance names joint {}, not one of the arm's", tol.name),
            ));
        }
    }
    let limits = Puma560::limits();
    let per_joint = |values: &[f64], what: &str, k: usize| -> Result<Option<Joints>, Refusal> {
        match values.len() {
            0 => Ok(None),
            6 => {
                let v: Joints = std::array::from_fn(|j| values[order[j]]);
                if v.iter().all(|x| x.is_finite()) {
                    Ok(Some(v))
                } else {
                    Err(refuse(
                        BAD_GOAL,
                        format!("point {k}: one of its {what} is not finite"),
                    ))
                }
            }
            n => Err(refuse(
                BAD_GOAL,
                format!("point {k}: {n} {what} for 6 joints"),
            )),
        }
    };
    let mut points = Vec::with_capacity(tr.points.len());
    let mut last_t = -1.0;
    for (k, p) in tr.points.iter().enumerate() {
        let d = &p.time_from_start;
        let t = f64::from(d.sec) + f64::from(d.nanosec) * 1e-9;
        if t <= last_t || t < 0.0 {
            return Err(refuse(
                BAD_GOAL,
                format!("point {k}: time_from_start {t:.3} s does not follow the point before"),
            ));
        }
        last_t = t;
        let Some(q) = per_joint(&p.positions, "positions", k)? else {
            return Err(refuse(BAD_GOAL, format!("point {k} has no positions")));
        };
        for (j, (lo, hi)) in limits.iter().enumerate() {
            if q[j] < *lo - 1e-9 || q[j] > *hi + 1e-9 {
                return Err(refuse(
                    BAD_GOAL,
                    format!(
                        "point {k}: {} = {:.4} rad is outside its limits [{lo:.4}, {hi:.4}]",
                        names[j], q[j]
                    ),
                ));
            }
        }
        let v = per_joint(&p.velocities, "velocities", k)?;
        let a = per_joint(&p.accelerations, "accelerations", k)?;
        if a.is_some() && v.is_none() {
            return Err(refuse(
                BAD_GOAL,
                format!("point {k}: accelerations without velocities"),
            ));
        }
        points.push(Point {
            t: t - elapsed,
            q,
            v,
            a,
        });
    }
    if elapsed > 0.0 {
        points.retain(|p| p.t > 0.0);
    }
    if points.is_empty() {
        return Err(refuse(
            FollowJointTrajectoryResult::OLD_HEADER_TIMESTAMP,
            format!(
                "the trajectory ended {:.3} s before it was received (header stamp in the past)",
                -last_t + elapsed
            ),
        ));
    }
    Ok(Plan { points })
}

/// The state (positions, velocities, accelerations) at `t` seconds after
/// the start, the arm having been at rest at `start` then; after the last
/// point, its position at rest.
pub fn sample(plan: &Plan, start: &Joints, t: f64) -> (Joints, Joints, Joints) {
    joint_trajectory::sample(&plan.points, start, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_msgs::builtin_interfaces::Duration;
    use retrieval_msgs::trajectory_msgs::JointTrajectoryPoint;

    fn names() -> [String; 6] {
        crate::robot_description::joint_names("hand")
    }

    /// Time, positions and velocities of a point, in the arm's joint order.
    type TestPoint = (f64, [f64; 6], Option<[f64; 6]>);

    fn goal(points: &[TestPoint]) -> FollowJointTrajectoryGoal {
        let mut g = FollowJointTrajectoryGoal::default();
        // The goal names the joints in reverse order.
        g.trajectory.joint_names = names().iter().rev().cloned().collect();
        for (t, q, v) in points {
            g.trajectory.points.push(JointTrajectoryPoint {
                positions: q.iter().rev().copied().collect(),
                velocities: v
                    .map(|v| v.iter().rev().copied().collect())
                    .unwrap_or_default(),
                time_from_start: Duration::from_secs_f64(*t),
                ..Default::default()
            });
        }
        g
    }

    #[test]
    fn a_goal_is_put_in_the_arms_joint_order_and_followed_through_its_points() {
        let q1 = [0.1, 0.2, -0.3, 0.4, 0.5, -0.6];
        let q2 = [0.2, 0.1, -0.2, 0.3, 0.6, -0.4];
        let plan = check(&goal(&[(1.0, q1, None), (2.0, q2, None)]), &names(), 0.0).expect("valid");
        assert_eq!(plan.points[0].q, q1);
        let start = [0.0; 6];
        let (q, _, _) = sample(&plan, &start, 0.5);
        for j in 0..6 {
            assert!((q[j] - 0.5 * q1[j]).abs() < 1e-12);
        }
        assert_eq!(sample(&plan, &start, 1.0).0, q1);
        let (q, v, _) = sample(&plan, &start, 1.5);
        for j in 0..6 {
            assert!((q[j] - 0.5 * (q1[j] + q2[j])).abs() < 1e-12);
            assert!((v[j] - (q2[j] - q1[j])).abs() < 1e-12);
        }
        assert_eq!(sample(&plan, &start, 9.0), (q2, [0.0; 6], [0.0; 6]));
    }

    #[test]
    fn with_velocities_the_spline_meets_them_at_the_points() {
        let q1 = [0.3; 6];
        let v1 = [0.2; 6];
        let q2 = [0.5; 6];
        let plan = check(
            &goal(&[(1.0, q1, Some(v1)), (3.0, q2, Some([0.0; 6]))]),
            &names(),
            0.0,
        )
        .expect("valid");
        let start = [0.0; 6];
        let (q, v, _) = sample(&plan, &start, 1.0 - 1e-9);
        assert!(
            (q[0] - 0.3).abs() < 1e-6 && (v[0] - 0.2).abs() < 1e-6,
            "{q:?} {v:?}"
        );
        let (_, v, _) = sample(&plan, &start, 1e-9);
        assert!(v[0].abs() < 1e-6, "starts at rest: {v:?}");
        let (q, v, _) = sample(&plan, &start, 3.0 - 1e-9);
        assert!((q[0] - 0.5).abs() < 1e-6 && v[0].abs() < 1e-6);
    }

    #[test]
    fn bad_goals_are_refused_with_the_controllers_error_codes() {
        let q = [0.1; 6];
        let mut wrong = goal(&[(1.0, q, None)]);
        wrong.trajectory.joint_names[0] = "elbow".into();
        let e = check(&wrong, &names(), 0.0).expect_err("wrong joint");
        assert_eq!(e.code, FollowJointTrajectoryResult::INVALID_JOINTS);
        assert!(e.reason.contains("hand_joint6"), "{}", e.reason);
        let e = check(&goal(&[(1.0, q, None), (1.0, q, None)]), &names(), 0.0).expect_err("times");
        assert_eq!(e.code, FollowJointTrajectoryResult::INVALID_GOAL);
        let far = [0.1, 0.1, 0.1, 0.1, 3.0, 0.1];
        let e = check(&goal(&[(1.0, far, None)]), &names(), 0.0).expect_err("limits");
        assert!(e.reason.contains("hand_joint5"), "{}", e.reason);
        let mut short = goal(&[(1.0, q, None)]);
        short.trajectory.points[0].positions.pop();
        assert_eq!(
            check(&short, &names(), 0.0).expect_err("5 positions").code,
            FollowJointTrajectoryResult::INVALID_GOAL
        );
        let mut nan = goal(&[(1.0, q, None)]);
        nan.trajectory.points[0].positions[2] = f64::NAN;
        assert_eq!(
            check(&nan, &names(), 0.0).expect_err("NaN").code,
            FollowJointTrajectoryResult::INVALID_GOAL
        );
        assert_eq!(
            check(&goal(&[]), &names(), 0.0).expect_err("empty").code,
            FollowJointTrajectoryResult::INVALID_GOAL
        );
        let e = check(&goal(&[(1.0, q, None)]), &names(), 5.0).expect_err("old");
        assert_eq!(e.code, FollowJointTrajectoryResult::OLD_HEADER_TIMESTAMP);
        // A trajectory half past keeps its points to come.
        let plan =
            check(&goal(&[(1.0, q, None), (4.0, q, None)]), &names(), 2.0).expect("half past");
        assert_eq!(plan.points.len(), 1);
        assert!((plan.points[0].t - 2.0).abs() < 1e-12);
    }
}
