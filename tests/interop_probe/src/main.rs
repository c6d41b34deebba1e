//! `interop_probe`: the Rust side of the rclpy interop tests
//! (`tests/python/test_interop.py`). Topics are relative, under `probe/`:
//!
//! - `probe/out/<Type>`: `Type::sample(1)` for every message type of
//!   `retrieval_msgs`, republished every 0.5 s (results QoS);
//! - `probe/in/<Type>`: a received message is compared with
//!   `Type::sample(2)`; the verdict goes to `probe/verdicts`
//!   (`std_msgs/String`, "in <Type> ok" or "in <Type> MISMATCH ...");
//! - service `probe/plan_grasp` (`PlanGrasp`): answers
//!   `plan = GraspPlan::sample(10 + number of objects)` and
//!   `message = "objects: <ids>"`;
//! - action `probe/scan_region` (`ScanRegion`): rejects a non-finite pose or a
//!   non-positive size; otherwise sends `rows` feedbacks, the first at once
//!   after accepting, then 0.2 s apart, then
//!   succeeds with `subscans_completed = rows`, `set_id = cols`; honours cancel;
//! - `probe/large_image`: a 1000 x 500 32FC1 image (2 MB) whose pixel (u, v)
//!   is `v * 1000 + u` metres (results QoS), republished every 0.5 s;
//! - on "client" on `probe/commands`: calls the service `py/plan_grasp` with
//!   `PlanGraspRequest::sample(3)` and expects `PlanGraspResponse::sample(4)`,
//!   sends goal `rows = 3` to the action `py/scan_region`, and reports
//!   "client service ok" / "client action ok" (or the mismatch) as verdicts;
//! - `probe/ephemeral` (`std_msgs/String`): a publisher that exists from the
//!   start until "drop_ephemeral" on `probe/commands` drops it (the probe stays
//!   up); verdict "dropped ephemeral".

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use futures::StreamExt;
use retrieval_kit::{NodeParams, RosNode, info, node::shutdown_signal, qos, warn};
use retrieval_msgs::Sample;
use retrieval_msgs::action::{ScanRegion, ScanRegionFeedback, ScanRegionGoal, ScanRegionResult};
use retrieval_msgs::msg::GraspPlan;
use retrieval_msgs::srv::{PlanGrasp, PlanGraspRequest, PlanGraspResponse};
use retrieval_msgs::std_msgs::StringMsg;
use ros2_client::AsyncActionServer;
use ros2_client::action::GoalEndStatus;
use serde::{Deserialize, Serialize};
use tokio::sync::mpsc;

/// The probe has no parameters of its own.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Params {}
impl NodeParams for Params {}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("interop_probe") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [interop_probe]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    match run(&mut node).await {
        Ok(()) => {
            node.stop();
            ExitCode::SUCCESS
        }
        Err(e) => {
            retrieval_kit::error!(node.logger, "{e}");
            node.stop();
            ExitCode::FAILURE
        }
    }
}

async fn run(node: &mut RosNode<Params>) -> Result<(), retrieval_kit::NodeError> {
    let verdict_pub = node.publisher::<StringMsg>("probe/verdicts", qos::commands())?;
    let (tx, mut rx) = mpsc::unbounded_channel::<String>();
    let logger = node.logger.clone();

    let mut republish: Vec<Box<dyn Fn() + Send>> = Vec::new();
    macro_rules! wire_type {
        ($t:ty, $name:literal) => {{
            let p = node.publisher::<$t>(concat!("probe/out/", $name), qos::results())?;
            republish.push(Box::new(move || {
                let _ = p.publish(<$t>::sample(1));
            }));
            let sub = node.subscription::<$t>(concat!("probe/in/", $name), qos::commands())?;
            let tx = tx.clone();
            let logger = logger.clone();
            tokio::spawn(async move {
                let mut s = Box::pin(sub.async_stream());
                while let Some(item) = s.next().await {
                    let verdict = match item {
                        Ok((m, _)) if m == <$t>::sample(2) => format!("in {} ok", $name),
                        Ok((m, _)) => format!("in {} MISMATCH: got {:?}", $name, m),
                        Err(e) => format!("in {} MISMATCH: undecodable: {e:?}", $name),
                    };
                    info!(logger, "{verdict}");
                    let _ = tx.send(verdict);
                }
            });
        }};
    }
    retrieval_msgs::for_each_package_message!(wire_type);

    let large =
        node.publisher::<retrieval_msgs::sensor_msgs::Image>("probe/large_image", qos::results())?;
    #[allow(clippy::cast_precision_loss)]
    let pixels: Vec<f32> = (0..500 * 1000).map(|i| i as f32).collect();
    let image = retrieval_kit::image::to_image(
        retrieval_msgs::std_msgs::Header::now("probe"),
        1000,
        500,
        &pixels,
    );
    republish.push(Box::new(move || {
        let _ = large.publish(image.clone());
    }));

    // Service served by Rust.
    let server = node.server::<PlanGrasp>("probe/plan_grasp")?;
    {
        let logger = logger.clone();
        tokio::spawn(async move {
            let mut requests = Box::pin(server.receive_request_stream());
            while let Some(r) = requests.next().await {
                match r {
                    Ok((id, req)) => {
                        let ids: Vec<String> =
                            req.scene.objects.iter().map(|o| o.id.to_string()).collect();
                        let resp = PlanGraspResponse {
                            success: true,
                            message: format!("objects: {}", ids.join(",")),
                            plan: GraspPlan::sample(10 + req.scene.objects.len() as u64),
                        };
                        if let Err(e) = server.async_send_response(id, resp).await {
                            warn!(logger, "cannot answer plan_grasp: {e:?}");
                        }
                    }
                    Err(e) => warn!(logger, "bad plan_grasp request: {e:?}"),
                }
            }
        });
    }

    // A service whose reply is as large as asked: `current_wrist.position.x`
    // bytes of message text (large replies, both ways, in the wire tests).
    let big_server = node.server::<PlanGrasp>("probe/big_reply")?;
    {
        let logger = logger.clone();
        tokio::spawn(async move {
            let mut requests = Box::pin(big_server.receive_request_stream());
            while let Some(r) = requests.next().await {
                match r {
                    Ok((id, req)) => {
                        let resp = PlanGraspResponse {
                            success: true,
                            message: big_text(req.current_wrist.position.x),
                            plan: GraspPlan::default(),
                        };
                        if let Err(e) = big_server.async_send_response(id, resp).await {
                            warn!(logger, "cannot answer big_reply: {e:?}");
                        }
                    }
                    Err(e) => warn!(logger, "bad big_reply request: {e:?}"),
                }
            }
        });
    }
    let big_client = node.client::<PlanGrasp>("py/big_reply")?;

    // Action served by Rust.
    let action = Arc::new(node.action_server::<ScanRegion>("probe/scan_region")?);
    {
        let action = Arc::clone(&action);
        let logger = logger.clone();
        tokio::spawn(async move {
            loop {
                let handle = match action.receive_new_goal().await {
                    Ok(h) => h,
                    Err(e) => {
                        warn!(logger, "goal receive failed: {e:?}");
                        continue;
                    }
                };
                let Some(goal) = action.get_new_goal(handle.clone()) else {
                    continue;
                };
                if let Err(reason) = check_goal(&goal) {
                    info!(logger, "goal rejected: {reason}");
                    let _ = action.reject_goal(handle).await;
                    continue;
                }
                tokio::spawn(run_goal(Arc::clone(&action), handle, goal, logger.clone()));
            }
        });
    }

    // Clients of rclpy's service and action, on command.
    let py_client = node.client::<PlanGrasp>("py/plan_grasp")?;
    let py_action = node.action_client::<ScanRegion>("py/scan_region")?;
    let commands = node.subscription::<StringMsg>("probe/commands", qos::commands())?;
    let mut ephemeral = Some(node.publisher::<StringMsg>("probe/ephemeral", qos::commands())?);
    let client_checks = async {
        let mut s = Box::pin(commands.async_stream());
        let mut done = false;
        while let Some(item) = s.next().await {
            if matches!(&item, Ok((m, _)) if m.data == "drop_ephemeral") {
                drop(ephemeral.take());
                let _ = tx.send("dropped ephemeral".into());
                continue;
            }
            if let Ok((m, _)) = &item
                && let Some(n) = m.data.strip_prefix("big_client ")
            {
                let v = call_big_reply(&big_client, n.trim().parse().unwrap_or(0)).await;
                let _ = tx.send(v);
                continue;
            }
            if done || !matches!(&item, Ok((m, _)) if m.data == "client") {
                continue;
            }
            done = true;
            let v = call_py_service(&py_client).await;
            let _ = tx.send(v);
            let v = call_py_action(&py_action).await;
            let _ = tx.send(v);
        }
    };
    tokio::pin!(client_checks);

    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    let mut tick = tokio::time::interval(Duration::from_millis(500));
    info!(logger, "probe ready");
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = &mut client_checks => {}
            _ = tick.tick() => republish.iter().for_each(|f| f()),
            Some(v) = rx.recv() => {
                let _ = verdict_pub.publish(StringMsg { data: v });
            }
        }
    }
    Ok(())
}

fn check_goal(goal: &ScanRegionGoal) -> Result<(), String> {
    if !retrieval_geometry::pose_is_finite(&goal.world_from_region) {
        return Err("world_from_region is not a finite pose".into());
    }
    if !(goal.length_x > 0.0 && goal.length_y > 0.0) {
        return Err(format!(
            "region size {} x {} is not positive",
            goal.length_x, goal.length_y
        ));
    }
    Ok(())
}

async fn run_goal(
    action: Arc<AsyncActionServer<ScanRegionGoal, ScanRegionResult, ScanRegionFeedback>>,
    handle: ros2_client::action::NewGoalHandle<ScanRegionGoal>,
    goal: ScanRegionGoal,
    logger: retrieval_kit::log::Logger,
) {
    let Ok(accepted) = action.accept_goal(handle).await else {
        return;
    };
    let Ok(executing) = action.start_executing_goal(accepted).await else {
        return;
    };
    let total = goal.rows;
    let mut done = 0;
    let mut status = GoalEndStatus::Succeeded;
    // The first feedback goes out right after the acceptance (the goal
    // response must still reach the client first), then one every 0.2 s.
    let mut pause = Duration::ZERO;
    while done < total {
        tokio::select! {
            () = tokio::time::sleep(pause) => {
                pause = Duration::from_millis(200);
                done += 1;
                let fb = ScanRegionFeedback {
                    subscans_done: done,
                    subscans_total: total,
                    #[allow(clippy::cast_precision_loss)]
                    progress: done as f32 / total as f32,
                    stage: format!("scanning {done}/{total}"),
                };
                let _ = action.publish_feedback(executing.clone(), fb).await;
            }
            cancel = action.receive_cancel_request() => {
                if let Ok(cancel) = cancel
                    && cancel.contains_goal(&executing.goal_id()) {
                    let _ = action.respond_to_cancel_requests(&cancel, std::iter::once(executing.goal_id())).await;
                    status = GoalEndStatus::Canceled;
                    break;
                }
            }
        }
    }
    let result = ScanRegionResult {
        success: status == GoalEndStatus::Succeeded,
        message: if status == GoalEndStatus::Succeeded {
            "done".into()
        } else {
            "canceled".into()
        },
        set_id: goal.cols,
        subscans_completed: done,
        subscans_failed: 0,
        ..Default::default()
    };
    let sent = tokio::time::timeout(
        Duration::from_secs(10),
        action.send_result_response(executing, status, result),
    )
    .await;
    if !matches!(sent, Ok(Ok(()))) {
        warn!(logger, "result of a scan_region goal was not collected");
    }
}

/// `n` bytes of text (`n` from a request's float field; clamped to 16 MB).
fn big_text(n: f64) -> String {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = n.clamp(0.0, 16.0e6) as usize;
    "0123456789abcdef".chars().cycle().take(n).collect()
}

/// Calls `py/big_reply` for a reply of `n` bytes and checks it.
async fn call_big_reply(
    client: &ros2_client::dds::Client<PlanGraspRequest, PlanGraspResponse>,
    n: usize,
) -> String {
    let mut request = PlanGraspRequest::default();
    #[allow(clippy::cast_precision_loss)]
    {
        request.current_wrist.position.x = n as f64;
    }
    request.current_wrist.orientation.w = 1.0;
    for _attempt in 0..5 {
        match tokio::time::timeout(
            Duration::from_secs(10),
            client.async_call_service(request.clone()),
        )
        .await
        {
            Ok(Ok(resp)) if resp.message == big_text(n as f64) => {
                return format!("big reply {n} ok");
            }
            Ok(Ok(resp)) => {
                return format!("big reply {n} MISMATCH: {} bytes", resp.message.len());
            }
            Ok(Err(e)) => return format!("big reply {n} MISMATCH: call failed: {e:?}"),
            Err(_) => continue,
        }
    }
    format!("big reply {n} MISMATCH: no answer in 50 s")
}

async fn call_py_service(
    client: &ros2_client::dds::Client<PlanGraspRequest, PlanGraspResponse>,
) -> String {
    for _attempt in 0..5 {
        match tokio::time::timeout(
            Duration::from_secs(4),
            client.async_call_service(PlanGraspRequest::sample(3)),
        )
        .await
        {
            Ok(Ok(resp)) if resp == PlanGraspResponse::sample(4) => {
                return "client service ok".into();
            }
            Ok(Ok(resp)) => return format!("client service MISMATCH: {resp:?}"),
            Ok(Err(e)) => return format!("client service MISMATCH: call failed: {e:?}"),
            Err(_) => continue,
        }
    }
    "client service MISMATCH: no answer in 20 s".into()
}

async fn call_py_action(
    client: &ros2_client::action::ActionClient<
        ScanRegionGoal,
        ScanRegionResult,
        ScanRegionFeedback,
    >,
) -> String {
    let goal = ScanRegionGoal {
        length_x: 0.3,
        length_y: 0.2,
        rows: 3,
        cols: 7,
        ..Default::default()
    };
    let sent = tokio::time::timeout(Duration::from_secs(15), client.async_send_goal(goal)).await;
    let goal_id = match sent {
        Ok(Ok((id, resp))) if resp.accepted => id,
        Ok(Ok(_)) => return "client action MISMATCH: goal rejected".into(),
        Ok(Err(e)) => return format!("client action MISMATCH: send failed: {e:?}"),
        Err(_) => return "client action MISMATCH: no goal response in 15 s".into(),
    };
    let feedback = async {
        let mut n = 0u32;
        let mut s = Box::pin(client.feedback_stream(goal_id));
        while let Some(Ok(_fb)) = s.next().await {
            n += 1;
        }
        n
    };
    let result = tokio::time::timeout(
        Duration::from_secs(15),
        client.async_request_result(goal_id),
    );
    let mut fb_count = 0;
    tokio::pin!(feedback);
    tokio::pin!(result);
    let outcome = loop {
        tokio::select! {
            n = &mut feedback => fb_count = n,
            r = &mut result => break r,
        }
    };
    match outcome {
        Ok(Ok((_status, r))) if r.success && r.subscans_completed == 3 && r.set_id == 7 => {
            format!("client action ok ({fb_count} feedback seen while waiting)")
        }
        Ok(Ok((status, r))) => format!("client action MISMATCH: {status:?} {r:?}"),
        Ok(Err(e)) => format!("client action MISMATCH: result failed: {e:?}"),
        Err(_) => "client action MISMATCH: no result in 15 s".into(),
    }
}
