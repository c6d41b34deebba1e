//! The `scene_sim` node: starts as a ROS 2 node with its parameters declared and
//! stays up until SIGINT/SIGTERM.

use std::process::ExitCode;

use retrieval_kit::{RosNode, info, node::shutdown_signal};
use scene_sim::Params;

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let node = match RosNode::<Params>::start("scene_sim") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [scene_sim]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    info!(node.logger, "parameters: {:?}", node.params.get());
    shutdown_signal().await;
    node.stop();
    ExitCode::SUCCESS
}
