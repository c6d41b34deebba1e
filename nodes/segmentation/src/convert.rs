//! Conversions between the messages and the segmentation's domain types.

use retrieval_geometry::{Iso3, iso_from_pose};
use retrieval_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use retrieval_msgs::msg::{CulledRegion, SceneObject, SceneObjects, Subscan};
use retrieval_msgs::sensor_msgs::{PointCloud2, PointField};
use retrieval_msgs::std_msgs::{ColorRGBA, Header};
use retrieval_msgs::visualization_msgs::{Marker, MarkerArray};

use crate::InputError;
use crate::merge::RangeImage;
use crate::pipeline::{SegObject, Segmentation};

/// A checked subscan's range image.
pub fn range_image(index: usize, s: &Subscan, max_pixels: u64) -> Result<RangeImage, InputError> {
    let img = retrieval_kit::image::height_image(&s.range_image, max_pixels)
        .map_err(|source| InputError::Image { index, source })?;
    Ok(RangeImage {
        world_from_image: iso_from_pose(&s.world_from_image),
        res_x: s.resolution_x,
        res_y: s.resolution_y,
        width: img.width,
        height: img.height,
        data: img.data,
    })
}

/// The scene message.
pub fn scene_message(
    seg: &Segmentation,
    set_id: u32,
    plane_z: f64,
    header: &Header,
) -> SceneObjects {
    let objects = seg
        .objects
        .iter()
        .map(|o: &SegObject| {
            let status = if o.fitted {
                SceneObject::STATUS_FITTED
            } else {
                SceneObject::STATUS_UNIDENTIFIED
            };
            SceneObject {
                fit_residual: o.rms,
                fit_quality: o.quality,
                area_pixels: u32::try_from(o.area).unwrap_or(u32::MAX),
                num_points: u32::try_from(o.num_points).unwrap_or(u32::MAX),
                split_from: o.split_from,
                touches_border: o.touches_border,
                ..retrieval_geometry::scene_object(o.id, status, &o.sq.params(), o.bbox)
            }
        })
        .collect();
    SceneObjects {
        header: header.clone(),
        set_id,
        support_plane_z: plane_z,
        objects,
        culled: seg
            .culled
            .iter()
            .map(|c| CulledRegion {
                centroid: Point {
                    x: c.centroid.x,
                    y: c.centroid.y,
                    z: c.centroid.z,
                },
                area_pixels: u32::try_from(c.area).unwrap_or(u32::MAX),
                area_m2: c.area_m2,
            })
            .collect(),
        highest_surface: seg.highest_surface,
    }
}

/// The merged height map as a 32FC1 image (REP-118), its frame the map's corner.
pub fn height_map_image(seg: &Segmentation, header: &Header) -> retrieval_msgs::sensor_msgs::Image {
    let m = &seg.map;
    retrieval_kit::image::to_image(
        header.clone(),
        u32::try_from(m.width).unwrap_or(0),
        u32::try_from(m.height).unwrap_or(0),
        &m.data,
    )
}

/// The points of the objects' regions as an x, y, z float32 cloud in the world frame.
#[allow(clippy::cast_possible_truncation)]
pub fn cloud(seg: &Segmentation, header: &Header) -> PointCloud2 {
    let m = &seg.map;
    let mut data = Vec::new();
    let mut n = 0u32;
    for (c, l) in seg.labels.iter().enumerate() {
        if *l == 0 {
            continue;
        }
        let p = m.world_point(c % m.width, c / m.width);
        for v in [p.x, p.y, p.z] {
            data.extend_from_slice(&(v as f32).to_le_bytes());
        }
        n += 1;
    }
    let field = |name: &str, offset| PointField {
        name: name.into(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    PointCloud2 {
        header: header.clone(),
        height: 1,
        width: n,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        is_bigendian: false,
        point_step: 12,
        row_step: 12 * n,
        data,
        is_dense: true,
    }
}

fn pose(t: &Iso3) -> Pose {
    retrieval_geometry::pose_from_iso(t)
}

/// RViz markers: each superquadric as a triangle mesh, obstacle boxes, labels.
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap
)]
pub fn markers(seg: &Segmentation, header: &Header) -> MarkerArray {
    let mut out = vec![Marker {
        header: header.clone(),
        ns: "objects".into(),
        action: Marker::DELETEALL,
        ..Default::default()
    }];
    let identity = Pose {
        orientation: Quaternion {
            w: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    for o in &seg.objects {
        let id = o.id as i32;
        if o.fitted {
            let (ne, no) = (12usize, 24usize);
            let mut pts = Vec::new();
            let at = |i: usize, j: usize| {
                let eta =
                    -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / ne as f64;
                let om = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * j as f64 / no as f64;
                let p = o.sq.surface_point(eta, om);
                Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                }
            };
            for i in 0..ne {
                for j in 0..no {
                    let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                    pts.extend([a.clone(), b, c.clone(), a, c, d]);
                }
            }
            out.push(Marker {
                header: header.clone(),
                ns: "superquadrics".into(),
                id,
                r#type: Marker::TRIANGLE_LIST,
                action: Marker::ADD,
                pose: identity.clone(),
                scale: Vector3 {
                    x: 1.0,
                    y: 1.0,
                    z: 1.0,
                },
                color: ColorRGBA::rgba(0.2, 0.6, 0.9, 0.8),
                points: pts,
                ..Default::default()
            });
        } else {
            let (lo, hi) = o.bbox;
            let c = (lo + hi) / 2.0;
            out.push(Marker {
                header: header.clone(),
                ns: "obstacles".into(),
                id,
                r#type: Marker::CUBE,
                action: Marker::ADD,
                pose: pose(&Iso3::translation(c.x, c.y, c.z)),
                scale: Vector3 {
                    x: hi.x - lo.x,
                    y: hi.y - lo.y,
                    z: (hi.z - lo.z).max(1e-3),
                },
                color: ColorRGBA::rgba(0.6, 0.6, 0.6, 0.6),
                ..Default::default()
            });
        }
        let (_, hi) = o.bbox;
        let c = o.sq.world_from_object.translation.vector;
        out.push(Marker {
            header: header.clone(),
            ns: "labels".into(),
            id,
            r#type: Marker::TEXT_VIEW_FACING,
            action: Marker::ADD,
            pose: pose(&Iso3::translation(c.x, c.y, hi.z + 0.02)),
            scale: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.015,
            },
            color: ColorRGBA::rgba(1.0, 1.0, 1.0, 1.0),
            text: format!(
                "{} {} q={:.2}",
                o.id,
                if o.fitted { "sq" } else { "obstacle" },
                o.quality
            ),
            ..Default::default()
        });
    }
    MarkerArray { markers: out }
}
