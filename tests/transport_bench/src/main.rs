//! `transport_bench`: the Rust side of the transport benchmark
//! (`tests/bench/transport_bench.py`).
//!
//! - `transport_bench pub SIZE COUNT PERIOD_MS`: waits for a subscriber of
//!   `bench/images`, then publishes COUNT `sensor_msgs/Image`s of SIZE data
//!   bytes, PERIOD_MS apart (0: back to back), each stamped with its send
//!   time (system clock); prints `{"first_send_ns": ..}`.
//! - `transport_bench sub COUNT TIMEOUT_S`: receives up to COUNT images for at
//!   most TIMEOUT_S seconds and prints `{"received": n, "latency_ns": [...],
//!   "last_receive_ns": ..}` (latency = receive time - stamp, one host).
//!
//! QoS: reliable, volatile, keep last COUNT (nothing is dropped for depth).

use std::process::ExitCode;
use std::time::Duration;

use futures::StreamExt;
use retrieval_kit::{NodeParams, RosNode};
use retrieval_msgs::sensor_msgs::Image;
use retrieval_msgs::std_msgs::Header;
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Params {}
impl NodeParams for Params {}

fn qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_secs(30)))
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: depth.max(1),
        })
}

fn system_ns() -> i64 {
    ros2_client::builtin_interfaces::Time::now().to_nanos()
}

fn arg<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> Result<T, String> {
    args.get(i)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("argument {i} ({what}) missing or invalid"))
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("transport_bench") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("transport_bench: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let args = node.other_args().to_vec();
    let out = match args.first().map(String::as_str) {
        Some("pub") => publish(&mut node, &args).await,
        Some("sub") => subscribe(&mut node, &args).await,
        _ => Err("usage: transport_bench pub SIZE COUNT PERIOD_MS | sub COUNT TIMEOUT_S".into()),
    };
    node.stop();
    match out {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("transport_bench: {e}");
            ExitCode::FAILURE
        }
    }
}

async fn publish(node: &mut RosNode<Params>, args: &[String]) -> Result<String, String> {
    let size: usize = arg(args, 1, "SIZE")?;
    let count: usize = arg(args, 2, "COUNT")?;
    let period_ms: u64 = arg(args, 3, "PERIOD_MS")?;
    let publisher = node
        .publisher::<Image>("bench/images", qos(count))
        .map_err(|e| e.to_string())?;
    // Wait for the subscriber (its readiness is announced on bench/ready).
    let ready = node
        .subscription::<retrieval_msgs::std_msgs::StringMsg>(
            "bench/ready",
            retrieval_kit::qos::results(),
        )
        .map_err(|e| e.to_string())?;
    let mut ready = Box::pin(ready.async_stream());
    tokio::time::timeout(Duration::from_secs(60), ready.next())
        .await
        .map_err(|_| "no subscriber announced itself on bench/ready within 60 s")?;
    // Let the reliable writer match the reader before the first sample.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let data = vec![0x5a_u8; size];
    let mut first_send = None;
    for k in 0..count {
        let stamp = system_ns();
        first_send.get_or_insert(stamp);
        let mut header = Header::now(&k.to_string());
        header.stamp = retrieval_msgs::builtin_interfaces::Time::from_nanos(stamp);
        let image = Image {
            header,
            height: 1,
            width: u32::try_from(size).unwrap_or(u32::MAX),
            encoding: "8UC1".into(),
            is_bigendian: 0,
            step: u32::try_from(size).unwrap_or(u32::MAX),
            data: data.clone(),
        };
        publisher
            .async_publish(image)
            .await
            .map_err(|e| format!("publish {k}: {e:?}"))?;
        if period_ms > 0 {
            tokio::time::sleep(Duration::from_millis(period_ms)).await;
        }
    }
    // Keep the writer up while the reader repairs what it lost.
    tokio::time::sleep(Duration::from_secs(5)).await;
    Ok(serde_json::json!({ "first_send_ns": first_send }).to_string())
}

async fn subscribe(node: &mut RosNode<Params>, args: &[String]) -> Result<String, String> {
    let count: usize = arg(args, 1, "COUNT")?;
    let timeout: f64 = arg(args, 2, "TIMEOUT_S")?;
    let sub = node
        .subscription::<Image>("bench/images", qos(count))
        .map_err(|e| e.to_string())?;
    let ready = node
        .publisher::<retrieval_msgs::std_msgs::StringMsg>(
            "bench/ready",
            retrieval_kit::qos::results(),
        )
        .map_err(|e| e.to_string())?;
    ready
        .publish(retrieval_msgs::std_msgs::StringMsg {
            data: "ready".into(),
        })
        .map_err(|e| format!("{e:?}"))?;
    let mut stream = Box::pin(sub.async_stream());
    let mut latency = Vec::with_capacity(count);
    let mut last = 0;
    let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(timeout);
    while latency.len() < count {
        match tokio::time::timeout_at(deadline, stream.next()).await {
            Ok(Some(Ok((image, _)))) => {
                last = system_ns();
                let sent = i64::from(image.header.stamp.sec) * 1_000_000_000
                    + i64::from(image.header.stamp.nanosec);
                latency.push(last - sent);
            }
            Ok(Some(Err(e))) => return Err(format!("receive: {e:?}")),
            Ok(None) | Err(_) => break,
        }
    }
    Ok(serde_json::json!({
        "received": latency.len(),
        "latency_ns": latency,
        "last_receive_ns": last,
    })
    .to_string())
}
