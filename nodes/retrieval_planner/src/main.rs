//! The `retrieval_planner` node.
//!
//! Subscribes to `scene_objects`; publishes the next action on `grasp_plan`
//! (with every rejected candidate and why) and RViz markers on `~/markers`;
//! serves `~/plan` (`PlanGrasp`) to plan for a given scene without the graph.
//! A scene with duplicate ids is refused with the reason; bad objects are
//! marked ungraspable with theirs; "nothing graspable" is a normal plan.

use std::process::ExitCode;

use futures::StreamExt;
use retrieval_kit::{RosNode, info, node::shutdown_signal, qos, warn};
use retrieval_msgs::msg::{GraspPlan, SceneObjects};
use retrieval_msgs::srv::{PlanGrasp, PlanGraspRequest, PlanGraspResponse};
use retrieval_msgs::visualization_msgs::MarkerArray;
use retrieval_planner::convert::{markers, plan_message, planner_objects, wrist_from};
use retrieval_planner::{Params, plan_next};

/// The `~/plan` answer: the whole plan, every candidate turned down included.
fn plan_response(plan: GraspPlan) -> PlanGraspResponse {
    let total = plan.rejected.len();
    let message = if plan.graspable {
        format!("object {} ({total} candidates turned down)", plan.object_id)
    } else {
        format!("nothing graspable ({total} candidates turned down)")
    };
    PlanGraspResponse {
        success: true,
        message,
        plan,
    }
}

/// Plans written so far: numbers the plan figures, so that the plans of one
/// scene (a scene carried over between attempts) each keep their figure.
static PLANS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

fn plan(
    req: &PlanGraspRequest,
    p: &Params,
    logger: &retrieval_kit::log::Logger,
) -> Result<(GraspPlan, MarkerArray, String), String> {
    let scene = &req.scene;
    let objects = planner_objects(req);
    let out = plan_next(
        &objects,
        scene.support_plane_z,
        &wrist_from(&req.current_wrist),
        p,
    )
    .map_err(|e| e.to_string())?;
    if !p.figure_dir.is_empty() {
        let dir = std::path::Path::new(&p.figure_dir);
        let n = PLANS.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let path = dir.join(format!("plan_{}_{n:03}.png", scene.set_id));
        // The attempt when the caller names it (the motion coordinator
        // does), else the node's plan count.
        let title = format!(
            "{}scan {}, {}",
            if p.figure_label.is_empty() {
                String::new()
            } else {
                format!("{}, ", p.figure_label)
            },
            scene.set_id,
            match (
                req.attempt,
                out.chosen.is_some() || matches!(out.push, Some(Ok(_)))
            ) {
                (0, _) => format!("plan {n}"),
                (k, true) => format!("attempt {k}"),
                (k, false) => format!("nothing graspable after {} attempt(s)", k - 1),
            }
        );
        let written = std::fs::create_dir_all(dir)
            .map_err(|e| e.to_string())
            .and_then(|()| retrieval_figures::Extent::from_corners(&p.figure_extent))
            .and_then(|extent| {
                retrieval_planner::figure::write_plan_figure(
                    &path,
                    &objects,
                    &out,
                    p.vertical_epsilon,
                    &title,
                    extent,
                )
            });
        if let Err(e) = written {
            warn!(logger, "cannot write {}: {e}", path.display());
        }
    }
    let summary = match &out.chosen {
        Some(c) => format!(
            "object {}: {:?} grasp from the {}, the wrist at ({:.4}, {:.4}, {:.4}) m turned {:.1} deg about z, opening {:.1} mm for {:.1} mm{}, stratum {}, group {}, hull layer {}, transport at {:.3} m{} ({} candidates turned down)",
            c.object_id,
            c.grasp,
            if c.approach == retrieval_planner::Approach::Top {
                "top"
            } else {
                "side"
            },
            c.grasp_pose.translation.x,
            c.grasp_pose.translation.y,
            c.grasp_pose.translation.z,
            c.grasp_pose.rotation.euler_angles().2.to_degrees(),
            c.aperture * 1e3,
            c.closing_width * 1e3,
            c.raised_depth.map_or(String::new(), |d| format!(
                ", raised above its neighbours: gripped by its top {:.0} mm",
                d * 1e3
            )),
            c.stratum,
            c.group,
            c.hull_layer,
            c.transport_height,
            {
                let away = (c.lift.translation.vector - c.grasp_pose.translation.vector).xy();
                if away.norm() > 1e-4 {
                    format!(
                        ", drawn away {:.1} mm towards ({:.2}, {:.2}) as it leaves the table",
                        away.norm() * 1e3,
                        away.x / away.norm(),
                        away.y / away.norm()
                    )
                } else {
                    String::new()
                }
            },
            out.rejected.len()
        ),
        None if out.rejected.is_empty() => {
            "nothing graspable: the scene has no objects".to_string()
        }
        None => format!(
            "nothing graspable{}: {}",
            match &out.push {
                Some(Ok(push)) => format!(
                    "; a push of object {} by {:.0} mm towards ({:.2}, {:.2}), expected gap {:.0} mm, then object {} graspable",
                    push.object_id,
                    push.distance * 1e3,
                    push.direction.x,
                    push.direction.y,
                    push.expected_gap * 1e3,
                    push.enables
                ),
                Some(Err(why)) => format!(" and no push: {why}"),
                None => String::new(),
            },
            out.rejected
                .iter()
                .map(|r| format!("{}: {}", r.object_id, r.reason))
                .collect::<Vec<_>>()
                .join("; ")
        ),
    };
    Ok((
        plan_message(&out, scene, "world"),
        markers(&out, scene, "world"),
        summary,
    ))
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("retrieval_planner") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [retrieval_planner]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let endpoints = (
        node.subscription::<SceneObjects>("scene_objects", qos::inputs()),
        node.publisher::<GraspPlan>("grasp_plan", qos::results()),
        node.publisher::<MarkerArray>("~/markers", qos::results()),
        node.health(),
        node.server::<PlanGrasp>("~/plan"),
    );
    let (scenes, plans, marker_pub, diag, server) = match endpoints {
        (Ok(a), Ok(b), Ok(c), Ok(d), Ok(e)) => (a, b, c, d, e),
        (Err(e), ..)
        | (_, Err(e), ..)
        | (_, _, Err(e), ..)
        | (_, _, _, Err(e), _)
        | (.., Err(e)) => {
            retrieval_kit::error!(node.logger, "cannot create endpoints: {e}");
            node.stop();
            return ExitCode::FAILURE;
        }
    };
    let mut scene_stream = Box::pin(scenes.async_stream());
    let mut requests = Box::pin(server.receive_request_stream());
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            item = scene_stream.next() => {
                let Some(item) = item else { break };
                match item {
                    // A scene on the topic: planned from the rest pose, nothing excluded.
                    Ok((scene, _)) => {
                        let set_id = scene.set_id;
                        let req = PlanGraspRequest { scene, ..Default::default() };
                        match plan(&req, &node.params.get(), &node.logger) {
                            Ok((msg, m, summary)) => {
                                diag.accept("scene_objects");
                                info!(node.logger, "scene {set_id}: {summary}");
                                let _ = plans.publish(msg);
                                let _ = marker_pub.publish(m);
                            }
                            Err(e) => diag.reject("scene_objects", format!("scene {set_id} refused: {e}")),
                        }
                    }
                    Err(e) => diag.reject("scene_objects", format!("undecodable scene: {e:?}")),
                }
            }
            req = requests.next() => {
                let Some(req) = req else { break };
                let Some((id, req)) = diag.decoded("plan", "request", req) else { continue };
                let resp = match plan(&req, &node.params.get(), &node.logger) {
                    Ok((msg, _, summary)) => {
                        info!(node.logger, "~/plan: {summary}");
                        plan_response(msg)
                    }
                    Err(e) => {
                        warn!(node.logger, "~/plan refused: {e}");
                        PlanGraspResponse { success: false, message: e, plan: GraspPlan::default() }
                    }
                };
                if let Err(e) = server.async_send_response(id, resp).await {
                    warn!(node.logger, "cannot answer ~/plan: {e:?}");
                }
            }
        }
    }
    node.stop();
    ExitCode::SUCCESS
}
