//! The `image_coordinator` node: the `scan_region` action.
//!
//! A goal's region is decomposed into subscans ([`image_coordinator::decompose`])
//! and checked against the scanner arm's reach; then, for each subscan: START
//! on `scan_trigger`; a free move of the scanner arm to the line's start
//! and, with the laser on (`scanner/laser`), the line at the scan velocity,
//! both as joint trajectories on the arm driver's
//! `scanner_arm/follow_joint_trajectory` (from its `scanner_arm/joint_states`);
//! STOP, and GUS's range image from `subscans`. A subscan that failed or lost
//! frames is retried up to `max_retries` times; so is one whose move was
//! cancelled because the scanner arm's joint states fell silent for
//! `link_timeout` (the link to its driver lost). The complete set goes out on
//! `subscan_sets`; the arm returns to its safe position. An impossible goal
//! is accepted and aborted at once with the reason in the result.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Duration;

use arm_client::{Arm, FreeMove};
use futures::StreamExt;
use image_coordinator::reach::{check_reach, scanner_arm, tool_pose};
use image_coordinator::{Params, RegionRequest, SubscanPlan, coverage, decompose};
use retrieval_geometry::joint_trajectory::{self, LineTiming};
use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::{Vec3, iso_from_pose, pose_from_iso};
use retrieval_kit::calls::call_service;
use retrieval_kit::log::Logger;
use retrieval_kit::node::{ActionServerOf, shutdown_signal};
use retrieval_kit::{RosNode, error, info, qos, warn};
use retrieval_msgs::action::{ScanRegion, ScanRegionFeedback, ScanRegionGoal, ScanRegionResult};
use retrieval_msgs::geometry_msgs::Vector3;
use retrieval_msgs::msg::{ScanTrigger, Subscan, SubscanSet};
use retrieval_msgs::srv::{SetLaser, SetLaserRequest, SetLaserResponse};
use retrieval_msgs::std_msgs::Header;
use ros2_client::action::GoalEndStatus;
use ros2_client::dds::{Client, Publisher};
use tokio::sync::{Mutex, mpsc};

struct Shared {
    params: retrieval_kit::ParamStore<Params>,
    arm: Arm,
    laser: Client<SetLaserRequest, SetLaserResponse>,
    triggers: Publisher<ScanTrigger>,
    sets: Publisher<SubscanSet>,
    subscans: Mutex<mpsc::UnboundedReceiver<Subscan>>,
    busy: AtomicBool,
    next_set: AtomicU32,
    logger: Logger,
    clock: retrieval_kit::clock::Clock,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("image_coordinator") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [image_coordinator]: cannot start: {e}");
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

/// The largest range image a subscan may carry, pixels (segmentation's
/// default `max_pixels`).
const MAX_SUBSCAN_PIXELS: u64 = 1 << 24;

/// Why a subscan from GUS cannot be used, if it cannot: its range image
/// not a well-formed 32FC1 image, or a resolution that is not a finite
/// positive number.
fn subscan_problem(s: &Subscan) -> Option<String> {
    if let Err(e) =
        retrieval_kit::image::check_layout(&s.range_image, "32FC1", 4, MAX_SUBSCAN_PIXELS)
    {
        return Some(format!("range image: {e}"));
    }
    for (name, v) in [
        ("resolution_x", s.resolution_x),
        ("resolution_y", s.resolution_y),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Some(format!("{name} = {v} is not a finite positive number"));
        }
    }
    None
}

async fn run(node: &mut RosNode<Params>) -> Result<(), retrieval_kit::NodeError> {
    let server = Arc::new(node.action_server::<ScanRegion>("scan_region")?);
    let joint_names = node.params.get().joint_names();
    let health = node.health()?;
    let arm = Arm::new(
        node,
        "scanner_arm",
        joint_names,
        "the scanner arm",
        Arc::clone(&health),
    )?;
    let laser = node.client::<SetLaser>("scanner/laser")?;
    let triggers = node.publisher::<ScanTrigger>("scan_trigger", qos::commands())?;
    let sets = node.publisher::<SubscanSet>("subscan_sets", qos::results())?;
    let subscans = node.subscription::<Subscan>("subscans", qos::commands())?;
    let (tx, rx) = mpsc::unbounded_channel();
    let logger = node.logger.clone();
    // Subscans from GUS: well-formed ones go to the scan that waits for
    // them; the others are dropped with the reason (counted on /diagnostics).
    let subscan_health = Arc::clone(&health);
    tokio::spawn(async move {
        let health = subscan_health;
        let mut s = Box::pin(subscans.async_stream());
        while let Some(item) = s.next().await {
            let subscan = health.checked("subscans", "subscan", item, |m| {
                subscan_problem(m)
                    .map(|why| format!("subscan {} of set {}: {why}", m.subscan_index, m.set_id))
            });
            if let Some(m) = subscan {
                let _ = tx.send(m);
            }
        }
    });
    // Ids unique across restarts of the node: seconds since the epoch, then counting.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let first_set = (std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
        % 1_000_000) as u32
        * 100;
    let shared = Arc::new(Shared {
        params: node.params.clone(),
        arm,
        laser,
        triggers,
        sets,
        subscans: Mutex::new(rx),
        busy: AtomicBool::new(false),
        next_set: AtomicU32::new(first_set.max(1)),
        logger: logger.clone(),
        clock: node.clock.clone(),
    });
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            handle = server.receive_new_goal() => {
                let Some(handle) = health.decoded("scan_region", "goal", handle) else { continue };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                if shared.busy.swap(true, Ordering::SeqCst) {
                    warn!(logger, "scan_region goal rejected: a scan is already running");
                    let _ = server.reject_goal(handle).await;
                    continue;
                }
                let (server, shared) = (Arc::clone(&server), Arc::clone(&shared));
                tokio::spawn(async move {
                    let Ok(accepted) = server.accept_goal(handle).await else {
                        shared.busy.store(false, Ordering::SeqCst);
                        return;
                    };
                    let Ok(executing) = server.start_executing_goal(accepted).await else {
                        shared.busy.store(false, Ordering::SeqCst);
                        return;
                    };
                    let result = scan(&server, &executing, &goal, &shared).await;
                    shared.busy.store(false, Ordering::SeqCst);
                    let status = if result.success { GoalEndStatus::Succeeded } else { GoalEndStatus::Aborted };
                    if result.success {
                        info!(shared.logger, "scan {} done: {} subscans", result.set_id, result.subscans_completed);
                    } else {
                        warn!(shared.logger, "scan aborted: {}", result.message);
                    }
                    let sent = tokio::time::timeout(Duration::from_secs(10), server.send_result_response(executing, status, result)).await;
                    if !matches!(sent, Ok(Ok(()))) {
                        warn!(shared.logger, "the result of a scan_region goal was not collected");
                    }
                });
            }
        }
    }
    Ok(())
}

fn aborted(message: String, set_id: u32, done: u32, failed: u32) -> ScanRegionResult {
    ScanRegionResult {
        success: false,
        message,
        set_id,
        subscans_completed: done,
        subscans_failed: failed,
        ..Default::default()
    }
}

async fn scan(
    server: &ActionServerOf<ScanRegion>,
    executing: &ros2_client::action::ExecutingGoalHandle<ScanRegionGoal>,
    goal: &ScanRegionGoal,
    shared: &Shared,
) -> ScanRegionResult {
    let p = shared.params.get();
    if !retrieval_geometry::pose_is_finite(&goal.world_from_region) {
        return aborted("world_from_region is not a finite pose".into(), 0, 0, 0);
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let req = RegionRequest {
        world_from_region: iso_from_pose(&goal.world_from_region),
        length_x: goal.length_x,
        length_y: goal.length_y,
        rows: goal.rows,
        cols: goal.cols,
        velocity: if goal.scan_velocity == 0.0 {
            p.default_velocity
        } else {
            goal.scan_velocity
        },
        directions: if goal.directions == 0 {
            p.default_directions as u32
        } else {
            goal.directions
        },
        imaging_height: goal.imaging_height,
    };
    let (plans, heights) = match decompose(&req, &p.scanner, &p.limits())
        .and_then(|plans| Ok((plans, coverage(&req, &p.scanner, &p.limits())?)))
    {
        Ok(ok) => ok,
        Err(e) => return aborted(e, 0, 0, 0),
    };
    let arm = scanner_arm(&p.scanner_arm_base, p.scanner_tool_length);
    if let Err(e) = check_reach(&arm, &plans, p.wrist_margin) {
        return aborted(e, 0, 0, 0);
    }
    let safe = match safe_joints(&arm, &p) {
        Ok(q) => q,
        Err(e) => return aborted(e, 0, 0, 0),
    };
    let set_id = shared.next_set.fetch_add(1, Ordering::SeqCst);
    #[allow(clippy::cast_possible_truncation)]
    let total = plans.len() as u32;
    info!(
        shared.logger,
        "scan {set_id}: {total} subscans at {} m/s from {} direction(s), {} layer(s): tops covered up to {:.0} mm, imaged up to {:.0} mm",
        req.velocity,
        req.directions,
        heights.layers.len(),
        heights.covered_height * 1e3,
        heights.imaging_top * 1e3
    );
    let mut collected = Vec::with_capacity(plans.len());
    let mut rx = shared.subscans.lock().await;
    while rx.try_recv().is_ok() {}
    for plan in &plans {
        let mut last_error = String::new();
        let mut got = None;
        #[allow(clippy::cast_sign_loss)]
        for attempt in 0..=(p.max_retries as u32) {
            let fb = ScanRegionFeedback {
                subscans_done: plan.index,
                subscans_total: total,
                #[allow(clippy::cast_precision_loss)]
                progress: plan.index as f32 / total as f32,
                stage: format!(
                    "scanning {}/{total}{}",
                    plan.index + 1,
                    if attempt > 0 {
                        format!(" (retry {attempt})")
                    } else {
                        String::new()
                    }
                ),
            };
            let _ = server.publish_feedback(executing.clone(), fb).await;
            match one_subscan(plan, set_id, shared, &p, &arm, &mut rx).await {
                Ok(s) => {
                    got = Some(s);
                    break;
                }
                Err(e) => {
                    warn!(shared.logger, "scan {set_id} subscan {}: {e}", plan.index);
                    last_error = e;
                    // A lost link: retried once the driver's joint states are back.
                    if shared.arm.link_is_lost(p.link_timeout) {
                        info!(
                            shared.logger,
                            "waiting up to 120 s for the scanner arm's joint states before the retry"
                        );
                        if shared.arm.link_back(Duration::from_secs(120)).await {
                            info!(shared.logger, "the scanner arm's joint states are back");
                        }
                    }
                }
            }
        }
        match got {
            Some(s) => collected.push(s),
            None => {
                if let Err(e) = free_move(shared, &p, &safe).await {
                    warn!(
                        shared.logger,
                        "the scanner did not return to its safe position: {e}"
                    );
                }
                return aborted(
                    format!(
                        "subscan {} failed after {} retries: {last_error}",
                        plan.index, p.max_retries
                    ),
                    set_id,
                    u32::try_from(collected.len()).unwrap_or(0),
                    total - u32::try_from(collected.len()).unwrap_or(0),
                );
            }
        }
    }
    if let Err(e) = free_move(shared, &p, &safe).await {
        warn!(
            shared.logger,
            "the scanner did not return to its safe position: {e}"
        );
    }
    let set = SubscanSet {
        header: Header::now("world"),
        set_id,
        world_from_region: goal.world_from_region.clone(),
        length_x: goal.length_x,
        length_y: goal.length_y,
        subscans: collected,
    };
    let _ = shared.sets.publish(set);
    let _ = server
        .publish_feedback(
            executing.clone(),
            ScanRegionFeedback {
                subscans_done: total,
                subscans_total: total,
                progress: 1.0,
                stage: "done".into(),
            },
        )
        .await;
    ScanRegionResult {
        success: true,
        message: format!("{total} subscans published as set {set_id}"),
        set_id,
        subscans_completed: total,
        subscans_failed: 0,
        covered_height: heights.covered_height,
        imaging_top: heights.imaging_top,
    }
}

fn trigger(command: u8, plan: &SubscanPlan, set_id: u32, velocity: f64) -> ScanTrigger {
    let d = plan.scan_direction;
    ScanTrigger {
        header: Header::now("world"),
        command,
        set_id,
        subscan_index: plan.index,
        grid_row: plan.grid_row,
        grid_col: plan.grid_col,
        direction_index: plan.direction_index,
        world_from_image: pose_from_iso(&plan.world_from_image),
        scan_direction: Vector3 {
            x: d.x,
            y: d.y,
            z: d.z,
        },
        scan_velocity: velocity,
        resolution_x: plan.resolution_x,
        resolution_y: plan.resolution_y,
        columns: plan.columns,
        frames_expected: plan.frames_expected,
    }
}

async fn one_subscan(
    plan: &SubscanPlan,
    set_id: u32,
    shared: &Shared,
    p: &Params,
    arm: &Puma560,
    rx: &mut mpsc::UnboundedReceiver<Subscan>,
) -> Result<Subscan, String> {
    let velocity = plan.resolution_y * p.camera_rate_hz;
    // One point per camera frame, at the distances the frames are expected at.
    let current = shared.arm.joints(10.0).await?;
    let line = joint_trajectory::line(
        arm,
        &current,
        &tool_pose(&plan.start_head),
        &tool_pose(&plan.end_head),
        velocity,
        LineTiming::Constant,
        1.0 / p.camera_rate_hz,
        p.wrist_margin,
    )?;
    // START well before the first frame (GUS sets up meanwhile).
    let _ = shared
        .triggers
        .publish(trigger(ScanTrigger::START, plan, set_id, velocity));
    let moved = match free_move(shared, p, &line[0].q).await {
        Ok(()) => scan_line(shared, p, plan, set_id, &line).await,
        Err(e) => Err(e),
    };
    let _ = shared
        .triggers
        .publish(trigger(ScanTrigger::STOP, plan, set_id, velocity));
    moved?;
    let wait = tokio::time::timeout(Duration::from_secs_f64(p.subscan_timeout), async {
        while let Some(s) = rx.recv().await {
            if s.set_id == set_id && s.subscan_index == plan.index {
                return Some(s);
            }
        }
        None
    })
    .await;
    match wait {
        Ok(Some(s)) if s.frames_received == s.frames_expected => Ok(s),
        Ok(Some(s)) => Err(format!(
            "GUS assembled {} of {} frames",
            s.frames_received, s.frames_expected
        )),
        Ok(None) => Err("the subscans topic closed".into()),
        Err(_) => Err(format!(
            "no range image from GUS within {} s",
            p.subscan_timeout
        )),
    }
}

/// The joints of the scanner's safe position, as the arm's driver computes
/// them from the same position.
fn safe_joints(arm: &Puma560, p: &Params) -> Result<Joints, String> {
    let s = &p.scanner_safe_position;
    arm.safe_joints(Vec3::new(s[0], s[1], s[2]), p.wrist_margin)
        .map_err(|e| format!("the scanner's safe position {s:?} is {e}"))
}

/// A free move of the arm from where it is to `target`.
async fn free_move(shared: &Shared, p: &Params, target: &Joints) -> Result<(), String> {
    let profile = FreeMove {
        velocity: p.joint_velocity,
        acceleration: p.joint_acceleration,
        period: p.trajectory_period,
        link_timeout: p.link_timeout,
    };
    shared
        .arm
        .free_move(target, &profile, &shared.clock, p.time_scale, 30.0)
        .await
}

/// The subscan line with the laser on; the laser goes off after it
/// whatever happened.
async fn scan_line(
    shared: &Shared,
    p: &Params,
    plan: &SubscanPlan,
    set_id: u32,
    line: &[joint_trajectory::Point],
) -> Result<(), String> {
    let laser = |on: bool| SetLaserRequest {
        on,
        set_id,
        subscan_index: plan.index,
    };
    let r = call_service(&shared.laser, laser(true), "the scanner's laser").await?;
    if !r.success {
        return Err(format!("the scanner's laser did not go on: {}", r.message));
    }
    let duration = line.last().map_or(0.0, |pt| pt.t);
    let timeout = shared.clock.scaled(duration, p.time_scale) * 3.0 + 30.0;
    // A silent link cancels the line (its frames may be lost with it).
    let lost = AtomicBool::new(false);
    let link = async {
        let silent = shared
            .arm
            .link_lost(Duration::from_secs_f64(p.link_timeout))
            .await;
        lost.store(true, Ordering::SeqCst);
        format!(
            "no joint state from the scanner arm for {:.1} s",
            silent.as_secs_f64()
        )
    };
    let moved = shared.arm.follow(line, &shared.clock, timeout, link).await;
    let off = call_service(&shared.laser, laser(false), "the scanner's laser").await;
    if lost.load(Ordering::SeqCst) {
        let why = match moved {
            Ok(f) => f.stopped.unwrap_or_default(),
            Err(e) => e,
        };
        return Err(format!(
            "{why}: the link to the scanner arm's driver is lost, the line was cancelled"
        ));
    }
    moved?;
    match off {
        Ok(r) if r.success => Ok(()),
        Ok(r) => Err(format!("the scanner's laser did not go off: {}", r.message)),
        Err(e) => Err(e),
    }
}
