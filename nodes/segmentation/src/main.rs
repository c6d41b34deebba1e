//! The `segmentation` node. Subscribes to the subscan sets, checks every
//! subscan before any kernel runs (a malformed one is logged with its reason
//! and dropped), and reports accepted and rejected input on `/diagnostics`.

use std::process::ExitCode;
use std::time::Duration;

use futures::StreamExt;
use retrieval_kit::diagnostics::{self, InputHealth};
use retrieval_kit::{RosNode, info, node::shutdown_signal, qos, warn};
use retrieval_msgs::diagnostic_msgs::DiagnosticArray;
use retrieval_msgs::msg::SubscanSet;
use segmentation::{Params, check_subscan_set};

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("segmentation") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [segmentation]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let endpoints = (
        node.subscription::<SubscanSet>("subscan_sets", qos::results()),
        node.publisher::<DiagnosticArray>("/diagnostics", qos::diagnostics()),
    );
    let (sets, diag) = match endpoints {
        (Ok(s), Ok(d)) => (s, d),
        (Err(e), _) | (_, Err(e)) => {
            retrieval_kit::error!(node.logger, "cannot create endpoints: {e}");
            node.stop();
            return ExitCode::FAILURE;
        }
    };
    info!(node.logger, "parameters: {:?}", node.params.get());
    let mut health = InputHealth::default();
    let mut stream = Box::pin(sets.async_stream());
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tick.tick() => {
                let _ = diag.publish(diagnostics::array(vec![health.status("segmentation", "subscan_sets")]));
            }
            item = stream.next() => {
                match item {
                    Some(Ok((set, _info))) => match check_subscan_set(&set, &node.params.get()) {
                        Ok(pixels) => {
                            health.accept();
                            info!(node.logger, "subscan set {}: {} subscans, {} pixels accepted", set.set_id, set.subscans.len(), pixels);
                        }
                        Err(e) => {
                            health.reject(e.to_string());
                            warn!(node.logger, "subscan set {} dropped: {e}", set.set_id);
                        }
                    },
                    Some(Err(e)) => {
                        health.reject(format!("undecodable message: {e:?}"));
                        warn!(node.logger, "undecodable subscan set dropped: {e:?}");
                    }
                    None => break,
                }
                let _ = diag.publish(diagnostics::array(vec![health.status("segmentation", "subscan_sets")]));
            }
        }
    }
    node.stop();
    ExitCode::SUCCESS
}
