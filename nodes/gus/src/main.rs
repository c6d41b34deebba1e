//! The `gus` node: range-image assembly.
//!
//! Subscribes to `scan_trigger` (START opens a subscan, STOP closes it) and
//! `stripe_frames`; publishes one `Subscan` per START/STOP pair on
//! `subscans`, with `frames_received` next to `frames_expected` so that a
//! lost frame is never a silent hole. Frames that arrive before their START
//! are held briefly; frames still on their way at STOP get
//! `late_frame_grace` seconds. Malformed frames and triggers are logged with
//! the reason and dropped; counts are on `/diagnostics`.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use futures::StreamExt;
use gus::{Assembler, Params, SubscanGeometry};
use retrieval_geometry::{iso_from_pose, pose_from_iso, pose_is_finite};
use retrieval_kit::diagnostics::Health;
use retrieval_kit::{RosNode, info, node::shutdown_signal, qos};
use retrieval_msgs::msg::{ScanTrigger, StripeFrame, Subscan};
use retrieval_msgs::std_msgs::Header;

struct Open {
    trigger: ScanTrigger,
    asm: Assembler,
    opened: Instant,
    stop_deadline: Option<Instant>,
    /// Time spent detecting and triangulating this subscan's frames.
    busy: Duration,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    let mut node = match RosNode::<Params>::start("gus") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("[ERROR] [gus]: cannot start: {e}");
            return ExitCode::FAILURE;
        }
    };
    let endpoints = (
        node.subscription::<ScanTrigger>("scan_trigger", qos::commands()),
        node.subscription::<StripeFrame>("stripe_frames", qos::sensor_stream()),
        node.publisher::<Subscan>("subscans", qos::commands()),
        node.health(),
    );
    let (triggers, frames, out, diag) = match endpoints {
        (Ok(t), Ok(f), Ok(o), Ok(d)) => (t, f, o, d),
        (Err(e), ..) | (_, Err(e), ..) | (_, _, Err(e), _) | (.., Err(e)) => {
            retrieval_kit::error!(node.logger, "cannot create endpoints: {e}");
            node.stop();
            return ExitCode::FAILURE;
        }
    };
    let mut open: Option<Open> = None;
    let mut early: Vec<StripeFrame> = Vec::new();
    let mut trig_stream = Box::pin(triggers.async_stream());
    let mut frame_stream = Box::pin(frames.async_stream());
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    let res_z = node.params.get().scanner.resolution_z();
    let publish = |o: Open, logger: &retrieval_kit::log::Logger, why: &str| {
        let t = &o.trigger;
        let g = o.asm.geometry();
        #[allow(clippy::cast_possible_truncation)]
        let msg = Subscan {
            header: Header {
                stamp: t.header.stamp.clone(),
                frame_id: t.header.frame_id.clone(),
            },
            set_id: t.set_id,
            subscan_index: t.subscan_index,
            grid_row: t.grid_row,
            grid_col: t.grid_col,
            direction_index: t.direction_index,
            range_image: retrieval_kit::image::to_image(
                Header::now(&t.header.frame_id),
                g.columns as u32,
                g.rows as u32,
                &o.asm.data,
            ),
            world_from_image: pose_from_iso(&g.world_from_image),
            resolution_x: g.resolution_x,
            resolution_y: g.resolution_y,
            resolution_z: res_z,
            scan_direction: t.scan_direction.clone(),
            scan_velocity: t.scan_velocity,
            frames_expected: t.frames_expected,
            frames_received: o.asm.frames_received,
        };
        let valid = o.asm.data.iter().filter(|v| v.is_finite()).count();
        info!(
            logger,
            "subscan {}/{} ({why}): {} of {} frames, {} x {} px, {:.1} % with a return; processing {:.1} ms",
            t.set_id,
            t.subscan_index,
            o.asm.frames_received,
            t.frames_expected,
            g.columns,
            g.rows,
            100.0 * valid as f64 / o.asm.data.len().max(1) as f64,
            o.busy.as_secs_f64() * 1e3
        );
        let _ = out.publish(msg);
    };
    loop {
        let params = node.params.get();
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tick.tick() => {
                let now = Instant::now();
                let due = open.as_ref().is_some_and(|o| {
                    o.stop_deadline.is_some_and(|d| now >= d)
                        || now.duration_since(o.opened).as_secs_f64() > params.subscan_timeout
                });
                if due && let Some(o) = open.take() {
                    let why = if o.stop_deadline.is_some() { "stopped" } else { "timed out without STOP" };
                    publish(o, &node.logger, why);
                }
            }
            item = trig_stream.next() => {
                let Some(item) = item else { break };
                let t = match item {
                    Ok((t, _)) => t,
                    Err(e) => {
                        diag.reject("scan_trigger", format!("undecodable trigger: {e:?}"));
                        continue;
                    }
                };
                match t.command {
                    ScanTrigger::START => match geometry_of(&t) {
                        Ok(g) => {
                            diag.accept("scan_trigger");
                            if let Some(o) = open.take() {
                                publish(o, &node.logger, "superseded by a new START");
                            }
                            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                            let asm = Assembler::new(g, params.scanner.clone(), params.projection_correction, params.min_peak as u8);
                            let mut o = Open { trigger: t, asm, opened: Instant::now(), stop_deadline: None, busy: Duration::ZERO };
                            for f in std::mem::take(&mut early) {
                                if f.set_id == o.trigger.set_id && f.subscan_index == o.trigger.subscan_index {
                                    add(&mut o, &f, &diag);
                                }
                            }
                            open = Some(o);
                        }
                        Err(reason) => diag.reject("scan_trigger", format!("START trigger {}/{}: {reason}", t.set_id, t.subscan_index)),
                    },
                    ScanTrigger::STOP => {
                        match open.as_mut() {
                            Some(o) if o.trigger.set_id == t.set_id && o.trigger.subscan_index == t.subscan_index => {
                                diag.accept("scan_trigger");
                                o.stop_deadline = Some(Instant::now() + Duration::from_secs_f64(params.late_frame_grace));
                                if o.asm.frames_received >= o.trigger.frames_expected
                                    && let Some(o) = open.take() {
                                    publish(o, &node.logger, "stopped");
                                }
                            }
                            _ => diag.reject("scan_trigger", format!("STOP for {}/{} with no such subscan open", t.set_id, t.subscan_index)),
                        }
                    }
                    c => diag.reject("scan_trigger", format!("unknown trigger command {c}")),
                }
            }
            item = frame_stream.next() => {
                let Some(item) = item else { break };
                let f = match item {
                    Ok((f, _)) => f,
                    Err(e) => {
                        diag.reject("stripe_frames", format!("undecodable frame: {e:?}"));
                        continue;
                    }
                };
                match open.as_mut() {
                    Some(o) if o.trigger.set_id == f.set_id && o.trigger.subscan_index == f.subscan_index => {
                        add(o, &f, &diag);
                        if o.stop_deadline.is_some() && o.asm.frames_received >= o.trigger.frames_expected
                            && let Some(o) = open.take() {
                            publish(o, &node.logger, "stopped");
                        }
                    }
                    _ => {
                        // Before its START (topics are not ordered with each other): hold a few.
                        if early.len() >= 64 {
                            early.remove(0);
                        }
                        early.push(f);
                    }
                }
            }
        }
    }
    node.stop();
    ExitCode::SUCCESS
}

fn add(o: &mut Open, f: &StripeFrame, health: &Health) {
    let img = &f.image;
    let checked = o
        .asm
        .check_frame(
            img.width,
            img.height,
            img.step,
            &img.encoding,
            img.data.len(),
        )
        .and_then(|()| {
            if pose_is_finite(&f.world_from_scanner) {
                Ok(())
            } else {
                Err(gus::FrameError::Pose)
            }
        })
        .and_then(|()| {
            let started = Instant::now();
            let r = o.asm.add_frame(
                &img.data,
                img.step as usize,
                &iso_from_pose(&f.world_from_scanner),
            );
            o.busy += started.elapsed();
            r
        });
    match checked {
        Ok(_) => health.accept("stripe_frames"),
        Err(e) => health.reject(
            "stripe_frames",
            format!(
                "stripe frame {}/{}/{}: {e}",
                f.set_id, f.subscan_index, f.frame_index
            ),
        ),
    }
}

fn geometry_of(t: &ScanTrigger) -> Result<SubscanGeometry, String> {
    if !pose_is_finite(&t.world_from_image) {
        return Err("world_from_image is not a finite pose".into());
    }
    for (name, v) in [
        ("resolution_x", t.resolution_x),
        ("resolution_y", t.resolution_y),
    ] {
        retrieval_geometry::require_positive(name, v)?;
    }
    let pixels = u64::from(t.columns) * u64::from(t.frames_expected);
    if t.columns == 0 || t.frames_expected == 0 || pixels > 16 * 1024 * 1024 {
        return Err(format!(
            "a {} x {} range image is empty or too large",
            t.columns, t.frames_expected
        ));
    }
    Ok(SubscanGeometry {
        world_from_image: iso_from_pose(&t.world_from_image),
        resolution_x: t.resolution_x,
        resolution_y: t.resolution_y,
        columns: t.columns as usize,
        rows: t.frames_expected as usize,
    })
}
