//! The `scene_sim` node: the two robots, the scanner, the hand and the scene.
//!
//!   the hand moves through the scene on the way: a held object moves with
//!   it, an object it hits is recorded as a true collision and pushed aside;
//! - service `scanner/laser` (`SetLaser`): while the laser is on and the
//!   scanner arm follows a trajectory, a `StripeFrame` per camera period on
//!   `stripe_frames`;
//! - service `hand/command` (`HandCommand`): preshape, close, open; an
//!   object released off the table leaves the scene;
//! - `tactile` (`TactileState`): the finger sensors at every control period
//!   of the hand arm's motions (a guarded move is the coordinator's: it
//!   cancels the trajectory on the reading);
//! - service `~/inject_fault` (`InjectFault`): move, add or remove an object,
//!   tactile noise;
//! - `/robot_description` (`std_msgs/String`, transient local): the cell's
//!   URDF (both PUMA 560s from their DH parameters and joint limits, the
//!   scanner head, the hand);
//! - `/tf` (the arms' revolute joints) and `/tf_static` (the fixed ones):
//!   the transforms `robot_state_publisher` computes from that URDF and the
//!   joint states;
//! - `~/ground_truth` (`SceneObjects`) and `~/truth_log` (JSON in
//!   `std_msgs/String`: objects removed, true collisions (with their peak
//!   force in the physical world), released on the table, and the physical
//!   world's drops, moves, topples and falls): what really happened, for
//!   tests and benchmarks only.
//!
//! The work cell's interlock lives here, in one place: an arm may leave its
//! safe position only while the other is at its own.

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures::StreamExt;
use nalgebra::{Translation3, UnitQuaternion};
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{
    Iso3, SplitMix64, Superquadric, Vec3, iso_from_pose, pose_from_iso, pose_is_finite,
};
use retrieval_kit::log::Logger;
use retrieval_kit::node::{ActionServerOf, shutdown_signal};
use retrieval_kit::{RosNode, error, info, qos, warn};
use retrieval_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
};
use retrieval_msgs::geometry_msgs::{Transform, TransformStamped, Vector3};
use retrieval_msgs::msg::{SceneObject, SceneObjects, StripeFrame, TactileState};
use retrieval_msgs::rosgraph_msgs::Clock;
use retrieval_msgs::sensor_msgs::Image;
use retrieval_msgs::sensor_msgs::JointState;
use retrieval_msgs::srv::{
    HandCommand, HandCommandRequest, HandCommandResponse, InjectFault, InjectFaultRequest,
    InjectFaultResponse, SetLaser, SetLaserRequest, SetLaserResponse,
};
use retrieval_msgs::std_msgs::{Header, StringMsg};
use retrieval_msgs::tf2_msgs::TFMessage;
use retrieval_msgs::trajectory_msgs::JointTrajectoryPoint;
use ros2_client::action::GoalEndStatus;
use ros2_client::dds::Publisher;
use scene_sim::Params;
use scene_sim::hand_sim::{HandState, Layout, Touch};
use scene_sim::physics::Physics;
use scene_sim::robot_description::{self, RobotDescription};
use scene_sim::scanner_arm::ScannerArm;
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::StripeRenderer;

mod world_file;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Scanner,
    Hand,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Self::Scanner => "scanner",
            Self::Hand => "hand",
        }
    }
}

/// The truth log as written to `truth_file` and `~/truth_log`: the objects
/// on the table, those removed, and the contacts with objects other than the
/// target (true collisions) and with the target, each with its phase.
#[derive(Debug, serde::Serialize)]
struct TruthFile {
    objects: Vec<TruthObject>,
    removed: Vec<u32>,
    collisions: Vec<TruthEntry>,
    target_contacts: Vec<TruthEntry>,
    released_on_table: Vec<u32>,
    held: Option<u32>,
    /// Physics only: held objects that left the hand before it opened.
    dropped: Vec<TruthEntry>,
    /// Objects (other than the held one) a hand motion displaced by more than `physics.moved_threshold`.
    moved: Vec<TruthMove>,
    /// Objects a hand motion tilted by more than `physics.topple_angle`.
    toppled: Vec<TruthMove>,
    /// Objects that fell off the table without being released over the drop-off.
    fell_off: Vec<TruthEntry>,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct TruthMove {
    object: u32,
    during: String,
    /// Displacement of the centre, metres.
    distance: f64,
    /// Change of tilt, radians.
    tilt: f64,
    /// When the motion ended, the cell's time (`/clock`), seconds.
    #[serde(default)]
    at: f64,
}

#[derive(Debug, serde::Serialize)]
struct TruthObject {
    id: u32,
    name: String,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct TruthEntry {
    object: u32,
    during: String,
    /// Physics only, for contacts: the peak contact force, newtons.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    force: Option<f64>,
    /// For contacts: the spans of the cell's time (`/clock`, seconds) it
    /// lasted, a new one when it starts again after `EPISODE_GAP` without
    /// (so a contact is paired with the motion that made it, e.g. a push).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    episodes: Vec<[f64; 2]>,
}

/// Seconds without a contact that end its episode.
const EPISODE_GAP: f64 = 0.25;

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct TruthLog {
    removed: Vec<u32>,
    collisions: Vec<TruthEntry>,
    target_contacts: Vec<TruthEntry>,
    released_on_table: Vec<u32>,
    dropped: Vec<(u32, String)>,
    moved: Vec<TruthMove>,
    toppled: Vec<TruthMove>,
    fell_off: Vec<(u32, String)>,
}

struct World {
    objects: Vec<WorldObject>,
    plane_z: f64,
    scanner: ScannerArm,
    hand_arm: ScannerArm,
    hand: HandState,
    rng: SplitMix64,
    tactile_noise: f64,
    log: TruthLog,
    next_id: u32,
    /// The physical world, when `physics.enabled`.
    physics: Option<Physics>,
    /// The laser, while it is on.
    laser: Option<Laser>,
}

/// The laser switched on for a subscan: what its frames are stamped with.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct Laser {
    set_id: u32,
    subscan_index: u32,
    frames: u32,
}

impl World {
    fn arm(&mut self, w: Which) -> &mut ScannerArm {
        match w {
            Which::Scanner => &mut self.scanner,
            Which::Hand => &mut self.hand_arm,
        }
    }
    /// Within 1 mrad of the safe joints on every joint (a driver's joint
    /// states at rest are that close).
    fn at_safe(arm: &ScannerArm) -> bool {
        arm.joints
            .iter()
            .zip(&arm.safe_joints)
            .all(|(a, b)| (a - b).abs() < 1e-3)
    }
}

struct Shared {
    world: Mutex<World>,
    /// The cell's URDF, from which /tf and /tf_static are computed.
    description: RobotDescription,
    /// The arms' joint names, in [`Which`] order.
    joint_names: [[String; 6]; 2],
    /// The arms' joint states, `None` for an arm another driver moves
    /// (`external_hand_arm`).
    joint_states: [Option<Publisher<JointState>>; 2],
    busy: [AtomicBool; 2],
    params: Params,
    renderer: StripeRenderer,
    frames: Publisher<StripeFrame>,
    tf: Publisher<TFMessage>,
    tactile: Publisher<TactileState>,
    truth: Publisher<SceneObjects>,
    truth_log: Publisher<StringMsg>,
    logger: Logger,
    /// The world on disk (`world_file`).
    world_file: world_file::WorldFile,
    /// A failed write of it was logged.
    world_file_warned: AtomicBool,
}

/// Writes the world to `world_file` (during a motion: when due); a failure
/// is logged once.
fn keep_world(shared: &Shared, w: &World, in_motion: bool) {
    let saved = if in_motion {
        shared.world_file.save_in_motion(w, &shared.params)
    } else {
        shared.world_file.save(w, &shared.params)
    };
    if let Err(e) = saved
        && !shared.world_file_warned.swap(true, Ordering::SeqCst)
    {
        warn!(
            shared.logger,
            "cannot keep the world in world_file: {e} (a restarted simulator would not find it)"
        );
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("scene_sim") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [scene_sim]: cannot start: {e}");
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

fn arm_from(
    base: &[f64],
    tool: f64,
    safe: &[f64],
    margin: f64,
    what: &str,
) -> Result<ScannerArm, String> {
    ScannerArm::new(
        [base[0], base[1], base[2], base[3]],
        tool,
        Vec3::new(safe[0], safe[1], safe[2]),
        margin,
    )
    .map_err(|e| format!("{what}: {e}"))
}

fn load_world(p: &Params) -> Result<World, String> {
    let path = p.scene_path(retrieval_kit::node::default_config_dir().as_deref());
    let scene = SceneFile::load(&path).map_err(|e| e.to_string())?;
    let objects = scene.objects().map_err(|e| e.to_string())?;
    let scanner = arm_from(
        &p.scanner_arm_base,
        p.scanner_tool_length,
        &p.scanner_safe_position,
        p.wrist_margin,
        "scanner arm",
    )?;
    let hand_arm = arm_from(
        &p.hand_arm_base,
        0.0,
        &p.hand_safe_position,
        p.wrist_margin,
        "hand arm",
    )?;
    #[allow(clippy::cast_sign_loss)]
    let rng = SplitMix64::new(p.seed as u64);
    #[allow(clippy::cast_possible_truncation)]
    let next_id = objects.len() as u32 + 1;
    let physics = if p.physics.enabled {
        let ext = [
            p.table_extent[0],
            p.table_extent[1],
            p.table_extent[2],
            p.table_extent[3],
        ];
        let mut physics = Physics::for_scene(
            &scene,
            &objects,
            ext,
            p.hand.clone(),
            &hand_arm.tool_pose(),
            p.physics.clone(),
        )?;
        physics.attach_arm(&hand_arm.arm.link_poses(&hand_arm.joints));
        physics.settle(p.physics.settle_time);
        Some(physics)
    } else {
        None
    };
    Ok(World {
        objects,
        plane_z: scene.support_plane_z,
        scanner,
        hand_arm,
        hand: HandState::new(p.hand.clone()),
        rng,
        tactile_noise: 0.0,
        log: TruthLog::default(),
        next_id,
        physics,
        laser: None,
    })
}

/// Copies the bodies' poses into the objects the renderer draws; objects
/// fallen off the table leave the scene: removed when the hand released
/// them there (`released`), else logged as fallen off.
fn sync_physics(w: &mut World, released: Option<u32>, during: &str) {
    let Some(ph) = w.physics.as_mut() else { return };
    for (id, pose) in ph.poses() {
        // 0.2 m below the table top: off the table, falling.
        if pose.translation.z < w.plane_z - 0.2 {
            ph.remove_object(id);
            if released == Some(id) {
                w.log.removed.push(id);
            } else {
                w.log.fell_off.push((id, during.to_string()));
            }
            w.objects.retain(|o| o.id != id);
        } else if let Some(o) = w.objects.iter_mut().find(|o| o.id == id) {
            o.sq.world_from_object = pose;
        }
    }
}

/// The objects' poses before a hand motion.
fn snapshot(w: &World) -> Vec<(u32, Iso3)> {
    w.objects
        .iter()
        .map(|o| (o.id, o.sq.world_from_object))
        .collect()
}

/// Logs the objects other than the held one that the motion since `before`
/// moved or toppled.
/// Logs the objects (the held one aside) a hand motion moved or toppled;
/// the one the hand let go of onto the table (`released`) is marked so.
fn note_motion(
    w: &mut World,
    before: &[(u32, Iso3)],
    during: &str,
    released: Option<u32>,
    p: &Params,
) {
    if w.physics.is_none() {
        return;
    }
    let held = w.hand.held.map(|h| h.0);
    let up = |i: &Iso3| i.rotation * Vec3::z();
    for o in &w.objects {
        if Some(o.id) == held {
            continue;
        }
        let Some((_, b)) = before.iter().find(|(id, _)| *id == o.id) else {
            continue;
        };
        let now = o.sq.world_from_object;
        let distance = (now.translation.vector - b.translation.vector).norm();
        let tilt = up(&now).dot(&up(b)).clamp(-1.0, 1.0).acos();
        let entry = TruthMove {
            object: o.id,
            during: if Some(o.id) == released {
                format!("{during}, released")
            } else {
                during.to_string()
            },
            distance,
            tilt,
            #[allow(clippy::cast_precision_loss)]
            at: retrieval_msgs::clock_nanos() as f64 * 1e-9,
        };
        if tilt > p.physics.topple_angle {
            w.log.toppled.push(entry);
        } else if distance > p.physics.moved_threshold {
            w.log.moved.push(entry);
        }
    }
}

/// The simulated time: it starts at the wall-clock time of the simulator's
/// start and runs `time_scale` times faster, the pace of the simulated arms.
/// Every stamp of the simulator and `/clock` read it. A simulator that
/// resumes a saved world goes on with the clock of the one before (the time
/// it was down included), so the cell's time never runs backwards.
#[derive(Debug)]
struct SimClock {
    start_wall: std::time::Instant,
    start_nanos: i64,
    scale: f64,
    /// The wall-clock time (ns since the epoch) at which the simulated time
    /// was `epoch.1`, at `epoch.2` times the wall clock's pace since.
    epoch: (i64, i64, f64),
}

impl SimClock {
    fn new(scale: f64) -> Self {
        let now = ros2_client::builtin_interfaces::Time::now().to_nanos();
        Self {
            start_wall: std::time::Instant::now(),
            start_nanos: now,
            scale,
            epoch: (now, now, scale),
        }
    }

    /// The clock of a simulator before this one (`epoch`, as saved), now
    /// running at `scale`.
    fn continuing(epoch: (i64, i64, f64), scale: f64) -> Self {
        let now = ros2_client::builtin_interfaces::Time::now().to_nanos();
        #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
        let since = ((now - epoch.0).max(0) as f64 * epoch.2) as i64;
        let start_nanos = epoch.1.saturating_add(since);
        Self {
            start_wall: std::time::Instant::now(),
            start_nanos,
            scale,
            epoch: (now, start_nanos, scale),
        }
    }

    fn now_nanos(&self) -> i64 {
        #[allow(clippy::cast_possible_truncation)]
        let elapsed = (self.start_wall.elapsed().as_secs_f64() * self.scale * 1e9) as i64;
        self.start_nanos.saturating_add(elapsed)
    }
}

async fn run(node: &mut RosNode<Params>) -> Result<(), String> {
    let params = node.params.get();
    // The simulator keeps the cell's clock: its stamps and /clock.
    // A simulator started again (killed, respawned) finds the world it
    // left, and goes on with its clock.
    let saved = world_file::load(&params)?;
    let sim_clock = Arc::new(
        match saved.as_ref().and_then(world_file::SavedWorld::clock) {
            Some(epoch) => SimClock::continuing(epoch, params.time_scale),
            None => SimClock::new(params.time_scale),
        },
    );
    {
        let c = Arc::clone(&sim_clock);
        retrieval_msgs::set_clock(move || c.now_nanos());
    }
    let mut world = load_world(&params)?;
    let placed = snapshot(&world);
    sync_physics(&mut world, None, "settling");
    let settled = placed
        .iter()
        .zip(&world.objects)
        .map(|((_, a), o)| {
            (o.sq.world_from_object.translation.vector - a.translation.vector).norm()
        })
        .fold(0.0, f64::max);
    info!(
        node.logger,
        "scene {:?}: {} objects on the plane z = {:.3} m{}; both arms at their safe positions",
        params.scene_file,
        world.objects.len(),
        world.plane_z,
        if world.physics.is_some() {
            format!(
                ", settled under gravity (largest shift {:.1} mm)",
                settled * 1e3
            )
        } else {
            " (geometric world: physics.enabled is false)".to_string()
        }
    );
    if let Some(saved) = &saved {
        let summary = world_file::resume(saved, &mut world, &params)?;
        sync_physics(&mut world, None, "resuming");
        info!(node.logger, "{summary}");
    }
    let e = |e: retrieval_kit::NodeError| e.to_string();
    let frames = node
        .publisher::<StripeFrame>("stripe_frames", qos::sensor_stream())
        .map_err(e)?;
    let tf = node
        .publisher::<TFMessage>("/tf", qos::commands())
        .map_err(e)?;
    let tactile = node
        .publisher::<TactileState>("tactile", qos::sensor_stream())
        .map_err(e)?;
    let truth = node
        .publisher::<SceneObjects>("~/ground_truth", qos::results())
        .map_err(e)?;
    let truth_log = node
        .publisher::<StringMsg>("~/truth_log", qos::results())
        .map_err(e)?;
    let description = RobotDescription::cell(
        &params.world_frame,
        &world.scanner.arm,
        &world.hand_arm.arm,
        &params.hand,
    );
    let robot_description = node
        .publisher::<StringMsg>("/robot_description", qos::results())
        .map_err(e)?;
    robot_description
        .publish(StringMsg {
            data: description.urdf(),
        })
        .map_err(|err| format!("/robot_description: {err:?}"))?;
    let tf_static = node
        .publisher::<TFMessage>("/tf_static", qos::results())
        .map_err(e)?;
    {
        let (_, fixed) = description.transforms(&[world.scanner.joints, world.hand_arm.joints]);
        let transforms = fixed
            .iter()
            .map(|(parent, child, t)| transform(t, parent, child))
            .collect();
        tf_static
            .publish(TFMessage { transforms })
            .map_err(|err| format!("/tf_static: {err:?}"))?;
    }
    let external = params.external_hand_arm;
    let joint_states = [
        Some(
            node.publisher::<JointState>("scanner_arm/joint_states", qos::commands())
                .map_err(e)?,
        ),
        if external {
            None
        } else {
            Some(
                node.publisher::<JointState>("hand_arm/joint_states", qos::commands())
                    .map_err(e)?,
            )
        },
    ];
    let mut trajectory_actions = vec![(
        Which::Scanner,
        Arc::new(
            node.action_server::<FollowJointTrajectory>("scanner_arm/follow_joint_trajectory")
                .map_err(e)?,
        ),
    )];
    let external_states = if external {
        Some(
            node.subscription::<JointState>("hand_arm/joint_states", qos::commands())
                .map_err(e)?,
        )
    } else {
        trajectory_actions.push((
            Which::Hand,
            Arc::new(
                node.action_server::<FollowJointTrajectory>("hand_arm/follow_joint_trajectory")
                    .map_err(e)?,
            ),
        ));
        None
    };
    let laser_srv = node.server::<SetLaser>("scanner/laser").map_err(e)?;
    let hand_srv = node.server::<HandCommand>("hand/command").map_err(e)?;
    let fault_srv = node.server::<InjectFault>("~/inject_fault").map_err(e)?;
    let shared = Arc::new(Shared {
        renderer: StripeRenderer::new(params.scanner.clone(), params.noise.clone()),
        world: Mutex::new(world),
        description,
        joint_names: [
            robot_description::joint_names(robot_description::ARMS[0]),
            robot_description::joint_names(robot_description::ARMS[1]),
        ],
        joint_states,
        busy: [AtomicBool::new(false), AtomicBool::new(false)],
        params: params.clone(),
        frames,
        tf,
        tactile,
        truth,
        truth_log,
        logger: node.logger.clone(),
        world_file: world_file::WorldFile::new(&params, sim_clock.epoch),
        world_file_warned: AtomicBool::new(false),
    });
    publish_truth(&shared);
    // Counters of the undecodable requests and goals, on /diagnostics.
    let health = node.health().map_err(e)?;
    for (which, action) in trajectory_actions {
        let (shared, health) = (Arc::clone(&shared), Arc::clone(&health));
        tokio::spawn(async move { serve_trajectories(which, action, shared, health).await });
    }
    if let Some(sub) = external_states {
        info!(
            shared.logger,
            "the hand arm is driven by another driver: following its joint states ({:?})",
            shared.params.hand_joints
        );
        let shared = Arc::clone(&shared);
        tokio::spawn(async move { follow_external_hand(sub, shared).await });
    }
    // The robot description and the static transforms stay with the node
    // (transient local: late subscribers get them).
    let _keep = (robot_description, tf_static);
    let mut hand_requests = Box::pin(hand_srv.receive_request_stream());
    let mut fault_requests = Box::pin(fault_srv.receive_request_stream());
    let mut laser_requests = Box::pin(laser_srv.receive_request_stream());
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    if params.clock_rate_hz > 0.0 {
        let clock_pub = node.publisher::<Clock>("/clock", qos::clock()).map_err(e)?;
        let period = Duration::from_secs_f64(1.0 / params.clock_rate_hz);
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            loop {
                tick.tick().await;
                let clock =
                    retrieval_msgs::builtin_interfaces::Time::from_nanos(sim_clock.now_nanos());
                let _ = clock_pub.publish(Clock { clock });
            }
        });
    }
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / params.tf_rate_hz));
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tick.tick() => publish_tf(&shared),
            req = hand_requests.next() => {
                let Some(req) = req else { continue };
                let Some((id, req)) = health.decoded("hand/command", "request", req) else { continue };
                let resp = hand_command(&shared, &req);
                let _ = hand_srv.async_send_response(id, resp).await;
            }
            req = laser_requests.next() => {
                let Some(req) = req else { continue };
                let Some((id, req)) = health.decoded("scanner/laser", "request", req) else { continue };
                let resp = set_laser(&shared, &req);
                info!(shared.logger, "scanner/laser: {}", resp.message);
                let _ = laser_srv.async_send_response(id, resp).await;
            }
            req = fault_requests.next() => {
                let Some(req) = req else { continue };
                let Some((id, req)) = health.decoded("inject_fault", "request", req) else { continue };
                let resp = inject_fault(&shared, &req);
                info!(shared.logger, "inject_fault: {}", resp.message);
                let _ = fault_srv.async_send_response(id, resp).await;
            }
        }
    }
    Ok(())
}

async fn serve_trajectories(
    which: Which,
    action: Arc<ActionServerOf<FollowJointTrajectory>>,
    shared: Arc<Shared>,
    health: Arc<retrieval_kit::diagnostics::Health>,
) {
    let k = which as usize;
    let input = format!("{}_arm/follow_joint_trajectory", which.name());
    loop {
        let Some(handle) = health.decoded(&input, "goal", action.receive_new_goal().await) else {
            continue;
        };
        let Some(goal) = action.get_new_goal(handle.clone()) else {
            continue;
        };
        if shared.busy[k].swap(true, Ordering::SeqCst) {
            warn!(
                shared.logger,
                "{} arm trajectory rejected: the arm is already moving",
                which.name()
            );
            let _ = action.reject_goal(handle).await;
            continue;
        }
        let (action, shared) = (Arc::clone(&action), Arc::clone(&shared));
        tokio::spawn(async move {
            let Ok(accepted) = action.accept_goal(handle).await else {
                shared.busy[k].store(false, Ordering::SeqCst);
                return;
            };
            let Ok(executing) = action.start_executing_goal(accepted).await else {
                shared.busy[k].store(false, Ordering::SeqCst);
                return;
            };
            let (status, result) =
                follow_trajectory(which, &action, &executing, &goal, &shared).await;
            shared.busy[k].store(false, Ordering::SeqCst);
            if result.error_code != FollowJointTrajectoryResult::SUCCESSFUL {
                warn!(
                    shared.logger,
                    "{} arm trajectory failed (error code {}): {}",
                    which.name(),
                    result.error_code,
                    result.error_string
                );
            }
            let sent = tokio::time::timeout(
                Duration::from_secs(10),
                action.send_result_response(executing, status, result),
            )
            .await;
            if !matches!(sent, Ok(Ok(()))) {
                warn!(
                    shared.logger,
                    "the result of a {} arm trajectory was not collected",
                    which.name()
                );
            }
        });
    }
}

fn trajectory_point(q: &[f64; 6], v: &[f64; 6], a: &[f64; 6], t: f64) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: q.to_vec(),
        velocities: v.to_vec(),
        accelerations: a.to_vec(),
        effort: Vec::new(),
        time_from_start: retrieval_msgs::builtin_interfaces::Duration::from_secs_f64(t),
    }
}

/// Follows a checked joint trajectory at the hand arm's control rate in
/// simulated time. The arms are position controlled and kinematic: the
/// actual state is the desired one, so path and goal tolerances hold (the
/// feedback's error is zero); with the hand arm, the hand moves through the
/// world on the way (contacts, a held object, the physical world's steps).
#[allow(clippy::too_many_lines)]
async fn follow_trajectory(
    which: Which,
    action: &ActionServerOf<FollowJointTrajectory>,
    executing: &ros2_client::action::ExecutingGoalHandle<FollowJointTrajectoryGoal>,
    goal: &FollowJointTrajectoryGoal,
    shared: &Shared,
) -> (GoalEndStatus, FollowJointTrajectoryResult) {
    let p = &shared.params;
    let k = which as usize;
    let names = &shared.joint_names[k];
    let fail = |code: i32, reason: String| {
        (
            GoalEndStatus::Aborted,
            FollowJointTrajectoryResult {
                error_code: code,
                error_string: reason,
            },
        )
    };
    // A stamp in the future is waited for; one in the past counts the
    // trajectory from it.
    let stamp = goal.trajectory.header.stamp.to_nanos();
    let now = retrieval_msgs::clock_nanos();
    #[allow(clippy::cast_precision_loss)]
    let elapsed = if stamp == 0 {
        0.0
    } else {
        (now - stamp) as f64 * 1e-9
    };
    let plan = match scene_sim::trajectory::check(goal, names, elapsed.max(0.0)) {
        Ok(plan) => plan,
        Err(refusal) => return fail(refusal.code, refusal.reason),
    };
    if elapsed < 0.0 {
        tokio::time::sleep(Duration::from_secs_f64(-elapsed / p.time_scale)).await;
    }
    let (start, before) = match shared.world.lock() {
        Ok(mut w) => {
            if let Err(why) = interlock(&w, which) {
                return fail(FollowJointTrajectoryResult::INVALID_GOAL, why);
            }
            (w.arm(which).joints, snapshot(&w))
        }
        Err(_) => {
            return fail(
                FollowJointTrajectoryResult::INVALID_GOAL,
                "simulator state poisoned".into(),
            );
        }
    };
    let end = plan.points.last().map_or(0.0, |pt| pt.t);
    // The scanner's controller runs at the camera's rate (a frame per
    // period while the laser is on), the hand arm's at `hand_rate_hz`.
    let dt = match which {
        Which::Scanner => 1.0 / p.camera_rate_hz,
        Which::Hand => 1.0 / p.hand_rate_hz,
    };
    // Periods to the end; the last may be short. A trajectory that ends at
    // a whole number of periods takes that many (no extra period for the
    // rounding of end / dt).
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = ((end / dt - 1e-9).ceil().max(0.0) as usize).max(1);
    let zero = [0.0; 6];
    if which == Which::Scanner {
        // The first frame where the trajectory starts (a point at time 0 is reached at once).
        let (q, _, _) = scene_sim::trajectory::sample(&plan, &start, 0.0);
        take_frame(shared, &q);
    }
    let mut deadline = tokio::time::Instant::now();
    // The first outer contact of this trajectory (period, tool position,
    // force): how far the hand went on after it is logged when a guard
    // cancels the trajectory.
    let mut first_contact: Option<(usize, Vec3, f64)> = None;
    for step in 1..=steps {
        #[allow(clippy::cast_precision_loss)]
        let t = (step as f64 * dt).min(end);
        let (q, v, a) = scene_sim::trajectory::sample(&plan, &start, t);
        match which {
            Which::Scanner => take_frame(shared, &q),
            Which::Hand => {
                if let Ok(mut w) = shared.world.lock() {
                    w.hand_arm.joints = q;
                    let tool = w.hand_arm.tool_pose();
                    let touch = hand_step(shared, &mut w, &tool, "trajectory", dt);
                    let peak = touch.outer.iter().copied().fold(0.0, f64::max);
                    if first_contact.is_none() && peak >= p.contact_stop_force {
                        first_contact = Some((step, tool.translation.vector, peak));
                    }
                    let noise = w.tactile_noise;
                    let msg = tactile_message(&touch, noise, &mut w.rng);
                    keep_world(shared, &w, true);
                    let _ = shared.tactile.publish(msg);
                }
            }
        }
        if step % 5 == 0 {
            publish_tf(shared);
        }
        if step % 10 == 0 || step == steps {
            let desired = trajectory_point(&q, &v, &a, t);
            let fb = FollowJointTrajectoryFeedback {
                header: Header::now(""),
                joint_names: names.to_vec(),
                actual: desired.clone(),
                error: trajectory_point(&zero, &zero, &zero, t),
                desired,
                ..Default::default()
            };
            let _ = action.publish_feedback(executing.clone(), fb).await;
        }
        deadline += Duration::from_secs_f64(dt / p.time_scale);
        tokio::select! {
            () = tokio::time::sleep_until(deadline) => {}
            cancel = action.receive_cancel_request() => {
                if let Ok(cancel) = cancel
                    && cancel.contains_goal(&executing.goal_id()) {
                    let _ = action
                        .respond_to_cancel_requests(&cancel, std::iter::once(executing.goal_id()))
                        .await;
                    publish_tf(shared);
                    if which == Which::Hand {
                        if let Ok(mut w) = shared.world.lock() {
                            note_motion(&mut w, &before, "trajectory", None, p);
                            if let Some((at, position, force)) = first_contact {
                                let on = (w.hand_arm.tool_pose().translation.vector - position).norm();
                                info!(
                                    shared.logger,
                                    "hand arm trajectory canceled {} control periods ({:.1} mm) after its first outer contact ({force:.2} N)",
                                    step - at,
                                    on * 1e3
                                );
                            }
                        }
                        publish_truth(shared);
                    } else if let Ok(w) = shared.world.lock() {
                        keep_world(shared, &w, false);
                    }
                    return (
                        GoalEndStatus::Canceled,
                        FollowJointTrajectoryResult {
                            error_code: FollowJointTrajectoryResult::SUCCESSFUL,
                            error_string: format!("canceled at {t:.3} s of {end:.3} s"),
                        },
                    );
                }
            }
        }
    }
    publish_tf(shared);
    if which == Which::Hand {
        if let Ok(mut w) = shared.world.lock() {
            note_motion(&mut w, &before, "trajectory", None, p);
        }
        publish_truth(shared);
    } else if let Ok(w) = shared.world.lock() {
        // Where the scanner stopped, before the result says so (a simulator
        // started again finds it there, at its safe position say).
        keep_world(shared, &w, false);
    }
    (
        GoalEndStatus::Succeeded,
        FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::SUCCESSFUL,
            error_string: String::new(),
        },
    )
}

/// The hand arm as another driver moves it (`external_hand_arm`): each of
/// its joint states moves the hand through the scene over the time since the
/// one before (their stamps); the tactile sensors read after each one,
/// moving or at rest (they stream at the driver's rate); when the arm comes
/// to rest the motion's moved and toppled objects are logged.
async fn follow_external_hand(sub: ros2_client::Subscription<JointState>, shared: Arc<Shared>) {
    let p = &shared.params;
    let names: [String; 6] =
        std::array::from_fn(|k| p.hand_joints.get(k).cloned().unwrap_or_default());
    let mut last_stamp: Option<i64> = None;
    let mut motion_start: Option<Vec<(u32, Iso3)>> = None;
    let mut warned = false;
    let mut stream = Box::pin(sub.async_stream());
    while let Some(item) = stream.next().await {
        let Ok((msg, _)) = item else { continue };
        let Some(q) = arm_client::positions_of(&msg, &names) else {
            if !warned {
                warned = true;
                warn!(
                    shared.logger,
                    "a joint state of the hand arm without finite positions of {names:?} (it has {:?}): ignored",
                    msg.name
                );
            }
            continue;
        };
        let stamp = msg.header.stamp.to_nanos();
        if last_stamp.is_some_and(|t| stamp != 0 && stamp < t) {
            // Older than one already followed: the arm was past it.
            continue;
        }
        #[allow(clippy::cast_precision_loss)]
        let dt = match last_stamp {
            Some(t) if stamp > t => ((stamp - t) as f64 * 1e-9).min(0.2),
            _ => 1.0 / p.hand_rate_hz,
        };
        last_stamp = Some(stamp);
        let Ok(mut w) = shared.world.lock() else {
            continue;
        };
        let moved = w
            .hand_arm
            .joints
            .iter()
            .zip(&q)
            .any(|(a, b)| (a - b).abs() > 1e-9);
        if moved {
            if motion_start.is_none() {
                motion_start = Some(snapshot(&w));
            }
            w.hand_arm.joints = q;
            let tool = w.hand_arm.tool_pose();
            let touch = hand_step(&shared, &mut w, &tool, "trajectory", dt);
            let noise = w.tactile_noise;
            let reading = tactile_message(&touch, noise, &mut w.rng);
            keep_world(&shared, &w, true);
            drop(w);
            let _ = shared.tactile.publish(reading);
        } else {
            let tool = w.hand_arm.tool_pose();
            let touch = match w.physics.as_ref() {
                Some(ph) => ph.touch(),
                None => w.hand.touch(&w.objects, w.plane_z, &tool),
            };
            let noise = w.tactile_noise;
            let reading = tactile_message(&touch, noise, &mut w.rng);
            let rested = motion_start.take();
            if let Some(before) = &rested {
                note_motion(&mut w, before, "trajectory", None, p);
            }
            drop(w);
            let _ = shared.tactile.publish(reading);
            if rested.is_some() {
                publish_truth(&shared);
            }
        }
    }
}

/// Switches the laser and keeps the world on disk, under one lock (the
/// file holds the instant the answer tells of).
fn set_laser(shared: &Shared, req: &SetLaserRequest) -> SetLaserResponse {
    let Ok(mut w) = shared.world.lock() else {
        return SetLaserResponse {
            success: false,
            message: "simulator state poisoned".into(),
            frames_published: 0,
        };
    };
    let resp = switch_laser(&mut w, req);
    keep_world(shared, &w, false);
    resp
}

/// Switches the laser: on for a subscan (the frames' stamps), off with the
/// count of frames it sent.
fn switch_laser(w: &mut World, req: &SetLaserRequest) -> SetLaserResponse {
    let before = w.laser.take();
    if req.on {
        w.laser = Some(Laser {
            set_id: req.set_id,
            subscan_index: req.subscan_index,
            frames: 0,
        });
        SetLaserResponse {
            success: true,
            message: format!(
                "laser on for set {} subscan {}",
                req.set_id, req.subscan_index
            ),
            frames_published: 0,
        }
    } else {
        let frames = before.map_or(0, |l| l.frames);
        SetLaserResponse {
            success: true,
            message: match before {
                Some(l) => format!(
                    "laser off after {frames} frames of set {} subscan {}",
                    l.set_id, l.subscan_index
                ),
                None => "laser off (it was off)".into(),
            },
            frames_published: frames,
        }
    }
}

/// Moves the scanner arm to `q` and, while the laser is on, takes a camera
/// frame there and sends it (unless the noise model drops it).
fn take_frame(shared: &Shared, q: &retrieval_geometry::puma560::Joints) {
    let p = &shared.params;
    let (img, world_from_head, laser) = {
        let Ok(mut w) = shared.world.lock() else {
            return;
        };
        w.scanner.joints = *q;
        keep_world(shared, &w, true);
        let Some(laser) = w.laser else { return };
        let world_from_head = w.scanner.tool_pose() * ScannerHead::tool_from_head();
        let World {
            objects,
            plane_z,
            rng,
            laser: on,
            ..
        } = &mut *w;
        let img = shared
            .renderer
            .render(objects, *plane_z, &world_from_head, rng);
        if let Some(on) = on.as_mut() {
            on.frames += 1;
        }
        if rng.uniform() < p.noise.frame_drop_probability {
            return;
        }
        // `laser` is the state before this frame: its count is the frame's index.
        (img, world_from_head, laser)
    };
    let cam = shared.renderer.camera();
    #[allow(clippy::cast_possible_truncation)]
    let msg = StripeFrame {
        header: Header::now("scanner_head"),
        set_id: laser.set_id,
        subscan_index: laser.subscan_index,
        frame_index: laser.frames,
        image: Image {
            header: Header::now("scanner_head"),
            height: cam.rows as u32,
            width: cam.width as u32,
            encoding: "mono8".into(),
            is_bigendian: 0,
            step: cam.width as u32,
            data: img,
        },
        world_from_scanner: pose_from_iso(&world_from_head),
    };
    let _ = shared.frames.publish(msg);
}

fn object_message(o: &WorldObject) -> SceneObject {
    SceneObject {
        fit_quality: 1.0,
        ..retrieval_geometry::scene_object(
            o.id,
            SceneObject::STATUS_FITTED,
            &o.sq.params(),
            o.sq.world_aabb(),
        )
    }
}

fn publish_truth(shared: &Shared) {
    let Ok(w) = shared.world.lock() else { return };
    let scene = SceneObjects {
        header: Header::now(&shared.params.world_frame),
        set_id: 0,
        support_plane_z: w.plane_z,
        objects: w.objects.iter().map(object_message).collect(),
        culled: Vec::new(),
        // The truth's highest surface: the tallest object's top.
        highest_surface: w
            .objects
            .iter()
            .map(|o| o.sq.world_aabb().1.z - w.plane_z)
            .fold(0.0, f64::max),
    };
    let entry = |(id, during): &(u32, String)| TruthEntry {
        object: *id,
        during: during.clone(),
        force: None,
        episodes: Vec::new(),
    };
    let truth = TruthFile {
        objects: w
            .objects
            .iter()
            .map(|o| TruthObject {
                id: o.id,
                name: o.name.clone(),
            })
            .collect(),
        removed: w.log.removed.clone(),
        collisions: w.log.collisions.clone(),
        target_contacts: w.log.target_contacts.clone(),
        released_on_table: w.log.released_on_table.clone(),
        held: w.hand.held.map(|h| h.0),
        dropped: w.log.dropped.iter().map(entry).collect(),
        moved: w.log.moved.clone(),
        toppled: w.log.toppled.clone(),
        fell_off: w.log.fell_off.iter().map(entry).collect(),
    };
    let json = serde_json::to_string(&truth)
        .unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }).to_string());
    keep_world(shared, &w, false);
    drop(w);
    if !shared.params.truth_file.is_empty() {
        // Written whole to a temporary name, then renamed: a reader never sees half.
        let tmp = format!("{}.tmp", shared.params.truth_file);
        if std::fs::write(&tmp, &json).is_ok() {
            let _ = std::fs::rename(&tmp, &shared.params.truth_file);
        }
    }
    let _ = shared.truth.publish(scene);
    let _ = shared.truth_log.publish(StringMsg { data: json });
}

fn transform(parent_from_child: &Iso3, parent: &str, child: &str) -> TransformStamped {
    let p = pose_from_iso(parent_from_child);
    TransformStamped {
        header: Header::now(parent),
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 {
                x: p.position.x,
                y: p.position.y,
                z: p.position.z,
            },
            rotation: p.orientation,
        },
    }
}

fn publish_tf(shared: &Shared) {
    let q = {
        let Ok(w) = shared.world.lock() else { return };
        [w.scanner.joints, w.hand_arm.joints]
    };
    let (moving, _) = shared.description.transforms(&q);
    let transforms = moving
        .iter()
        .map(|(parent, child, t)| transform(t, parent, child))
        .collect();
    let _ = shared.tf.publish(TFMessage { transforms });
    for (k, publisher) in shared.joint_states.iter().enumerate() {
        let Some(publisher) = publisher else { continue };
        let _ = publisher.publish(JointState {
            header: Header::now(""),
            name: shared.joint_names[k].to_vec(),
            position: q[k].to_vec(),
            velocity: Vec::new(),
            effort: Vec::new(),
        });
    }
}

fn tactile_message(t: &Touch, noise: f64, rng: &mut SplitMix64) -> TactileState {
    let n = |v: f64, rng: &mut SplitMix64| {
        if noise > 0.0 {
            (v + noise * rng.gaussian()).abs()
        } else {
            v
        }
    };
    TactileState {
        header: Header::now("hand_tool"),
        outer_contacts: t.outer.iter().map(|v| n(*v, rng)).collect(),
        inner_contacts: t.inner.iter().map(|v| n(*v, rng)).collect(),
    }
}

/// Whether object `id` lies on the hand's axis (between the fingers, ahead
/// of the palm): the one being grasped.
fn on_axis(w: &World, tool: &Iso3, id: u32) -> bool {
    w.objects.iter().find(|o| o.id == id).is_some_and(|o| {
        (0..50).any(|k| {
            let p = tool
                .transform_point(&Vec3::new(0.0, 0.0, f64::from(k) * 0.01).into())
                .coords;
            o.sq.inside_outside(&p) < 1.0
        })
    })
}

fn physical_hand_step(
    shared: &Shared,
    w: &mut World,
    tool: &Iso3,
    during: &str,
    duration: f64,
) -> Touch {
    let threshold = shared.params.physics.collision_force;
    let Some(ph) = w.physics.as_mut() else {
        return Touch::default();
    };
    let held_before = ph.held();
    ph.move_arm(&w.hand_arm.arm.link_poses(&w.hand_arm.joints));
    let c = ph.advance(tool, duration);
    let held = ph.held();
    if let Some(lost) = c.lost {
        w.log.dropped.push((lost, during.to_string()));
        w.hand.held = None;
    }
    sync_physics(w, None, during);
    let mut hits: Vec<(u32, String, Option<f64>)> = Vec::new();
    for (id, f) in &c.robot {
        if *id != 0 && *f >= threshold {
            hits.push((*id, during.to_string(), Some(*f)));
        }
    }
    for (id, f) in &c.arm {
        if *id != 0 && *f >= threshold {
            hits.push((*id, format!("{during}, by the arm"), Some(*f)));
        }
    }
    for (id, f) in &c.carried {
        if *f >= threshold {
            hits.push((*id, format!("{during}, by the carried object"), Some(*f)));
        }
    }
    log_contacts(w, tool, hits, |id| {
        held_before == Some(id) || held == Some(id)
    });
    c.touch
}

/// Logs each `(object, during)` the robot pressed once, with the peak of its
/// force where the world gives one: a contact with the target (`is_target`,
/// or the object on the hand's axis), else a true collision.
fn log_contacts(
    w: &mut World,
    tool: &Iso3,
    hits: Vec<(u32, String, Option<f64>)>,
    is_target: impl Fn(u32) -> bool,
) {
    #[allow(clippy::cast_precision_loss)]
    let now = retrieval_msgs::clock_nanos() as f64 * 1e-9;
    for (object, during, force) in hits {
        let target = is_target(object) || on_axis(w, tool, object);
        let log = if target {
            &mut w.log.target_contacts
        } else {
            &mut w.log.collisions
        };
        match log
            .iter_mut()
            .find(|e| e.object == object && e.during == during)
        {
            Some(e) => {
                e.force = match (e.force, force) {
                    (Some(a), Some(b)) => Some(a.max(b)),
                    (a, b) => a.or(b),
                };
                match e.episodes.last_mut() {
                    Some(span) if now - span[1] <= EPISODE_GAP => span[1] = span[1].max(now),
                    _ => e.episodes.push([now, now]),
                }
            }
            None => log.push(TruthEntry {
                object,
                during,
                force,
                episodes: vec![[now, now]],
            }),
        }
    }
}

/// The interlock: `which` may leave its safe position only while the other arm is at its own.
fn interlock(w: &World, which: Which) -> Result<(), String> {
    let (other, name) = match which {
        Which::Scanner => (&w.hand_arm, "hand"),
        Which::Hand => (&w.scanner, "scanner"),
    };
    if World::at_safe(other) {
        Ok(())
    } else {
        Err(format!(
            "interlock: the {name} arm is out of its safe position"
        ))
    }
}

/// The hand moves to `tool` over `duration` simulated seconds. With physics
/// the world steps: what the robot or the object it carries presses harder
/// than `physics.collision_force` is a true collision (or a contact with the
/// target), a held object that leaves the hand is dropped. Without, the held
/// object moves with the hand; an outer contact with another object is a
/// true collision: recorded, and the object is pushed away from the hand.
fn hand_step(shared: &Shared, w: &mut World, tool: &Iso3, during: &str, duration: f64) -> Touch {
    if w.physics.is_some() {
        return physical_hand_step(shared, w, tool, during, duration);
    }
    if let Some((id, tool_from_object)) = w.hand.held
        && let Some(o) = w.objects.iter_mut().find(|o| o.id == id)
    {
        o.sq.world_from_object = tool * tool_from_object;
    }
    let touch = w.hand.touch(&w.objects, w.plane_z, tool);
    if touch
        .outer
        .iter()
        .any(|f| *f >= shared.params.contact_stop_force)
    {
        // The object on the hand's axis (between the fingers, ahead of the
        // palm) is the one being grasped: touching it is a failed grasp, not
        // a collision with a non-target object.
        let touched: Vec<u32> = touch
            .outer_objects
            .iter()
            .copied()
            .filter(|id| *id != 0)
            .collect();
        let hits = touched
            .iter()
            .map(|id| (*id, during.to_string(), None))
            .collect();
        log_contacts(w, tool, hits, |_| false);
        for id in &touched {
            if let Some(o) = w.objects.iter_mut().find(|o| o.id == *id) {
                let c = o.sq.world_from_object.translation.vector;
                let away = Vec3::new(c.x - tool.translation.x, c.y - tool.translation.y, 0.0)
                    .try_normalize(1e-9)
                    .unwrap_or(Vec3::x());
                o.sq.world_from_object.translation.vector += away * 0.01;
            }
        }
    }
    touch
}

fn hand_command(shared: &Shared, req: &HandCommandRequest) -> HandCommandResponse {
    let p = &shared.params;
    let Ok(mut w) = shared.world.lock() else {
        return HandCommandResponse {
            success: false,
            message: "simulator state poisoned".into(),
            ..Default::default()
        };
    };
    let tool = w.hand_arm.tool_pose();
    if w.physics.is_some() {
        return physical_hand_command(shared, w, req);
    }
    let (success, message) = match req.command {
        HandCommandRequest::PRESHAPE => {
            if !(req.aperture.is_finite()
                && req.aperture > 0.0
                && req.aperture <= p.hand.max_aperture + 1e-9)
            {
                (
                    false,
                    format!(
                        "aperture {} outside (0, {}]",
                        req.aperture, p.hand.max_aperture
                    ),
                )
            } else if w.hand.held.is_some() {
                (false, "the hand holds an object: open it first".into())
            } else {
                w.hand.layout = Layout::from_code(req.grasp_type);
                w.hand.aperture = req.aperture;
                (true, format!("preshaped to {:.1} mm", req.aperture * 1e3))
            }
        }
        HandCommandRequest::CLOSE => {
            let World {
                hand,
                objects,
                plane_z,
                ..
            } = &mut *w;
            let _ = hand.close(objects, *plane_z, &tool, p.grip_force);
            match hand.held {
                Some((id, _)) => (
                    true,
                    format!("holding object {id} at {:.1} mm", hand.aperture * 1e3),
                ),
                None => (true, "closed on nothing".into()),
            }
        }
        HandCommandRequest::OPEN => {
            let released = w.hand.held.take();
            w.hand.aperture = p.hand.max_aperture;
            match released {
                Some((id, _)) => {
                    let (plane, ext) = (w.plane_z, p.table_extent.clone());
                    let Some(idx) = w.objects.iter().position(|o| o.id == id) else {
                        return HandCommandResponse {
                            success: true,
                            message: "released".into(),
                            ..Default::default()
                        };
                    };
                    let c = w.objects[idx].sq.world_from_object.translation.vector;
                    if c.x < ext[0] || c.x > ext[1] || c.y < ext[2] || c.y > ext[3] {
                        w.objects.remove(idx);
                        w.log.removed.push(id);
                        (
                            true,
                            format!("object {id} released off the table: removed from the scene"),
                        )
                    } else {
                        // It falls back onto the table where it is.
                        let (lo, _) = w.objects[idx].sq.world_aabb();
                        w.objects[idx].sq.world_from_object.translation.vector.z -= lo.z - plane;
                        w.log.released_on_table.push(id);
                        (true, format!("object {id} released onto the table"))
                    }
                }
                None => (true, "opened".into()),
            }
        }
        c => (false, format!("unknown hand command {c}")),
    };
    let touch = w.hand.touch(&w.objects, w.plane_z, &tool);
    let mut touch = touch;
    if w.hand.held.is_some() {
        touch.inner = vec![p.grip_force; touch.inner.len()];
    }
    hand_response(shared, w, &touch, success, message)
}

/// The answer to a hand command: the tactile reading `touch` (published,
/// and in the answer) and the hand's opening; the truth is published.
fn hand_response(
    shared: &Shared,
    mut w: std::sync::MutexGuard<'_, World>,
    touch: &Touch,
    success: bool,
    message: String,
) -> HandCommandResponse {
    let noise = w.tactile_noise;
    let tactile = tactile_message(touch, noise, &mut w.rng);
    let closed_width = w.hand.aperture;
    drop(w);
    let _ = shared.tactile.publish(tactile.clone());
    publish_truth(shared);
    HandCommandResponse {
        success,
        message,
        closed_width,
        tactile,
    }
}

/// `hand/command` on the physical hand: preshape rebuilds the fingers at
/// the aperture, close squeezes with the grip force until the fingers stop,
/// open releases and lets the world come to rest.
fn physical_hand_command(
    shared: &Shared,
    mut w: std::sync::MutexGuard<'_, World>,
    req: &HandCommandRequest,
) -> HandCommandResponse {
    let p = &shared.params;
    let tool = w.hand_arm.tool_pose();
    let before = snapshot(&w);
    let mut during = "";
    let mut released = None;
    // What the fingers pressed while closing (the held object aside): the
    // object on the hand's axis before the close is the target (closing may
    // squeeze it off the axis), a neighbour a true collision.
    let mut closing: Vec<(u32, String, Option<f64>)> = Vec::new();
    let targets: Vec<u32> = if req.command == HandCommandRequest::CLOSE {
        w.objects
            .iter()
            .filter(|o| on_axis(&w, &tool, o.id))
            .map(|o| o.id)
            .collect()
    } else {
        Vec::new()
    };
    let (success, message, touch) = {
        let World { physics, hand, .. } = &mut *w;
        let Some(ph) = physics.as_mut() else {
            return HandCommandResponse {
                success: false,
                message: "no physical world".into(),
                ..Default::default()
            };
        };
        match req.command {
            HandCommandRequest::PRESHAPE => {
                if !(req.aperture.is_finite()
                    && req.aperture > 0.0
                    && req.aperture <= p.hand.max_aperture + 1e-9)
                {
                    let m = format!(
                        "aperture {} outside (0, {}]",
                        req.aperture, p.hand.max_aperture
                    );
                    (false, m, ph.touch())
                } else if ph.held().is_some() {
                    (
                        false,
                        "the hand holds an object: open it first".into(),
                        ph.touch(),
                    )
                } else {
                    hand.layout = Layout::from_code(req.grasp_type);
                    ph.set_layout(hand.layout, req.aperture);
                    let c = ph.advance(&tool, 0.05);
                    hand.aperture = ph.aperture();
                    (
                        true,
                        format!("preshaped to {:.1} mm", req.aperture * 1e3),
                        c.touch,
                    )
                }
            }
            HandCommandRequest::CLOSE => {
                during = "close";
                let c = ph.close(p.grip_force);
                hand.aperture = ph.aperture();
                hand.grip = p.grip_force;
                hand.held = ph.held().map(|id| (id, Iso3::identity()));
                let m = match ph.held() {
                    Some(id) => format!("holding object {id} at {:.1} mm", hand.aperture * 1e3),
                    None => format!("closed at {:.1} mm, holding nothing", hand.aperture * 1e3),
                };
                closing = c
                    .robot
                    .iter()
                    .filter(|(id, f)| {
                        *id != 0 && *f >= p.physics.collision_force && Some(*id) != ph.held()
                    })
                    .map(|(id, f)| (*id, "close".to_string(), Some(*f)))
                    .collect();
                (true, m, c.touch)
            }
            HandCommandRequest::OPEN => {
                during = "open";
                // What the hand holds: the object it gripped, or failing
                // that the one its inner sensors press.
                let t = ph.touch();
                released = ph.held().or_else(|| {
                    t.inner_objects
                        .iter()
                        .zip(&t.inner)
                        .filter(|(o, f)| o.is_some_and(|id| id != 0) && **f > 0.05)
                        .max_by(|a, b| a.1.total_cmp(b.1))
                        .and_then(|(o, _)| *o)
                });
                hand.held = None;
                let c = ph.open(p.hand.max_aperture);
                hand.aperture = ph.aperture();
                (true, "opened".to_string(), c.touch)
            }
            c => (false, format!("unknown hand command {c}"), ph.touch()),
        }
    };
    let mut message = message;
    if !during.is_empty() {
        let removed_before = w.log.removed.len();
        sync_physics(&mut w, released, during);
        if let Some(id) = released {
            message = if w.log.removed.len() > removed_before {
                format!("object {id} released off the table: removed from the scene")
            } else {
                w.log.released_on_table.push(id);
                format!("object {id} released onto the table")
            };
        }
        note_motion(&mut w, &before, during, released, p);
    }
    log_contacts(&mut w, &tool, closing, |id| targets.contains(&id));
    hand_response(shared, w, &touch, success, message)
}

/// The fault's change carried into the physical world, which then comes to rest.
fn physical_fault(w: &mut World, req: &InjectFaultRequest, p: &Params) -> Option<String> {
    let World {
        physics, objects, ..
    } = &mut *w;
    let ph = physics.as_mut()?;
    match req.kind {
        InjectFaultRequest::MOVE_OBJECT => {
            if let Some(o) = objects.iter().find(|o| o.id == req.object_id) {
                ph.place_object(o.id, &o.sq.world_from_object);
            }
        }
        InjectFaultRequest::ADD_OBJECT => {
            if let Some(o) = objects.last()
                && let Err(e) = ph.add_object(o, p.physics.default_material())
            {
                let id = o.id;
                objects.retain(|o| o.id != id);
                return Some(e);
            }
        }
        InjectFaultRequest::REMOVE_OBJECT => ph.remove_object(req.object_id),
        _ => return None,
    }
    ph.settle(p.physics.settle_time);
    sync_physics(w, None, "inject_fault");
    None
}

fn inject_fault(shared: &Shared, req: &InjectFaultRequest) -> InjectFaultResponse {
    let Ok(mut w) = shared.world.lock() else {
        return InjectFaultResponse {
            success: false,
            message: "simulator state poisoned".into(),
        };
    };
    let plane = w.plane_z;
    let out = match req.kind {
        InjectFaultRequest::MOVE_OBJECT | InjectFaultRequest::ADD_OBJECT
            if !pose_is_finite(&req.pose) =>
        {
            (false, "pose is not finite".to_string())
        }
        InjectFaultRequest::MOVE_OBJECT => {
            match w.objects.iter_mut().find(|o| o.id == req.object_id) {
                Some(o) => {
                    let mut t = iso_from_pose(&req.pose);
                    let lift = o.sq.world_from_object.translation.z - plane;
                    t.translation.z = plane + lift;
                    o.sq.world_from_object = Iso3::from_parts(
                        Translation3::from(t.translation.vector),
                        t.rotation * UnitQuaternion::identity(),
                    );
                    (
                        true,
                        format!(
                            "object {} moved to ({:.3}, {:.3})",
                            req.object_id, t.translation.x, t.translation.y
                        ),
                    )
                }
                None => (false, format!("no object {}", req.object_id)),
            }
        }
        InjectFaultRequest::ADD_OBJECT => {
            let a = [req.a1, req.a2, req.a3];
            if !a.iter().all(|v| v.is_finite() && *v > 0.0)
                || !(0.05..=2.0).contains(&req.e1)
                || !(0.05..=2.0).contains(&req.e2)
            {
                (
                    false,
                    "sizes must be positive, e1 and e2 in [0.05, 2]".to_string(),
                )
            } else {
                let id = w.next_id;
                w.next_id += 1;
                let t = iso_from_pose(&req.pose);
                let sq = Superquadric {
                    world_from_object: Iso3::from_parts(
                        Translation3::new(t.translation.x, t.translation.y, plane + a[2]),
                        t.rotation,
                    ),
                    a,
                    e1: req.e1,
                    e2: req.e2,
                };
                w.objects.push(WorldObject {
                    id,
                    name: format!("added_{id}"),
                    sq,
                });
                (true, format!("object {id} added"))
            }
        }
        InjectFaultRequest::REMOVE_OBJECT => {
            match w.objects.iter().position(|o| o.id == req.object_id) {
                Some(i) => {
                    w.objects.remove(i);
                    (true, format!("object {} removed", req.object_id))
                }
                None => (false, format!("no object {}", req.object_id)),
            }
        }
        InjectFaultRequest::TACTILE_NOISE if req.value.is_finite() && req.value >= 0.0 => {
            w.tactile_noise = req.value;
            (true, format!("tactile noise {} N", req.value))
        }
        InjectFaultRequest::TACTILE_NOISE => (
            false,
            format!("tactile noise {} must be a finite number >= 0", req.value),
        ),
        k => (false, format!("unknown fault kind {k}")),
    };
    let out = if out.0 {
        physical_fault(&mut w, req, &shared.params).map_or(out, |e| (false, e))
    } else {
        out
    };
    drop(w);
    publish_truth(shared);
    InjectFaultResponse {
        success: out.0,
        message: out.1,
    }
}
