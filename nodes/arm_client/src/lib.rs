//! The coordinators' side of an arm driver, as ros2_control's
//! `joint_trajectory_controller` and `joint_state_broadcaster` (or a
//! vendor's driver) present an arm: joint trajectories go to
//! `<arm>/follow_joint_trajectory` (`control_msgs/action/FollowJointTrajectory`),
//! the arm's state comes from `<arm>/joint_states` (`sensor_msgs/JointState`).
//! Both names are remappable (`-r hand_arm/follow_joint_trajectory:=...`),
//! and the joint names are the caller's (a parameter of each coordinator).
//!
//! A guarded trajectory is the caller's: [`Arm::follow`] runs it until the
//! `stop` future resolves (a tactile reading), then cancels the goal, as a
//! controller offers no tactile guard of its own.
#![warn(missing_docs)]

use std::future::Future;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use retrieval_geometry::joint_trajectory::{self, Point};
use retrieval_geometry::puma560::Joints;
use retrieval_kit::clock::Clock;
use retrieval_kit::diagnostics::Health;
use retrieval_kit::node::ActionClientOf;
use retrieval_kit::{NodeError, RosNode, qos};
use retrieval_msgs::builtin_interfaces;
use retrieval_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
};
use retrieval_msgs::sensor_msgs::JointState;
use retrieval_msgs::std_msgs::Header;
use retrieval_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use ros2_client::action::GoalStatusEnum;

/// The newest joint state, in the caller's joint order, and how many have come.
#[derive(Default)]
struct State {
    joints: Mutex<Option<Joints>>,
    /// When the newest good joint state came (real time).
    at: Mutex<Option<Instant>>,
    count: AtomicU64,
    changed: tokio::sync::Notify,
}

/// How a trajectory ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Followed {
    /// `Some(reason)` when the caller's `stop` ended it (the goal was cancelled).
    pub stopped: Option<String>,
    /// The joints where the arm came to rest (its joint states after the result).
    pub joints: Joints,
}

/// The profile of a free move ([`joint_trajectory::joint_move`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeMove {
    /// Fastest joint, rad/s.
    pub velocity: f64,
    /// Joint acceleration, rad/s^2.
    pub acceleration: f64,
    /// Time between the trajectory's points, seconds.
    pub period: f64,
    /// Silence of the joint states after which the move is cancelled (the
    /// link to the driver lost: nobody watches the arm), seconds; 0 = never.
    pub link_timeout: f64,
}

/// One arm behind its driver's standard interfaces.
pub struct Arm {
    what: String,
    action: ActionClientOf<FollowJointTrajectory>,
    joint_names: [String; 6],
    state: Arc<State>,
}

impl Arm {
    /// The client of the arm `prefix` (`hand_arm`: `hand_arm/follow_joint_trajectory`,
    /// `hand_arm/joint_states`) with its six `joint_names` in kinematic
    /// order; `what` names it in errors ("the hand arm").
    /// Each joint state is counted on `health` (input `<prefix>/joint_states`):
    /// one without finite positions of the six joints is dropped with the reason.
    pub fn new<P: retrieval_kit::NodeParams>(
        node: &mut RosNode<P>,
        prefix: &str,
        joint_names: [String; 6],
        what: &str,
        health: Arc<Health>,
    ) -> Result<Self, NodeError> {
        let action = node
            .action_client::<FollowJointTrajectory>(&format!("{prefix}/follow_joint_trajectory"))?;
        let sub =
            node.subscription::<JointState>(&format!("{prefix}/joint_states"), qos::commands())?;
        let state = Arc::new(State::default());
        spawn_state_reader(
            sub,
            Arc::clone(&state),
            joint_names.clone(),
            health,
            format!("{prefix}/joint_states"),
        );
        Ok(Self {
            what: what.to_string(),
            action,
            joint_names,
            state,
        })
    }

    /// The newest joint state, waiting up to `wait` seconds (real time)
    /// for the first one.
    pub async fn joints(&self, wait: f64) -> Result<Joints, String> {
        let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(wait);
        loop {
            let notified = self.state.changed.notified();
            if let Some(q) = self.latest() {
                return Ok(q);
            }
            if tokio::time::timeout_at(deadline, notified).await.is_err() {
                return Err(format!(
                    "no joint state from {} within {wait:.0} s (joints {:?})",
                    self.what, self.joint_names
                ));
            }
        }
    }

    /// How long the driver's joint states have been silent (real time),
    /// `None` before the first one.
    pub fn silent_for(&self) -> Option<Duration> {
        self.state
            .at
            .lock()
            .ok()
            .and_then(|at| at.map(|t| t.elapsed()))
    }

    /// Resolves once the joint states have been silent for `limit` (the
    /// link to the driver lost: a partition, or a driver that stopped),
    /// with the silence; never when `limit` is zero.
    pub async fn link_lost(&self, limit: Duration) -> Duration {
        if limit.is_zero() {
            return std::future::pending().await;
        }
        loop {
            if let Some(s) = self.silent_for()
                && s >= limit
            {
                return s;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Whether the joint states have been silent for `limit` seconds now
    /// (as [`Self::link_lost`] resolves); never when `limit` is zero.
    pub fn link_is_lost(&self, limit: f64) -> bool {
        limit > 0.0 && self.silent_for().is_some_and(|s| s.as_secs_f64() >= limit)
    }

    /// Waits up to `wait` (real time) for a joint state newer than now;
    /// whether one came.
    pub async fn link_back(&self, wait: Duration) -> bool {
        let before = self.state.count.load(Ordering::SeqCst);
        tokio::time::timeout(wait, async {
            loop {
                let notified = self.state.changed.notified();
                if self.state.count.load(Ordering::SeqCst) > before {
                    return;
                }
                notified.await;
            }
        })
        .await
        .is_ok()
    }

    fn latest(&self) -> Option<Joints> {
        self.state.joints.lock().ok().and_then(|q| *q)
    }

    /// The arm's joints once the driver's joint states have caught up
    /// with its result (they travel apart): a state within 1 mrad of `end`
    /// when the trajectory ran to its end, else the first state after the
    /// `count`-th; waiting up to 2 s (real time), then the newest one.
    async fn state_after(&self, count: u64, end: Option<&Joints>) -> Option<Joints> {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
        loop {
            let notified = self.state.changed.notified();
            let latest = self.latest();
            let caught_up = match (end, latest) {
                (Some(end), Some(q)) => q.iter().zip(end).all(|(a, b)| (a - b).abs() < 1e-3),
                _ => self.state.count.load(Ordering::SeqCst) > count,
            };
            if caught_up {
                return latest;
            }
            if tokio::time::timeout_at(deadline, notified).await.is_err() {
                return self.latest();
            }
        }
    }

    /// A free move from where the arm is to `target`, waiting three times
    /// its duration (at `time_scale`, [`Clock::scaled`]) plus `slack`
    /// seconds for the result.
    pub async fn free_move(
        &self,
        target: &Joints,
        profile: &FreeMove,
        clock: &Clock,
        time_scale: f64,
        slack: f64,
    ) -> Result<(), String> {
        let current = self.joints(10.0).await?;
        let points = joint_trajectory::joint_move(
            &current,
            target,
            profile.velocity,
            profile.acceleration,
            profile.period,
        );
        let duration = points.last().map_or(0.0, |pt| pt.t);
        let timeout = clock.scaled(duration, time_scale) * 3.0 + slack;
        let link = async {
            let silent = self
                .link_lost(Duration::from_secs_f64(profile.link_timeout))
                .await;
            format!(
                "no joint state from {} for {:.1} s",
                self.what,
                silent.as_secs_f64()
            )
        };
        match self.follow(&points, clock, timeout, link).await?.stopped {
            None => Ok(()),
            Some(why) => Err(format!(
                "{why}: the link to its driver is lost, the move was cancelled"
            )),
        }
    }

    /// Sends `points` as one trajectory (starting on receipt) and waits up
    /// to `timeout` seconds of node time for its result. When `stop`
    /// resolves first, the goal is cancelled and the result is waited for.
    /// A refused or failed trajectory is an error with the controller's code
    /// and text.
    pub async fn follow(
        &self,
        points: &[Point],
        clock: &Clock,
        timeout: f64,
        stop: impl Future<Output = String>,
    ) -> Result<Followed, String> {
        let goal = FollowJointTrajectoryGoal {
            trajectory: JointTrajectory {
                header: Header {
                    stamp: builtin_interfaces::Time::default(),
                    frame_id: String::new(),
                },
                joint_names: self.joint_names.to_vec(),
                points: points.iter().map(message_point).collect(),
            },
            ..Default::default()
        };
        let id = retrieval_kit::calls::send_goal::<FollowJointTrajectory>(
            &self.action,
            goal,
            &self.what,
        )
        .await?;
        let result = self.action.async_request_result(id);
        tokio::pin!(result);
        let stopped = tokio::select! {
            r = clock.timeout(timeout, &mut result) => {
                let r = match r {
                    Ok(Ok(r)) => r,
                    Ok(Err(e)) => return Err(format!("no result from {}: {e:?}", self.what)),
                    Err(_) => {
                        let _ = self.action.cancel_goal(id);
                        return Err(format!("{} did not finish within {timeout:.0} s", self.what));
                    }
                };
                check_result(&self.what, &r)?;
                None
            }
            reason = stop => {
                self.action
                    .cancel_goal(id)
                    .map_err(|e| format!("cannot cancel the trajectory of {}: {e:?}", self.what))?;
                match clock.timeout(10.0, &mut result).await {
                    Ok(Ok((GoalStatusEnum::Canceled | GoalStatusEnum::Succeeded, _))) => {}
                    Ok(Ok((status, r))) => {
                        return Err(format!(
                            "{} ended a cancelled trajectory {status:?}: {}",
                            self.what, r.error_string
                        ));
                    }
                    Ok(Err(e)) => return Err(format!("no result from {}: {e:?}", self.what)),
                    Err(_) => {
                        // A driver started again since knows nothing of
                        // the trajectory; where the arm is, its joint
                        // states tell.
                        return Err(format!(
                            "{} did not answer the cancel within 10 s (the trajectory's end is unknown)",
                            self.what
                        ));
                    }
                }
                // The states from here on are the stopped arm's.
                Some((reason, self.state.count.load(Ordering::SeqCst)))
            }
        };
        let joints = match &stopped {
            Some((_, before)) => self.state_after(*before, None).await,
            None => self.state_after(0, points.last().map(|pt| &pt.q)).await,
        }
        .ok_or_else(|| format!("no joint state from {}", self.what))?;
        Ok(Followed {
            stopped: stopped.map(|(reason, _)| reason),
            joints,
        })
    }
}

/// An error for a result that is not a success.
fn check_result(
    what: &str,
    (status, r): &(GoalStatusEnum, FollowJointTrajectoryResult),
) -> Result<(), String> {
    if *status == GoalStatusEnum::Succeeded
        && r.error_code == FollowJointTrajectoryResult::SUCCESSFUL
    {
        return Ok(());
    }
    let code = match r.error_code {
        FollowJointTrajectoryResult::SUCCESSFUL => "SUCCESSFUL",
        FollowJointTrajectoryResult::INVALID_GOAL => "INVALID_GOAL",
        FollowJointTrajectoryResult::INVALID_JOINTS => "INVALID_JOINTS",
        FollowJointTrajectoryResult::OLD_HEADER_TIMESTAMP => "OLD_HEADER_TIMESTAMP",
        FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED => "PATH_TOLERANCE_VIOLATED",
        FollowJointTrajectoryResult::GOAL_TOLERANCE_VIOLATED => "GOAL_TOLERANCE_VIOLATED",
        _ => "unknown error code",
    };
    Err(format!(
        "{what} refused or failed the trajectory ({status:?}, {code}): {}",
        r.error_string
    ))
}

fn message_point(p: &Point) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: p.q.to_vec(),
        velocities: p.v.map(|v| v.to_vec()).unwrap_or_default(),
        accelerations: p.a.map(|a| a.to_vec()).unwrap_or_default(),
        effort: Vec::new(),
        time_from_start: builtin_interfaces::Duration::from_secs_f64(p.t),
    }
}

/// The positions of `names` in a joint state, `None` when one is missing
/// (a driver may publish other joints too, in any order).
pub fn positions_of(msg: &JointState, names: &[String; 6]) -> Option<Joints> {
    let mut q = [0.0; 6];
    for (k, name) in names.iter().enumerate() {
        let i = msg.name.iter().position(|n| n == name)?;
        q[k] = *msg.position.get(i)?;
        if !q[k].is_finite() {
            return None;
        }
    }
    Some(q)
}

fn spawn_state_reader(
    sub: ros2_client::Subscription<JointState>,
    state: Arc<State>,
    names: [String; 6],
    health: Arc<Health>,
    input: String,
) {
    tokio::spawn(async move {
        let mut s = Box::pin(sub.async_stream());
        while let Some(item) = s.next().await {
            let mut q = None;
            let accepted = health.checked(&input, "joint state", item, |msg| {
                q = positions_of(msg, &names);
                q.is_none().then(|| {
                    format!(
                        "a joint state without finite positions of {names:?} (it names {:?}, {} positions)",
                        msg.name,
                        msg.position.len()
                    )
                })
            });
            if let (Some(_), Some(q)) = (accepted, q) {
                if let Ok(mut j) = state.joints.lock() {
                    *j = Some(q);
                }
                if let Ok(mut at) = state.at.lock() {
                    *at = Some(Instant::now());
                }
                state.count.fetch_add(1, Ordering::SeqCst);
                state.changed.notify_waiters();
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> [String; 6] {
        std::array::from_fn(|k| format!("j{}", k + 1))
    }

    #[test]
    fn a_joint_state_is_read_by_name_in_any_order_with_other_joints() {
        let msg = JointState {
            name: vec![
                "gripper".into(),
                "j6".into(),
                "j5".into(),
                "j4".into(),
                "j3".into(),
                "j2".into(),
                "j1".into(),
            ],
            position: vec![9.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0],
            ..Default::default()
        };
        assert_eq!(
            positions_of(&msg, &names()),
            Some([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
        );
        let short = JointState {
            name: vec!["j1".into()],
            position: vec![1.0],
            ..Default::default()
        };
        assert_eq!(positions_of(&short, &names()), None);
        let mut nan = msg.clone();
        nan.position[1] = f64::NAN;
        assert_eq!(positions_of(&nan, &names()), None);
        let mut missing_value = msg;
        missing_value.position.truncate(3);
        assert_eq!(positions_of(&missing_value, &names()), None);
    }

    #[test]
    fn a_point_goes_out_with_what_it_gives() {
        let p = Point {
            t: 1.25,
            q: [0.1; 6],
            v: Some([0.2; 6]),
            a: None,
        };
        let m = message_point(&p);
        assert_eq!(m.positions, vec![0.1; 6]);
        assert_eq!(m.velocities, vec![0.2; 6]);
        assert!(m.accelerations.is_empty());
        assert_eq!(
            (m.time_from_start.sec, m.time_from_start.nanosec),
            (1, 250_000_000)
        );
    }
}
