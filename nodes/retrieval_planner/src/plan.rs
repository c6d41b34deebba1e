//! The next action (paper section 3, fig. 3): strata tallest first; within a
//! stratum the groups and their onion layers, hull objects first; for each
//! candidate the approach decision, then the lateral cone or the top grasps,
//! ranked by stability and screened for collisions; the first candidate with
//! a collision-free grasp wins, with its transport height. Every candidate
//! turned down is kept with the reason.

use retrieval_geometry::{Iso3, Rot3, Vec2, Vec3};

use crate::Params;
use crate::collision::{Box2, finger_boxes, finger_boxes_at, footprint};
use crate::convex_hull::{hull_angles, onion_layers};
use crate::grasp::{
    GraspType, grasp_types, least_wrist_rotation, spread, stability, top_orientations, top_poses,
};
use crate::groups::DistanceTable;
use crate::lateral::{Obstacle, exterior_interval, find_cone};
use crate::object_frame::{ObjectFrame, PlannerObject, object_frame};

/// Top or lateral.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// Normal to the plane of support.
    Top,
    /// Parallel to the plane of support.
    Lateral,
}

impl Approach {
    /// The message constant.
    pub fn code(self) -> u8 {
        match self {
            Self::Top => 0,
            Self::Lateral => 1,
        }
    }
}

/// A candidate turned down.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// The object.
    pub object_id: u32,
    /// The grasp, if one was tried.
    pub grasp: Option<GraspType>,
    /// The approach.
    pub approach: Approach,
    /// Why.
    pub reason: String,
}

/// The chosen action.
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    /// Target object.
    pub object_id: u32,
    /// Grasp primitive.
    pub grasp: GraspType,
    /// Approach.
    pub approach: Approach,
    /// Wrist poses: before enclosure, at enclosure, after the lift.
    pub pre_grasp: Iso3,
    /// At enclosure.
    pub grasp_pose: Iso3,
    /// After lifting to the transport height.
    pub lift: Iso3,
    /// Spread of the coupled fingers, radians.
    pub spread: f64,
    /// Opening before enclosure, metres.
    pub aperture: f64,
    /// Expected width at contact, metres.
    pub closing_width: f64,
    /// Wrist height for transport, world z.
    pub transport_height: f64,
    /// Stability score.
    pub stability: f64,
    /// Stratum (0 = tallest).
    pub stratum: u32,
    /// Group within the stratum.
    pub group: u32,
    /// Onion layer within the group (0 = hull).
    pub hull_layer: u32,
    /// Interior hull angle at the object, radians.
    pub hull_angle: f64,
    /// The finger boxes of the chosen grasp (for markers and figures).
    pub finger_boxes: Vec<Box2>,
    /// For a raised top grasp, how far down the target's side its fingers
    /// reach from its top, metres (`None`: the usual depth).
    pub raised_depth: Option<f64>,
}

/// The planner's answer: a chosen action or none, and every rejection.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// The action, `None` when nothing is graspable now.
    pub chosen: Option<Chosen>,
    /// Candidates turned down, in the order considered.
    pub rejected: Vec<Rejection>,
    /// The strata (object ids), tallest first.
    pub strata: Vec<Vec<u32>>,
    /// Per stratum, per group, the onion layers (object ids).
    pub hulls: Vec<Vec<Vec<Vec<u32>>>>,
    /// When nothing is graspable: the push to singulate an object
    /// ([`crate::push`]), or why there is none (`None` with pushes disabled).
    pub push: Option<Result<crate::push::Push, String>>,
}

/// Why a request was refused as a whole.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Two objects share an id.
    #[error("duplicate object id {0}")]
    DuplicateId(u32),
}

/// A candidate in processing order: item index, group, hull layer, hull
/// angle, and the hull neighbours before and after it.
type Candidate = (usize, u32, u32, f64, Option<Vec2>, Option<Vec2>);

/// An object as a planning pass sees it.
pub(crate) struct Item {
    pub(crate) obj: PlannerObject,
    pub(crate) frame: Option<ObjectFrame>,
    pub(crate) footprint: Box2,
    /// Margin around the fitted cross-section in the screening, metres.
    pub(crate) margin: f64,
}

/// Checks one object's numbers: its frame, or the reason it cannot be a
/// target.
fn object_checked(o: &PlannerObject, plane_z: f64, eps: f64) -> Result<ObjectFrame, String> {
    let p = &o.params;
    if !p.iter().all(|v| v.is_finite()) {
        return Err("non-finite parameters".into());
    }
    if !(p[6] > 0.0 && p[7] > 0.0 && p[8] > 0.0) {
        return Err(format!(
            "semi-axes {:.4} {:.4} {:.4} must be positive",
            p[6], p[7], p[8]
        ));
    }
    if !((0.05..=2.0).contains(&p[9]) && (0.05..=2.0).contains(&p[10])) {
        return Err(format!(
            "squareness e1 = {:.3}, e2 = {:.3} outside [0.05, 2]",
            p[9], p[10]
        ));
    }
    if p[2] < plane_z - 1e-3 {
        return Err(format!(
            "centre z = {:.3} m lies below the table at {plane_z:.3} m",
            p[2]
        ));
    }
    object_frame(p, eps)
        .ok_or_else(|| "no principal axis is vertical: not resting on the plane of support".into())
}

/// Plans the next action for `objects` resting on the plane at `plane_z`,
/// with the hand currently at `wrist`.
///
/// Beyond the paper: when nothing is graspable, a push to singulate an
/// object ([`crate::push`], with `push.enabled`). And when nothing is
/// graspable and some tall object was only left for a later pass for want of a lateral approach cone, the pass is
/// made again with top grasps for those (a tall thin object can be taken by
/// its top); the first pass's rejections are kept in front.
pub fn plan_next(
    objects: &[PlannerObject],
    plane_z: f64,
    wrist: &Iso3,
    p: &Params,
) -> Result<PlanOutcome, PlanError> {
    // The objects' frames, footprints and margins serve both passes.
    let (items, prepared) = prepare(objects, plane_z, p)?;
    let first = plan_pass(&items, prepared.clone(), plane_z, wrist, p);
    let waiting_lateral = first
        .rejected
        .iter()
        .any(|r| r.approach == Approach::Lateral && r.reason.contains("later pass"));
    let mut out = if first.chosen.is_some() || !p.lateral_approaches || !waiting_lateral {
        first
    } else {
        let top_only = Params {
            lateral_approaches: false,
            ..p.clone()
        };
        let mut second = plan_pass(&items, prepared, plane_z, wrist, &top_only);
        let mut rejected = first.rejected;
        rejected.append(&mut second.rejected);
        second.rejected = rejected;
        second
    };
    if out.chosen.is_none() && p.push.enabled && !items.is_empty() {
        out.push = Some(crate::push::choose_push(objects, &items, plane_z, wrist, p));
    }
    Ok(out)
}

/// The objects as the passes see them (frames, footprints, margins), and
/// the rejections of those that cannot be targets.
pub(crate) fn prepare(
    objects: &[PlannerObject],
    plane_z: f64,
    p: &Params,
) -> Result<(Vec<Item>, Vec<Rejection>), PlanError> {
    let mut seen = std::collections::HashSet::new();
    for o in objects {
        if !seen.insert(o.id) {
            return Err(PlanError::DuplicateId(o.id));
        }
    }
    let mut rejected = Vec::new();
    let mut items: Vec<Item> = Vec::new();
    for o in objects {
        let bbox_ok = o
            .bbox
            .0
            .iter()
            .chain(o.bbox.1.iter())
            .all(|v| v.is_finite());
        let target = o.fitted && o.obstacle.is_none();
        let (frame, problem) = if target {
            match object_checked(o, plane_z, p.vertical_epsilon) {
                Ok(f) => (Some(f), None),
                Err(why) => (None, Some(why)),
            }
        } else {
            (None, None)
        };
        let fp = match &frame {
            Some(f) => footprint(f, plane_z),
            None if bbox_ok => Box2::aabb(o.bbox.0, o.bbox.1),
            None => {
                rejected.push(Rejection {
                    object_id: o.id,
                    grasp: None,
                    approach: Approach::Top,
                    reason: format!(
                        "{}; no finite bounding box either, ignored",
                        problem.unwrap_or_default()
                    ),
                });
                continue;
            }
        };
        if let Some(why) = &o.obstacle {
            rejected.push(Rejection {
                object_id: o.id,
                grasp: None,
                approach: Approach::Top,
                reason: format!("{why}: avoided by its bounding box"),
            });
        } else if !o.fitted {
            rejected.push(Rejection {
                object_id: o.id,
                grasp: None,
                approach: Approach::Top,
                reason: "unidentified obstacle (poor fit): avoided by its bounding box".into(),
            });
        } else if let Some(why) = problem {
            rejected.push(Rejection {
                object_id: o.id,
                grasp: None,
                approach: Approach::Top,
                reason: format!("{why}: avoided by its bounding box"),
            });
        }
        let margin = frame.as_ref().map_or(0.0, |f| {
            SHAPE_MARGIN + crate::collision::silhouette_excess(f, o.params[10], &o.bbox)
        });
        items.push(Item {
            obj: o.clone(),
            frame,
            footprint: fp,
            margin,
        });
    }
    Ok((items, rejected))
}

/// One planning pass (the paper's order, or the ablations'), after the
/// rejections `rejected` of [`prepare`].
#[allow(clippy::too_many_lines)]
fn plan_pass(
    items: &[Item],
    mut rejected: Vec<Rejection>,
    plane_z: f64,
    wrist: &Iso3,
    p: &Params,
) -> PlanOutcome {
    let targets: Vec<usize> = (0..items.len())
        .filter(|&i| items[i].frame.is_some())
        .collect();
    let heights: Vec<f64> = targets
        .iter()
        .map(|&i| items[i].frame.as_ref().map_or(0.0, |f| f.height))
        .collect();
    let random = p.ordering == "random";
    let strata: Vec<Vec<usize>> = if random {
        // The ablation: no strata, one shuffled list.
        vec![targets.clone()]
    } else {
        crate::strata::height_strata(&heights, p.strata_gap)
            .iter()
            .map(|s| s.iter().map(|&k| targets[k]).collect())
            .collect()
    };
    let centres: Vec<Vec2> = items.iter().map(|it| it.footprint.centre).collect();
    let mut outcome = PlanOutcome {
        chosen: None,
        rejected: Vec::new(),
        strata: strata
            .iter()
            .map(|s| s.iter().map(|&i| items[i].obj.id).collect())
            .collect(),
        hulls: Vec::new(),
        push: None,
    };
    let current_rot: Rot3 = wrist.rotation.to_rotation_matrix();
    // The top of everything still on the table (fitted or not, any stratum):
    // what a carried object must clear.
    let scene_top = items
        .iter()
        .map(|it| it.frame.as_ref().map_or(it.obj.bbox.1.z, |f| f.top_z))
        .filter(|z| z.is_finite())
        .fold(plane_z, f64::max);
    for (si, stratum) in strata.iter().enumerate() {
        let pts: Vec<Vec2> = stratum.iter().map(|&i| centres[i]).collect();
        let table = DistanceTable::new(&pts);
        let groups = table.groups(p.d_t);
        let mut stratum_hulls = Vec::new();
        let mut candidates: Vec<Candidate> = Vec::new();
        for (gi, g) in groups.iter().enumerate() {
            let layers = onion_layers(&pts, g);
            stratum_hulls.push(
                layers
                    .iter()
                    .map(|l| l.iter().map(|&k| items[stratum[k]].obj.id).collect())
                    .collect(),
            );
            for (li, layer) in layers.iter().enumerate() {
                let angles = hull_angles(&pts, layer);
                let n = layer.len();
                let mut order: Vec<usize> = (0..n).collect();
                order.sort_by(|&a, &b| {
                    heights_of(items, stratum[layer[b]])
                        .total_cmp(&heights_of(items, stratum[layer[a]]))
                });
                for k in order {
                    let (prev, next) = match n {
                        1 => (None, None),
                        2 => (Some(pts[layer[1 - k]]), None),
                        _ => (
                            Some(pts[layer[(k + n - 1) % n]]),
                            Some(pts[layer[(k + 1) % n]]),
                        ),
                    };
                    #[allow(clippy::cast_possible_truncation)]
                    candidates.push((
                        stratum[layer[k]],
                        gi as u32,
                        li as u32,
                        angles[k],
                        prev,
                        next,
                    ));
                }
            }
        }
        outcome.hulls.push(stratum_hulls);
        if random {
            #[allow(clippy::cast_sign_loss)]
            let mut seed = p.order_seed as u64;
            for &(i, ..) in &candidates {
                seed = seed.rotate_left(7) ^ u64::from(items[i].obj.id);
            }
            let mut rng = retrieval_geometry::SplitMix64::new(seed);
            // Fisher-Yates.
            for k in (1..candidates.len()).rev() {
                #[allow(
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    clippy::cast_precision_loss
                )]
                let j = ((rng.uniform() * (k + 1) as f64) as usize).min(k);
                candidates.swap(k, j);
            }
        }
        let stratum_top = stratum
            .iter()
            .filter_map(|&i| items[i].frame.as_ref().map(|f| f.top_z))
            .fold(plane_z, f64::max);
        for (i, gi, li, angle, prev, next) in candidates {
            let Some(f) = items[i].frame.clone() else {
                continue;
            };
            let id = items[i].obj.id;
            let [ax, ay, az] = f.a_sorted;
            let lateral = p.lateral_approaches
                && !items[i].obj.top_only
                && f.vertical_axis_is_largest()
                && az > p.lateral_height
                && az / ax > p.rho_min
                && az / ay > p.rho_min;
            // The paper's transport height; never below the grasp itself (the
            // wrist of a short object's grasp sits higher, so that the
            // fingertips clear the table), so the lift never goes down.
            let paper_height = stratum_top + f.height + p.hand.palm_to_wrist + p.hand.clearance;
            let (top_pre, top_grasp) = top_poses(&f, &p.hand, plane_z);
            // Beyond the paper: lifted by at least what puts the lowest point
            // of the object and hand (the object's bottom, on the plane at the
            // grasp) above everything left on the table. The paper's height
            // assumes the palm on the object's top; for a short object the
            // palm rides higher (the fingertips keep off the table), and an
            // object left for a later pass can stand above the stratum.
            let clear_all =
                |wrist_above_lowest: f64| scene_top + p.hand.clearance + wrist_above_lowest;
            let transport_height = if lateral {
                let half_span = p.hand.finger_spacing / 2.0 + p.hand.finger_width;
                paper_height.max(clear_all((0.4 * f.height).max(half_span)))
            } else {
                paper_height
                    .max(top_grasp.z + p.hand.clearance)
                    .max(clear_all(top_grasp.z - plane_z))
            };
            #[allow(clippy::cast_possible_truncation)]
            let base =
                |grasp, approach, pre, g, lift: Iso3, aperture, closing, stab, boxes| Chosen {
                    object_id: id,
                    grasp,
                    approach,
                    pre_grasp: pre,
                    grasp_pose: g,
                    lift,
                    spread: spread(grasp, &p.hand),
                    aperture,
                    closing_width: closing,
                    transport_height,
                    stability: stab,
                    stratum: si as u32,
                    group: gi,
                    hull_layer: li,
                    hull_angle: angle,
                    finger_boxes: boxes,
                    raised_depth: None,
                };
            if lateral {
                if li > 0 {
                    rejected.push(Rejection { object_id: id, grasp: Some(GraspType::Cylindrical), approach: Approach::Lateral, reason: "needs a lateral approach but lies inside its group's hull: left for a later pass".into() });
                    continue;
                }
                let c = Vec2::new(f.centre.x, f.centre.y);
                let radius_hand =
                    p.hand.finger_spacing / 2.0 + p.hand.finger_width + p.hand.clearance;
                let obstacles: Vec<Obstacle> = items
                    .iter()
                    .enumerate()
                    .filter(|(j, it)| *j != i && (it.footprint.centre - c).norm() < p.d_a)
                    .map(|(_, it)| Obstacle {
                        centre: it.footprint.centre,
                        radius: it.footprint.half.norm() + radius_hand,
                    })
                    .collect();
                let (start, width) = exterior_interval(c, prev, next);
                let towards_arm =
                    (Vec2::new(wrist.translation.x, wrist.translation.y) - c).try_normalize(1e-9);
                match find_cone(
                    c,
                    &obstacles,
                    start,
                    width,
                    p.l_min,
                    p.alpha_min,
                    towards_arm,
                ) {
                    Ok(cone) => {
                        let width_across = 2.0 * f.horizontal.0;
                        if width_across > p.hand.max_aperture - 2.0 * p.hand.clearance {
                            rejected.push(Rejection {
                                object_id: id,
                                grasp: Some(GraspType::Cylindrical),
                                approach: Approach::Lateral,
                                reason: format!(
                                    "too large for the hand: {:.0} mm across",
                                    width_across * 1e3
                                ),
                            });
                            continue;
                        }
                        let out = Vec3::new(cone.outward.x, cone.outward.y, 0.0);
                        let tool_z = -out;
                        let tool_x = Vec3::z();
                        let tool_y = tool_z.cross(&tool_x);
                        let rot = Rot3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
                            tool_x, tool_y, tool_z,
                        ]));
                        let grasp_z = plane_z + f.height * 0.4;
                        let reach = f.horizontal.1 + p.hand.clearance + p.hand.palm_to_wrist;
                        let g = Vec3::new(c.x, c.y, grasp_z) + out * reach;
                        let pre = g + out * (2.0 * f.horizontal.1 + p.hand.palm_to_wrist);
                        // Beyond the paper: the open hand swept along the
                        // approach at every step (the cone's discs are
                        // drawn from the target's centre): from the wrist
                        // at the pre-grasp pose to the fingertips beyond
                        // the target at the grasp, as wide as the open
                        // fingers, as high as the coupled fingers or the
                        // palm; clear of every other object.
                        let aperture = width_across + 2.0 * p.hand.clearance;
                        let tips = f.horizontal.1 + p.hand.clearance - p.hand.finger_length;
                        let back = f.horizontal.1
                            + p.hand.clearance
                            + p.hand.palm_to_wrist
                            + 2.0 * f.horizontal.1
                            + p.hand.palm_to_wrist;
                        let across =
                            (aperture / 2.0 + p.hand.finger_thickness).max(p.hand.palm_radius);
                        let up = (p.hand.finger_spacing / 2.0 + p.hand.finger_width / 2.0)
                            .max(p.hand.palm_radius);
                        let sweep = Box2 {
                            centre: c + cone.outward * ((tips + back) / 2.0),
                            axis: cone.outward,
                            half: Vec2::new((back - tips) / 2.0, across),
                            z: (grasp_z - up, grasp_z + up),
                        };
                        if p.collision_screening
                            && let Some((_, it)) = items
                                .iter()
                                .enumerate()
                                .find(|(j, it)| *j != i && reaches(&sweep, it))
                        {
                            rejected.push(Rejection {
                                object_id: id,
                                grasp: Some(GraspType::Cylindrical),
                                approach: Approach::Lateral,
                                reason: format!(
                                    "the open hand's sweep along the lateral approach reaches object {}: left for a later pass",
                                    it.obj.id
                                ),
                            });
                            continue;
                        }
                        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
                        let lift = Vec3::new(g.x, g.y, transport_height);
                        let stab = GraspType::Cylindrical.base_stability() + 1.0;
                        outcome.chosen = Some(base(
                            GraspType::Cylindrical,
                            Approach::Lateral,
                            Iso3::from_parts(pre.into(), q),
                            Iso3::from_parts(g.into(), q),
                            Iso3::from_parts(lift.into(), q),
                            width_across + 2.0 * p.hand.clearance,
                            width_across,
                            stab,
                            Vec::new(),
                        ));
                        outcome.rejected = rejected;
                        return outcome;
                    }
                    Err(why) => {
                        rejected.push(Rejection {
                            object_id: id,
                            grasp: Some(GraspType::Cylindrical),
                            approach: Approach::Lateral,
                            reason: format!("{why}: left for a later pass"),
                        });
                        continue;
                    }
                }
            }
            let types = match grasp_types(&f, &p.hand) {
                Ok(t) => t,
                Err(why) => {
                    rejected.push(Rejection {
                        object_id: id,
                        grasp: None,
                        approach: Approach::Top,
                        reason: why,
                    });
                    continue;
                }
            };
            // The paper's two orientations pi apart, least wrist rotation first; for an
            // object about as wide as long, also the pair turned by pi/2 (closing on
            // the other side), tried after them.
            let mut orientations: Vec<Rot3> = {
                let pair = top_orientations(&f);
                let first = least_wrist_rotation(&pair, &current_rot);
                let second = if first == pair[0] { pair[1] } else { pair[0] };
                vec![first, second]
            };
            // Beyond the paper: when the long side fits the hand too, the
            // pair turned by pi/2 (closing across the long side) is tried
            // last, for objects whose narrow sides touch a neighbour.
            let about_as_wide_as_long = f.horizontal.1 / f.horizontal.0 <= p.hand.spherical_aspect;
            if about_as_wide_as_long
                || 2.0 * (f.horizontal.1 + p.hand.clearance) <= p.hand.max_aperture
            {
                let quarter = Rot3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
                let extra: Vec<Rot3> = orientations.iter().map(|r| r * quarter).collect();
                orientations.extend(extra);
            }
            // Beyond the paper: a round cross-section (about as wide as long,
            // horizontal squareness `e2` at least `ROUND_E2`) has no sides
            // to close across: the hand may close at any turn about the
            // vertical, so the turns between those above are tried last,
            // every `ROUND_YAW_STEP_DEG`, for a way between the neighbours
            // that the fitted axes (arbitrary on a round outline) miss.
            if about_as_wide_as_long && items[i].obj.params[10] >= ROUND_E2 {
                let first = orientations[0];
                orientations.extend(
                    round_turns()
                        .map(|a| first * Rot3::from_axis_angle(&Vec3::z_axis(), a.to_radians())),
                );
            }
            let mut ranked: Vec<(f64, GraspType)> = types
                .iter()
                .map(|&t| (stability(t, &f, &p.hand), t))
                .collect();
            ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
            // Beyond the paper: when the fingers' nominal opening collides,
            // the preshape opens only `tight_clearance` wider than the object.
            let mut openings = vec![p.hand.clearance];
            if p.tight_clearance > 0.0 && p.tight_clearance < p.hand.clearance {
                openings.push(p.tight_clearance);
            }
            let tries: Vec<(f64, usize)> = openings
                .iter()
                .flat_map(|&c| (0..orientations.len()).map(move |k| (c, k)))
                .collect();
            // The sides on which the target touches a neighbour (see
            // `touching_sides`), for the spherical and raised grasps below.
            let touching = touching_sides(items, i);
            // An ellipsoid (a curved flank, `e1` over 0.5) touching a
            // neighbour: its fit, cut short where the two touch (see
            // `TOUCH_GAP`), cannot tell which of three fingers meets it
            // first; the one opposite the neighbour, meeting an outline
            // longer towards it than fitted, shoves it in (packed seed
            // 8733: fitted 44.0 x 45.5 mm with its long axis across the
            // neighbour, truly 47.8 x 52.4 mm with it towards it; pressed
            // at 0.36 N). Two fingers closing across the side they touch
            // on move it along that side, not into it.
            let curved_touching = !touching.is_empty() && curved_flank(&items[i]);
            for (stab, t) in ranked {
                // Beyond the paper: whether the grasp's fingers meet the
                // object as they must, per orientation, whatever the opening.
                // A cylindrical grasp's coupled fingers meet its sides, not
                // pass beside a narrow one or slide off a slanted one (the
                // thumb would push it between them); a spherical grasp's
                // three fingers meet it together (a round section), else the
                // first to touch shoves it into what stands beside it (a box
                // met on two corners by up to 4 mm), nor into a neighbour it
                // touches (see `shoves_into`).
                let offered: Vec<bool> = orientations
                    .iter()
                    .map(|r| match t {
                        GraspType::Cylindrical => {
                            crate::collision::coupled_fingers_bear(&f, r, &p.hand)
                        }
                        GraspType::Spherical => {
                            !curved_touching
                                && crate::collision::spherical_reach_spread(&f, r, &p.hand)
                                    .is_some_and(|d| d <= p.max_spherical_reach_spread)
                                && !crate::collision::spherical_shove(&f, r, &p.hand)
                                    .is_some_and(|d| shoves_into(&touching, d))
                        }
                        GraspType::Pinch => true,
                    })
                    .collect();
                let mut found = None;
                let mut blocker = None;
                let blocking = |boxes: &[Box2]| {
                    if p.collision_screening {
                        items
                            .iter()
                            .enumerate()
                            .find(|(j, it)| *j != i && boxes.iter().any(|b| reaches(b, it)))
                            .map(|(_, it)| it)
                    } else {
                        None
                    }
                };
                // Beyond the paper: when every try collides, the same tries
                // raised above the neighbours they reach (see `raised_palm`).
                'passes: for raise in [false, true] {
                    for &(opening, k) in &tries {
                        if !offered[k] {
                            continue;
                        }
                        let rot = &orientations[k];
                        let boxes = finger_boxes(&f, t, rot, &p.hand, opening);
                        let (boxes, palm) = if raise {
                            // The fingers pass above the neighbours: one
                            // touching the target along the closing direction
                            // is what the first finger to meet it (off its
                            // fitted centre by the fit's error) shoves it into
                            // (packed seed 8703: a can shoved into an
                            // ellipsoid, which rolled over); turned off the
                            // target's axes (a round one), no more than
                            // `MAX_RAISED_CLOSE_TOWARDS_TOUCHING` of the
                            // shove may point at it.
                            let (_, ty) = crate::grasp::plane_axes(rot);
                            if touching
                                .iter()
                                .any(|u| u.dot(&ty).abs() > MAX_RAISED_CLOSE_TOWARDS_TOUCHING)
                            {
                                continue;
                            }
                            let Some(palm) = raised_palm(items, i, &f, &boxes, p) else {
                                continue;
                            };
                            (
                                finger_boxes_at(&f, t, rot, &p.hand, opening, palm),
                                Some(palm),
                            )
                        } else {
                            (boxes, None)
                        };
                        match blocking(&boxes) {
                            Some(it) => blocker = Some(it.obj.id),
                            None => {
                                found = Some((*rot, boxes, opening, palm));
                                break 'passes;
                            }
                        }
                    }
                }
                let Some((rot, boxes, opening, raised)) = found else {
                    let reason = match blocker {
                        Some(b) => format!("finger boxes collide with object {b}"),
                        None if t == GraspType::Spherical && curved_touching => {
                            "its flank is curved and it touches a neighbour: the first of three fingers to meet it could shove it into that neighbour".to_string()
                        }
                        None if t == GraspType::Spherical
                            && orientations.iter().any(|r| {
                                crate::collision::spherical_reach_spread(&f, r, &p.hand)
                                    .is_some_and(|d| d <= p.max_spherical_reach_spread)
                            }) =>
                        {
                            format!(
                                "the first finger to meet it would shove it into a neighbour it touches (more than {:.1} mm)",
                                MAX_SHOVE_TOWARDS_TOUCHING * 1e3
                            )
                        }
                        None if t == GraspType::Spherical => format!(
                            "the three fingers would not meet it together (more than {:.1} mm apart: not round enough)",
                            p.max_spherical_reach_spread * 1e3
                        ),
                        None => format!(
                            "the coupled fingers would not bear on its sides (more than {:.0} degrees off their closing direction, or beside it)",
                            crate::collision::MAX_BEARING_TILT_DEG
                        ),
                    };
                    rejected.push(Rejection {
                        object_id: id,
                        grasp: Some(t),
                        approach: Approach::Top,
                        reason,
                    });
                    continue;
                };
                let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
                let (pre, g, transport) = match raised {
                    None => (top_pre, top_grasp, transport_height),
                    Some(palm) => {
                        let g = Vec3::new(top_grasp.x, top_grasp.y, palm + p.hand.palm_to_wrist);
                        // Lifted so that the object's bottom, as low
                        // below the wrist as at the grasp, clears all.
                        let transport = transport_height
                            .max(g.z + p.hand.clearance)
                            .max(clear_all(g.z - plane_z));
                        (top_pre + (g - top_grasp), g, transport)
                    }
                };
                let away = if p.collision_screening {
                    draw_away(items, i, &boxes)
                } else {
                    Vec2::zeros()
                };
                let lift = Vec3::new(g.x + away.x, g.y + away.y, transport);
                let aperture = match t {
                    // The three fingers at 120 degrees may stand where the
                    // footprint reaches farthest (a box's corners).
                    GraspType::Spherical => 2.0 * f.footprint_radius,
                    _ => 2.0 * crate::collision::closing_half_width(&f, &rot),
                } + 2.0 * opening;
                let closing = aperture - 2.0 * opening;
                let mut chosen = base(
                    t,
                    Approach::Top,
                    Iso3::from_parts(pre.into(), q),
                    Iso3::from_parts(g.into(), q),
                    Iso3::from_parts(lift.into(), q),
                    aperture,
                    closing,
                    stab,
                    boxes,
                );
                chosen.transport_height = transport;
                chosen.raised_depth = raised.map(|palm| f.top_z - (palm - p.hand.finger_length));
                outcome.chosen = Some(chosen);
                outcome.rejected = rejected;
                return outcome;
            }
        }
    }
    outcome.rejected = rejected;
    outcome
}

/// Least horizontal squareness `e2` of a round cross-section (a cylinder's
/// and an ellipsoid's fit near 1, a box's near 0.1, a rounded block's 0.5).
const ROUND_E2: f64 = 0.8;

/// Largest share of a raised grasp's closing direction that may point at a
/// neighbour the target touches (the cosine between them): on the target's
/// own axes a touching side lies along the closing direction (1) or across
/// it (0); a round target's turns are kept within about 17 degrees of
/// closing across every touching side.
const MAX_RAISED_CLOSE_TOWARDS_TOUCHING: f64 = 0.3;

/// Step, degrees, of the extra turns tried for a round cross-section.
const ROUND_YAW_STEP_DEG: u32 = 15;

/// The extra turns, degrees, about the vertical tried for a round
/// cross-section, beyond the quarter turns: every [`ROUND_YAW_STEP_DEG`]
/// round the full turn (a cylindrical grasp's thumb and coupled fingers
/// change sides at 180), the multiples of 90 left out.
fn round_turns() -> impl Iterator<Item = f64> {
    (1..360 / ROUND_YAW_STEP_DEG)
        .map(|k| k * ROUND_YAW_STEP_DEG)
        .filter(|a| a % 90 != 0)
        .map(f64::from)
}

/// Beyond the paper: the palm's height for a top grasp of item `i` (frame
/// `f`) raised above the neighbours its finger and palm boxes at the usual
/// depth (`boxes`) reach: the fingertips `raised_grasp_clearance` above the
/// highest of their tops. `None` when that leaves less than
/// `raised_grasp_depth` of the target's side to grip, or the target is not
/// an upright object with straight sides (its vertical squareness `e1` at
/// most 0.5: a box, a cylinder, a rounded block; an ellipsoid's flank turns
/// in towards its top, and fingers on it would slip up and off).
fn raised_palm(
    items: &[Item],
    i: usize,
    f: &crate::object_frame::ObjectFrame,
    boxes: &[Box2],
    p: &crate::Params,
) -> Option<f64> {
    if p.raised_grasp_depth <= 0.0 || f.vertical_axis != 2 || curved_flank(&items[i]) {
        return None;
    }
    let highest = items
        .iter()
        .enumerate()
        .filter(|(j, it)| *j != i && boxes.iter().any(|b| reaches(b, it)))
        .map(|(_, it)| it.footprint.z.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let tip = highest + p.raised_grasp_clearance;
    (highest.is_finite() && f.top_z - tip >= p.raised_grasp_depth)
        .then_some(tip + p.hand.finger_length)
}

/// Whether an object's fitted flank is curved (vertical squareness `e1`
/// over 0.5: an ellipsoid's turns in towards its top and bottom), not
/// straight (a box, a cylinder, a rounded block).
fn curved_flank(it: &Item) -> bool {
    it.obj.params[9] > 0.5
}

/// Whether a finger box reaches a neighbour: its bounding rectangle (the
/// paper's test), and, for a fitted upright neighbour, its true
/// cross-section; both grown by the neighbour's margin.
pub(crate) fn reaches(b: &Box2, it: &Item) -> bool {
    reaches_by(b, it, it.margin)
}

/// [`reaches`] with the neighbour grown by `margin` instead of its own.
fn reaches_by(b: &Box2, it: &Item, margin: f64) -> bool {
    let grown = Box2 {
        half: it.footprint.half.add_scalar(margin),
        ..it.footprint
    };
    if !b.overlaps(&grown) {
        return false;
    }
    match &it.frame {
        Some(f) if it.obj.fitted && f.vertical_axis == 2 => {
            crate::collision::box_reaches_superellipse(b, f, it.obj.params[10], margin)
        }
        _ => true,
    }
}

/// Gap, metres, between the fitted footprints under which a neighbour
/// touches the target for the lift's draw-away ([`draw_away`]): the packed
/// scenes' face-to-face objects stand 0.5 mm apart and a push leaves the row
/// it moved touching, but the fits of two touching objects come out short
/// of each other by up to 3.5 mm together (the segmentation's erosion and
/// its split of touching regions take their common boundary; packed seed
/// 8509 after a push).
const TOUCH_GAP: f64 = 0.005;

/// How far, metres, a top grasp's lift draws the object away from the
/// neighbours it touches as it leaves the table, at most (then 1 mm if the
/// fingers would reach something else there, else not at all).
const DRAW_AWAY: f64 = 0.002;

/// Gap, metres, between the fitted footprints within which a neighbour
/// standing on the side a lift would draw the target towards forbids the
/// draw-away ([`draw_away`]): twice [`TOUCH_GAP`], since the fit of a curved
/// flank comes out short of the true outline by more than the fits of two
/// touching boxes do (packed seed 8962: an upright ellipsoid between two
/// neighbours, each within 1 mm of it, fitted touching only one).
const AHEAD_GAP: f64 = 2.0 * TOUCH_GAP;

/// Beyond the paper: the horizontal draw-away of a top grasp's lift from the
/// neighbours the target touches (its footprint grown by [`TOUCH_GAP`]
/// reaches their fitted cross-sections), made as the object leaves the table.
/// Lifted straight up, an object pressed against a neighbour (a row a push
/// moved; packed seed 8509) drags along it for centimetres. The direction is
/// the sum, over those neighbours, of the target's own axis (major or minor)
/// that separates the two best, pointing away; zero when nothing touches,
/// when touching neighbours stand on opposite sides, when a neighbour within
/// [`AHEAD_GAP`] stands on the side it draws towards, or when the finger and
/// palm boxes (`boxes`) moved by it would reach any other object.
fn draw_away(items: &[Item], i: usize, boxes: &[Box2]) -> Vec2 {
    let sum = touching_sides(items, i)
        .iter()
        .fold(Vec2::zeros(), |s, u| s + u);
    let Some(dir) = sum.try_normalize(1e-6) else {
        return Vec2::zeros();
    };
    // A neighbour ahead, farther in the fits than touching but within
    // `AHEAD_GAP`, may truly touch the target too: drawn towards it, the
    // target presses it as it leaves the table.
    if sides_within(items, i, AHEAD_GAP)
        .iter()
        .any(|u| u.dot(&dir) < -std::f64::consts::FRAC_1_SQRT_2)
    {
        return Vec2::zeros();
    }
    for dist in [DRAW_AWAY, DRAW_AWAY / 2.0] {
        let shift = dir * dist;
        let clear = boxes.iter().all(|b| {
            let moved = Box2 {
                centre: b.centre + shift,
                ..*b
            };
            items
                .iter()
                .enumerate()
                .all(|(j, it)| j == i || !reaches(&moved, it))
        });
        if clear {
            return shift;
        }
    }
    Vec2::zeros()
}

/// How far, metres, a spherical grasp's close may shove the target towards
/// a neighbour it touches ([`TOUCH_GAP`]): the packed scenes' neighbours
/// stand 0.5 mm apart, and an ellipsoid shoved 0.4 mm into its neighbour
/// by the first finger to meet it presses it at 0.36 N as it is lifted, above the
/// truth's 0.3 N (packed seed 8733).
const MAX_SHOVE_TOWARDS_TOUCHING: f64 = 0.000_2;

/// Whether a close that shoves the target by `shove` (see
/// [`crate::collision::spherical_shove`]) moves it towards any neighbour
/// it touches (`touching`, as from [`touching_sides`]) by more than
/// [`MAX_SHOVE_TOWARDS_TOUCHING`].
fn shoves_into(touching: &[Vec2], shove: Vec2) -> bool {
    touching
        .iter()
        .any(|u| shove.dot(u) < -MAX_SHOVE_TOWARDS_TOUCHING)
}

/// The sides on which the target touches a neighbour (its footprint grown
/// by [`TOUCH_GAP`] reaches their fitted cross-sections): for each, the
/// target's own axis (major or minor) that separates the two best, as a
/// unit vector pointing away from that neighbour.
fn touching_sides(items: &[Item], i: usize) -> Vec<Vec2> {
    sides_within(items, i, TOUCH_GAP)
}

/// [`touching_sides`] for the neighbours within `gap` of the target's
/// fitted footprint.
fn sides_within(items: &[Item], i: usize, gap: f64) -> Vec<Vec2> {
    let target = &items[i];
    let touch = Box2 {
        half: target.footprint.half.add_scalar(gap),
        ..target.footprint
    };
    let ax = target.footprint.axis;
    let axes = [ax, Vec2::new(-ax.y, ax.x)];
    // A footprint's half extent along `u`.
    let reach = |b: &Box2, u: &Vec2| {
        let (bx, by) = (b.axis, Vec2::new(-b.axis.y, b.axis.x));
        b.half.x * bx.dot(u).abs() + b.half.y * by.dot(u).abs()
    };
    let mut sides = Vec::new();
    for (j, it) in items.iter().enumerate() {
        if j == i || !reaches_by(&touch, it, 0.0) {
            continue;
        }
        let d = target.footprint.centre - it.footprint.centre;
        // The separating axis: the one along which the two footprints'
        // projections overlap least (or stand farthest apart).
        let Some(u) = axes.iter().max_by(|u, v| {
            let sep =
                |w: &Vec2| d.dot(w).abs() - reach(&target.footprint, w) - reach(&it.footprint, w);
            sep(u).total_cmp(&sep(v))
        }) else {
            continue;
        };
        sides.push(u * d.dot(u).signum());
    }
    sides
}

/// Least margin around a neighbour's fitted cross-section in the screening,
/// metres (the fit's centre and size errors on scanned scenes are about 1 mm).
const SHAPE_MARGIN: f64 = 0.002;

fn heights_of(items: &[Item], i: usize) -> f64 {
    items[i].frame.as_ref().map_or(0.0, |f| f.height)
}
