//! The `scene_sim` node: the scanner arm, the scanner and the scene.
//!
//! - action `scanner_arm/move_linear` (`MoveLinear`): free move to the
//!   start, then a straight fixed-velocity line; with `laser_on` a
//!   `StripeFrame` per camera frame on `stripe_frames`;
//! - `/tf`: the arm's links, its tool and the scanner head;
//! - `~/ground_truth` (`SceneObjects`): the true objects, for tests and
//!   benchmarks only (no pipeline node subscribes to it).

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, SplitMix64, Vec3, iso_from_pose, pose_from_iso, pose_is_finite};
use retrieval_kit::log::Logger;
use retrieval_kit::node::{ActionServerOf, shutdown_signal};
use retrieval_kit::{RosNode, error, info, qos, warn};
use retrieval_msgs::action::{MoveLinear, MoveLinearFeedback, MoveLinearGoal, MoveLinearResult};
use retrieval_msgs::geometry_msgs::{Transform, TransformStamped, Vector3};
use retrieval_msgs::msg::{SceneObject, SceneObjects, StripeFrame};
use retrieval_msgs::sensor_msgs::Image;
use retrieval_msgs::std_msgs::Header;
use retrieval_msgs::tf2_msgs::TFMessage;
use ros2_client::action::GoalEndStatus;
use ros2_client::dds::Publisher;
use scene_sim::Params;
use scene_sim::scanner_arm::ScannerArm;
use scene_sim::scene::{SceneFile, WorldObject};
use scene_sim::stripe_render::StripeRenderer;

struct World {
    objects: Vec<WorldObject>,
    plane_z: f64,
    arm: ScannerArm,
    rng: SplitMix64,
}

struct Shared {
    world: Mutex<World>,
    busy: AtomicBool,
    params: Params,
    renderer: StripeRenderer,
    frames: Publisher<StripeFrame>,
    tf: Publisher<TFMessage>,
    logger: Logger,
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

fn load_world(p: &Params) -> Result<World, String> {
    let path = p.scene_path(retrieval_kit::node::default_config_dir().as_deref());
    let scene = SceneFile::load(&path).map_err(|e| e.to_string())?;
    let objects = scene.objects().map_err(|e| e.to_string())?;
    let b = &p.scanner_arm_base;
    let s = &p.scanner_safe_position;
    let arm = ScannerArm::new(
        [b[0], b[1], b[2], b[3]],
        p.scanner_tool_length,
        Vec3::new(s[0], s[1], s[2]),
        p.wrist_margin,
    )?;
    #[allow(clippy::cast_sign_loss)]
    let rng = SplitMix64::new(p.seed as u64);
    Ok(World {
        objects,
        plane_z: scene.support_plane_z,
        arm,
        rng,
    })
}

async fn run(node: &mut RosNode<Params>) -> Result<(), String> {
    let params = node.params.get();
    let world = load_world(&params)?;
    info!(
        node.logger,
        "scene {:?}: {} objects on the plane z = {:.3} m; scanner arm at its safe position",
        params.scene_file,
        world.objects.len(),
        world.plane_z
    );
    let e = |e: retrieval_kit::NodeError| e.to_string();
    let frames = node
        .publisher::<StripeFrame>("stripe_frames", qos::sensor_stream())
        .map_err(e)?;
    let tf = node
        .publisher::<TFMessage>("/tf", qos::commands())
        .map_err(e)?;
    let truth = node
        .publisher::<SceneObjects>("~/ground_truth", qos::results())
        .map_err(e)?;
    let action = Arc::new(
        node.action_server::<MoveLinear>("scanner_arm/move_linear")
            .map_err(e)?,
    );
    let _ = truth.publish(ground_truth(&world, &params.world_frame));
    let shared = Arc::new(Shared {
        renderer: StripeRenderer::new(params.scanner.clone(), params.noise.clone()),
        world: Mutex::new(world),
        busy: AtomicBool::new(false),
        params: params.clone(),
        frames,
        tf,
        logger: node.logger.clone(),
    });
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / params.tf_rate_hz));
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tick.tick() => {
                if !shared.busy.load(Ordering::SeqCst) {
                    publish_tf(&shared);
                }
            }
            handle = action.receive_new_goal() => {
                let Ok(handle) = handle else { continue };
                let Some(goal) = action.get_new_goal(handle.clone()) else { continue };
                if shared.busy.swap(true, Ordering::SeqCst) {
                    warn!(shared.logger, "move_linear goal rejected: the arm is already moving");
                    let _ = action.reject_goal(handle).await;
                    continue;
                }
                let (action, shared) = (Arc::clone(&action), Arc::clone(&shared));
                tokio::spawn(async move {
                    let Ok(accepted) = action.accept_goal(handle).await else {
                        shared.busy.store(false, Ordering::SeqCst);
                        return;
                    };
                    let Ok(executing) = action.start_executing_goal(accepted).await else {
                        shared.busy.store(false, Ordering::SeqCst);
                        return;
                    };
                    let (status, result) = execute(&action, &executing, &goal, &shared).await;
                    shared.busy.store(false, Ordering::SeqCst);
                    if !result.success {
                        warn!(shared.logger, "move_linear failed: {}", result.message);
                    }
                    let sent = tokio::time::timeout(Duration::from_secs(10), action.send_result_response(executing, status, result)).await;
                    if !matches!(sent, Ok(Ok(()))) {
                        warn!(shared.logger, "the result of a move_linear goal was not collected");
                    }
                });
            }
        }
    }
    Ok(())
}

fn ground_truth(world: &World, frame: &str) -> SceneObjects {
    let objects = world
        .objects
        .iter()
        .map(|o| {
            let p = o.sq.params();
            let (lo, hi) = o.sq.world_aabb();
            SceneObject {
                id: o.id,
                status: SceneObject::STATUS_FITTED,
                x: p[0],
                y: p[1],
                z: p[2],
                phi: p[3],
                theta: p[4],
                psi: p[5],
                a1: p[6],
                a2: p[7],
                a3: p[8],
                e1: p[9],
                e2: p[10],
                fit_quality: 1.0,
                bbox_min: retrieval_msgs::geometry_msgs::Point {
                    x: lo.x,
                    y: lo.y,
                    z: lo.z,
                },
                bbox_max: retrieval_msgs::geometry_msgs::Point {
                    x: hi.x,
                    y: hi.y,
                    z: hi.z,
                },
                ..Default::default()
            }
        })
        .collect();
    SceneObjects {
        header: Header::now(frame),
        set_id: 0,
        support_plane_z: world.plane_z,
        objects,
    }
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
    let (arm, joints) = {
        let Ok(w) = shared.world.lock() else { return };
        (w.arm.arm, w.arm.joints)
    };
    let links = arm.link_poses(&joints);
    let mut out = vec![transform(
        &arm.world_from_base,
        &shared.params.world_frame,
        "scanner_base",
    )];
    let mut parent_pose = arm.world_from_base;
    let mut parent = "scanner_base".to_string();
    for (i, l) in links.iter().enumerate() {
        let child = format!("scanner_link{}", i + 1);
        out.push(transform(&(parent_pose.inverse() * l), &parent, &child));
        parent_pose = *l;
        parent = child;
    }
    out.push(transform(&arm.flange_from_tool, &parent, "scanner_tool"));
    out.push(transform(
        &ScannerHead::tool_from_head(),
        "scanner_tool",
        "scanner_head",
    ));
    let _ = shared.tf.publish(TFMessage { transforms: out });
}

fn fail(message: String) -> (GoalEndStatus, MoveLinearResult) {
    (
        GoalEndStatus::Aborted,
        MoveLinearResult {
            success: false,
            message,
            frames_published: 0,
        },
    )
}

async fn execute(
    action: &ActionServerOf<MoveLinear>,
    executing: &ros2_client::action::ExecutingGoalHandle<MoveLinearGoal>,
    goal: &MoveLinearGoal,
    shared: &Shared,
) -> (GoalEndStatus, MoveLinearResult) {
    let p = &shared.params;
    let joint_speed = 1.0 * p.time_scale; // rad/s of simulated motion, scaled to wall time
    let free_move = |target: retrieval_geometry::puma560::Joints| {
        let path = shared
            .world
            .lock()
            .map(|w| w.arm.joint_path(&target, 0.05))
            .unwrap_or_default();
        async move {
            for q in path {
                if let Ok(mut w) = shared.world.lock() {
                    w.arm.joints = q;
                }
                publish_tf(shared);
                tokio::time::sleep(Duration::from_secs_f64(0.05 / joint_speed)).await;
            }
        }
    };
    if goal.to_safe_position {
        let safe = shared
            .world
            .lock()
            .map(|w| w.arm.safe_joints)
            .unwrap_or_default();
        free_move(safe).await;
        return (
            GoalEndStatus::Succeeded,
            MoveLinearResult {
                success: true,
                message: "at the safe position".into(),
                frames_published: 0,
            },
        );
    }
    if !pose_is_finite(&goal.start) || !pose_is_finite(&goal.end) {
        return fail("start or end is not a finite pose".into());
    }
    let (start, end) = (iso_from_pose(&goal.start), iso_from_pose(&goal.end));
    let line = match shared.world.lock() {
        Ok(w) => w
            .arm
            .plan_line(&start, &end, goal.velocity, p.camera_rate_hz),
        Err(_) => Err("simulator state poisoned".into()),
    };
    let line = match line {
        Ok(l) => l,
        Err(e) => return fail(e),
    };
    free_move(line[0].joints).await;
    let period = Duration::from_secs_f64(1.0 / (p.camera_rate_hz * p.time_scale));
    let mut deadline = tokio::time::Instant::now();
    let mut published = 0u32;
    let n = line.len();
    let tool_from_head = ScannerHead::tool_from_head();
    for (k, sample) in line.iter().enumerate() {
        let world_from_head = sample.world_from_tool * tool_from_head;
        let frame = {
            let Ok(mut w) = shared.world.lock() else {
                return fail("simulator state poisoned".into());
            };
            w.arm.joints = sample.joints;
            if goal.laser_on {
                let World {
                    objects,
                    plane_z,
                    rng,
                    ..
                } = &mut *w;
                let img = shared
                    .renderer
                    .render(objects, *plane_z, &world_from_head, rng);
                let dropped = rng.uniform() < p.noise.frame_drop_probability;
                (!dropped).then_some(img)
            } else {
                None
            }
        };
        if let Some(img) = frame {
            let cam = shared.renderer.camera();
            #[allow(clippy::cast_possible_truncation)]
            let msg = StripeFrame {
                header: Header::now("scanner_head"),
                set_id: goal.set_id,
                subscan_index: goal.subscan_index,
                frame_index: k as u32,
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
            if shared.frames.publish(msg).is_ok() {
                published += 1;
            }
        }
        if k % 10 == 0 {
            publish_tf(shared);
        }
        if k % 20 == 0 || k + 1 == n {
            #[allow(clippy::cast_precision_loss)]
            let fb = MoveLinearFeedback {
                progress: (k + 1) as f32 / n as f32,
                frames_published: published,
            };
            let _ = action.publish_feedback(executing.clone(), fb).await;
        }
        deadline += period;
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => {}
            cancel = action.receive_cancel_request() => {
                if let Ok(cancel) = cancel
                    && cancel.contains_goal(&executing.goal_id()) {
                    let _ = action.respond_to_cancel_requests(&cancel, std::iter::once(executing.goal_id())).await;
                    return (GoalEndStatus::Canceled, MoveLinearResult { success: false, message: "canceled".into(), frames_published: published });
                }
            }
        }
    }
    publish_tf(shared);
    (
        GoalEndStatus::Succeeded,
        MoveLinearResult {
            success: true,
            message: format!("{n} poses along the line"),
            frames_published: published,
        },
    )
}
