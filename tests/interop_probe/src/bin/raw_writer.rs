//! `raw_writer`: a plain DDS participant that writes given bytes, unchecked,
//! as samples of any DDS topic under any type name: the fuzzing tests'
//! way to reach inputs that rclpy cannot publish raw bytes to, such as a
//! service's request topic (`rq/<service>Request`) or an action's goal
//! requests (`rq/<action>/_action/send_goalRequest`).
//!
//! ```text
//! raw_writer --topic rq/gus/get_parametersRequest \
//!            --type rcl_interfaces::srv::dds_::GetParameters_Request_ \
//!            --payloads FILE [--match-timeout 30]
//! ```
//!
//! FILE holds samples as a 4-byte little-endian length and that many bytes,
//! each a serialized message with its 4-byte encapsulation header (as
//! `rclpy.serialization.serialize_message` gives it) or any prefix of one:
//! the bytes after the header go out as the payload of a CDR_LE sample,
//! shorter samples as an empty one. Samples carry no related sample
//! identity, like a plain DDS writer's. The writer is reliable and volatile
//! (a service's request QoS); it waits until a reader of the topic is
//! discovered, writes everything, then waits for the last acknowledgement
//! and prints `written N` on stdout. Exit code 1 when no reader showed up.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use ros2_client::dds::rustdds::{
    self, DomainParticipant, QosPolicyBuilder, RepresentationIdentifier, TopicKind,
    policy::{Durability, History, Reliability},
};

/// A sample: bytes as they are.
struct Raw(Vec<u8>);

/// Serializes a [`Raw`] as its bytes.
struct RawAdapter;

impl rustdds::no_key::SerializerAdapter<Raw> for RawAdapter {
    type Error = std::convert::Infallible;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &Raw) -> Result<rustdds::bytes::Bytes, Self::Error> {
        Ok(rustdds::bytes::Bytes::copy_from_slice(&value.0))
    }
}

struct Args {
    topic: String,
    type_name: String,
    payloads: String,
    match_timeout: Duration,
}

fn args() -> Result<Args, String> {
    let mut a = std::env::args().skip(1);
    let (mut topic, mut type_name, mut payloads, mut match_timeout) = (None, None, None, 30.0);
    while let Some(flag) = a.next() {
        let value = a.next().ok_or(format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--topic" => topic = Some(value),
            "--type" => type_name = Some(value),
            "--payloads" => payloads = Some(value),
            "--match-timeout" => {
                match_timeout = value
                    .parse::<f64>()
                    .map_err(|e| format!("--match-timeout: {e}"))?;
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(Args {
        topic: topic.ok_or("--topic is required")?,
        type_name: type_name.ok_or("--type is required")?,
        payloads: payloads.ok_or("--payloads is required")?,
        match_timeout: Duration::from_secs_f64(match_timeout.max(0.0)),
    })
}

/// The samples of a payload file (see the module's documentation).
fn read_payloads(path: &str) -> Result<Vec<Vec<u8>>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let mut out = Vec::new();
    let mut rest = bytes.as_slice();
    while !rest.is_empty() {
        let (len, tail) = rest
            .split_at_checked(4)
            .ok_or(format!("{path}: a length cut short"))?;
        let n = u32::from_le_bytes([len[0], len[1], len[2], len[3]]) as usize;
        let (sample, tail) = tail
            .split_at_checked(n)
            .ok_or(format!("{path}: a sample cut short"))?;
        out.push(sample.get(4..).unwrap_or_default().to_vec());
        rest = tail;
    }
    Ok(out)
}

fn run(args: &Args) -> Result<usize, String> {
    let samples = read_payloads(&args.payloads)?;
    let domain = std::env::var("ROS_DOMAIN_ID")
        .ok()
        .and_then(|d| d.parse().ok())
        .unwrap_or(0u16);
    let dp = DomainParticipant::new(domain).map_err(|e| format!("participant: {e}"))?;
    let qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_secs(1),
        })
        .durability(Durability::Volatile)
        .history(History::KeepAll)
        .build();
    let topic = dp
        .create_topic(
            args.topic.clone(),
            args.type_name.clone(),
            &qos,
            TopicKind::NoKey,
        )
        .map_err(|e| format!("topic: {e}"))?;
    let publisher = dp
        .create_publisher(&qos)
        .map_err(|e| format!("publisher: {e}"))?;
    let writer = publisher
        .create_datawriter_no_key::<Raw, RawAdapter>(&topic, None)
        .map_err(|e| format!("writer: {e}"))?;
    let start = Instant::now();
    let reader_seen = || {
        dp.discovered_readers()
            .iter()
            .any(|r| *r.subscription_topic_data.topic_name() == args.topic)
    };
    while !reader_seen() {
        if start.elapsed() > args.match_timeout {
            return Err(format!(
                "no reader of {} within {:?}",
                args.topic, args.match_timeout
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500)); // for the reader to match our writer
    let mut written = 0;
    for (k, sample) in samples.into_iter().enumerate() {
        // A reliable writer blocks (up to max_blocking_time) when its window
        // is full; a sample it could not place is counted as not written.
        if writer.write(Raw(sample), None).is_ok() {
            written += 1;
        }
        if k % 10 == 9 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let _ = writer.wait_for_acknowledgments(Duration::from_secs(10));
    Ok(written)
}

fn main() -> ExitCode {
    let args = match args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("raw_writer: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(n) => {
            println!("written {n}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("raw_writer: {e}");
            ExitCode::FAILURE
        }
    }
}
