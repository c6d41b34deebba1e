//! Collision screening in the plane (paper section 3.4): conservative boxes
//! of the finger trajectories during enclosure, clipped against the boxes of
//! the neighbouring objects (fitted and unidentified). Each box carries the
//! height range it occupies, so a finger above a low neighbour is no collision.

use retrieval_geometry::{Vec2, Vec3};

use crate::grasp::{GraspType, plane_axes};
use crate::hand::HandModel;
use crate::object_frame::ObjectFrame;

/// An oriented rectangle in the plane with a height range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Box2 {
    /// Centre.
    pub centre: Vec2,
    /// Unit direction of the first half extent.
    pub axis: Vec2,
    /// Half extents along `axis` and its perpendicular.
    pub half: Vec2,
    /// Lowest and highest z occupied.
    pub z: (f64, f64),
}

impl Box2 {
    /// The four corners.
    pub fn corners(&self) -> [Vec2; 4] {
        let u = self.axis * self.half.x;
        let v = Vec2::new(-self.axis.y, self.axis.x) * self.half.y;
        [
            self.centre + u + v,
            self.centre - u + v,
            self.centre - u - v,
            self.centre + u - v,
        ]
    }

    /// A world axis-aligned box.
    pub fn aabb(lo: Vec3, hi: Vec3) -> Self {
        Self {
            centre: Vec2::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0),
            axis: Vec2::x(),
            half: Vec2::new((hi.x - lo.x) / 2.0, (hi.y - lo.y) / 2.0),
            z: (lo.z, hi.z),
        }
    }

    /// Whether the two boxes overlap in the plane and in height (separating axes).
    pub fn overlaps(&self, other: &Box2) -> bool {
        if self.z.1 < other.z.0 || other.z.1 < self.z.0 {
            return false;
        }
        let (a, b) = (self.corners(), other.corners());
        for axis in [
            self.axis,
            Vec2::new(-self.axis.y, self.axis.x),
            other.axis,
            Vec2::new(-other.axis.y, other.axis.x),
        ] {
            let (amin, amax) = a
                .iter()
                .map(|p| p.dot(&axis))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
            let (bmin, bmax) = b
                .iter()
                .map(|p| p.dot(&axis))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
            if amax < bmin || bmax < amin {
                return false;
            }
        }
        true
    }
}

/// The footprint box of a fitted object: its horizontal semi-axes about its
/// centre, from the plane to its top.
pub fn footprint(f: &ObjectFrame, plane_z: f64) -> Box2 {
    let (minor, major, dir) = f.horizontal;
    Box2 {
        centre: Vec2::new(f.centre.x, f.centre.y),
        axis: dir,
        half: Vec2::new(major, minor),
        z: (plane_z, f.top_z),
    }
}

/// Whether the box `b` reaches into the horizontal cross-section of an
/// upright superquadric (frame `f`, squareness `e2` around its vertical
/// axis): the superellipse `|u/a|^(2/e2) + |v/b|^(2/e2) <= 1` of its
/// horizontal semi-axes grown by `margin`. Beyond the paper's rectangles:
/// the corners of a round neighbour's bounding box are empty, and a finger
/// may pass there. Tested both ways on samples: the box's points inside the
/// superellipse, the superellipse's outline inside the box.
#[allow(clippy::cast_precision_loss)]
pub fn box_reaches_superellipse(b: &Box2, f: &ObjectFrame, e2: f64, margin: f64) -> bool {
    let (minor, major, dir) = f.horizontal;
    let (am, an) = (major + margin, minor + margin);
    let perp = Vec2::new(-dir.y, dir.x);
    let c = Vec2::new(f.centre.x, f.centre.y);
    let ex = 2.0 / e2.clamp(0.05, 2.0);
    let inside_shape = |p: Vec2| {
        let d = p - c;
        (d.dot(&dir) / am).abs().powf(ex) + (d.dot(&perp) / an).abs().powf(ex) <= 1.0
    };
    let bu = b.axis;
    let bv = Vec2::new(-bu.y, bu.x);
    const N: usize = 8;
    for i in 0..=N {
        for j in 0..=N {
            let s = 2.0 * i as f64 / N as f64 - 1.0;
            let t = 2.0 * j as f64 / N as f64 - 1.0;
            if inside_shape(b.centre + bu * (s * b.half.x) + bv * (t * b.half.y)) {
                return true;
            }
        }
    }
    let inside_box = |p: Vec2| {
        let d = p - b.centre;
        d.dot(&bu).abs() <= b.half.x && d.dot(&bv).abs() <= b.half.y
    };
    superellipse_outline(f, e2, margin, 96).any(inside_box)
}

/// `n` points evenly spread in angle on the outline of an upright
/// superquadric's horizontal cross-section (frame `f`, squareness `e2`),
/// its semi-axes grown by `margin`, in world x-y.
#[allow(clippy::cast_precision_loss)]
fn superellipse_outline(
    f: &ObjectFrame,
    e2: f64,
    margin: f64,
    n: usize,
) -> impl Iterator<Item = Vec2> {
    let (minor, major, dir) = f.horizontal;
    let perp = Vec2::new(-dir.y, dir.x);
    let c = Vec2::new(f.centre.x, f.centre.y);
    let e = e2.clamp(0.05, 2.0);
    let sp = move |x: f64| x.signum() * x.abs().powf(e);
    (0..n).map(move |k| {
        let w = std::f64::consts::TAU * k as f64 / n as f64;
        c + dir * ((major + margin) * sp(w.cos())) + perp * ((minor + margin) * sp(w.sin()))
    })
}

/// How far the horizontal cross-section of an upright superquadric (frame
/// `f`, squareness `e2`) reaches from its centre along the unit vector `u`:
/// its support function, in closed form. The outline is
/// `|x/a|^p + |y/b|^p = 1` with `p = 2/e2` (convex: `e2` is clamped to at
/// most 2), so by Hoelder's inequality the farthest reach along `u` is the
/// dual `q`-norm, `q = p/(p - 1) = 2/(2 - e2)`, of `(a u_major, b u_minor)`:
/// exact, where sampling the outline falls short between samples, and
/// without the outline's powers and sines (it was nine tenths of planning).
fn superellipse_support(f: &ObjectFrame, e2: f64, u: Vec2) -> f64 {
    let (minor, major, dir) = f.horizontal;
    let perp = Vec2::new(-dir.y, dir.x);
    let e = e2.clamp(0.05, 2.0);
    let (x, y) = ((major * u.dot(&dir)).abs(), (minor * u.dot(&perp)).abs());
    let (m, r) = (x.max(y), x.min(y));
    if m == 0.0 || e >= 2.0 - 1e-9 {
        return m; // q infinite: a diamond reaches farthest at a vertex
    }
    if r == 0.0 {
        return m;
    }
    // m (1 + (r/m)^q)^(1/q), its powers as exponentials and logarithms
    // (half the time of two `powf`).
    let q = 2.0 / (2.0 - e);
    m * ((q * (r / m).ln()).exp().ln_1p() / q).exp()
}

/// How far a region's measured silhouette (its points' world bounding box
/// `bbox`) reaches beyond the fitted cross-section, metres (0 when inside):
/// a round object's widest part is its equator, below which the scanner
/// cannot see, and the fit can come out a few millimetres narrow there.
pub fn silhouette_excess(f: &ObjectFrame, e2: f64, bbox: &(Vec3, Vec3)) -> f64 {
    if !(bbox.0.iter().chain(bbox.1.iter()).all(|v| v.is_finite())) {
        return 0.0;
    }
    let c = Vec2::new(f.centre.x, f.centre.y);
    let reach = Vec2::new(
        superellipse_support(f, e2, Vec2::x()),
        superellipse_support(f, e2, Vec2::y()),
    );
    let (lo, hi) = (c - reach, c + reach);
    [
        bbox.1.x - hi.x,
        bbox.1.y - hi.y,
        lo.x - bbox.0.x,
        lo.y - bbox.0.y,
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// Half the object's width along the hand's closing axis (the tool y) for
/// the hand orientation `rot`: the minor half-width when the hand closes
/// across the narrow side, the major one when turned by pi/2.
pub fn closing_half_width(f: &ObjectFrame, rot: &retrieval_geometry::Rot3) -> f64 {
    let (_, ty) = plane_axes(rot);
    half_width_along(f, ty)
}

/// Half the object's footprint width along the horizontal unit vector `d`.
fn half_width_along(f: &ObjectFrame, d: Vec2) -> f64 {
    let (minor, major, major_dir) = f.horizontal;
    let along = d.dot(&major_dir).abs().min(1.0);
    along * major + (1.0 - along * along).max(0.0).sqrt() * minor
}

/// Conservative boxes swept by the fingers (and the palm) of a top grasp
/// with hand rotation `rot`, from open to contact. Fingers close along the
/// tool y (across the object's narrow side, or its wide one when the hand is
/// turned): the thumb on one side, the coupled fingers `finger_spacing`
/// apart on the other; for a spherical grasp the three at 120 degrees. Each
/// finger's inner face travels from `opening` off the object's side (the
/// preshape: aperture / 2 from the axis) in to the side, so the finger
/// sweeps the band from the side to `opening + finger_thickness` out.
pub fn finger_boxes(
    f: &ObjectFrame,
    t: GraspType,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
    opening: f64,
) -> Vec<Box2> {
    finger_boxes_at(f, t, rot, hand, opening, top_palm(f, hand))
}

/// The palm's height in a top grasp: `clearance` above the object's top,
/// or higher so that the fingertips stop `clearance` above the table (see
/// `top_poses`).
pub fn top_palm(f: &ObjectFrame, hand: &HandModel) -> f64 {
    (f.top_z + hand.clearance).max(f.top_z - f.height + hand.clearance + hand.finger_length)
}

/// [`finger_boxes`] with the palm at height `palm` (a grasp raised above
/// the neighbours: the fingers reach `finger_length` down from it).
pub fn finger_boxes_at(
    f: &ObjectFrame,
    t: GraspType,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
    opening: f64,
    palm: f64,
) -> Vec<Box2> {
    let (tx, ty) = plane_axes(rot);
    let c = Vec2::new(f.centre.x, f.centre.y);
    // The widths across and along the closing direction (minor and major
    // when the hand closes across the narrow side).
    let minor = half_width_along(f, ty);
    let z = (palm - hand.finger_length, palm);
    // A finger sweeping radially along `dir`: inner face from `contact +
    // opening` (at most the hand's full opening) in to `contact`.
    let sweep = |dir: Vec2, contact: f64| {
        let outer = (contact + opening).min(hand.max_aperture / 2.0) + hand.finger_thickness;
        Box2 {
            centre: c + dir * ((outer + contact) / 2.0),
            axis: dir,
            half: Vec2::new((outer - contact) / 2.0, hand.finger_width / 2.0),
            z: (z.0, z.1),
        }
    };
    let mut out = Vec::new();
    match t {
        GraspType::Spherical => {
            let r = f.footprint_radius;
            for k in 0..3 {
                let a = f64::from(k) * 2.0 * std::f64::consts::PI / 3.0;
                let dir = tx * a.sin() + ty * (-a.cos());
                out.push(sweep(dir, r));
            }
        }
        GraspType::Cylindrical => {
            out.push(sweep(-ty, minor));
            // The coupled fingers stand `finger_spacing` apart whatever the
            // object's length (as the hand is built).
            let s = hand.finger_spacing / 2.0;
            for side in [-1.0, 1.0] {
                let mut b = sweep(ty, minor);
                b.centre += tx * side * s;
                out.push(b);
            }
        }
        GraspType::Pinch => {
            out.push(sweep(-ty, minor));
            out.push(sweep(ty, minor));
        }
    }
    // The palm above the object.
    out.push(Box2 {
        centre: c,
        axis: tx,
        half: Vec2::new(hand.palm_radius, hand.palm_radius),
        z: (palm, palm + hand.palm_to_wrist),
    });
    out
}

/// Largest angle between a finger's closing direction and the object's
/// outward normal where the finger's inner face first meets it, degrees, for
/// a grip that holds. A coupled finger meets a can's flank with the inner
/// edge of its face, the can wedged between the two; as the can slides
/// towards one of them, that one's contact turns square and the other's
/// steeper, so each pushes it on (the wedge is unstable) and only friction
/// holds it. In the physical world, turning the wrist 180 degrees to the
/// carrying posture, a can whose flank meets those edges 36 degrees off (34
/// mm across) slides until a finger reads it on its outer sensor (packed
/// seed 8409: 9 N, the attempt stopped); a 40 mm can (30 degrees), a 50 mm
/// can (24 degrees) and a box on no turn (`scene_sim`'s physics test
/// `the_coupled_fingers_hold_what_they_bear_on_and_lose_what_slips_between_them`;
/// the 40 mm can slid on some turns while the simulated fingers did not yet
/// hold where they closed, so this limit keeps 5 degrees in hand).
pub const MAX_BEARING_TILT_DEG: f64 = 25.0;

/// Where the inner face of a finger that stands `out` from the hand's axis
/// (unit, horizontal), `lateral` to the side of that line (along `out`
/// turned by +pi/2) and `width` wide, first meets the object's
/// mid-section outline as it closes: the angle between the outline's
/// outward normal there and `out`, radians, or `None` when the face passes
/// beside the outline without meeting it.
pub fn bearing_tilt(f: &ObjectFrame, out: Vec2, lateral: f64, width: f64) -> Option<f64> {
    let (_, n) = first_contact(f, out, lateral, width)?;
    let n = n.try_normalize(1e-12)?;
    Some(n.dot(&out).clamp(-1.0, 1.0).acos())
}

/// Where a finger face as in [`bearing_tilt`] first meets the mid-section
/// outline: its reach along `out` from the object's centre, metres, and the
/// outline's outward normal there (not normalised); `None` when the face
/// passes beside it.
fn first_contact(f: &ObjectFrame, out: Vec2, lateral: f64, width: f64) -> Option<(f64, Vec2)> {
    let (minor, major, major_dir) = f.horizontal;
    let minor_dir = Vec2::new(-major_dir.y, major_dir.x);
    let side = Vec2::new(-out.y, out.x);
    let e = f.footprint_e.clamp(0.05, 2.0);
    let p = 2.0 / e;
    // The outline in polar form, sampled by angle (even a rectangle's flat
    // sides get points every 0.1 mm at 5 cm): r(phi) =
    // (|cos phi / a|^(2/e) + |sin phi / b|^(2/e))^(-e/2).
    const SAMPLES: usize = 2880;
    let mut best: Option<(f64, Vec2)> = None;
    for k in 0..SAMPLES {
        #[allow(clippy::cast_precision_loss)]
        let phi = k as f64 * std::f64::consts::TAU / SAMPLES as f64;
        let (s, c) = phi.sin_cos();
        let r = ((c / major).abs().powf(p) + (s / minor).abs().powf(p)).powf(-e / 2.0);
        let (x, y) = (r * c, r * s);
        let q = major_dir * x + minor_dir * y;
        if (q.dot(&side) - lateral).abs() > width / 2.0 {
            continue;
        }
        let reach = q.dot(&out);
        if best.is_none_or(|(b, _)| reach > b) {
            // The gradient of |x/a|^(2/e) + |y/b|^(2/e) (its positive factor dropped).
            let gx = (x / major).abs().powf(p - 1.0) * x.signum() / major;
            let gy = (y / minor).abs().powf(p - 1.0) * y.signum() / minor;
            best = Some((reach, major_dir * gx + minor_dir * gy));
        }
    }
    best
}

/// Largest difference, metres, between the reaches at which the three
/// fingers of a spherical top grasp meet an object (see
/// [`spherical_reach_spread`]) for the grasp to be offered: the fingers
/// close together from one opening, so the first to touch shoves the object
/// until the others meet it, by about two thirds of this.
pub const MAX_SPHERICAL_REACH_SPREAD: f64 = 0.0015;

/// How far apart, metres, the three fingers of a spherical top grasp with
/// hand rotation `rot` meet the fitted mid-section outline, measured from
/// the hand's axis through the fitted centre: the largest reach less the
/// smallest. The fingers close radially at 120 degrees, the first along
/// -tool y (as in `finger_boxes`). 0 on a circle; on an ellipse of semi-axes
/// a and b at least about 0.75 (a - b); on a box some millimetres, where
/// two fingers meet its corners. `None` when a finger
/// passes beside it.
pub fn spherical_reach_spread(
    f: &ObjectFrame,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
) -> Option<f64> {
    let (lo, hi) = spherical_meets(f, rot, hand)?
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, r)| {
            (lo.min(*r), hi.max(*r))
        });
    Some(hi - lo)
}

/// Each finger of a spherical top grasp with hand rotation `rot`: the
/// direction it closes from (`out`, horizontal, unit; radially at 120
/// degrees, the first along -tool y as in `finger_boxes`) and its reach
/// from the hand's axis where it meets the fitted mid-section outline;
/// `None` when a finger passes beside it.
fn spherical_meets(
    f: &ObjectFrame,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
) -> Option<[(Vec2, f64); 3]> {
    let (tx, ty) = plane_axes(rot);
    let meet = |k: u8| {
        let a = f64::from(k) * 2.0 * std::f64::consts::PI / 3.0;
        let out = tx * a.sin() + ty * (-a.cos());
        Some((out, first_contact(f, out, 0.0, hand.finger_width)?.0))
    };
    Some([meet(0)?, meet(1)?, meet(2)?])
}

/// Where the three fingers of a spherical top grasp with hand rotation `rot`
/// leave the object once they all touch it, relative to where it stood,
/// metres (horizontal): the first to meet it (the farthest reach) shoves it
/// until the others do. Fingers `k` close along `out_k` and meet the
/// outline at reach `R_k`; shifted by `d` it meets them at `R_k + d . out_k`,
/// all at their mean `m` when `d = 2/3 sum (m - R_k) out_k` (the three
/// `out_k` at 120 degrees sum to zero and `sum out_k out_k^T = 3/2 I`).
/// About two thirds of [`spherical_reach_spread`] long; `None` when a finger
/// passes beside the object.
pub fn spherical_shove(
    f: &ObjectFrame,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
) -> Option<Vec2> {
    let meets = spherical_meets(f, rot, hand)?;
    let mean = meets.iter().map(|(_, r)| r).sum::<f64>() / 3.0;
    Some(
        meets
            .iter()
            .fold(Vec2::zeros(), |d, (out, r)| d + out * (mean - r))
            * (2.0 / 3.0),
    )
}

/// Whether the coupled fingers of a cylindrical top grasp with hand
/// rotation `rot` bear on the object: each meets its outline within
/// [`MAX_BEARING_TILT_DEG`] of its closing direction. They stand
/// `finger_spacing` apart, so on an object narrower than that they pass
/// beside it (and the thumb pushes it between them), and on an ellipsoid's
/// narrow end or a thin can's flank they meet it at a slant and slide off.
pub fn coupled_fingers_bear(
    f: &ObjectFrame,
    rot: &retrieval_geometry::Rot3,
    hand: &HandModel,
) -> bool {
    let (_, ty) = plane_axes(rot);
    // `finger_boxes`: the coupled fingers on +ty, `finger_spacing / 2` to
    // either side along the tool x.
    let s = hand.finger_spacing / 2.0;
    let limit = MAX_BEARING_TILT_DEG.to_radians();
    [-s, s]
        .iter()
        .all(|&lateral| bearing_tilt(f, ty, lateral, hand.finger_width).is_some_and(|t| t <= limit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::top_orientations;
    use crate::object_frame::object_frame;

    #[test]
    fn the_closed_form_reach_of_a_cross_section_is_the_outlines_farthest_point() {
        let mut rng = retrieval_geometry::SplitMix64::new(5);
        for _ in 0..200 {
            let (a, b) = (rng.range(0.01, 0.05), rng.range(0.01, 0.05));
            let e2 = rng.range(0.05, 2.0);
            let f = object_frame(
                &[
                    rng.range(-0.2, 0.2),
                    rng.range(-0.2, 0.2),
                    0.04,
                    rng.range(-3.0, 3.0),
                    0.0,
                    0.0,
                    a,
                    b,
                    0.04,
                    0.5,
                    e2,
                ],
                0.05,
            )
            .expect("upright");
            let t = rng.range(0.0, std::f64::consts::TAU);
            let u = Vec2::new(t.cos(), t.sin());
            let c = Vec2::new(f.centre.x, f.centre.y);
            let sampled = superellipse_outline(&f, e2, 0.0, 20_000)
                .map(|q| (q - c).dot(&u))
                .fold(f64::NEG_INFINITY, f64::max);
            let exact = superellipse_support(&f, e2, u);
            // Never short of a sampled point, and short of the densely
            // sampled outline's reach by little.
            assert!(exact >= sampled - 1e-12, "{exact} < {sampled} (e2 {e2})");
            assert!(
                exact - sampled < 2e-4 * a.max(b),
                "{exact} vs {sampled} (e2 {e2})"
            );
        }
        // A circle reaches its radius in every direction; a diamond (e2 = 2)
        // its vertex.
        let circle = object_frame(
            &[0.0, 0.0, 0.04, 0.7, 0.0, 0.0, 0.03, 0.03, 0.04, 1.0, 1.0],
            0.05,
        )
        .expect("upright");
        assert!((superellipse_support(&circle, 1.0, Vec2::x()) - 0.03).abs() < 1e-12);
        let diamond = object_frame(
            &[0.0, 0.0, 0.04, 0.0, 0.0, 0.0, 0.02, 0.03, 0.04, 1.0, 2.0],
            0.05,
        )
        .expect("upright");
        let d = Vec2::new(1.0, 1.0).normalize();
        assert!((superellipse_support(&diamond, 2.0, d) - 0.03 / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_box_in_the_empty_corner_of_a_cylinders_square_does_not_reach_it() {
        // An upright cylinder of radius 3 cm at the origin (e2 = 1: a circle).
        let f = object_frame(
            &[0.0, 0.0, 0.04, 0.0, 0.0, 0.0, 0.03, 0.03, 0.04, 0.1, 1.0],
            0.05,
        )
        .expect("upright");
        let at = |x: f64, y: f64| Box2 {
            centre: Vec2::new(x, y),
            axis: Vec2::x(),
            half: Vec2::new(0.004, 0.004),
            z: (0.0, 0.1),
        };
        // In the corner of the bounding square, 0.0325 from the axes: outside the circle.
        let corner = at(0.0265, 0.0265);
        assert!(
            corner.overlaps(&footprint(&f, 0.0)),
            "the rectangle test says yes"
        );
        assert!(!box_reaches_superellipse(&corner, &f, 1.0, 0.0));
        // The same place reaches a box-like superquadric (e2 = 0.1).
        assert!(box_reaches_superellipse(&corner, &f, 0.1, 0.0));
        // Touching the circle's side, and a thin box crossing it, reach it.
        assert!(box_reaches_superellipse(&at(0.033, 0.0), &f, 1.0, 0.0));
        let across = Box2 {
            centre: Vec2::zeros(),
            axis: Vec2::x(),
            half: Vec2::new(0.1, 0.001),
            z: (0.0, 0.1),
        };
        assert!(box_reaches_superellipse(&across, &f, 1.0, 0.0));
        // The margin grows the shape.
        assert!(box_reaches_superellipse(&corner, &f, 1.0, 0.01));
    }

    /// An upright superquadric at the origin: semi-axes `(ax, ay)` along x
    /// and y, 15.5 mm half height, squareness `e2` about its vertical axis.
    fn upright(ax: f64, ay: f64, e1: f64, e2: f64) -> ObjectFrame {
        object_frame(
            &[0.0, 0.0, 0.0155, 0.0, 0.0, 0.0, ax, ay, 0.0155, e1, e2],
            0.1,
        )
        .expect("upright")
    }

    #[test]
    fn three_fingers_shove_an_ellipse_by_two_thirds_of_their_spread_away_from_the_first() {
        let hand = HandModel::default();
        // A can: they meet it together, no shove.
        let can = upright(0.025, 0.025, 0.1, 1.0);
        for r in top_orientations(&can) {
            let d = spherical_shove(&can, &r, &hand).expect("meets it");
            assert!(d.norm() < 1e-4, "{d}");
        }
        // An ellipse 50 x 40 mm, the hand's x along its major axis: the two
        // fingers at 120 degrees from the first meet it nearer its ends,
        // before the first (along -tool y) meets its flank, and shove it
        // towards that one by about two thirds of the spread; the other way
        // when the hand is turned by pi.
        let e = upright(0.025, 0.020, 1.0, 1.0);
        let [r0, r1] = top_orientations(&e);
        let spread = spherical_reach_spread(&e, &r0, &hand).expect("meets it");
        let (d0, d1) = (
            spherical_shove(&e, &r0, &hand).expect("meets it"),
            spherical_shove(&e, &r1, &hand).expect("meets it"),
        );
        assert!(
            (d0.norm() - 2.0 / 3.0 * spread).abs() < 0.25 * spread,
            "{} for a spread of {spread}",
            d0.norm()
        );
        let (_, ty) = plane_axes(&r0);
        assert!(d0.dot(&(-ty)) > 0.99 * d0.norm(), "{d0} against {ty}");
        assert!((d0 + d1).norm() < 1e-6, "{d0} {d1}");
    }

    #[test]
    fn the_coupled_fingers_bear_on_a_can_and_a_box_but_not_beside_a_thin_can_or_an_ellipsoids_end()
    {
        let hand = HandModel::default();
        let quarter =
            retrieval_geometry::Rot3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
        // A 40 mm can: the coupled fingers' inner edges, 10 mm off the
        // closing line, meet its circular flank asin(10 / 20) = 30 degrees off.
        let can = upright(0.020, 0.020, 0.1, 1.0);
        let rot = top_orientations(&can)[0];
        let (_, ty) = plane_axes(&rot);
        let tilt = bearing_tilt(&can, ty, 0.02, hand.finger_width).expect("meets it");
        assert!(
            (tilt.to_degrees() - 30.0).abs() < 0.2,
            "{}",
            tilt.to_degrees()
        );
        assert!(!coupled_fingers_bear(&can, &rot, &hand));
        // A 50 mm can: 23.6 degrees.
        let can = upright(0.025, 0.025, 0.1, 1.0);
        assert!(coupled_fingers_bear(
            &can,
            &top_orientations(&can)[0],
            &hand
        ));
        // A 34 mm can: 36 degrees.
        let thin = upright(0.017, 0.017, 0.1, 1.0);
        assert!(!coupled_fingers_bear(
            &thin,
            &top_orientations(&thin)[0],
            &hand
        ));
        // A 10 mm rod: the fingers pass beside it.
        let rod = upright(0.005, 0.005, 0.1, 1.0);
        let (_, ty) = plane_axes(&top_orientations(&rod)[0]);
        assert_eq!(bearing_tilt(&rod, ty, 0.02, hand.finger_width), None);
        // An ellipsoid 56 x 30 mm: across its narrow side the fingers meet
        // its flank; across its long side they meet its narrow ends slanted.
        let ellipsoid = upright(0.028, 0.015, 1.0, 1.0);
        let across = top_orientations(&ellipsoid)[0];
        assert!(coupled_fingers_bear(&ellipsoid, &across, &hand));
        assert!(!coupled_fingers_bear(
            &ellipsoid,
            &(across * quarter),
            &hand
        ));
        // A box of the same outline has flat ends: both ways bear.
        let brick = upright(0.028, 0.015, 0.1, 0.1);
        let across = top_orientations(&brick)[0];
        assert!(coupled_fingers_bear(&brick, &across, &hand));
        assert!(coupled_fingers_bear(&brick, &(across * quarter), &hand));
    }

    #[test]
    fn the_spherical_fingers_meet_a_can_together_but_an_ellipse_or_a_box_apart() {
        let hand = HandModel::default();
        let spread = |f: &ObjectFrame| {
            let pair = top_orientations(f);
            let quarter = retrieval_geometry::Rot3::from_axis_angle(
                &Vec3::z_axis(),
                std::f64::consts::FRAC_PI_2,
            );
            [pair[0], pair[1], pair[0] * quarter, pair[1] * quarter]
                .iter()
                .map(|r| spherical_reach_spread(f, r, &hand).expect("meets it"))
                .fold(f64::INFINITY, f64::min)
        };
        // A can: together, in every orientation.
        let can = upright(0.025, 0.025, 0.1, 1.0);
        assert!(spread(&can) < 1e-4, "{}", spread(&can));
        // Ellipses: three quarters of (a - b) at best, within the limit at
        // 25 x 23.5 mm, past it at 25 x 22 (the 8503 ellipsoid, 29.2 x 23.4
        // mm, was shoved 2.6 mm into its neighbour).
        let near = spread(&upright(0.025, 0.0235, 1.0, 1.0));
        assert!((near - 0.75 * 0.0015).abs() < 2e-4, "{near}");
        assert!(near <= MAX_SPHERICAL_REACH_SPREAD);
        assert!(spread(&upright(0.025, 0.022, 1.0, 1.0)) > MAX_SPHERICAL_REACH_SPREAD);
        assert!(spread(&upright(0.0292, 0.0234, 1.0, 1.0)) > 0.004);
        // A square box: one finger on a face, two on corners, 9 mm further
        // out (25 (sin 60 + cos 60) - 25).
        let square = spread(&upright(0.025, 0.025, 0.1, 0.1));
        assert!((square - 0.009).abs() < 0.0015, "{square}");
    }

    #[test]
    fn boxes_overlap_in_plane_and_height() {
        let a = Box2 {
            centre: Vec2::zeros(),
            axis: Vec2::x(),
            half: Vec2::new(1.0, 0.5),
            z: (0.0, 1.0),
        };
        // A diamond whose corner reaches x = 1.6 - 0.707 = 0.89 < 1: overlaps; moved to 1.8 it does not.
        let diamond = Box2 {
            centre: Vec2::new(1.6, 0.0),
            axis: Vec2::new(1.0, 1.0).normalize(),
            half: Vec2::new(0.5, 0.5),
            z: (0.0, 1.0),
        };
        assert!(diamond.overlaps(&a));
        assert!(
            !Box2 {
                centre: Vec2::new(1.8, 0.0),
                ..diamond
            }
            .overlaps(&a)
        );
        let far = Box2 {
            centre: Vec2::new(2.1, 0.0),
            ..a
        };
        assert!(!a.overlaps(&far));
        let near = Box2 {
            centre: Vec2::new(1.9, 0.0),
            ..a
        };
        assert!(a.overlaps(&near));
        let above = Box2 {
            z: (1.5, 2.0),
            ..near
        };
        assert!(!a.overlaps(&above));
    }

    #[test]
    fn cylindrical_fingers_hit_a_neighbour_beside_the_narrow_side_only() {
        let hand = HandModel::default();
        // 16 cm tall: the 9 cm fingers stop 7 cm above the table.
        let f = object_frame(
            &[0.0, 0.0, 0.08, 0.0, 0.0, 0.0, 0.02, 0.05, 0.08, 0.1, 0.1],
            0.05,
        )
        .expect("upright");
        let rot = top_orientations(&f)[0];
        let boxes = finger_boxes(&f, GraspType::Cylindrical, &rot, &hand, hand.clearance);
        // The narrow side faces world x: a neighbour 4 cm away along x is in the fingers' way...
        let beside = Box2::aabb(Vec3::new(0.035, -0.02, 0.0), Vec3::new(0.06, 0.02, 0.15));
        assert!(boxes.iter().any(|b| b.overlaps(&beside)));
        // ... one beyond the major axis end is not, and neither is a low one under the fingertips.
        let end = Box2::aabb(Vec3::new(-0.02, 0.06, 0.0), Vec3::new(0.02, 0.09, 0.15));
        assert!(!boxes.iter().any(|b| b.overlaps(&end)));
        let low = Box2::aabb(Vec3::new(0.035, -0.02, 0.0), Vec3::new(0.06, 0.02, 0.05));
        assert!(!boxes.iter().any(|b| b.overlaps(&low)));
    }
}
