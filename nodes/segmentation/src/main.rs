//! The `segmentation` node.
//!
//! Subscribes to `subscan_sets`; checks every subscan before any kernel runs
//! (a malformed set is logged with its reason and dropped, nothing is
//! published for it); merges, thresholds, grows regions and fits
//! superquadrics; publishes `scene_objects`, the merged `height_map`
//! (32FC1), `cloud` (PointCloud2), `~/markers` and `/diagnostics`; serves
//! `~/fit` (`FitRangeImage`) for a single given range image; writes the
//! merged range image and the superquadrics as PNGs when `figure_dir` is set.

use std::process::ExitCode;

use futures::StreamExt;
use retrieval_geometry::{iso_from_pose, pose_is_finite};
use retrieval_kit::{RosNode, info, node::shutdown_signal, qos, warn};
use retrieval_msgs::msg::{SceneObjects, SubscanSet};
use retrieval_msgs::sensor_msgs::{Image, PointCloud2};
use retrieval_msgs::srv::{FitRangeImage, FitRangeImageRequest, FitRangeImageResponse};
use retrieval_msgs::std_msgs::Header;
use retrieval_msgs::visualization_msgs::MarkerArray;
use segmentation::convert::{cloud, height_map_image, markers, range_image, scene_message};
use segmentation::merge::RangeImage;
use segmentation::pipeline::{Segmentation, segment};
use segmentation::{Params, check_subscan_set};

struct Outputs {
    scenes: ros2_client::dds::Publisher<SceneObjects>,
    maps: ros2_client::dds::Publisher<Image>,
    clouds: ros2_client::dds::Publisher<PointCloud2>,
    markers: ros2_client::dds::Publisher<MarkerArray>,
}

fn summary(seg: &Segmentation) -> String {
    let fitted = seg.objects.iter().filter(|o| o.fitted).count();
    format!(
        "{} regions, {} objects ({fitted} fitted, {} unidentified, {} from splits), {} speckles rejected; merge {:.0} ms, regions {:.0} ms, fitting {:.0} ms",
        seg.regions_found,
        seg.objects.len(),
        seg.objects.len() - fitted,
        seg.objects.iter().filter(|o| o.split_from > 0).count(),
        seg.speckles,
        seg.timings.merge * 1e3,
        seg.timings.regions * 1e3,
        seg.timings.fitting * 1e3
    )
}

fn write_figures(seg: &Segmentation, p: &Params, set_id: u32) -> Result<Vec<String>, String> {
    use segmentation::figures::{merged_range_image, superquadrics_from_above};
    let dir = std::path::Path::new(&p.figure_dir);
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let extent = retrieval_figures::Extent::from_corners(&p.figure_extent)?;
    let title = |what: &str| {
        if p.figure_label.is_empty() {
            format!("scan {set_id}: {what}")
        } else {
            format!("{}, scan {set_id}: {what}", p.figure_label)
        }
    };
    let a = dir.join(format!("merged_range_image_{set_id}.png"));
    merged_range_image(seg, &title("merged range image"), extent).write(&a)?;
    let b = dir.join(format!("superquadrics_{set_id}.png"));
    superquadrics_from_above(seg, &title("superquadrics from above"), extent).write(&b)?;
    Ok(vec![a.display().to_string(), b.display().to_string()])
}

async fn run_segmentation(
    images: Vec<RangeImage>,
    region: retrieval_geometry::Iso3,
    lx: f64,
    ly: f64,
    p: Params,
) -> Option<Segmentation> {
    tokio::task::spawn_blocking(move || segment(&images, &region, lx, ly, &p))
        .await
        .ok()
}

fn images_of(set: &SubscanSet, p: &Params) -> Result<Vec<RangeImage>, String> {
    check_subscan_set(set, p).map_err(|e| e.to_string())?;
    #[allow(clippy::cast_sign_loss)]
    let max = p.max_pixels as u64;
    set.subscans
        .iter()
        .enumerate()
        .map(|(i, s)| range_image(i, s, max).map_err(|e| e.to_string()))
        .collect()
}

fn fit_request(
    req: &FitRangeImageRequest,
    p: &Params,
) -> Result<(Vec<RangeImage>, retrieval_geometry::Iso3, f64, f64), String> {
    if !pose_is_finite(&req.world_from_image) {
        return Err("world_from_image is not a finite pose".into());
    }
    for (n, v) in [
        ("resolution_x", req.resolution_x),
        ("resolution_y", req.resolution_y),
    ] {
        retrieval_geometry::require_positive(n, v)?;
    }
    if !req.support_plane_z.is_finite() {
        return Err("support_plane_z is not finite".into());
    }
    #[allow(clippy::cast_sign_loss)]
    let img = retrieval_kit::image::height_image(&req.range_image, p.max_pixels as u64)
        .map_err(|e| format!("range image: {e}"))?;
    if img.valid_fraction() == 0.0 {
        return Err("range image: no pixel has a return (all NaN)".into());
    }
    let world_from_image = iso_from_pose(&req.world_from_image);
    #[allow(clippy::cast_precision_loss)]
    let (lx, ly) = (
        img.width as f64 * req.resolution_x,
        img.height as f64 * req.resolution_y,
    );
    let region = world_from_image * retrieval_geometry::Iso3::translation(lx / 2.0, ly / 2.0, 0.0);
    let mut region = region;
    region.translation.z = req.support_plane_z;
    let ri = RangeImage {
        world_from_image,
        res_x: req.resolution_x,
        res_y: req.resolution_y,
        width: img.width,
        height: img.height,
        data: img.data,
    };
    Ok((vec![ri], region, lx, ly))
}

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
        node.subscription::<SubscanSet>("subscan_sets", qos::inputs()),
        node.health(),
        node.publisher::<SceneObjects>("scene_objects", qos::results()),
        node.publisher::<Image>("height_map", qos::results()),
        node.publisher::<PointCloud2>("cloud", qos::results()),
        node.publisher::<MarkerArray>("~/markers", qos::results()),
        node.server::<FitRangeImage>("~/fit"),
    );
    let (sets, diag, out, server) = match endpoints {
        (Ok(s), Ok(d), Ok(scenes), Ok(maps), Ok(clouds), Ok(m), Ok(srv)) => (
            s,
            d,
            Outputs {
                scenes,
                maps,
                clouds,
                markers: m,
            },
            srv,
        ),
        (Err(e), ..)
        | (_, Err(e), ..)
        | (_, _, Err(e), ..)
        | (_, _, _, Err(e), ..)
        | (_, _, _, _, Err(e), ..)
        | (.., Err(e), _)
        | (.., Err(e)) => {
            retrieval_kit::error!(node.logger, "cannot create endpoints: {e}");
            node.stop();
            return ExitCode::FAILURE;
        }
    };
    info!(node.logger, "parameters: {:?}", node.params.get());
    let mut stream = Box::pin(sets.async_stream());
    let mut requests = Box::pin(server.receive_request_stream());
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            item = stream.next() => {
                let Some(item) = item else { break };
                let set = match item {
                    Ok((set, _)) => set,
                    Err(e) => {
                        diag.reject("subscan_sets", format!("undecodable message: {e:?}"));
                        continue;
                    }
                };
                let p = node.params.get();
                let images = match images_of(&set, &p) {
                    Ok(i) => i,
                    Err(e) => {
                        diag.reject("subscan_sets", format!("subscan set {}: {e}", set.set_id));
                        continue;
                    }
                };
                diag.accept("subscan_sets");
                let pixels: usize = images.iter().map(|i| i.data.len()).sum();
                info!(node.logger, "subscan set {}: {} subscans, {} pixels accepted", set.set_id, set.subscans.len(), pixels);
                let region = iso_from_pose(&set.world_from_region);
                let Some(seg) = run_segmentation(images, region, set.length_x, set.length_y, p.clone()).await else { continue };
                info!(node.logger, "subscan set {}: {}", set.set_id, summary(&seg));
                if !p.figure_dir.is_empty() {
                    match write_figures(&seg, &p, set.set_id) {
                        Ok(files) => info!(node.logger, "figures: {}", files.join(", ")),
                        Err(e) => warn!(node.logger, "cannot write figures: {e}"),
                    }
                }
                // Every output carries the subscan set's stamp (REP-118's rule
                // for data derived from a sensor's): a reader pairs them by it.
                let header = Header { stamp: set.header.stamp.clone(), frame_id: "world".to_string() };
                let _ = out.scenes.publish(scene_message(&seg, set.set_id, region.translation.z, &header));
                let _ = out.maps.publish(height_map_image(&seg, &header));
                let _ = out.clouds.publish(cloud(&seg, &header));
                let _ = out.markers.publish(markers(&seg, &header));
            }
            req = requests.next() => {
                let Some(req) = req else { break };
                let Some((id, req)) = diag.decoded("fit", "request", req) else { continue };
                let p = node.params.get();
                let resp = match fit_request(&req, &p) {
                    Ok((images, region, lx, ly)) => match run_segmentation(images, region, lx, ly, p).await {
                        Some(seg) => {
                            let s = summary(&seg);
                            info!(node.logger, "~/fit: {s}");
                            FitRangeImageResponse { success: true, message: s, scene: scene_message(&seg, 0, req.support_plane_z, &Header::now("world")) }
                        }
                        None => FitRangeImageResponse { success: false, message: "segmentation failed".into(), scene: SceneObjects::default() },
                    },
                    Err(e) => {
                        warn!(node.logger, "~/fit refused: {e}");
                        FitRangeImageResponse { success: false, message: e, scene: SceneObjects::default() }
                    }
                };
                if let Err(e) = server.async_send_response(id, resp).await {
                    warn!(node.logger, "cannot answer ~/fit: {e:?}");
                }
            }
        }
    }
    node.stop();
    ExitCode::SUCCESS
}
