//! The `motion_coordinator` node.
//!
//! - action `execute_grasp` (`ExecuteGrasp`): one grasp plan through the
//!   motion queue on the hand arm (joint trajectories on the arm driver's
//!   `hand_arm/follow_joint_trajectory`, from its `hand_arm/joint_states`;
//!   `hand/command`), watching the tactile sensors (`tactile`): a guarded
//!   line's trajectory is cancelled at the first outer contact; on an
//!   unexpected contact or a lost target it backs off up and to the safe
//!   position and reports it;
//! - before either goal moves anything, a hand arm found away from its safe
//!   position (a coordinator started again after dying mid-motion) is
//!   brought back: at rest, up, to the drop-off, released, home;
//! - the link to the hand arm's driver is watched: joint states silent for
//!   `link_timeout` are logged, the motion in flight is cancelled, and the
//!   hand backs off once they are back (the attempt ends, the loop scans
//!   again);
//! - action `retrieve_objects` (`RetrieveObjects`): the loop: scan
//!   (`scan_region`), wait for the scene (`scene_objects`), plan the next
//!   action (`retrieval_planner/plan`), execute; after a success the scene
//!   carries over less the object taken, after an anomaly or a failure a
//!   fresh scan, so an anomaly costs one rescan and one replan of the next
//!   action only; a carried-over scene with nothing graspable is scanned
//!   again; ends when nothing graspable is left or the attempts run out,
//!   with a run report.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use arm_client::{Arm, FreeMove};
use futures::StreamExt;
use motion_coordinator::queue::{QueueError, Step, hand_arm, motion_queue, recovery_queue};
use motion_coordinator::report::{
    Attempt, PushRow, RunReport, ScanRow, object_row, split_contacts,
};
use motion_coordinator::sweep::Screen;
use motion_coordinator::{Area, Params};
use retrieval_geometry::joint_trajectory::{self, LineTiming};
use retrieval_geometry::puma560::Joints;
use retrieval_geometry::{Iso3, Vec3, iso_from_pose, pose_from_iso};
use retrieval_kit::calls::{call_action, call_service};
use retrieval_kit::log::Logger;
use retrieval_kit::node::{ActionClientOf, ActionServerOf, shutdown_signal};
use retrieval_kit::{RosNode, error, info, qos, warn};
use retrieval_msgs::action::{
    ExecuteGrasp, ExecuteGraspFeedback, ExecuteGraspGoal, ExecuteGraspResult, RetrieveObjects,
    RetrieveObjectsFeedback, RetrieveObjectsGoal, RetrieveObjectsResult, ScanRegion,
    ScanRegionGoal,
};
use retrieval_msgs::msg::{GraspPlan, SceneObject, SceneObjects, TactileState};
use retrieval_msgs::srv::{
    HandCommand, HandCommandRequest, HandCommandResponse, PlanGrasp, PlanGraspRequest,
    PlanGraspResponse,
};
use retrieval_msgs::std_msgs::StringMsg;
use ros2_client::action::GoalEndStatus;
use ros2_client::dds::Client;
use tokio::sync::{Mutex, mpsc};

struct Shared {
    params: retrieval_kit::ParamStore<Params>,
    arm: Arm,
    hand: Client<HandCommandRequest, HandCommandResponse>,
    scan: ActionClientOf<ScanRegion>,
    planner: Client<PlanGraspRequest, PlanGraspResponse>,
    scenes: Mutex<mpsc::UnboundedReceiver<SceneObjects>>,
    /// The newest tactile reading (the guard of a guarded line waits on it).
    tactile: tokio::sync::watch::Sender<Option<TactileState>>,
    /// The simulator's newest ground truth and truth log, for the report.
    ground_truth: std::sync::Mutex<Option<SceneObjects>>,
    truth_log: std::sync::Mutex<Option<StringMsg>>,
    /// The goal being executed, answered with an abort if the node stops first.
    in_flight: std::sync::Mutex<Option<InFlight>>,
    /// The newest scene from segmentation (an `execute_grasp` goal's plan is
    /// screened against the scene of its set).
    latest_scene: std::sync::Mutex<Option<SceneObjects>>,
    /// The scene and the hand the free moves of the grasp in execution are
    /// screened against (`screen_motions`); none between grasps.
    screen: std::sync::Mutex<Option<Screen>>,
    busy: AtomicBool,
    logger: Logger,
    clock: retrieval_kit::clock::Clock,
}

/// A goal in execution (at most one: the node is busy while it runs).
enum InFlight {
    Execute(ros2_client::action::ExecutingGoalHandle<ExecuteGraspGoal>),
    Retrieve(ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>),
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("motion_coordinator") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [motion_coordinator]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let code = match run(&mut node).await {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            error!(node.logger, "{e}");
            ExitCode::FAILURE
        }
    };
    node.stop();
    code
}

async fn run(node: &mut RosNode<Params>) -> Result<(), retrieval_kit::NodeError> {
    let execute_server = Arc::new(node.action_server::<ExecuteGrasp>("execute_grasp")?);
    let retrieve_server = Arc::new(node.action_server::<RetrieveObjects>("retrieve_objects")?);
    let scenes_sub = node.subscription::<SceneObjects>("scene_objects", qos::inputs())?;
    let tactile_sub = node.subscription::<TactileState>("tactile", qos::sensor_stream())?;
    let (tx, rx) = mpsc::unbounded_channel();
    let joint_names = node.params.get().joint_names();
    let health = node.health()?;
    let shared = Arc::new(Shared {
        params: node.params.clone(),
        arm: Arm::new(
            node,
            "hand_arm",
            joint_names,
            "the hand arm",
            Arc::clone(&health),
        )?,
        hand: node.client::<HandCommand>("hand/command")?,
        scan: node.action_client::<ScanRegion>("scan_region")?,
        planner: node.client::<PlanGrasp>("retrieval_planner/plan")?,
        scenes: Mutex::new(rx),
        tactile: tokio::sync::watch::Sender::new(None),
        ground_truth: std::sync::Mutex::new(None),
        truth_log: std::sync::Mutex::new(None),
        in_flight: std::sync::Mutex::new(None),
        latest_scene: std::sync::Mutex::new(None),
        screen: std::sync::Mutex::new(None),
        busy: AtomicBool::new(false),
        logger: node.logger.clone(),
        clock: node.clock.clone(),
    });
    // Scenes from segmentation and the tactile readings: the well-formed
    // ones are used, the others dropped with the reason (on /diagnostics).
    {
        let (shared, health) = (Arc::clone(&shared), Arc::clone(&health));
        tokio::spawn(async move {
            let mut s = Box::pin(scenes_sub.async_stream());
            while let Some(item) = s.next().await {
                let scene = health.checked("scene_objects", "scene", item, |m| {
                    motion_coordinator::scene_problem(m)
                        .map(|why| format!("scene {}: {why}", m.set_id))
                });
                if let Some(m) = scene {
                    if let Ok(mut l) = shared.latest_scene.lock() {
                        *l = Some(m.clone());
                    }
                    let _ = tx.send(m);
                }
            }
        });
    }
    {
        let (shared, health) = (Arc::clone(&shared), Arc::clone(&health));
        tokio::spawn(async move {
            let mut s = Box::pin(tactile_sub.async_stream());
            while let Some(item) = s.next().await {
                let reading = health.checked(
                    "tactile",
                    "reading",
                    item,
                    motion_coordinator::tactile_problem,
                );
                if let Some(m) = reading {
                    shared.tactile.send_replace(Some(m));
                }
            }
        });
    }
    // The link to the hand arm's driver, watched whatever the node is doing
    // (a scan, a plan, a motion): its joint states going silent and coming
    // back are logged.
    {
        let shared = Arc::clone(&shared);
        tokio::spawn(async move {
            let mut lost: Option<Duration> = None;
            loop {
                tokio::time::sleep(Duration::from_millis(200)).await;
                let limit = shared.params.get().link_timeout;
                let silent = shared.arm.silent_for();
                match (lost, silent) {
                    (None, Some(s)) if limit > 0.0 && s.as_secs_f64() >= limit => {
                        warn!(
                            shared.logger,
                            "no joint state from the hand arm for {:.1} s: the link to its driver is lost (a network partition, or the driver stopped)",
                            s.as_secs_f64()
                        );
                        lost = Some(s);
                    }
                    (Some(_), Some(s)) if s.as_secs_f64() < limit.max(0.2) => {
                        info!(
                            shared.logger,
                            "the link to the hand arm's driver is back (joint states again)"
                        );
                        lost = None;
                    }
                    _ => {}
                }
            }
        });
    }
    // In simulation, the truth the report compares with (read once: the
    // topics are fixed at start).
    let p = node.params.get();
    if !p.ground_truth_topic.is_empty() {
        let sub = node.subscription::<SceneObjects>(&p.ground_truth_topic, qos::results())?;
        keep_newest(sub, Arc::clone(&shared), |s| &s.ground_truth);
    }
    if !p.truth_log_topic.is_empty() {
        let sub = node.subscription::<StringMsg>(&p.truth_log_topic, qos::results())?;
        keep_newest(sub, Arc::clone(&shared), |s| &s.truth_log);
    }
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => {
                abort_in_flight(&shared, &execute_server, &retrieve_server).await;
                break;
            }
            handle = execute_server.receive_new_goal() => {
                let Some(handle) = health.decoded("execute_grasp", "goal", handle) else { continue };
                let Some(goal) = execute_server.get_new_goal(handle.clone()) else { continue };
                if shared.busy.swap(true, Ordering::SeqCst) {
                    let _ = execute_server.reject_goal(handle).await;
                    continue;
                }
                let (server, shared) = (Arc::clone(&execute_server), Arc::clone(&shared));
                tokio::spawn(async move {
                    let Ok(accepted) = server.accept_goal(handle).await else { shared.busy.store(false, Ordering::SeqCst); return };
                    let Ok(executing) = server.start_executing_goal(accepted).await else { shared.busy.store(false, Ordering::SeqCst); return };
                    set_in_flight(&shared, Some(InFlight::Execute(executing.clone())));
                    let fb = |phase: &str, progress: f32| ExecuteGraspFeedback { phase: phase.into(), progress, tactile: TactileState::default() };
                    let (server2, exec2) = (Arc::clone(&server), executing.clone());
                    let scene = shared
                        .latest_scene
                        .lock()
                        .ok()
                        .and_then(|s| s.clone())
                        .filter(|s| s.set_id == goal.plan.set_id);
                    let result = execute(&shared, &goal.plan, scene.as_ref(), move |phase, progress| {
                        let (s, e, f) = (Arc::clone(&server2), exec2.clone(), fb(phase, progress));
                        tokio::spawn(async move { let _ = s.publish_feedback(e, f).await; });
                    }).await;
                    set_in_flight(&shared, None);
                    shared.busy.store(false, Ordering::SeqCst);
                    let status = if result.success { GoalEndStatus::Succeeded } else { GoalEndStatus::Aborted };
                    let _ = tokio::time::timeout(Duration::from_secs(10), server.send_result_response(executing, status, result)).await;
                });
            }
            handle = retrieve_server.receive_new_goal() => {
                let Some(handle) = health.decoded("retrieve_objects", "goal", handle) else { continue };
                let Some(goal) = retrieve_server.get_new_goal(handle.clone()) else { continue };
                if shared.busy.swap(true, Ordering::SeqCst) {
                    warn!(shared.logger, "retrieve_objects goal rejected: busy");
                    let _ = retrieve_server.reject_goal(handle).await;
                    continue;
                }
                let (server, shared) = (Arc::clone(&retrieve_server), Arc::clone(&shared));
                tokio::spawn(async move {
                    let Ok(accepted) = server.accept_goal(handle).await else { shared.busy.store(false, Ordering::SeqCst); return };
                    let Ok(executing) = server.start_executing_goal(accepted).await else { shared.busy.store(false, Ordering::SeqCst); return };
                    set_in_flight(&shared, Some(InFlight::Retrieve(executing.clone())));
                    let result = retrieve(&server, &executing, &goal, &shared).await;
                    set_in_flight(&shared, None);
                    shared.busy.store(false, Ordering::SeqCst);
                    info!(shared.logger, "retrieval finished: {}", result.message);
                    let status = if result.success { GoalEndStatus::Succeeded } else { GoalEndStatus::Aborted };
                    let sent = tokio::time::timeout(Duration::from_secs(30), server.send_result_response(executing, status, result)).await;
                    if !matches!(sent, Ok(Ok(()))) {
                        warn!(shared.logger, "the result of a retrieve_objects goal was not collected");
                    }
                });
            }
        }
    }
    Ok(())
}

/// Keeps the newest message of `sub` in the slot of `shared` that `slot`
/// names, for the node's life.
fn keep_newest<M>(
    sub: ros2_client::Subscription<M>,
    shared: Arc<Shared>,
    slot: fn(&Shared) -> &std::sync::Mutex<Option<M>>,
) where
    M: serde::de::DeserializeOwned + Send + Sync + 'static,
{
    tokio::spawn(async move {
        let mut s = Box::pin(sub.async_stream());
        while let Some(item) = s.next().await {
            if let Ok((m, _)) = item
                && let Ok(mut t) = slot(&shared).lock()
            {
                *t = Some(m);
            }
        }
    });
}

fn set_in_flight(shared: &Shared, goal: Option<InFlight>) {
    if let Ok(mut g) = shared.in_flight.lock() {
        *g = goal;
    }
}

/// On a stop: the goal in execution is answered, aborted with the reason,
/// so that its client is not left waiting for a result that never comes.
async fn abort_in_flight(
    shared: &Shared,
    execute_server: &ActionServerOf<ExecuteGrasp>,
    retrieve_server: &ActionServerOf<RetrieveObjects>,
) {
    let goal = shared.in_flight.lock().ok().and_then(|mut g| g.take());
    let why = "aborted: the motion coordinator was stopped while the goal ran";
    let wait = Duration::from_secs(3);
    match goal {
        Some(InFlight::Execute(h)) => {
            warn!(shared.logger, "stopping: execute_grasp goal {why}");
            let r = outcome_result(ExecuteGraspResult::OUTCOME_ABORTED, why.into());
            let _ = tokio::time::timeout(
                wait,
                execute_server.send_result_response(h, GoalEndStatus::Aborted, r),
            )
            .await;
        }
        Some(InFlight::Retrieve(h)) => {
            warn!(shared.logger, "stopping: retrieve_objects goal {why}");
            let r = RetrieveObjectsResult {
                success: false,
                message: why.into(),
                ..Default::default()
            };
            let _ = tokio::time::timeout(
                wait,
                retrieve_server.send_result_response(h, GoalEndStatus::Aborted, r),
            )
            .await;
        }
        None => {}
    }
}

fn outcome_result(outcome: u8, message: String) -> ExecuteGraspResult {
    ExecuteGraspResult {
        success: outcome == ExecuteGraspResult::OUTCOME_SUCCEEDED,
        outcome,
        message,
    }
}

async fn hand_cmd(shared: &Shared, req: HandCommandRequest) -> Result<HandCommandResponse, String> {
    let r = call_service(&shared.hand, req, "the hand").await?;
    if r.success {
        Ok(r)
    } else {
        Err(format!("the hand refused: {}", r.message))
    }
}

/// Where a line ended: the hand's pose, and why it stopped short when a
/// guard stopped it.
struct LineEnd {
    at: Iso3,
    stopped: Option<Stop>,
}

/// Why a guard stopped a line.
enum Stop {
    /// An outer finger felt a contact.
    Contact(String),
    /// The arm's joint states went silent: the link to its driver is lost.
    LinkLost(String),
}

/// Logs a line stopped because the link to the arm's driver was lost.
fn link_lost_during(shared: &Shared, phase: &str, why: &str) {
    warn!(
        shared.logger,
        "during {phase}: {why}: the link to the hand arm's driver is lost; the line was cancelled, backing off once the link is back"
    );
}
/// A free move of the hand arm to `from`, then the straight line to `to` at
/// `speed` (ramped at `line_acceleration`), both as joint trajectories;
/// `guarded`: the line's trajectory is cancelled at the first outer-finger
/// reading of at least `contact_threshold`.
async fn line(
    shared: &Shared,
    from: &Iso3,
    to: &Iso3,
    speed: f64,
    guarded: bool,
    p: &Params,
) -> Result<LineEnd, String> {
    let arm = hand_arm(&p.hand_arm_base);
    let current = shared.arm.joints(10.0).await?;
    let points = joint_trajectory::line(
        &arm,
        &current,
        from,
        to,
        speed,
        LineTiming::Ramped(p.line_acceleration),
        p.trajectory_period,
        p.wrist_margin,
    )
    .map_err(|e| {
        format!(
            "the line to {:?} is out of reach: {e}",
            to.translation.vector.as_slice()
        )
    })?;
    free_move(shared, p, &points[0].q).await?;
    let duration = points.last().map_or(0.0, |pt| pt.t);
    let timeout = shared.clock.scaled(duration, p.time_scale) * 3.0 + 60.0;
    let link_lost = std::sync::atomic::AtomicBool::new(false);
    let followed = if guarded {
        // The guard: the first outer contact, or the silence of the arm's
        // joint states (the link to its driver lost: the tactile readings
        // that guard the line may be lost with it).
        let guard = async {
            tokio::select! {
                why = outer_contact(shared.tactile.subscribe(), p.contact_threshold) => why,
                silent = shared.arm.link_lost(Duration::from_secs_f64(p.link_timeout)) => {
                    link_lost.store(true, Ordering::SeqCst);
                    format!("no joint state from the hand arm for {:.1} s", silent.as_secs_f64())
                }
            }
        };
        shared
            .arm
            .follow(&points, &shared.clock, timeout, guard)
            .await?
    } else {
        shared
            .arm
            .follow(&points, &shared.clock, timeout, std::future::pending())
            .await?
    };
    Ok(LineEnd {
        at: arm.forward(&followed.joints),
        stopped: followed.stopped.map(|why| {
            if link_lost.load(Ordering::SeqCst) {
                Stop::LinkLost(why)
            } else {
                Stop::Contact(why)
            }
        }),
    })
}

/// Resolves at the first tactile reading after now with an outer finger at
/// `threshold` or more, naming it.
async fn outer_contact(
    mut readings: tokio::sync::watch::Receiver<Option<TactileState>>,
    threshold: f64,
) -> String {
    readings.mark_unchanged();
    loop {
        if readings.changed().await.is_err() {
            return std::future::pending().await;
        }
        let peak = readings.borrow_and_update().as_ref().and_then(|t| {
            t.outer_contacts
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, f)| *f >= threshold)
                .max_by(|a, b| a.1.total_cmp(&b.1))
        });
        if let Some((finger, force)) = peak {
            return format!("outer contact {force:.2} N on finger {}", finger + 1);
        }
    }
}

/// A free move of the hand arm from where it is to `target`; screened
/// against the scene of the grasp in execution (`screen_motions`): straight
/// when that strikes nothing, else over the scene, refused when no way is
/// clear.
async fn free_move(shared: &Shared, p: &Params, target: &Joints) -> Result<(), String> {
    let profile = FreeMove {
        velocity: p.joint_velocity,
        acceleration: p.joint_acceleration,
        period: p.trajectory_period,
        link_timeout: p.link_timeout,
    };
    let screen = shared.screen.lock().ok().and_then(|s| s.clone());
    let path = match screen {
        Some(screen) => {
            let current = shared.arm.joints(10.0).await?;
            let arm = hand_arm(&p.hand_arm_base);
            let path = screen
                .free_path(&arm, &current, target, p.wrist_margin)
                .map_err(|e| format!("the free move is not clear of the scene: {e}"))?;
            if let Some((hit, over)) = &path.avoided {
                info!(
                    shared.logger,
                    "free move: {hit}; going over the scene at {over:.2} m instead"
                );
            }
            path.joints
        }
        None => vec![*target],
    };
    for q in &path {
        shared
            .arm
            .free_move(q, &profile, &shared.clock, p.time_scale, 60.0)
            .await?;
    }
    Ok(())
}

/// The screen of a grasp's free moves: the scene planned on and the hand
/// open to the preshape.
fn screen_of(scene: &SceneObjects, p: &Params, opening: f64) -> Screen {
    let r = &p.max_region;
    let table = [
        r[0] - r[3] / 2.0,
        r[0] + r[3] / 2.0,
        r[1] - r[4] / 2.0,
        r[1] + r[4] / 2.0,
    ];
    Screen::new(
        scene,
        table,
        &p.arm_link_radii,
        &p.hand,
        opening,
        p.motion_clearance,
    )
}

/// Changes the screen of the grasp in execution, if any.
fn with_screen(shared: &Shared, f: impl FnOnce(&mut Screen)) {
    if let Ok(mut s) = shared.screen.lock()
        && let Some(s) = s.as_mut()
    {
        f(s);
    }
}

async fn to_safe(shared: &Shared) -> Result<(), String> {
    let p = shared.params.get();
    let safe = safe_joints(&p)?;
    free_move(shared, &p, &safe).await
}

/// The joints of the hand arm's safe position, as the arm's driver computes
/// them from the same position.
fn safe_joints(p: &Params) -> Result<Joints, String> {
    let s = &p.hand_safe_position;
    hand_arm(&p.hand_arm_base)
        .safe_joints(Vec3::new(s[0], s[1], s[2]), p.wrist_margin)
        .map_err(|e| format!("the hand arm's safe position {s:?} is {e}"))
}

/// Backs off `back_off` straight up from where the hand is, opens it when
/// asked, and returns to the safe position.
async fn back_off(shared: &Shared, at: &Iso3, open: bool, p: &Params) {
    // Only with a live link: the arm's own state says where it really is
    // (a trajectory may have run on after the link was lost).
    let mut at = *at;
    if shared.arm.link_is_lost(p.link_timeout) {
        warn!(
            shared.logger,
            "backing off waits for the hand arm's joint states (the link to its driver is lost)"
        );
        if !shared.arm.link_back(Duration::from_secs_f64(120.0)).await {
            warn!(
                shared.logger,
                "no joint state from the hand arm within 120 s: not backing off"
            );
            return;
        }
        info!(
            shared.logger,
            "the hand arm's joint states are back: backing off"
        );
        if let Ok(q) = shared.arm.joints(10.0).await {
            at = hand_arm(&p.hand_arm_base).forward(&q);
        }
    }
    if open {
        let _ = hand_cmd(
            shared,
            HandCommandRequest {
                command: HandCommandRequest::OPEN,
                ..Default::default()
            },
        )
        .await;
    }
    let up = Iso3::from_parts(
        (at.translation.vector + Vec3::new(0.0, 0.0, p.back_off)).into(),
        at.rotation,
    );
    if let Err(e) = line(shared, &at, &up, p.approach_speed, false, p).await {
        warn!(shared.logger, "back-off move failed: {e}");
    }
    if let Err(e) = to_safe(shared).await {
        warn!(shared.logger, "return to the safe position failed: {e}");
    }
}

/// Whether two joint vectors agree within `tolerance` on every joint.
fn same_joints(a: &Joints, b: &Joints, tolerance: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < tolerance)
}

/// The hand arm's joints once it is at rest: unchanged (0.1 mrad) over half
/// a second of joint states, waiting up to `max_wait` seconds (real time).
/// A trajectory sent before this goal (by a coordinator that died during
/// it) may still be running; the arm's driver takes no other until it ends.
async fn at_rest(shared: &Shared, max_wait: f64) -> Result<Joints, String> {
    let started = Instant::now();
    let mut last = shared.arm.joints(10.0).await?;
    let mut still_since = Instant::now();
    loop {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let q = shared.arm.joints(10.0).await?;
        if !same_joints(&q, &last, 1e-4) {
            (last, still_since) = (q, Instant::now());
        } else if still_since.elapsed() >= Duration::from_millis(500) {
            return Ok(q);
        }
        if started.elapsed().as_secs_f64() > max_wait {
            return Err(format!(
                "the hand arm was still moving after {max_wait:.0} s"
            ));
        }
    }
}

/// Makes sure the hand arm is at its safe position before a goal moves
/// anything: where a goal finds it elsewhere (this node was started again
/// after dying mid-motion), it waits for the arm to come to rest and brings
/// the hand back through [`recovery_queue`]; when that queue is out of
/// reach, it opens the hand and moves to the safe position. Returns what it
/// did, `None` when the arm was already there.
async fn recover(shared: &Shared, p: &Params) -> Result<Option<String>, String> {
    let safe = safe_joints(p)?;
    if same_joints(&shared.arm.joints(10.0).await?, &safe, 1e-3) {
        return Ok(None);
    }
    let current = at_rest(shared, 120.0).await?;
    if same_joints(&current, &safe, 1e-3) {
        return Ok(None);
    }
    let arm = hand_arm(&p.hand_arm_base);
    let at = arm.forward(&current);
    let v = at.translation.vector;
    let found = format!(
        "the hand arm was found at rest away from its safe position, at ({:.3}, {:.3}, {:.3}) m",
        v.x, v.y, v.z
    );
    let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
    let steps = match recovery_queue(&at, drop, &arm, p) {
        Ok(q) => q,
        Err(QueueError::Rejected(m) | QueueError::Unreachable(m)) => {
            warn!(
                shared.logger,
                "{found}; the way up and to the drop-off is not possible ({m}): opening the hand and moving to the safe position"
            );
            hand_cmd(
                shared,
                HandCommandRequest {
                    command: HandCommandRequest::OPEN,
                    ..Default::default()
                },
            )
            .await?;
            to_safe(shared).await?;
            return Ok(Some(format!(
                "{found}; opened the hand there and moved to the safe position"
            )));
        }
    };
    warn!(
        shared.logger,
        "{found}; backing off {:.0} mm up, releasing at the drop-off whatever the hand holds, and returning to the safe position",
        p.back_off * 1e3
    );
    for step in &steps {
        match step {
            Step::Line {
                phase,
                from,
                to,
                speed,
                guarded,
                ..
            } => {
                let r = line(shared, from, to, *speed, *guarded, p)
                    .await
                    .map_err(|e| format!("{phase}: {e}"))?;
                match r.stopped {
                    Some(Stop::Contact(why)) => {
                        warn!(
                            shared.logger,
                            "unexpected contact during {phase}: {why}; backing off"
                        );
                        back_off(shared, &r.at, true, p).await;
                        return Err(format!("{phase}: stopped by an {why}"));
                    }
                    Some(Stop::LinkLost(why)) => {
                        link_lost_during(shared, phase, &why);
                        back_off(shared, &r.at, true, p).await;
                        return Err(format!(
                            "{phase}: {why} (the link to the arm's driver was lost)"
                        ));
                    }
                    None => {}
                }
            }
            Step::Open => {
                hand_cmd(
                    shared,
                    HandCommandRequest {
                        command: HandCommandRequest::OPEN,
                        ..Default::default()
                    },
                )
                .await?;
            }
            Step::Retreat => to_safe(shared)
                .await
                .map_err(|e| format!("recovery: retreat: {e}"))?,
            Step::Preshape { .. } | Step::Close => {}
        }
    }
    Ok(Some(format!(
        "{found}; brought it up, released at the drop-off, and back to the safe position"
    )))
}

/// Whether every finger's inner sensor feels at least `threshold`.
fn all_inner(t: &TactileState, threshold: f64) -> bool {
    !t.inner_contacts.is_empty() && t.inner_contacts.iter().all(|f| *f >= threshold)
}

/// Whether the target is still held once the arm has stopped: the newest
/// reading after `settle_time` (a driver's result can arrive before the
/// readings of its last periods; a simulator's own arm has sent them all).
async fn settled_hold(shared: &Shared, p: &Params) -> bool {
    let mut readings = shared.tactile.subscribe();
    readings.mark_unchanged();
    let settle = shared.clock.scaled(p.settle_time, p.time_scale);
    let _ = shared
        .clock
        .timeout(settle, async {
            loop {
                if readings.changed().await.is_err() {
                    return;
                }
            }
        })
        .await;
    inner_held(shared, p.inner_contact_threshold)
}

/// Whether the latest tactile reading still holds the target.
fn inner_held(shared: &Shared, threshold: f64) -> bool {
    shared
        .tactile
        .borrow()
        .as_ref()
        .is_some_and(|t| all_inner(t, threshold))
}

/// Executes one grasp plan, its free moves screened against `scene` (the
/// scene it was planned on; `screen_motions`); `feedback(phase, progress)`
/// is called per step.
async fn execute(
    shared: &Shared,
    plan: &GraspPlan,
    scene: Option<&SceneObjects>,
    feedback: impl Fn(&str, f32),
) -> ExecuteGraspResult {
    let p = shared.params.get();
    if p.screen_motions {
        match scene {
            Some(scene) => {
                let s = screen_of(scene, &p, p.hand.max_aperture);
                if let Ok(mut screen) = shared.screen.lock() {
                    *screen = Some(s);
                }
            }
            None => warn!(
                shared.logger,
                "no scene of set {} known: the grasp's free moves are not screened", plan.set_id
            ),
        }
    }
    let r = execute_plan(shared, plan, feedback).await;
    if let Ok(mut screen) = shared.screen.lock() {
        *screen = None;
    }
    r
}

#[allow(clippy::too_many_lines)]
async fn execute_plan(
    shared: &Shared,
    plan: &GraspPlan,
    feedback: impl Fn(&str, f32),
) -> ExecuteGraspResult {
    let p = shared.params.get();
    let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
    let queue = match motion_queue(plan, drop, &hand_arm(&p.hand_arm_base), &p) {
        Ok(q) => q,
        Err(QueueError::Rejected(m)) => {
            return outcome_result(ExecuteGraspResult::OUTCOME_REJECTED, m);
        }
        Err(QueueError::Unreachable(m)) => {
            return outcome_result(ExecuteGraspResult::OUTCOME_UNREACHABLE, m);
        }
    };
    match recover(shared, &p).await {
        Ok(Some(done)) => info!(shared.logger, "before the grasp: {done}"),
        Ok(None) => {}
        Err(e) => {
            return outcome_result(
                ExecuteGraspResult::OUTCOME_ABORTED,
                format!("the hand arm could not be brought to its safe position first: {e}"),
            );
        }
    }
    let n = queue.len();
    let mut holding = false;
    // The hand opened at the drop-off.
    let mut released = false;
    for (k, step) in queue.iter().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        feedback(step.phase(), k as f32 / n as f32);
        match step {
            Step::Preshape {
                aperture,
                spread,
                grasp_type,
            } => {
                let req = HandCommandRequest {
                    command: HandCommandRequest::PRESHAPE,
                    aperture: *aperture,
                    spread: *spread,
                    grasp_type: *grasp_type,
                };
                if let Err(e) = hand_cmd(shared, req).await {
                    return outcome_result(ExecuteGraspResult::OUTCOME_ABORTED, e);
                }
                let opening = *aperture;
                with_screen(shared, |s| s.open_to(opening));
            }
            Step::Line {
                phase,
                from,
                to,
                speed,
                guarded,
                holding: must_hold,
            } => {
                let r = match line(shared, from, to, *speed, *guarded, &p).await {
                    Ok(r) => r,
                    Err(e) => {
                        // From where the arm is: a move refused before it
                        // started (out of reach, not clear of the scene)
                        // never took the hand to the line's start.
                        // A hand still at its safe position has nothing to
                        // back off from.
                        let current = shared.arm.joints(10.0).await;
                        let at_safe = match (&current, safe_joints(&p)) {
                            (Ok(q), Ok(safe)) => same_joints(q, &safe, 1e-3),
                            _ => false,
                        };
                        if !at_safe {
                            let at = match current {
                                Ok(q) => hand_arm(&p.hand_arm_base).forward(&q),
                                Err(_) => *from,
                            };
                            back_off(shared, &at, holding, &p).await;
                        }
                        let outcome = if e.contains("out of reach") || e.contains("interlock") {
                            ExecuteGraspResult::OUTCOME_UNREACHABLE
                        } else {
                            ExecuteGraspResult::OUTCOME_ABORTED
                        };
                        return outcome_result(outcome, format!("{phase}: {e}"));
                    }
                };
                let at = r.at;
                match r.stopped {
                    Some(Stop::Contact(why)) => {
                        warn!(
                            shared.logger,
                            "unexpected contact during {phase}: {why}; backing off"
                        );
                        back_off(shared, &at, holding, &p).await;
                        return outcome_result(
                            ExecuteGraspResult::OUTCOME_UNEXPECTED_CONTACT,
                            format!("{phase}: stopped by an {why}"),
                        );
                    }
                    Some(Stop::LinkLost(why)) => {
                        // The hand's state is unknown (the guard was blind):
                        // back off as from any anomaly once the link is back,
                        // and let the loop scan again.
                        link_lost_during(shared, phase, &why);
                        back_off(shared, &at, holding, &p).await;
                        return outcome_result(
                            ExecuteGraspResult::OUTCOME_ABORTED,
                            format!(
                                "{phase}: {why} (the link to the arm's driver was lost); backed off"
                            ),
                        );
                    }
                    None => {}
                }
                if *must_hold && !settled_hold(shared, &p).await {
                    warn!(
                        shared.logger,
                        "lost contact with the target during {phase}; backing off"
                    );
                    back_off(shared, &at, true, &p).await;
                    return outcome_result(
                        ExecuteGraspResult::OUTCOME_LOST_CONTACT,
                        format!("{phase}: the inner sensors lost the target"),
                    );
                }
            }
            Step::Close => {
                let r = match hand_cmd(
                    shared,
                    HandCommandRequest {
                        command: HandCommandRequest::CLOSE,
                        ..Default::default()
                    },
                )
                .await
                {
                    Ok(r) => r,
                    Err(e) => return outcome_result(ExecuteGraspResult::OUTCOME_ABORTED, e),
                };
                let grasp = iso_from_pose(&plan.grasp_pose);
                if !all_inner(&r.tactile, p.inner_contact_threshold) {
                    warn!(
                        shared.logger,
                        "the hand closed on nothing ({}); backing off", r.message
                    );
                    back_off(shared, &grasp, true, &p).await;
                    return outcome_result(
                        ExecuteGraspResult::OUTCOME_LOST_CONTACT,
                        format!("enclose: no contact with the target ({})", r.message),
                    );
                }
                let expected = plan.preshape.closing_width;
                if (r.closed_width - expected).abs() > 0.015 + 0.25 * expected {
                    warn!(
                        shared.logger,
                        "closed at {:.1} mm, expected {:.1} mm: not the planned object; backing off",
                        r.closed_width * 1e3,
                        expected * 1e3
                    );
                    back_off(shared, &grasp, true, &p).await;
                    return outcome_result(
                        ExecuteGraspResult::OUTCOME_LOST_CONTACT,
                        format!(
                            "enclose: closed at {:.1} mm, the plan expected {:.1} mm",
                            r.closed_width * 1e3,
                            expected * 1e3
                        ),
                    );
                }
                shared.tactile.send_replace(Some(r.tactile.clone()));
                holding = true;
                // The target moves with the hand from here on.
                let closed = r.closed_width;
                with_screen(shared, |s| {
                    s.open_to(closed);
                    s.carry(plan.object_id, &grasp);
                });
            }
            Step::Open => {
                if let Err(e) = hand_cmd(
                    shared,
                    HandCommandRequest {
                        command: HandCommandRequest::OPEN,
                        ..Default::default()
                    },
                )
                .await
                {
                    return outcome_result(ExecuteGraspResult::OUTCOME_ABORTED, e);
                }
                holding = false;
                released = true;
                with_screen(shared, |s| {
                    s.release();
                    s.open_to(p.hand.max_aperture);
                });
            }
            Step::Retreat => {
                if let Err(e) = to_safe(shared).await {
                    if released {
                        // The object is at the drop-off: retrieved; the
                        // hand is brought back before the next move.
                        warn!(
                            shared.logger,
                            "object {} released at the drop-off, but the retreat failed: {e}",
                            plan.object_id
                        );
                        return outcome_result(
                            ExecuteGraspResult::OUTCOME_SUCCEEDED,
                            format!(
                                "object {} retrieved; the retreat to the safe position failed: {e}",
                                plan.object_id
                            ),
                        );
                    }
                    return outcome_result(
                        ExecuteGraspResult::OUTCOME_ABORTED,
                        format!("retreat: {e}"),
                    );
                }
            }
        }
    }
    feedback("done", 1.0);
    outcome_result(
        ExecuteGraspResult::OUTCOME_SUCCEEDED,
        if plan.push {
            format!(
                "object {} pushed by {:.0} mm",
                plan.object_id,
                plan.push_distance * 1e3
            )
        } else {
            format!("object {} retrieved", plan.object_id)
        },
    )
}

/// Why the planner chose the plan's grasp, for the report.
fn why_chosen(plan: &GraspPlan) -> String {
    let mut s = format!(
        "stratum {}, group {}, hull layer {}, stability {:.2}; {} candidate(s) turned down",
        plan.stratum,
        plan.group,
        plan.hull_layer,
        plan.stability,
        plan.rejected.len()
    );
    let shown: Vec<String> = plan
        .rejected
        .iter()
        .take(4)
        .map(|r| {
            format!(
                "object {} ({}): {}",
                r.object_id,
                grasp_label(r.grasp_type, r.approach),
                r.reason
            )
        })
        .collect();
    if !shown.is_empty() {
        s.push_str(&format!(
            " ({}{})",
            shown.join("; "),
            if plan.rejected.len() > shown.len() {
                "; …"
            } else {
                ""
            }
        ));
    }
    s
}

/// The newest figure the planner wrote of a plan of scene `set_id` beside
/// the report (`plan_<set>_<n>.png`), by name; "" if none.
fn newest_plan_figure(dir: &str, set_id: u32) -> String {
    if dir.is_empty() {
        return String::new();
    }
    let names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    motion_coordinator::report::newest_plan_figure(&names, set_id)
}

/// The true collisions of the simulator's truth log (JSON), as
/// "object N during PHASE"; none if the log is not understood.
fn grasp_name(plan: &GraspPlan) -> String {
    grasp_label(plan.grasp_type, plan.approach)
}

/// "cylindrical, top" for a grasp type and approach code.
fn grasp_label(grasp_type: u8, approach: u8) -> String {
    let g = match grasp_type {
        GraspPlan::GRASP_SPHERICAL => "spherical",
        GraspPlan::GRASP_CYLINDRICAL => "cylindrical",
        GraspPlan::GRASP_PINCH => "pinch",
        _ => "none",
    };
    format!(
        "{g}, {}",
        if approach == GraspPlan::APPROACH_LATERAL {
            "lateral"
        } else {
            "top"
        }
    )
}

fn outcome_name(o: u8) -> &'static str {
    match o {
        ExecuteGraspResult::OUTCOME_SUCCEEDED => "succeeded",
        ExecuteGraspResult::OUTCOME_UNREACHABLE => "unreachable",
        ExecuteGraspResult::OUTCOME_UNEXPECTED_CONTACT => "unexpected contact",
        ExecuteGraspResult::OUTCOME_LOST_CONTACT => "lost contact",
        ExecuteGraspResult::OUTCOME_REJECTED => "rejected",
        _ => "aborted",
    }
}

/// `[x_min, x_max, y_min, y_max]` of an object's bounding box.
fn object_box(o: &SceneObject) -> [f64; 4] {
    [o.bbox_min.x, o.bbox_max.x, o.bbox_min.y, o.bbox_max.y]
}

/// Whether an object lies at one of the positions (within 2 cm).
fn near(at: &[(f64, f64)], o: &SceneObject) -> bool {
    at.iter().any(|(x, y)| (o.x - x).hypot(o.y - y) < 0.02)
}

/// Scans the region and waits for its scene; adds the seconds spent to
/// `times` (scanning, segmenting).
async fn scan_and_segment(
    shared: &Shared,
    goal: &ScanRegionGoal,
    times: &mut [f64; 4],
) -> Result<(SceneObjects, [f64; 2]), String> {
    let t0 = Instant::now();
    let r = call_action::<ScanRegion>(
        &shared.scan,
        goal.clone(),
        &shared.clock,
        600.0,
        "the image coordinator",
    )
    .await;
    times[0] += t0.elapsed().as_secs_f64();
    let r = r?;
    if !r.success {
        return Err(format!("scan failed: {}", r.message));
    }
    let t1 = Instant::now();
    let mut rx = shared.scenes.lock().await;
    let wait = tokio::time::timeout(Duration::from_secs(120), async {
        while let Some(s) = rx.recv().await {
            if s.set_id == r.set_id {
                return Some(s);
            }
        }
        None
    })
    .await;
    times[1] += t1.elapsed().as_secs_f64();
    match wait {
        Ok(Some(s)) => Ok((s, [r.covered_height, r.imaging_top])),
        _ => Err(format!(
            "no scene for subscan set {} from segmentation",
            r.set_id
        )),
    }
}

/// The hand arm at its safe position before the scanner moves: at the start
/// of a retrieval, and before every scan (an attempt that ended with the
/// hand elsewhere, e.g. its driver started again mid-motion, leaves it
/// there); `recovering` is published while it is brought back.
async fn safe_first(
    server: &ActionServerOf<RetrieveObjects>,
    executing: &ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>,
    shared: &Shared,
    p: &Params,
    when: &str,
    recovering: RetrieveObjectsFeedback,
) -> Result<(), String> {
    if !same_joints(
        &shared.arm.joints(10.0).await.unwrap_or_default(),
        &safe_joints(p).unwrap_or_default(),
        1e-3,
    ) {
        let _ = server.publish_feedback(executing.clone(), recovering).await;
    }
    match recover(shared, p).await {
        Ok(Some(done)) => {
            info!(shared.logger, "before {when}: {done}");
            Ok(())
        }
        Ok(None) => Ok(()),
        Err(e) => Err(format!(
            "stopped: the hand arm could not be brought to its safe position: {e}"
        )),
    }
}

/// Remembers where `plan`'s object stands (its fitted centre in `scene`, else
/// the grasp's position) as out of the hand arm's reach for that approach: a
/// lateral approach falls back to the object's top grasps (`top_only_at`);
/// out of reach from the top too, the object is left as out of reach.
fn remember_out_of_reach(
    plan: &GraspPlan,
    scene: &SceneObjects,
    top_only_at: &mut Vec<(f64, f64)>,
    unreachable_at: &mut Vec<(f64, f64)>,
) {
    let at = scene
        .objects
        .iter()
        .find(|o| o.id == plan.object_id)
        .map_or(
            (plan.grasp_pose.position.x, plan.grasp_pose.position.y),
            |o| (o.x, o.y),
        );
    if plan.approach == GraspPlan::APPROACH_LATERAL {
        top_only_at.push(at);
    } else {
        unreachable_at.push(at);
    }
}

/// Logs `note`, sends it to the retrieval's client as `feedback` and returns
/// it for the report (a look again, a look higher, a plan out of reach).
async fn tell_note(
    server: &ActionServerOf<RetrieveObjects>,
    executing: &ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>,
    shared: &Shared,
    note: String,
    feedback: RetrieveObjectsFeedback,
) -> String {
    info!(shared.logger, "{note}");
    let _ = server.publish_feedback(executing.clone(), feedback).await;
    note
}

#[allow(clippy::too_many_lines)]
/// Executes `plan` (made from `scene`) with each motion phase sent to the
/// retrieval's client as the feedback `feedback` makes of it.
async fn execute_telling(
    server: &ActionServerOf<RetrieveObjects>,
    executing: &ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>,
    shared: &Shared,
    plan: &GraspPlan,
    scene: &SceneObjects,
    feedback: impl Fn(&str) -> RetrieveObjectsFeedback,
) -> ExecuteGraspResult {
    let (phases, mut phase_rx) = mpsc::unbounded_channel::<String>();
    let motion = execute(shared, plan, Some(scene), move |phase, _| {
        let _ = phases.send(phase.to_string());
    });
    tokio::pin!(motion);
    loop {
        tokio::select! {
            r = &mut motion => break r,
            Some(phase) = phase_rx.recv() => {
                let _ = server.publish_feedback(executing.clone(), feedback(&phase)).await;
            }
        }
    }
}

/// Executes the push to singulate of `plan` (made from `scene`), with the
/// client told of its phases; its row for the report.
async fn push(
    server: &ActionServerOf<RetrieveObjects>,
    executing: &ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>,
    shared: &Shared,
    plan: &GraspPlan,
    scene: &SceneObjects,
    result: &RetrieveObjectsResult,
    p: &Params,
) -> PushRow {
    let (start, end) = (
        iso_from_pose(&plan.pre_grasp_pose),
        iso_from_pose(&plan.grasp_pose),
    );
    let d = (end.translation.vector - start.translation.vector).xy();
    let direction = d.try_normalize(1e-9).unwrap_or_default();
    let name = format!(
        "push of object {}{} by {:.0} mm towards ({:.2}, {:.2})",
        plan.object_id,
        if plan.push_along_ids.is_empty() {
            String::new()
        } else {
            format!(
                " (and along with it {})",
                plan.push_along_ids
                    .iter()
                    .map(u32::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        plan.push_distance * 1e3,
        direction.x,
        direction.y
    );
    info!(
        shared.logger,
        "push {}: {name} (scene {}): nothing is graspable; the planner expects a {:.0} mm gap after it",
        result.pushes,
        plan.set_id,
        plan.expected_gap * 1e3
    );
    let fb = |message: String| RetrieveObjectsFeedback {
        stage: "pushing".into(),
        objects_removed: result.objects_removed,
        attempts: result.attempts,
        current_object_id: plan.object_id,
        message,
    };
    let _ = server
        .publish_feedback(executing.clone(), fb(name.clone()))
        .await;
    let figure = newest_plan_figure(&p.report_dir, plan.set_id);
    #[allow(clippy::cast_precision_loss)]
    let now = || shared.clock.now_nanos() as f64 * 1e-9;
    let t0 = now();
    let r = execute_telling(server, executing, shared, plan, scene, |phase| {
        fb(format!("{name}: {phase}"))
    })
    .await;
    let t1 = now();
    if r.outcome == ExecuteGraspResult::OUTCOME_SUCCEEDED {
        info!(
            shared.logger,
            "push {}: done; scanning again", result.pushes
        );
    } else {
        warn!(
            shared.logger,
            "push {}: {}: {}",
            result.pushes,
            outcome_name(r.outcome),
            r.message
        );
    }
    PushRow {
        set_id: plan.set_id,
        object_id: plan.object_id,
        along: plan.push_along_ids.clone(),
        // Filled in by the caller, which has the scans' truth.
        true_object_id: None,
        true_along_ids: Vec::new(),
        direction: [direction.x, direction.y],
        distance: plan.push_distance,
        expected_gap: plan.expected_gap,
        outcome: outcome_name(r.outcome).into(),
        message: r.message,
        window: [t0, t1],
        why: format!(
            "every candidate is boxed in; a push of object {} by {:.0} mm opens a {:.0} mm gap",
            plan.object_id,
            plan.push_distance * 1e3,
            plan.expected_gap * 1e3
        ),
        figure,
    }
}

async fn retrieve(
    server: &ActionServerOf<RetrieveObjects>,
    executing: &ros2_client::action::ExecutingGoalHandle<RetrieveObjectsGoal>,
    goal: &RetrieveObjectsGoal,
    shared: &Shared,
) -> RetrieveObjectsResult {
    let p = shared.params.get();
    let limit = Area::from_slice(&p.max_region);
    let mut region = goal.world_from_region.clone();
    let (mut lx, mut ly) = (goal.length_x, goal.length_y);
    if goal.whole_table {
        region = pose_from_iso(&Iso3::translation(limit.x, limit.y, limit.z));
        (lx, ly) = (limit.lx, limit.ly);
    } else if lx == 0.0 && ly == 0.0 {
        let d = &p.default_region;
        region = pose_from_iso(&Iso3::translation(d[0], d[1], d[2]));
        (lx, ly) = (d[3], d[4]);
    }
    if !(retrieval_geometry::pose_is_finite(&region)
        && lx.is_finite()
        && ly.is_finite()
        && lx > 0.0
        && ly > 0.0)
    {
        return RetrieveObjectsResult {
            message: "the region must be a finite pose with a positive size".into(),
            ..Default::default()
        };
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let max_attempts = if goal.max_attempts == 0 {
        p.default_max_attempts as u32
    } else {
        goal.max_attempts
    };
    // The region grows (when a scan cuts an object off) only when it is
    // axis-aligned in the world, as the table is.
    let q = &region.orientation;
    let axis_aligned = (q.w.abs() - 1.0).abs() < 1e-9;
    let mut area = Area {
        x: region.position.x,
        y: region.position.y,
        z: region.position.z,
        lx,
        ly,
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let scan_goal_of =
        |region: retrieval_msgs::geometry_msgs::Pose, lx: f64, ly: f64| ScanRegionGoal {
            world_from_region: region,
            length_x: lx,
            length_y: ly,
            rows: 0,
            cols: 0,
            scan_velocity: p.scan_velocity,
            directions: p.scan_directions as u32,
            imaging_height: 0.0,
        };
    let mut scan_goal = scan_goal_of(region, lx, ly);
    let mut looks = 0i64;
    let mut higher_looks = 0i64;
    // What the last scan's stripes covered and imaged, metres above the plane.
    let mut heights = [0.0, 0.0];
    let started = Instant::now();
    let mut report = RunReport {
        title: format!("region {:.2} x {:.2} m", lx, ly),
        ..Default::default()
    };
    let mut result = RetrieveObjectsResult::default();
    let mut unreachable_at: Vec<(f64, f64)> = Vec::new();
    // Objects whose lateral approach was out of reach: top grasps only.
    let mut top_only_at: Vec<(f64, f64)> = Vec::new();
    let mut scans = 0u32;
    let mut failures_in_a_row = 0;
    // Unsuccessful attempts in a row, whatever the outcome (stop_after_failures).
    let mut misses_in_a_row = 0i64;
    let fb = |stage: &str, result: &RetrieveObjectsResult, obj: u32, message: String| {
        RetrieveObjectsFeedback {
            stage: stage.into(),
            objects_removed: result.objects_removed,
            attempts: result.attempts,
            current_object_id: obj,
            message,
        }
    };
    // The scene of the last scan less the objects taken since (after successes).
    let mut carried: Option<SceneObjects> = None;
    // The hand arm at its safe position before the scanner moves: at the
    // start, and before every scan (an attempt that ended with the hand
    // elsewhere, e.g. its driver started again mid-motion, leaves it there).
    let recovering = |result: &RetrieveObjectsResult| {
        fb(
            "recovering",
            result,
            0,
            "bringing the hand arm to its safe position".into(),
        )
    };
    if let Err(e) = safe_first(
        server,
        executing,
        shared,
        &p,
        "the retrieval",
        recovering(&result),
    )
    .await
    {
        result.message = e;
        return result;
    }
    let final_message;
    loop {
        let fresh = carried.is_none();
        let scene = if let Some(s) = carried.take() {
            s
        } else {
            if let Err(e) = safe_first(
                server,
                executing,
                shared,
                &p,
                "the scan",
                recovering(&result),
            )
            .await
            {
                final_message = e;
                break;
            }
            let _ = server
                .publish_feedback(
                    executing.clone(),
                    fb("scanning", &result, 0, format!("scan {}", scans + 1)),
                )
                .await;
            match scan_and_segment(shared, &scan_goal, &mut report.stage_seconds).await {
                Ok((s, h)) => {
                    heights = h;
                    if scans > 0 {
                        result.rescans += 1;
                    }
                    scans += 1;
                    let truth = shared.ground_truth.lock().ok().and_then(|t| t.clone());
                    report.scans.push(ScanRow {
                        set_id: s.set_id,
                        objects: s
                            .objects
                            .iter()
                            .map(|o| object_row(o, truth.as_ref().map(|t| t.objects.as_slice())))
                            .collect(),
                        culled: s.culled.len(),
                    });
                    s
                }
                Err(e) => {
                    warn!(shared.logger, "{e}; retrying the scan");
                    failures_in_a_row += 1;
                    if failures_in_a_row >= 3 {
                        final_message = format!("stopped: {e}");
                        break;
                    }
                    continue;
                }
            }
        };
        let _ = server
            .publish_feedback(
                executing.clone(),
                fb(
                    "planning",
                    &result,
                    0,
                    format!("{} objects in scene {}", scene.objects.len(), scene.set_id),
                ),
            )
            .await;
        // Look higher where a top rose above what the stripes covered (it may
        // fall between two stripes) or reached the imaging volume's top
        // (above it nothing images): the same region is scanned again
        // covering it; when the region also grows, the grown scan covers it.
        let higher = if fresh && higher_looks < p.max_higher_looks {
            motion_coordinator::higher_look(
                scene.highest_surface,
                heights[0],
                heights[1],
                p.higher_look_margin,
                p.higher_look_raise,
            )
        } else {
            None
        };
        if let Some(want) = higher {
            higher_looks += 1;
            let note = format!(
                "scan {scans} (scene {}): a surface {:.0} mm above the plane, {} the {:.0} mm the stripes covered (the scan images up to {:.0} mm); looking again covering {:.0} mm",
                scene.set_id,
                scene.highest_surface * 1e3,
                if scene.highest_surface >= heights[1] - p.higher_look_margin {
                    "at the imaging volume's top, above"
                } else {
                    "above"
                },
                heights[0] * 1e3,
                heights[1] * 1e3,
                want * 1e3
            );
            let feedback = fb("looking higher", &result, 0, note.clone());
            report
                .looks
                .push(tell_note(server, executing, shared, note, feedback).await);
            scan_goal.imaging_height = want;
        }
        // Look again where the scan cut an object off: the region grows to
        // hold it (up to max_region, the table) and is scanned again.
        let cut: Vec<&SceneObject> = scene.objects.iter().filter(|o| o.touches_border).collect();
        if fresh && !cut.is_empty() && axis_aligned && looks < p.max_look_arounds {
            let boxes: Vec<[f64; 4]> = cut.iter().map(|o| object_box(o)).collect();
            if let Some(g) = area.grown_to(&boxes, p.look_around_margin, &limit) {
                looks += 1;
                let ids: Vec<String> = cut.iter().map(|o| o.id.to_string()).collect();
                let note = format!(
                    "scan {scans} (scene {}): object(s) {} reach the edge of the {:.2} x {:.2} m region at ({:.3}, {:.3}); looking again over {:.2} x {:.2} m at ({:.3}, {:.3})",
                    scene.set_id,
                    ids.join(", "),
                    area.lx,
                    area.ly,
                    area.x,
                    area.y,
                    g.lx,
                    g.ly,
                    g.x,
                    g.y
                );
                let feedback = fb("looking again", &result, 0, note.clone());
                report
                    .looks
                    .push(tell_note(server, executing, shared, note, feedback).await);
                area = g;
                scan_goal = ScanRegionGoal {
                    imaging_height: scan_goal.imaging_height,
                    ..scan_goal_of(pose_from_iso(&Iso3::translation(g.x, g.y, g.z)), g.lx, g.ly)
                };
                report.title = format!("region {:.2} x {:.2} m", g.lx, g.ly);
                continue;
            }
        }
        if higher.is_some() {
            continue;
        }
        // Never attack what cannot be grasped: objects seen only in part,
        // and objects the arm could not reach, are obstacles, with the
        // reason the planner, this node and the report all give.
        let mut obstacle_ids = Vec::new();
        let mut obstacle_reasons = Vec::new();
        for o in &scene.objects {
            let reason = if o.touches_border {
                Some(
                    if limit.reaches_edge(&object_box(o), p.look_around_margin / 4.0) {
                        "extends beyond the table's edge: seen only in part".to_string()
                    } else {
                        format!(
                            "cut off by the edge of the {:.2} x {:.2} m scanned area: seen only in part",
                            area.lx, area.ly
                        )
                    },
                )
            } else if near(&unreachable_at, o) {
                Some("out of the hand arm's reach".to_string())
            } else {
                None
            };
            if let Some(r) = reason {
                obstacle_ids.push(o.id);
                obstacle_reasons.push(r);
            }
        }
        let top_only_ids: Vec<u32> = scene
            .objects
            .iter()
            .filter(|o| near(&top_only_at, o))
            .map(|o| o.id)
            .collect();
        let t1 = Instant::now();
        let req = PlanGraspRequest {
            scene: scene.clone(),
            obstacle_ids,
            obstacle_reasons,
            top_only_ids,
            attempt: result.attempts + 1,
            current_wrist: pose_from_iso(&retrieval_geometry::puma560::tool_down(
                Vec3::new(0.0, -0.25, 0.6),
                0.0,
            )),
        };
        let plan = match call_service(&shared.planner, req, "the planner").await {
            Ok(r) if r.success => r.plan,
            Ok(r) => {
                final_message = format!("stopped: the planner refused the scene: {}", r.message);
                break;
            }
            Err(e) => {
                warn!(shared.logger, "{e}; rescanning");
                failures_in_a_row += 1;
                if failures_in_a_row >= 3 {
                    final_message = format!("stopped: {e}");
                    break;
                }
                continue;
            }
        };
        report.stage_seconds[2] += t1.elapsed().as_secs_f64();
        if !plan.graspable && !fresh {
            info!(
                shared.logger,
                "nothing graspable in the scene carried over ({} object(s)): scanning again",
                scene.objects.len()
            );
            continue;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let push_now = plan.push && i64::from(result.pushes) < p.max_pushes;
        if plan.push && !push_now {
            info!(
                shared.logger,
                "the planner proposes a push of object {}, but this retrieval made its {} push(es) (max_pushes)",
                plan.object_id,
                result.pushes
            );
        }
        if push_now {
            result.pushes += 1;
            let mut row = push(server, executing, shared, &plan, &scene, &result, &p).await;
            row.true_object_id = report.true_id(plan.set_id, plan.object_id);
            row.true_along_ids = plan
                .push_along_ids
                .iter()
                .map(|&id| report.true_id(plan.set_id, id))
                .collect();
            if row.outcome == outcome_name(ExecuteGraspResult::OUTCOME_UNEXPECTED_CONTACT)
                || row.outcome == outcome_name(ExecuteGraspResult::OUTCOME_LOST_CONTACT)
            {
                result.anomalies += 1;
            }
            report.pushes.push(row);
            // The scene is scanned again: the push moved what it touched.
            continue;
        }
        if !plan.graspable {
            // The final scan's word: each object left once, with the
            // planner's first reason; regions culled as too small listed too.
            // The object's own reason (too large, seen only in part, out of
            // reach) first, then a neighbour in its fingers' way, then a
            // cylindrical grasp's coupled fingers that would not bear on it
            // or a spherical grasp's fingers that would not meet it together.
            let rank = |why: &str| {
                if why.starts_with("the coupled fingers would not bear")
                    || why.starts_with("the three fingers would not meet it together")
                {
                    0
                } else if why.starts_with("finger boxes collide") {
                    1
                } else {
                    2
                }
            };
            let mut left: Vec<(u32, String)> = Vec::new();
            for r in &plan.rejected {
                match left.iter_mut().find(|(id, _)| *id == r.object_id) {
                    None => left.push((r.object_id, r.reason.clone())),
                    Some(l) if rank(&r.reason) > rank(&l.1) => l.1.clone_from(&r.reason),
                    Some(_) => {}
                }
            }
            for o in &scene.objects {
                if !left.iter().any(|(id, _)| *id == o.id) {
                    left.push((o.id, "not planned (no candidate)".into()));
                }
            }
            let objects_left = left.len();
            for c in &scene.culled {
                left.push((
                    0,
                    format!(
                        "a region too small to grasp at ({:.3}, {:.3}) m: {} px, {:.0} mm², below the area cut",
                        c.centroid.x,
                        c.centroid.y,
                        c.area_pixels,
                        c.area_m2 * 1e6
                    ),
                ));
            }
            result.success = true;
            final_message = match (objects_left, scene.culled.len()) {
                (0, 0) => "the region is clear".to_string(),
                (0, n) => format!("no object left; {n} region(s) too small to grasp remain"),
                (k, 0) => format!("nothing graspable left: {k} object(s) remain"),
                (k, n) => format!(
                    "nothing graspable left: {k} object(s) and {n} region(s) too small to grasp remain"
                ),
            };
            result.left_object_ids = left.iter().map(|l| l.0).collect();
            result.left_reasons = left.iter().map(|l| l.1.clone()).collect();
            report.left = left;
            break;
        }
        // The plan's motions are solved for the hand arm before the attempt:
        // one it cannot follow moves nothing and is no attempt; the object is
        // planned again from the same scene without that approach (a lateral
        // one falls back to its top grasps), or left as out of reach.
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        if let Err(QueueError::Unreachable(why)) =
            motion_queue(&plan, drop, &hand_arm(&p.hand_arm_base), &p)
        {
            let lateral = plan.approach == GraspPlan::APPROACH_LATERAL;
            let note = format!(
                "not attempted: object {} of scene {} ({}): {why}; {}",
                plan.object_id,
                plan.set_id,
                grasp_name(&plan),
                if lateral {
                    "planning it again from the top"
                } else {
                    "left as out of reach"
                }
            );
            let feedback = fb("planning", &result, plan.object_id, note.clone());
            report
                .out_of_reach
                .push(tell_note(server, executing, shared, note, feedback).await);
            remember_out_of_reach(&plan, &scene, &mut top_only_at, &mut unreachable_at);
            carried = Some(scene);
            continue;
        }
        if result.attempts >= max_attempts {
            final_message = format!("stopped after {max_attempts} attempts");
            break;
        }
        result.attempts += 1;
        info!(
            shared.logger,
            "attempt {}: object {} of scene {} ({})",
            result.attempts,
            plan.object_id,
            plan.set_id,
            grasp_name(&plan)
        );
        let _ = server
            .publish_feedback(
                executing.clone(),
                fb("executing", &result, plan.object_id, grasp_name(&plan)),
            )
            .await;
        let plan_figure = newest_plan_figure(&p.report_dir, plan.set_id);
        let t2 = Instant::now();
        // The motion's phases go out as feedback while it runs ("cylindrical,
        // top: lift"), so a client sees where the hand is in the queue.
        let r = execute_telling(server, executing, shared, &plan, &scene, |phase| {
            let message = format!("{}: {phase}", grasp_name(&plan));
            fb("executing", &result, plan.object_id, message)
        })
        .await;
        report.stage_seconds[3] += t2.elapsed().as_secs_f64();
        report.attempts.push(Attempt {
            set_id: plan.set_id,
            object_id: plan.object_id,
            grasp: grasp_name(&plan),
            outcome: outcome_name(r.outcome).into(),
            message: r.message.clone(),
            why: why_chosen(&plan),
            figure: plan_figure,
        });
        if r.outcome != ExecuteGraspResult::OUTCOME_SUCCEEDED {
            misses_in_a_row += 1;
            warn!(
                shared.logger,
                "attempt {}: {}: {}",
                result.attempts,
                outcome_name(r.outcome),
                r.message
            );
        }
        if p.stop_after_failures > 0 && misses_in_a_row >= p.stop_after_failures {
            if r.outcome == ExecuteGraspResult::OUTCOME_UNEXPECTED_CONTACT
                || r.outcome == ExecuteGraspResult::OUTCOME_LOST_CONTACT
            {
                result.anomalies += 1;
            }
            final_message =
                format!("stopped after {misses_in_a_row} unsuccessful attempts in a row");
            break;
        }
        match r.outcome {
            ExecuteGraspResult::OUTCOME_SUCCEEDED => {
                result.objects_removed += 1;
                failures_in_a_row = 0;
                misses_in_a_row = 0;
                if !p.rescan_after_success {
                    let mut rest = scene.clone();
                    rest.objects.retain(|o| o.id != plan.object_id);
                    carried = Some(rest);
                }
            }
            ExecuteGraspResult::OUTCOME_UNEXPECTED_CONTACT
            | ExecuteGraspResult::OUTCOME_LOST_CONTACT => {
                result.anomalies += 1;
                let _ = server
                    .publish_feedback(
                        executing.clone(),
                        fb("recovering", &result, plan.object_id, r.message.clone()),
                    )
                    .await;
            }
            ExecuteGraspResult::OUTCOME_UNREACHABLE => {
                remember_out_of_reach(&plan, &scene, &mut top_only_at, &mut unreachable_at);
            }
            _ => {
                failures_in_a_row += 1;
                if failures_in_a_row >= 3 {
                    final_message = format!("stopped: {}", r.message);
                    break;
                }
            }
        }
    }
    let split = shared.truth_log.lock().ok().and_then(|t| {
        t.as_ref()
            .and_then(|m| split_contacts(&m.data, &report.pushes))
    });
    if let Some((unintended, intended)) = split {
        report.true_collisions = Some(unintended);
        report.push_contacts = Some(intended);
    }
    report.removed = result.objects_removed;
    report.anomalies = result.anomalies;
    report.rescans = result.rescans;
    report.verdict = format!("{final_message} ({:.0} s)", started.elapsed().as_secs_f64());
    result.message = final_message;
    if !p.report_dir.is_empty() {
        let dir = std::path::Path::new(&p.report_dir);
        if std::fs::create_dir_all(dir).is_ok() {
            let mut figures: Vec<String> = std::fs::read_dir(dir)
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().to_string())
                        .filter(|n| n.ends_with(".png"))
                        .collect()
                })
                .unwrap_or_default();
            figures.sort();
            report.figures = figures;
            let path = dir.join("report.md");
            if std::fs::write(&path, report.markdown()).is_ok() {
                result.report_path = path.display().to_string();
            }
            if let Err(e) = std::fs::write(dir.join("report.json"), report.json()) {
                warn!(shared.logger, "cannot write report.json: {e}");
            }
        }
    }
    result
}
