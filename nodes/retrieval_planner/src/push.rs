//! Push to singulate (beyond the paper, in its spirit of least commitment):
//! when nothing is graspable, the shortest push of one object that makes a
//! grasp exist, chosen from the fitted geometry; no learning (cf. Dogar &
//! Srinivasa 2010's push-grasping, Zeng et al. 2018's learned push-grasp
//! synergies).
//!
//! A push is a straight, low sweep of the closed hand, pointing down as for
//! a top grasp: the fingertips go down just behind the object (`clearance`
//! off its back), sweep along the push direction through contact and on by
//! the push distance, back off, and rise. The hand is turned so that it
//! sweeps across its closing direction (tool x along the push): the pinch
//! layout's two fingers, a pinch's width apart, lead side by side (a face
//! 38 mm wide); along the closing direction the push would backdrive the
//! fingers, whose drive holds only a grip's force. Each
//! candidate (object, one of `directions` directions, one of `distances`) is
//! kept when:
//! - the fingers' and the palm's sweep, the descent at its start and the
//!   rise at its end reach no other object (the finger-box screening of the
//!   grasps, grown by `clearance` along the push and around the palm, by
//!   `path_clearance` beside the fingers), and the palm stays above the
//!   pushed object; the face is tried centred on the object and half its
//!   half width to either side (the object's centre stays well inside the
//!   line of contact: a flat face drives it straight), which keeps the sweep
//!   off a neighbour beside the object's way;
//! - the pushed object's footprint, moved along the push, reaches no
//!   neighbour (`path_clearance` kept; one it would slide along is not
//!   allowed, one behind it is left), or only fitted ones ahead it then pushes
//!   along in turn (a row of up to [`MAX_CHAIN`] objects, all moved by the
//!   push's distance, each clear of the rest, each with its centre inside
//!   its pusher's width by [`ALONG_INSIDE`]: pushed off to its side it would
//!   turn); a neighbour touching already is ahead when backing the object
//!   off by more than the clearances frees it; every moved object ends
//!   inside `extent` (the table less a margin: nothing is pushed off, nor
//!   out of the scanned area);
//! - no moved object tips: the push's force acts at the middle of the
//!   fingers' contact (for an object pushed along, at half the lower of its
//!   and its pusher's heights), at height `h`, and quasi-statically an
//!   object tips about its leading bottom edge when `friction * h` exceeds
//!   the half depth `b` of its flat base along the push (none for a round
//!   bottom: it rolls); kept when `friction * h <= tip_margin * b`;
//! - with the object moved, the planner finds a grasp (the push's expected
//!   gain), of the pushed object itself or of another.
//!
//! The shortest such push wins; among equals, one after which a moved
//! object is graspable, then the fewest objects moved, then one square on a box's face (it slides
//! straight rather than turning), then the face centred on the object, then
//! the largest expected gap (the least
//! distance from the pushed object to a neighbour after the push). The
//! fingertips start `clearance` behind where the hand's leading face first
//! meets the object's fitted cross-section.

use retrieval_geometry::{Iso3, Rot3, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::collision::Box2;
use crate::object_frame::{ObjectFrame, PlannerObject};
use crate::plan::{Item, reaches};

/// Parameters of the pushes (`push.*`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PushParams {
    /// Push to singulate when nothing is graspable (false: never).
    pub enabled: bool,
    /// Push distances tried, shortest first, metres.
    pub distances: Vec<f64>,
    /// Push directions tried, evenly spaced around the object.
    pub directions: i64,
    /// Clearance kept between the hand and everything else along the push
    /// (ahead of and behind the fingers, around the palm), and between the
    /// fingertips and the object's back at the start, metres.
    pub clearance: f64,
    /// Clearance kept between the pushed object, along its whole way, and
    /// its neighbours, and beside the fingers' sweep and descent (across the
    /// push), metres.
    pub path_clearance: f64,
    /// Height of the fingertips above the plane of support during the sweep, metres.
    pub tip_height: f64,
    /// Friction coefficient between an object and the table assumed by the
    /// tipping test.
    pub friction: f64,
    /// Safety factor of the tipping test (< 1: the object slides well before it would tip).
    pub tip_margin: f64,
    /// Rectangle the pushed object must stay inside, `[x_min, y_min, x_max, y_max]`, metres.
    pub extent: Vec<f64>,
}

impl Default for PushParams {
    fn default() -> Self {
        Self {
            enabled: true,
            distances: vec![0.03, 0.05, 0.08],
            directions: 16,
            clearance: 0.008,
            path_clearance: 0.003,
            tip_height: 0.01,
            friction: 0.5,
            tip_margin: 0.8,
            extent: vec![-0.22, -0.22, 0.22, 0.22],
        }
    }
}

impl PushParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), String> {
        if self.distances.is_empty() || !self.distances.iter().all(|d| d.is_finite() && *d > 0.0) {
            return Err("push.distances must be positive numbers, at least one".into());
        }
        if self.directions < 1 {
            return Err("push.directions must be at least 1".into());
        }
        for (n, v) in [
            ("push.tip_height", self.tip_height),
            ("push.friction", self.friction),
            ("push.tip_margin", self.tip_margin),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("parameter {n} = {v} must be positive"));
            }
        }
        for (n, v) in [
            ("push.clearance", self.clearance),
            ("push.path_clearance", self.path_clearance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("parameter {n} = {v} must be >= 0"));
            }
        }
        match self.extent.as_slice() {
            [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok(()),
            e => Err(format!(
                "parameter push.extent = {e:?} must be [x_min, y_min, x_max, y_max] with min < max"
            )),
        }
    }
}

/// A chosen push.
#[derive(Debug, Clone, PartialEq)]
pub struct Push {
    /// The object pushed (the hand's).
    pub object_id: u32,
    /// The objects it pushes along in turn (a row), in order.
    pub along: Vec<u32>,
    /// Unit direction of the sweep, world plane.
    pub direction: Vec2,
    /// How far the object is moved, metres.
    pub distance: f64,
    /// Least distance from the pushed object to a neighbour after the push, metres.
    pub expected_gap: f64,
    /// The object the planner expects to grasp after the push.
    pub enables: u32,
    /// Wrist pose where the sweep starts (fingertips behind the object).
    pub start: Iso3,
    /// Wrist pose where it ends.
    pub end: Iso3,
    /// Wrist pose after backing off and rising.
    pub lift: Iso3,
    /// Opening of the closed hand, metres.
    pub aperture: f64,
    /// The swept boxes (fingers, palm), for markers and figures.
    pub sweep: Vec<Box2>,
}

/// Half extent of the footprint box of `f` along the unit `d` (the box's
/// support: it holds the whole cross-section).
fn extent_along(f: &ObjectFrame, d: Vec2) -> f64 {
    let (minor, major, dir) = f.horizontal;
    d.dot(&dir).abs() * major + d.perp(&dir).abs() * minor
}

/// Cosine of the largest angle between a push and a box's face normal that
/// counts as square on the face (12 degrees).
const SQUARE_ON: f64 = 0.978;

/// Whether the plane point `p` lies in the horizontal cross-section of the
/// upright object `f` (squareness `e2` about its vertical axis).
fn inside(f: &ObjectFrame, e2: f64, p: Vec2) -> bool {
    let (minor, major, dir) = f.horizontal;
    let r = p - Vec2::new(f.centre.x, f.centre.y);
    let (u, v) = (r.dot(&dir), dir.perp(&r));
    (u / major).abs().powf(2.0 / e2) + (v / minor).abs().powf(2.0 / e2) <= 1.0
}

/// How far behind the centre of `f`, against the push `d`, a face `2 w`
/// wide across `d` first meets the object's cross-section: the farthest
/// exit, against `d`, of the rays across the face (to 0.1 mm).
fn contact_distance(f: &ObjectFrame, e2: f64, d: Vec2, w: f64, offset: f64) -> f64 {
    let c = Vec2::new(f.centre.x, f.centre.y);
    let n = Vec2::new(-d.y, d.x);
    let reach = 1.5 * f.footprint_radius.max(f.horizontal.1);
    let mut farthest: f64 = 0.0;
    for k in -4..=4 {
        let o = c + n * (offset + w * f64::from(k) / 4.0);
        // The ray's inside is an interval (a convex section): its far end.
        let steps = 400;
        let at = |i: i32| reach * f64::from(i) / f64::from(steps);
        if let Some(i) = (-steps..=steps)
            .rev()
            .find(|&i| inside(f, e2, o - d * at(i)))
        {
            let (mut lo, mut hi) = (at(i), at(i + 1));
            while hi - lo > 1e-4 {
                let mid = (lo + hi) / 2.0;
                if inside(f, e2, o - d * mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            farthest = farthest.max(lo);
        }
    }
    farthest
}

/// Half the depth along `d` of the base `f` stands on (the tipping test's
/// lever): the footprint's for a flat bottom (vertical squareness e1 up to
/// 0.5: boxes, cylinders, rounded blocks fit at 0.1 to 0.4); none for a
/// round bottom (e1 above 0.5: an ellipsoid, fit at 0.6 to 0.7, rolls when
/// pushed) or an object lying on its side (its vertical axis not the
/// superquadric's own).
fn base_along(f: &ObjectFrame, params: &[f64; 11], d: Vec2) -> f64 {
    let e1 = params[9];
    if f.vertical_axis != 2 || e1 > 0.5 {
        return 0.0;
    }
    extent_along(f, d)
}

/// The objects with `ids` moved by `by` in the plane.
fn moved(objects: &[PlannerObject], ids: &[u32], by: Vec2) -> Vec<PlannerObject> {
    objects
        .iter()
        .map(|o| {
            let mut o = o.clone();
            if ids.contains(&o.id) {
                o.params[0] += by.x;
                o.params[1] += by.y;
                o.bbox.0 += Vec3::new(by.x, by.y, 0.0);
                o.bbox.1 += Vec3::new(by.x, by.y, 0.0);
            }
            o
        })
        .collect()
}

/// A candidate's rank, best highest: a moved object graspable next, fewer
/// objects moved, square on a box's face, the face centred on the object,
/// the expected gap.
type Rank = (bool, std::cmp::Reverse<usize>, bool, bool, f64);

/// How far inside the pusher's face an object pushed along must have its
/// centre (across the push), metres.
const ALONG_INSIDE: f64 = 0.0;

/// Most objects one push moves (the pushed one and those it pushes along).
pub const MAX_CHAIN: usize = 3;

/// The item `i` pushed along `d` by `distance` and the items it pushes along
/// in turn (indices, the pushed one first), or `None` when the way meets an
/// unidentified object (its shape unknown), leaves the extent, more than
/// [`MAX_CHAIN`] objects, or a moved object would tip (pushed at half the
/// lower of its and its pusher's heights).
fn chain_of(
    items: &[Item],
    i: usize,
    d: Vec2,
    distance: f64,
    plane_z: f64,
    q: &PushParams,
) -> Option<Vec<usize>> {
    let (x0, y0, x1, y1) = (q.extent[0], q.extent[1], q.extent[2], q.extent[3]);
    let mut chain = vec![i];
    let mut k = 0;
    while k < chain.len() {
        let m = &items[chain[k]];
        let end = Box2 {
            centre: m.footprint.centre + d * distance,
            ..m.footprint
        };
        if !end
            .corners()
            .iter()
            .all(|v| v.x >= x0 && v.x <= x1 && v.y >= y0 && v.y <= y1)
        {
            return None;
        }
        let steps = (distance / 0.005).ceil().max(1.0);
        for (j, o) in items.iter().enumerate() {
            if chain.contains(&j) {
                continue;
            }
            #[allow(clippy::cast_precision_loss)]
            let reached = |s: f64| {
                let at = Box2 {
                    centre: m.footprint.centre + d * (distance * s / steps),
                    half: m.footprint.half.add_scalar(q.path_clearance),
                    ..m.footprint
                };
                reaches(&at, o)
            };
            // Backed off by more than the clearances, a neighbour ahead of
            // it (touching already) is clear; one beside or behind it is not.
            let back = -(q.path_clearance + o.margin + 0.002) * steps / distance;
            if reached(0.0) && !reached(back) {
                // Ahead, touching already: pushed along.
            } else if reached(0.0) {
                // Behind it, it is left behind; beside it, the moved object
                // would slide along it (and drag it).
                if reached(steps) {
                    return None;
                }
                continue;
            }
            #[allow(
                clippy::cast_precision_loss,
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss
            )]
            let met = (1..=steps as usize).any(|s| reached(s as f64));
            if !met {
                continue;
            }
            let (Some(fm), Some(fo)) = (&m.frame, &o.frame) else {
                return None;
            };
            if o.obj.obstacle.is_some() || !o.obj.fitted || chain.len() >= MAX_CHAIN {
                return None;
            }
            // Pushed straight only when its centre is behind the pusher's
            // face (it would turn about a contact off to its side).
            let across = Vec2::new(-d.y, d.x);
            let lateral = (Vec2::new(fo.centre.x - fm.centre.x, fo.centre.y - fm.centre.y))
                .dot(&across)
                .abs();
            if lateral > extent_along(fm, across) - ALONG_INSIDE {
                return None;
            }
            let h = (fm.top_z.min(fo.top_z) - plane_z) / 2.0;
            if q.friction * h > q.tip_margin * base_along(fo, &o.obj.params, d) {
                return None;
            }
            chain.push(j);
        }
        k += 1;
    }
    Some(chain)
}

/// A box of the sweep: centre, axis, half extents, heights.
fn sweep_box(centre: Vec2, axis: Vec2, half: (f64, f64), z: (f64, f64)) -> Box2 {
    Box2 {
        centre,
        axis,
        half: Vec2::new(half.0, half.1),
        z,
    }
}

/// The least distance (to 1 mm, up to 50 mm) from the footprint `fp` to a
/// neighbour among `others`.
fn gap_to(fp: &Box2, others: &[&Item]) -> f64 {
    let mut g = 0.0;
    while g < 0.05 {
        let grown = Box2 {
            half: fp.half.add_scalar(g + 0.001),
            ..*fp
        };
        if others.iter().any(|it| reaches(&grown, it)) {
            break;
        }
        g += 0.001;
    }
    g
}

/// How far the hand rises after the sweep, metres.
pub const RISE: f64 = 0.1;

/// The push to make when nothing is graspable in `objects`, or why none.
/// `items` are the objects as the planning pass saw them, `p` the planner's
/// parameters (its pushes enabled).
pub(crate) fn choose_push(
    objects: &[PlannerObject],
    items: &[Item],
    plane_z: f64,
    wrist: &Iso3,
    p: &crate::Params,
) -> Result<Push, String> {
    let q = &p.push;
    let h = &p.hand;
    let no_push = crate::Params {
        push: PushParams {
            enabled: false,
            ..q.clone()
        },
        ..p.clone()
    };
    // The closed hand in the pinch layout: the thumb and one finger a
    // pinch's width apart, side by side across the push (tool x along it):
    // half its depth along the push (a finger's width) and half its width.
    let aperture = 2.0 * h.min_pinch_width;
    let (depth, width) = (h.finger_width / 2.0, aperture / 2.0 + h.finger_thickness);
    let mut distances = q.distances.clone();
    distances.sort_by(f64::total_cmp);
    let mut why = "no object can be pushed (none fitted)".to_string();
    let mut candidates = 0usize;
    // Why the candidates failed: [the moved objects' way, the hand's sweep
    // or descent or rise, no grasp after].
    let mut failed = [0usize; 3];
    for &distance in &distances {
        let mut best: Option<(Rank, Push)> = None;
        for (i, it) in items.iter().enumerate() {
            let Some(f) = &it.frame else { continue };
            if it.obj.obstacle.is_some() || !it.obj.fitted {
                continue;
            }
            let c = Vec2::new(f.centre.x, f.centre.y);
            // The fingertips low, the palm above the object.
            let tip = (plane_z + q.tip_height).max(f.top_z + q.clearance - h.finger_length);
            let palm = tip + h.finger_length;
            let wrist_z = palm + h.palm_to_wrist;
            // Where the force acts: the middle of the fingers' contact.
            let contact_h = (tip + f.top_z) / 2.0 - plane_z;
            #[allow(clippy::cast_precision_loss)]
            for k in 0..q.directions {
                let a = 2.0 * std::f64::consts::PI * k as f64 / q.directions as f64;
                let d = Vec2::new(a.cos(), a.sin());
                let n = Vec2::new(-d.y, d.x);
                let b = base_along(f, &it.obj.params, d);
                if q.friction * contact_h > q.tip_margin * b {
                    why = format!(
                        "object {}: a push would tip it ({:.0} mm high at the contact, {:.0} mm deep along the push)",
                        it.obj.id,
                        contact_h * 1e3,
                        2.0 * b * 1e3
                    );
                    continue;
                }
                // The objects the push moves: the pushed one, and those its
                // way meets, each moving on the ones its way meets (a row
                // pushed along, up to `MAX_CHAIN` objects), all by the
                // push's distance; clear of the rest along the whole way,
                // inside the extent, none tipping.
                candidates += 1;
                let Some(chain) = chain_of(items, i, d, distance, plane_z, q) else {
                    failed[0] += 1;
                    continue;
                };
                let others: Vec<&Item> = items
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| !chain.contains(j))
                    .map(|(_, o)| o)
                    .collect();
                let end_fp = Box2 {
                    centre: it.footprint.centre + d * distance,
                    ..it.footprint
                };
                // Whether some offset's sweep is clear, and whether a grasp follows.
                let (mut swept, mut planned) = (false, false);
                // The hand's face centred on the object, or off its centre
                // by half the face's half width (away from a neighbour
                // beside its way): the object's centre stays well inside
                // the line of contact, so a flat face drives it straight
                // rather than turning it.
                for offset in [0.0, width / 2.0, -width / 2.0] {
                    // The leading face meets the object where the farthest
                    // of the rays across its width leaves the cross-section.
                    let contact = contact_distance(f, it.obj.params[10], d, width, offset);
                    let back = c + n * offset - d * (contact + depth);
                    let start = back - d * q.clearance;
                    let end = back + d * distance;
                    let rise = end - d * q.clearance;
                    let len = (end - start).norm();
                    let mid = (start + end) / 2.0;
                    let g = q.clearance;
                    let side = q.path_clearance;
                    let fingers =
                        sweep_box(mid, d, (len / 2.0 + depth + g, width + side), (tip, palm));
                    let palm_box = sweep_box(
                        mid,
                        d,
                        (len / 2.0 + h.palm_radius + g, h.palm_radius + g),
                        (palm, wrist_z),
                    );
                    let column = |at: Vec2| {
                        [
                            sweep_box(at, d, (depth + g, width + side), (tip, f64::INFINITY)),
                            sweep_box(
                                at,
                                d,
                                (h.palm_radius + g, h.palm_radius + g),
                                (palm, f64::INFINITY),
                            ),
                        ]
                    };
                    let hits_others = |bx: &Box2| others.iter().any(|o| reaches(bx, o));
                    // The descent comes down clear of the object itself too:
                    // the fingers' leading face `clearance` off it.
                    let fingers_down = sweep_box(start, d, (depth, width), (tip, f64::INFINITY));
                    let blocked = hits_others(&fingers)
                        || hits_others(&palm_box)
                        || reaches(&palm_box, it)
                        || column(start).iter().any(hits_others)
                        || reaches(&fingers_down, it)
                        || column(rise).iter().any(hits_others);
                    if blocked {
                        continue;
                    }
                    swept = true;
                    // The expected gain: a grasp with the objects moved.
                    let ids: Vec<u32> = chain.iter().map(|&j| items[j].obj.id).collect();
                    let after = moved(objects, &ids, d * distance);
                    let Some(next) = crate::plan::plan_next(&after, plane_z, wrist, &no_push)
                        .ok()
                        .and_then(|plan| plan.chosen)
                    else {
                        continue;
                    };
                    planned = true;
                    let gap = gap_to(&end_fp, &others);
                    let own = ids.contains(&next.object_id);
                    // A box pushed square on a face slides straight; pushed
                    // at an angle it turns.
                    let (_, _, major) = f.horizontal;
                    let square = it.obj.params[10] >= 0.5
                        || d.dot(&major).abs().max(d.perp(&major).abs()) >= SQUARE_ON;
                    // Fewer objects moved first (least commitment).
                    let key = (
                        own,
                        std::cmp::Reverse(chain.len()),
                        square,
                        offset == 0.0,
                        gap,
                    );
                    let better = best.as_ref().is_none_or(|(k, _)| key > *k);
                    if !better {
                        continue;
                    }
                    let rot = push_rotation(n);
                    let pose = |v: Vec2, z: f64| {
                        Iso3::from_parts(
                            Vec3::new(v.x, v.y, z).into(),
                            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
                        )
                    };
                    best = Some((
                        key,
                        Push {
                            object_id: it.obj.id,
                            along: ids[1..].to_vec(),
                            direction: d,
                            distance,
                            expected_gap: gap,
                            enables: next.object_id,
                            start: pose(start, wrist_z),
                            end: pose(end, wrist_z),
                            lift: pose(rise, wrist_z + RISE),
                            aperture,
                            sweep: vec![fingers, palm_box],
                        },
                    ));
                }
                if !swept {
                    failed[1] += 1;
                } else if !planned {
                    failed[2] += 1;
                }
            }
        }
        if let Some((_, push)) = best {
            return Ok(push);
        }
    }
    if candidates > 0 {
        why = format!(
            "no push opens a grasp: each of {candidates} candidate sweeps would touch another object or leave the objects boxed in ({} refused for the moved objects' way: it meets an unfitted object, slides along a neighbour, leaves the extent, moves more than {MAX_CHAIN} or tips one; {} for the hand's sweep, descent or rise reaching another object; {} leave nothing graspable)",
            failed[0], failed[1], failed[2]
        );
    }
    Err(why)
}

/// The hand pointing down with its closing direction (tool y) along
/// `tool_y` (a push along `d` takes `d` turned a quarter: tool x is then
/// along the push, or against it: the coupled fingers stand symmetrically).
fn push_rotation(tool_y: Vec2) -> Rot3 {
    let ty = Vec3::new(tool_y.x, tool_y.y, 0.0);
    let tz = -Vec3::z();
    let tx = ty.cross(&tz);
    Rot3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[tx, ty, tz]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_refused() {
        assert_eq!(PushParams::default().validate(), Ok(()));
        let bad = PushParams {
            distances: vec![],
            ..PushParams::default()
        };
        assert!(bad.validate().is_err());
        let bad = PushParams {
            extent: vec![0.1, 0.0, -0.1, 0.2],
            ..PushParams::default()
        };
        assert!(bad.validate().is_err());
    }

    /// An upright object's frame at (0.1, 0), 40 mm high, its half sizes
    /// `minor` along y and `major` along x.
    fn frame(minor: f64, major: f64) -> ObjectFrame {
        ObjectFrame {
            world_rot: Rot3::identity(),
            centre: Vec3::new(0.1, 0.0, 0.02),
            vertical_axis: 2,
            height: 0.04,
            top_z: 0.04,
            a_sorted: [minor, major, 0.02],
            a_vertical: 0.02,
            horizontal: (minor, major, Vec2::x()),
            footprint_radius: (minor * minor + major * major).sqrt(),
            footprint_e: 0.1,
        }
    }

    /// A fitted upright 40 mm cube-sized object at `(x, 0)` of squareness `e2`
    /// about its vertical axis (0.1: a block, 1: a can).
    fn upright(id: u32, x: f64, e2: f64) -> PlannerObject {
        PlannerObject {
            obstacle: None,
            top_only: false,
            id,
            fitted: true,
            params: [x, 0.0, 0.02, 0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.1, e2],
            bbox: (
                Vec3::new(x - 0.02, -0.02, 0.0),
                Vec3::new(x + 0.02, 0.02, 0.04),
            ),
        }
    }

    #[test]
    fn the_leading_face_meets_a_box_at_its_face_and_a_cylinder_at_its_side() {
        // A box 60 x 40 mm pushed along +y square on its long face.
        let b = frame(0.02, 0.03);
        assert!((contact_distance(&b, 0.1, Vec2::y(), 0.019, 0.0) - 0.02).abs() < 1e-3);
        // Pushed along +x: its short face.
        assert!((contact_distance(&b, 0.1, Vec2::x(), 0.019, 0.0) - 0.03).abs() < 1e-3);
        // A cylinder of 20 mm pushed at 45 degrees: its side, not its box's corner.
        let cyl = frame(0.02, 0.02);
        let diag = Vec2::new(1.0, 1.0).normalize();
        let t = contact_distance(&cyl, 1.0, diag, 0.0, 0.0);
        assert!((t - 0.02).abs() < 1e-3, "{t}");
        assert!(extent_along(&cyl, diag) > 0.028);
    }

    #[test]
    fn a_face_off_the_centre_meets_a_box_where_a_centred_one_does() {
        let b = frame(0.02, 0.03);
        // Square on the long face, 9.5 mm off the centre either way: the
        // same face.
        for offset in [0.0095, -0.0095] {
            let t = contact_distance(&b, 0.1, Vec2::y(), 0.019, offset);
            assert!((t - 0.02).abs() < 1e-3, "{offset}: {t}");
        }
    }

    #[test]
    fn a_neighbour_touching_ahead_is_pushed_along_one_touching_beside_refuses() {
        // Two blocks 40 mm deep along x, 0.5 mm apart: the second touches
        // the first ahead of a push along +x (closer than the clearances),
        // beside a push along +y.
        let block = |id: u32, x: f64| upright(id, x, 0.1);
        let q = PushParams::default();
        let p = crate::Params::default();
        let pair = vec![block(1, 0.0), block(2, 0.0405)];
        let (items, _) = crate::plan::prepare(&pair, 0.0, &p).expect("valid");
        assert_eq!(
            chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q),
            Some(vec![0, 1])
        );
        assert_eq!(chain_of(&items, 0, Vec2::y(), 0.03, 0.0, &q), None);
        // Pushed away, it is left behind.
        assert_eq!(
            chain_of(&items, 0, -Vec2::x(), 0.03, 0.0, &q),
            Some(vec![0])
        );
        // Ahead but off to the side, its centre beyond the pusher's width:
        // pushed at its corner it would turn, so not pushed along.
        let mut off = block(2, 0.0405);
        off.params[1] = 0.025;
        off.bbox.0.y += 0.025;
        off.bbox.1.y += 0.025;
        let (items, _) = crate::plan::prepare(&[block(1, 0.0), off], 0.0, &p).expect("valid");
        assert_eq!(chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q), None);
    }

    #[test]
    fn a_push_moves_the_row_it_meets_up_to_three_objects_and_no_unknown_shape() {
        let can = |id: u32, x: f64| upright(id, x, 1.0);
        let q = PushParams::default();
        let p = crate::Params::default();
        let row: Vec<PlannerObject> = (0..3).map(|k| can(k + 1, 0.041 * f64::from(k))).collect();
        let (items, _) = crate::plan::prepare(&row, 0.0, &p).expect("valid");
        assert_eq!(
            chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q),
            Some(vec![0, 1, 2])
        );
        // Across the row it would slide along its neighbour: not made.
        assert_eq!(chain_of(&items, 0, Vec2::y(), 0.03, 0.0, &q), None);
        // With a 10 mm gap, only the pushed one moves across.
        let apart: Vec<PlannerObject> = (0..3).map(|k| can(k + 1, 0.05 * f64::from(k))).collect();
        let (spaced, _) = crate::plan::prepare(&apart, 0.0, &p).expect("valid");
        assert_eq!(
            chain_of(&spaced, 0, Vec2::y(), 0.03, 0.0, &q),
            Some(vec![0])
        );
        // Away from the row, too.
        assert_eq!(
            chain_of(&items, 0, -Vec2::x(), 0.03, 0.0, &q),
            Some(vec![0])
        );
        // A fourth in the row: too many.
        let mut four = row.clone();
        four.push(can(4, 0.123));
        let (items, _) = crate::plan::prepare(&four, 0.0, &p).expect("valid");
        assert_eq!(chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q), None);
        // An unidentified object on the way: its shape is unknown.
        let mut unknown = row.clone();
        unknown[2].fitted = false;
        let (items, _) = crate::plan::prepare(&unknown, 0.0, &p).expect("valid");
        assert_eq!(chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q), None);
        // A round-bottomed one on the way (an ellipsoid: it would roll).
        let mut round = row.clone();
        round[1].params[9] = 1.0;
        let (items, _) = crate::plan::prepare(&round, 0.0, &p).expect("valid");
        assert_eq!(chain_of(&items, 0, Vec2::x(), 0.03, 0.0, &q), None);
        // Off the extent.
        let (items, _) = crate::plan::prepare(&row, 0.0, &p).expect("valid");
        assert_eq!(chain_of(&items, 0, Vec2::x(), 0.12, 0.0, &q), None);
    }

    #[test]
    fn the_push_rotation_points_the_hand_down_and_closes_along_the_direction() {
        let d = Vec2::new(0.6, 0.8);
        let r = push_rotation(d);
        assert!((r * Vec3::z() - (-Vec3::z())).norm() < 1e-12);
        assert!((r * Vec3::y() - Vec3::new(0.6, 0.8, 0.0)).norm() < 1e-12);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
    }
}
