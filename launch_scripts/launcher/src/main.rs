//! `retrieval_launch`: starts the node set, each node its own process with
//! `--ros-args --params-file config/<node>.yaml`, checks over DDS that every
//! node answers its `list_parameters` service, prints a table, and stops the
//! nodes (SIGINT, then SIGKILL after a grace period) on SIGINT/SIGTERM, or at
//! once with `--check`.
//!
//! ```text
//! retrieval_launch [--check] [--bin-dir DIR] [--config-dir DIR] [--timeout SECONDS]
//!                  [--param NODE:NAME:=VALUE ...] [--respawn [--respawn-delay SECONDS]]
//!                  [--retrieve [--scene NAME] [--out DIR] [--time-scale X] [--record]
//!                   [--verbose]]
//! ```
//! With `--retrieve` the launcher runs the whole task once the nodes answer:
//! it sends the motion coordinator's `retrieve_objects` goal for the scene
//! (`config/scenes/NAME.yaml`, default `demo`), prints the progress as it
//! goes, and stops the nodes at the end; the run report and the figures (the
//! merged range image and the superquadrics of every scan) are written to
//! `--out` (default `output/<scene>-<time>`), named at the end, with the
//! planner's picture of each plan (strata, hulls, the chosen grasp).
//! With `--record` the run is also recorded to `OUT/recording` (rosbag2,
//! MCAP) by `retrieval-record` (the Python tools; `RETRIEVAL_PYTHON` names the
//! Python that has them, default `python3`): every topic but the raw camera
//! frames (`/stripe_frames`, about 40 MB/s) and `/parameter_events`; at
//! the end it waits until it holds the last subscan set's outputs
//! (`/scene_objects`, `/height_map`, `/cloud`, `/grasp_plan`) before it closes.
//! A retrieval keeps the console quiet: one progress line (a live bar on a
//! terminal, a line per change otherwise) and the outcome, while each node's
//! log (and the recorder's) goes to `OUT/logs/<name>.log`; `--verbose` shows
//! them on the console instead, with the table of nodes.
//! With `--respawn` (`ros2 launch`'s `respawn=True`), a node that ends while
//! the set runs (crashed, killed) is started again after `--respawn-delay`
//! seconds (default 1), with the same arguments, its log continued; a
//! retrieval whose motion coordinator was started again sends its goal anew
//! (the goal ended with the old process), at most four goals in all. The
//! simulator then keeps its world in `OUT/scene_sim_world.json`
//! (`world_file`), so a simulator started again finds the cell as it was
//! left (removed objects stay removed, a held object stays in the hand); the
//! file of an earlier launch is removed first.
//! The nodes inherit the environment, so `ROS_DOMAIN_ID` selects the domain
//! (and `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_STATIC_PEERS` their discovery).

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

#[derive(Clone)]
struct Options {
    check: bool,
    retrieve: bool,
    scene: String,
    out: Option<PathBuf>,
    time_scale: f64,
    record: bool,
    /// The nodes' and the recorder's output on the console (else in `OUT/logs`).
    verbose: bool,
    /// Extra `(node, "name:=value")` parameters.
    params: Vec<(String, String)>,
    /// Start a node again when it ends while the set runs (`ros2 launch`'s
    /// `respawn`), after this delay.
    respawn: Option<Duration>,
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
        retrieve: false,
        scene: "demo".into(),
        out: None,
        time_scale: 4.0,
        record: false,
        verbose: false,
        params: Vec::new(),
        respawn: None,
        config_dir: retrieval_kit::node::default_config_dir()
            .unwrap_or_else(|| PathBuf::from("config")),
        bin_dir: exe_dir,
        timeout: Duration::from_secs(30),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--check" => o.check = true,
            "--retrieve" => o.retrieve = true,
            "--record" => o.record = true,
            "--verbose" => o.verbose = true,
            "--respawn" => o.respawn = Some(o.respawn.unwrap_or(Duration::from_secs(1))),
            "--respawn-delay" => {
                let s = seconds(&mut args, "--respawn-delay")?;
                if !(0.0..=600.0).contains(&s) {
                    return Err(format!("--respawn-delay {s}: want 0 to 600 seconds"));
                }
                o.respawn = Some(Duration::from_secs_f64(s));
            }
            "--param" => {
                let v = args.next().ok_or("--param needs NODE:NAME:=VALUE")?;
                let (node, rest) = v
                    .split_once(':')
                    .filter(|(n, r)| NODES.contains(n) && r.contains(":="))
                    .ok_or(format!(
                        "--param {v:?}: want NODE:NAME:=VALUE with NODE one of {NODES:?}"
                    ))?;
                o.params.push((node.to_string(), rest.to_string()));
            }
            "--scene" => o.scene = args.next().ok_or("--scene needs a value")?,
            "--out" => o.out = Some(args.next().ok_or("--out needs a value")?.into()),
            "--time-scale" => {
                o.time_scale = args
                    .next()
                    .ok_or("--time-scale needs a value")?
                    .parse()
                    .map_err(|e| format!("--time-scale: {e}"))?;
            }
            "--bin-dir" => o.bin_dir = args.next().ok_or("--bin-dir needs a value")?.into(),
            "--config-dir" => {
                o.config_dir = args.next().ok_or("--config-dir needs a value")?.into()
            }
            "--timeout" => {
                let s = seconds(&mut args, "--timeout")?;
                o.timeout = Duration::from_secs_f64(s.max(1.0));
            }
            "--ros-args" => break,
            "-h" | "--help" => {
                return Err("usage: retrieval_launch [--check] [--bin-dir DIR] [--config-dir DIR] [--timeout SECONDS] [--param NODE:NAME:=VALUE ...] [--respawn [--respawn-delay SECONDS]] [--retrieve [--scene NAME] [--out DIR] [--time-scale X] [--record] [--verbose]]".into());
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(o)
}

/// The number of seconds that follows `flag` on the command line.
fn seconds(args: &mut impl Iterator<Item = String>, flag: &str) -> Result<f64, String> {
    args.next()
        .ok_or(format!("{flag} needs a value"))?
        .parse()
        .map_err(|e| format!("{flag}: {e}"))
}

/// Per-node parameters of a retrieval run: the simulator runs at the time
/// scale and publishes `/clock`; every other node follows it (`use_sim_time`),
/// as a Jazzy cell runs with a simulator.
fn run_params(o: &Options, node: &str, out: &Path) -> Vec<String> {
    let p = |v: String| ["-p".to_string(), v];
    let sim = p("use_sim_time:=true".to_string());
    match node {
        "scene_sim" => [
            p(format!("scene_file:={}", o.scene)),
            p(format!("time_scale:={}", o.time_scale)),
        ]
        .concat(),
        "segmentation" | "retrieval_planner" => [
            sim,
            p(format!("figure_dir:={}", out.display())),
            p(format!("figure_label:=scene {}", scene_name(&o.scene))),
        ]
        .concat(),
        "motion_coordinator" => [sim, p(format!("report_dir:={}", out.display()))].concat(),
        _ => sim.to_vec(),
    }
}

/// A scene's name: the file stem of a path, else the name itself.
fn scene_name(scene: &str) -> String {
    Path::new(scene)
        .file_stem()
        .map_or_else(|| scene.to_string(), |s| s.to_string_lossy().to_string())
}

/// Sends a child's stdout and stderr to `logs/<name>.log` (none: the console's).
/// `append`: a respawned node's log goes on after its predecessor's.
fn log_to(cmd: &mut Command, logs: Option<&Path>, name: &str, append: bool) -> Result<(), String> {
    if let Some(dir) = logs {
        let path = dir.join(format!("{name}.log"));
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let err = file
            .try_clone()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        cmd.stdout(file).stderr(err);
    }
    Ok(())
}

fn spawn(
    o: &Options,
    node: &str,
    extra: &[String],
    logs: Option<&Path>,
    append: bool,
) -> Result<Child, String> {
    let exe = o.bin_dir.join(node);
    let params = o.config_dir.join(format!("{node}.yaml"));
    let mut cmd = Command::new(&exe);
    cmd.args(["--ros-args", "--params-file"])
        .arg(&params)
        .args(extra)
        .env("RETRIEVAL_CONFIG_DIR", &o.config_dir)
        .stdin(Stdio::null());
    log_to(&mut cmd, logs, node, append)?;
    cmd.spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))
}

/// Topics the demo's recording leaves out (regex).
const RECORD_EXCLUDE: &str = "^/parameter_events$|^/stripe_frames$";

/// The outputs of a subscan set (all stamped with the set's stamp): a stop
/// of the recorder waits for those of the last set to be recorded.
const RECORD_SETTLE: &str = "/subscan_sets:/scene_objects,/height_map,/cloud,/grasp_plan";

/// Starts the recorder of the Python tools, writing to `out/recording`.
fn spawn_recorder(o: &Options, out: &Path, logs: Option<&Path>) -> Result<Child, String> {
    let python = std::env::var("RETRIEVAL_PYTHON").unwrap_or_else(|_| "python3".into());
    let profile = o.config_dir.join("fastdds_large_data.xml");
    let mut cmd = Command::new(&python);
    cmd.args(["-m", "retrieval_tools.record", "-o"])
        .arg(out.join("recording"))
        .args(["--exclude", RECORD_EXCLUDE, "--settle", RECORD_SETTLE])
        .stdin(Stdio::null());
    if std::env::var_os("FASTRTPS_DEFAULT_PROFILES_FILE").is_none() {
        // Large messages from the Rust nodes need Fast DDS's bigger socket buffers.
        cmd.env("FASTRTPS_DEFAULT_PROFILES_FILE", profile);
    }
    log_to(&mut cmd, logs, "retrieval-record", false)?;
    cmd.spawn()
        .map_err(|e| format!("cannot start the recorder ({python} -m retrieval_tools.record): {e}"))
}

fn stop(children: &mut [(String, Child)], quiet: bool) -> bool {
    stop_within(children, Duration::from_secs(10), quiet)
}

/// SIGINT to each child, SIGKILL to those still running after `grace`;
/// says how each ended (`quiet`: only those that did not end cleanly).
fn stop_within(children: &mut [(String, Child)], grace: Duration, quiet: bool) -> bool {
    for (_, c) in children.iter() {
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(c.id().to_string())
            .status();
    }
    let deadline = Instant::now() + grace;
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
        if !ok || !quiet {
            eprintln!(
                "[retrieval_launch] {name}: {}",
                status.map_or("killed".to_string(), |s| s.to_string())
            );
        }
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
    // A quiet retrieval: the launcher's own node logs warnings only.
    let own_args = if o.retrieve && !o.verbose {
        ["--ros-args", "--log-level", "warn"]
            .map(String::from)
            .to_vec()
    } else {
        Vec::new()
    };
    let mut node = match RosNode::<Params>::from_args("retrieval_launch", own_args) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[retrieval_launch] cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let out_dir = o.out.clone().unwrap_or_else(|| {
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        // A scene given as a path is named by its file's stem.
        PathBuf::from("output").join(format!("{}-{stamp}", scene_name(&o.scene)))
    });
    let out_dir = if o.retrieve || o.respawn.is_some() {
        if let Err(e) = std::fs::create_dir_all(&out_dir) {
            eprintln!(
                "[retrieval_launch] cannot create {}: {e}",
                out_dir.display()
            );
            node.stop();
            return ExitCode::FAILURE;
        }
        out_dir.canonicalize().unwrap_or(out_dir)
    } else {
        out_dir
    };
    // A retrieval's logs go to files unless --verbose.
    let logs = (o.retrieve && !o.verbose).then(|| out_dir.join("logs"));
    if let Some(dir) = &logs
        && let Err(e) = std::fs::create_dir_all(dir)
    {
        eprintln!("[retrieval_launch] cannot create {}: {e}", dir.display());
        node.stop();
        return ExitCode::FAILURE;
    }
    let logs = logs.as_deref();
    let mut children = Vec::new();
    if o.retrieve && o.record {
        // First, so that it sees every node and latched message from the start.
        match spawn_recorder(&o, &out_dir, logs) {
            Ok(c) => children.push(("retrieval-record".to_string(), c)),
            Err(e) => {
                eprintln!("[retrieval_launch] {e}");
                node.stop();
                return ExitCode::FAILURE;
            }
        }
    }
    // Respawned, the simulator finds the world it left (a restarted driver
    // finds the cell as it was); a new launch starts from the scene file.
    let world_file = out_dir.join("scene_sim_world.json");
    if o.respawn.is_some()
        && let Err(e) = std::fs::remove_file(&world_file)
        && e.kind() != std::io::ErrorKind::NotFound
    {
        eprintln!("[retrieval_launch] {}: {e}", world_file.display());
        node.stop();
        return ExitCode::FAILURE;
    }
    let mut extras = Vec::new();
    for name in NODES {
        let mut extra = if o.retrieve {
            run_params(&o, name, &out_dir)
        } else {
            Vec::new()
        };
        if *name == "scene_sim" && o.respawn.is_some() {
            extra.extend([
                "-p".to_string(),
                format!("world_file:={}", world_file.display()),
            ]);
        }
        // Last, so that they win over the run's own.
        for (_, v) in o.params.iter().filter(|(n, _)| n == name) {
            extra.extend(["-p".to_string(), v.clone()]);
        }
        let started = spawn(&o, name, &extra, logs, false);
        extras.push(((*name).to_string(), extra));
        match started {
            Ok(c) => children.push(((*name).to_string(), c)),
            Err(e) => {
                eprintln!("[retrieval_launch] {e}");
                stop(&mut children, false);
                node.stop();
                return ExitCode::FAILURE;
            }
        }
    }

    // One list_parameters client per node, all asked at once.
    let q = retrieval_kit::qos::services();
    let mut clients = Vec::new();
    for (name, child) in children.iter().filter(|(n, _)| NODES.contains(&n.as_str())) {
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

    let all_alive = alive.iter().all(|a| a.2.is_some());
    // The table on --check, --verbose, when the nodes just run, or when one
    // is not answering; a quiet retrieval prints its last line only.
    if logs.is_none() || !all_alive {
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
        println!();
    }
    println!(
        "{} of {} nodes alive on ROS domain {}{}",
        alive.iter().filter(|a| a.2.is_some()).count(),
        alive.len(),
        node.node.domain_id(),
        logs.map_or_else(String::new, |d| format!("; logs in {}", d.display()))
    );
    let mut task_ok = true;
    // Respawn: a supervisor starts again every node that ends while the set
    // runs (not with --check), and counts the coordinator's restarts.
    let shared = std::sync::Arc::new(std::sync::Mutex::new(children));
    let stop_flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (restarts_tx, restarts) = tokio::sync::watch::channel(0u32);
    let supervisor = match o.respawn {
        Some(delay) if !o.check && all_alive => Some(tokio::spawn(supervise(
            std::sync::Arc::clone(&shared),
            o.clone(),
            extras,
            logs.map(Path::to_path_buf),
            delay,
            std::sync::Arc::clone(&stop_flag),
            restarts_tx,
        ))),
        _ => None,
    };
    if o.retrieve && all_alive {
        task_ok = retrieve(&mut node, &o, &out_dir, logs.is_some(), restarts).await;
    } else if !o.check && all_alive {
        println!("running; press Ctrl-C to stop");
        shutdown_signal().await;
    }
    stop_flag.store(true, std::sync::atomic::Ordering::SeqCst);
    if let Some(s) = supervisor {
        let _ = s.await;
    }
    let mut children = std::mem::take(&mut *shared.lock().unwrap_or_else(|e| e.into_inner()));
    let recording = o.retrieve && o.record;
    let quiet = logs.is_some();
    let clean = if recording && !children.is_empty() {
        // The recorder first, with time to close the recording.
        let (rec, nodes) = children.split_at_mut(1);
        let rec_ok = stop_within(rec, Duration::from_secs(60), quiet);
        let nodes_ok = stop(nodes, quiet);
        if rec_ok {
            println!(
                "recording: {} (retrieval-replay, rosbags, Foxglove or ros2 bag open it)",
                out_dir.join("recording").display()
            );
        }
        rec_ok && nodes_ok
    } else {
        stop(&mut children, quiet)
    };
    node.stop();
    if all_alive && clean && task_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Starts again, `delay` after it ended, every node of `children` that ends
/// while the set runs, with the arguments it was started with (its log
/// continued), until `stop`; each restart of the motion coordinator bumps
/// `coordinator_restarts`.
async fn supervise(
    children: std::sync::Arc<std::sync::Mutex<Vec<(String, Child)>>>,
    o: Options,
    extras: Vec<(String, Vec<String>)>,
    logs: Option<PathBuf>,
    delay: Duration,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    coordinator_restarts: tokio::sync::watch::Sender<u32>,
) {
    use std::sync::atomic::Ordering;
    let mut due: Vec<(String, Instant)> = Vec::new();
    while !stop.load(Ordering::SeqCst) {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let Ok(mut ch) = children.lock() else { return };
        for (name, child) in ch.iter_mut() {
            if !NODES.contains(&name.as_str()) || due.iter().any(|(n, _)| n == name) {
                continue;
            }
            if let Ok(Some(status)) = child.try_wait() {
                eprintln!(
                    "[retrieval_launch] {name} ended ({status}); starting it again in {:.1} s",
                    delay.as_secs_f64()
                );
                due.push((name.clone(), Instant::now() + delay));
            }
        }
        let now = Instant::now();
        let (ready, waiting): (Vec<_>, Vec<_>) = due.drain(..).partition(|(_, t)| *t <= now);
        due = waiting;
        for (name, _) in ready {
            if stop.load(Ordering::SeqCst) {
                break;
            }
            let extra = extras
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, e)| e.as_slice())
                .unwrap_or(&[]);
            match spawn(&o, &name, extra, logs.as_deref(), true) {
                Ok(c) => {
                    eprintln!("[retrieval_launch] {name} started again (pid {})", c.id());
                    if let Some(slot) = ch.iter_mut().find(|(n, _)| *n == name) {
                        slot.1 = c;
                    }
                    if name == "motion_coordinator" {
                        coordinator_restarts.send_modify(|n| *n += 1);
                    }
                }
                Err(e) => {
                    eprintln!(
                        "[retrieval_launch] {e}; trying again in {:.1} s",
                        delay.as_secs_f64()
                    );
                    due.push((name, Instant::now() + delay));
                }
            }
        }
    }
}

/// Runs the retrieval through the motion coordinator's action, printing its progress.
/// The progress display: a live line on a terminal (quiet runs), else one
/// printed line per change.
fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    if !quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{spinner:.cyan} [{elapsed:>5}] {wide_msg}")
    {
        bar.set_style(style);
    }
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

async fn retrieve(
    node: &mut RosNode<Params>,
    o: &Options,
    out: &Path,
    quiet: bool,
    mut coordinator_restarts: tokio::sync::watch::Receiver<u32>,
) -> bool {
    use retrieval_msgs::action::{RetrieveObjects, RetrieveObjectsGoal};
    let client = match node.action_client::<RetrieveObjects>("/retrieve_objects") {
        Ok(c) => c,
        Err(e) => {
            eprintln!("[retrieval_launch] {e}");
            return false;
        }
    };
    println!(
        "\nretrieving the objects of scene {:?} (time scale {}):",
        o.scene, o.time_scale
    );
    let started = Instant::now();
    // A goal dies with its coordinator: when the supervisor starts the
    // coordinator again (--respawn), the goal is sent anew, at most this often.
    const GOALS: u32 = 4;
    let mut goals = 0;
    let outcome = loop {
        goals += 1;
        coordinator_restarts.mark_unchanged();
        let id = match retrieval_kit::calls::send_goal::<RetrieveObjects>(
            &client,
            RetrieveObjectsGoal::default(),
            "the motion coordinator",
        )
        .await
        {
            Ok(id) => id,
            Err(e) => {
                eprintln!("[retrieval_launch] {e}");
                return false;
            }
        };
        let bar = progress_bar(quiet);
        let feedback = async {
            let mut s = Box::pin(client.feedback_stream(id));
            let mut last = String::new();
            while let Some(item) = futures::StreamExt::next(&mut s).await {
                if let Ok(f) = item {
                    let line = format!(
                        "{:>10} | removed {:>2} | attempts {:>2} | {}",
                        f.stage, f.objects_removed, f.attempts, f.message
                    );
                    if line != last {
                        if bar.is_hidden() {
                            println!("  [{:>6.1} s] {line}", started.elapsed().as_secs_f64());
                        } else {
                            bar.set_message(line.clone());
                        }
                        last = line;
                    }
                }
            }
        };
        let result =
            tokio::time::timeout(Duration::from_secs(3600), client.async_request_result(id));
        // SIGINT / SIGTERM while the retrieval runs: give up on it, and the
        // caller stops every node (none is left running on the domain).
        let interrupted = shutdown_signal();
        tokio::pin!(feedback);
        tokio::pin!(result);
        tokio::pin!(interrupted);
        let restarted = coordinator_restarts.changed();
        tokio::pin!(restarted);
        let got = loop {
            tokio::select! {
                () = &mut feedback => {}
                r = &mut result => break Some(r),
                _ = &mut restarted => break None,
                () = &mut interrupted => {
                    bar.finish_and_clear();
                    eprintln!("[retrieval_launch] interrupted: stopping the nodes");
                    return false;
                }
            }
        };
        bar.finish_and_clear();
        match got {
            Some(r) => break r,
            None if goals < GOALS => eprintln!(
                "[retrieval_launch] the motion coordinator was started again: its goal ended with \
                 it; sending the goal again (goal {} of at most {GOALS})",
                goals + 1
            ),
            None => {
                eprintln!(
                    "[retrieval_launch] the motion coordinator was started again {goals} times: \
                     giving up on the retrieval"
                );
                return false;
            }
        }
    };
    match outcome {
        Ok(Ok((_, r))) => {
            println!(
                "\n{}: {} object(s) removed in {} attempt(s), {} anomaly(ies), {} rescan(s), {:.0} s",
                if r.success { "done" } else { "stopped" },
                r.objects_removed,
                r.attempts,
                r.anomalies,
                r.rescans,
                started.elapsed().as_secs_f64()
            );
            println!("{}", r.message);
            for (id, why) in r.left_object_ids.iter().zip(&r.left_reasons) {
                println!("  left: object {id}: {why}");
            }
            println!("\nrun report and figures: {}", out.display());
            if !r.report_path.is_empty() {
                println!("  {}", r.report_path);
            }
            r.success
        }
        Ok(Err(e)) => {
            eprintln!("[retrieval_launch] no result: {e:?}");
            false
        }
        Err(_) => {
            eprintln!("[retrieval_launch] the retrieval did not finish within an hour");
            false
        }
    }
}
