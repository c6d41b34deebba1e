//! `retrieval_launch`: starts the node set, each node its own process with
//! `--ros-args --params-file config/<node>.yaml`, checks over DDS that every
//! node answers its `list_parameters` service, prints a table, and stops the
//! nodes (SIGINT, then SIGKILL after a grace period) on SIGINT/SIGTERM, or at
//! once with `--check`.
//!
//! ```text
//! retrieval_launch [--check] [--bin-dir DIR] [--config-dir DIR] [--timeout SECONDS]
//! ```
//! The nodes inherit the environment, so `ROS_DOMAIN_ID` selects the domain.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use retrieval_kit::{NodeParams, RosNode, node::shutdown_signal};
use ros2_client::rcl_interfaces::{ListParametersRequest, ListParametersResponse};
use ros2_client::{Name, ServiceMapping, ServiceTypeName};
use serde::{Deserialize, Serialize};

/// The nodes, in start order.
const NODES: &[&str] = &[
    "scene_sim",
    "gus",
    "image_coordinator",
    "segmentation",
    "retrieval_planner",
    "motion_coordinator",
];

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Params {}
impl NodeParams for Params {}

struct Options {
    check: bool,
    bin_dir: PathBuf,
    config_dir: PathBuf,
    timeout: Duration,
}

fn options() -> Result<Options, String> {
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
        .unwrap_or_default();
    let mut o = Options {
        check: false,
        config_dir: retrieval_kit::node::default_config_dir()
            .unwrap_or_else(|| PathBuf::from("config")),
        bin_dir: exe_dir,
        timeout: Duration::from_secs(30),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--check" => o.check = true,
            "--bin-dir" => o.bin_dir = args.next().ok_or("--bin-dir needs a value")?.into(),
            "--config-dir" => {
                o.config_dir = args.next().ok_or("--config-dir needs a value")?.into()
            }
            "--timeout" => {
                let s: f64 = args
                    .next()
                    .ok_or("--timeout needs a value")?
                    .parse()
                    .map_err(|e| format!("--timeout: {e}"))?;
                o.timeout = Duration::from_secs_f64(s.max(1.0));
            }
            "--ros-args" => break,
            "-h" | "--help" => {
                return Err("usage: retrieval_launch [--check] [--bin-dir DIR] [--config-dir DIR] [--timeout SECONDS]".into());
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(o)
}

fn spawn(o: &Options, node: &str) -> Result<Child, String> {
    let exe = o.bin_dir.join(node);
    let params = o.config_dir.join(format!("{node}.yaml"));
    Command::new(&exe)
        .args(["--ros-args", "--params-file"])
        .arg(&params)
        .env("RETRIEVAL_CONFIG_DIR", &o.config_dir)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))
}

fn stop(children: &mut [(String, Child)]) -> bool {
    for (_, c) in children.iter() {
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(c.id().to_string())
            .status();
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut clean = true;
    for (name, c) in children.iter_mut() {
        let status = loop {
            match c.try_wait() {
                Ok(Some(s)) => break Some(s),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(50))
                }
                _ => {
                    let _ = c.kill();
                    break c.wait().ok();
                }
            }
        };
        let ok = status.is_some_and(|s| s.success());
        clean &= ok;
        eprintln!(
            "[retrieval_launch] {name}: {}",
            status.map_or("killed".to_string(), |s| s.to_string())
        );
    }
    clean
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let o = match options() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let mut node = match RosNode::<Params>::from_args("retrieval_launch", vec![]) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[retrieval_launch] cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut children = Vec::new();
    for name in NODES {
        match spawn(&o, name) {
            Ok(c) => children.push(((*name).to_string(), c)),
            Err(e) => {
                eprintln!("[retrieval_launch] {e}");
                stop(&mut children);
                node.stop();
                return ExitCode::FAILURE;
            }
        }
        // RustDDS participants created in the same instant can miss each
        // other in discovery; start them a little apart.
        tokio::time::sleep(Duration::from_millis(300)).await;
    }

    // One list_parameters client per node, all asked at once.
    let q = retrieval_kit::qos::services();
    let mut clients = Vec::new();
    for (name, child) in &children {
        let client = Name::new(&format!("/{name}"), "list_parameters")
            .map_err(|e| format!("{e:?}"))
            .and_then(|n| {
                node.node
                    .create_client::<ListParametersRequest, ListParametersResponse>(
                        ServiceMapping::Enhanced,
                        &n,
                        &ServiceTypeName::new("rcl_interfaces", "ListParameters"),
                        q.clone(),
                        q.clone(),
                    )
                    .map_err(|e| format!("{e:?}"))
            });
        clients.push((name.clone(), child.id(), client));
    }
    let started = Instant::now();
    let timeout = o.timeout;
    let alive: Vec<(String, u32, Option<usize>, Duration)> =
        futures::future::join_all(clients.iter().map(|(name, pid, client)| async move {
            let answer = match client {
                Ok(c) => {
                    let mut got = None;
                    while got.is_none() && started.elapsed() < timeout {
                        let call = c.async_call_service(ListParametersRequest {
                            prefixes: vec![],
                            depth: 0,
                        });
                        if let Ok(Ok(r)) = tokio::time::timeout(Duration::from_secs(3), call).await
                        {
                            got = Some(r.result.names.len());
                        }
                    }
                    got
                }
                Err(e) => {
                    eprintln!("[retrieval_launch] {name}: {e}");
                    None
                }
            };
            (name.clone(), *pid, answer, started.elapsed())
        }))
        .await;

    println!(
        "\n{:<20} {:>8} {:>12} {:>10}  status",
        "node", "pid", "parameters", "answer"
    );
    for (name, pid, answer, t) in &alive {
        match answer {
            Some(n) => println!(
                "{name:<20} {pid:>8} {n:>12} {:>8.0}ms  alive",
                t.as_secs_f64() * 1000.0
            ),
            None => println!("{name:<20} {pid:>8} {:>12} {:>10}  NOT ANSWERING", "-", "-"),
        }
    }
    let all_alive = alive.iter().all(|a| a.2.is_some());
    println!(
        "\n{} of {} nodes alive on ROS domain {}",
        alive.iter().filter(|a| a.2.is_some()).count(),
        alive.len(),
        node.node.domain_id()
    );
    if !o.check && all_alive {
        println!("running; press Ctrl-C to stop");
        shutdown_signal().await;
    }
    let clean = stop(&mut children);
    node.stop();
    if all_alive && clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
