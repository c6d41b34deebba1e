//! The simulated PENN hand and its tactile sensors, from the true geometry.
//!
//! Tool frame (the PUMA's wrist): z along the approach; the palm at
//! `palm_to_wrist` along z; each finger a box from the palm `finger_length`
//! further along z, its inner face at `aperture / 2` from the axis, facing
//! in. Cylindrical and pinch layouts put the thumb on -y and the coupled
//! fingers on +y (`finger_spacing` apart along x; one for a pinch); the
//! spherical layout spreads the three at 120 degrees.
//!
//! Sensors: sample points on each finger's outer face and tip (the outer
//! sensors) and on its inner face. A sample inside a true object (the
//! superquadric's inside-outside function below 1) or below the table is a
//! contact; its force grows with the depth (a stiff spring). Closing moves
//! the inner faces in until every finger touches the same object (a stable
//! grasp: the object is held) or the hand is shut.

use retrieval_geometry::hand::HandModel;
use retrieval_geometry::{Iso3, Vec2, Vec3};

use crate::scene::WorldObject;

/// Finger layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Three fingers at 120 degrees.
    Spherical,
    /// Thumb against two coupled fingers.
    Cylindrical,
    /// Thumb against one finger.
    Pinch,
}

impl Layout {
    /// From `GraspPlan.GRASP_*`.
    pub fn from_code(code: u8) -> Self {
        match code {
            1 => Self::Spherical,
            3 => Self::Pinch,
            _ => Self::Cylindrical,
        }
    }

    /// As `GraspPlan.GRASP_*` (the inverse of [`Self::from_code`]).
    pub fn code(self) -> u8 {
        match self {
            Self::Spherical => 1,
            Self::Cylindrical => 2,
            Self::Pinch => 3,
        }
    }
}

/// One finger: its inward unit direction in the tool x-y plane (from the
/// finger to the axis) and its lateral offset along the perpendicular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finger {
    /// Unit vector from the hand axis out to the finger (tool x-y plane).
    pub out: Vec2,
    /// Offset along the perpendicular, metres.
    pub lateral: f64,
}

/// The fingers of a layout.
pub fn fingers(layout: Layout, hand: &HandModel) -> Vec<Finger> {
    match layout {
        Layout::Spherical => (0..3)
            .map(|k| {
                let a = f64::from(k) * 2.0 * std::f64::consts::PI / 3.0;
                Finger {
                    out: Vec2::new(a.sin(), -a.cos()),
                    lateral: 0.0,
                }
            })
            .collect(),
        Layout::Cylindrical => vec![
            Finger {
                out: Vec2::new(0.0, -1.0),
                lateral: 0.0,
            },
            Finger {
                out: Vec2::new(0.0, 1.0),
                lateral: -hand.finger_spacing / 2.0,
            },
            Finger {
                out: Vec2::new(0.0, 1.0),
                lateral: hand.finger_spacing / 2.0,
            },
        ],
        Layout::Pinch => vec![
            Finger {
                out: Vec2::new(0.0, -1.0),
                lateral: 0.0,
            },
            Finger {
                out: Vec2::new(0.0, 1.0),
                lateral: 0.0,
            },
        ],
    }
}

/// The hand's state.
#[derive(Debug, Clone, PartialEq)]
pub struct HandState {
    /// Geometry.
    pub model: HandModel,
    /// Finger layout.
    pub layout: Layout,
    /// Opening between opposing inner faces, metres.
    pub aperture: f64,
    /// The held object and its pose in the tool frame.
    pub held: Option<(u32, Iso3)>,
    /// Grip force on the held object, newtons per finger.
    pub grip: f64,
}

/// Tactile readings: per finger, outer and inner forces (N), and the objects touched.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Touch {
    /// Outer sensor force per finger.
    pub outer: Vec<f64>,
    /// Inner sensor force per finger.
    pub inner: Vec<f64>,
    /// Object ids the outer sensors touch (0 = the table).
    pub outer_objects: Vec<u32>,
    /// Object id each finger's inner face touches, if any.
    pub inner_objects: Vec<Option<u32>>,
}

const STIFFNESS: f64 = 1000.0; // N/m

fn depth_inside(
    objects: &[WorldObject],
    plane_z: f64,
    p: &Vec3,
    skip: Option<u32>,
) -> Option<(f64, u32)> {
    let mut best: Option<(f64, u32)> = None;
    if p.z < plane_z {
        best = Some((plane_z - p.z, 0));
    }
    for o in objects {
        if Some(o.id) == skip {
            continue;
        }
        let f = o.sq.inside_outside(p);
        if f < 1.0 {
            let d = o.sq.radial_distance(p);
            if best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, o.id));
            }
        }
    }
    best
}

impl HandState {
    /// An open hand.
    pub fn new(model: HandModel) -> Self {
        let aperture = model.max_aperture;
        Self {
            model,
            layout: Layout::Cylindrical,
            aperture,
            held: None,
            grip: 0.0,
        }
    }

    /// Sample points of finger `f`'s inner face (`inner`) or outer face and tip, in the world.
    fn samples(&self, tool: &Iso3, f: &Finger, inner: bool) -> Vec<Vec3> {
        let m = &self.model;
        let perp = Vec2::new(-f.out.y, f.out.x);
        let mut out = Vec::new();
        let r_in = self.aperture / 2.0;
        let r_out = r_in + m.finger_thickness;
        for i in 0..3 {
            let lat = f.lateral + (f64::from(i) - 1.0) * m.finger_width / 2.0 * 0.9;
            for k in 0..6 {
                let z = m.palm_to_wrist + m.finger_length * (f64::from(k) + 0.5) / 6.0;
                let r = if inner { r_in } else { r_out };
                let xy = f.out * r + perp * lat;
                out.push(
                    tool.transform_point(&Vec3::new(xy.x, xy.y, z).into())
                        .coords,
                );
            }
            if !inner {
                // the tip, across the thickness
                for t in [0.2, 0.8] {
                    let xy = f.out * (r_in + t * m.finger_thickness) + perp * lat;
                    out.push(
                        tool.transform_point(
                            &Vec3::new(xy.x, xy.y, m.palm_to_wrist + m.finger_length).into(),
                        )
                        .coords,
                    );
                }
            }
        }
        out
    }

    /// The tactile readings with the tool at `tool`; the held object does
    /// not count against the outer sensors.
    pub fn touch(&self, objects: &[WorldObject], plane_z: f64, tool: &Iso3) -> Touch {
        let skip = self.held.map(|(id, _)| id);
        let mut t = Touch::default();
        for f in fingers(self.layout, &self.model) {
            let mut outer = 0.0f64;
            for p in self.samples(tool, &f, false) {
                if let Some((d, id)) = depth_inside(objects, plane_z, &p, skip) {
                    outer = outer.max(STIFFNESS * d);
                    if !t.outer_objects.contains(&id) {
                        t.outer_objects.push(id);
                    }
                }
            }
            let mut inner = 0.0f64;
            let mut inner_id = None;
            for p in self.samples(tool, &f, true) {
                if let Some((d, id)) = depth_inside(objects, plane_z, &p, None) {
                    inner = inner.max(STIFFNESS * d);
                    inner_id = Some(id);
                }
            }
            // A held object is squeezed with the grip force.
            if inner_id.is_some() && inner_id == skip {
                inner = inner.max(self.grip);
            }
            t.outer.push(outer);
            t.inner.push(inner);
            t.inner_objects.push(inner_id);
        }
        t
    }

    /// Closes from the current aperture in 0.5 mm steps until every finger's
    /// inner face touches one and the same object, which is then held (grip
    /// force `grip` newtons per finger); returns the touch at the end.
    pub fn close(
        &mut self,
        objects: &[WorldObject],
        plane_z: f64,
        tool: &Iso3,
        grip: f64,
    ) -> Touch {
        self.held = None;
        self.grip = grip;
        while self.aperture > 0.0 {
            let t = self.touch(objects, plane_z, tool);
            let first = t.inner_objects.first().copied().flatten();
            if let Some(id) = first
                && id != 0
                && t.inner_objects.iter().all(|o| *o == Some(id))
            {
                let obj = objects
                    .iter()
                    .find(|o| o.id == id)
                    .map(|o| o.sq.world_from_object);
                if let Some(world_from_object) = obj {
                    self.held = Some((id, tool.inverse() * world_from_object));
                }
                let mut t = t;
                t.inner = vec![grip; t.inner.len()];
                return t;
            }
            self.aperture = (self.aperture - 0.0005).max(0.0);
        }
        self.touch(objects, plane_z, tool)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneFile;

    fn box_scene() -> Vec<WorldObject> {
        SceneFile::parse(
            "objects:\n  - {name: b, shape: box, x: 0.0, y: 0.0, size: [0.03, 0.02, 0.03]}\n",
            "t",
        )
        .expect("yaml")
        .objects()
        .expect("valid")
    }

    #[test]
    fn closing_on_a_box_holds_it_at_its_width_and_a_finger_on_it_is_felt() {
        let objects = box_scene();
        let mut hand = HandState::new(HandModel::default());
        hand.aperture = 0.06;
        // Wrist 10 cm above the fingers' palm; the palm 1 cm above the 6 cm top... fingers reach to 1 cm above the table.
        let tool = retrieval_geometry::puma560::tool_down(Vec3::new(0.0, 0.0, 0.2), 0.0);
        let free = hand.touch(&objects, 0.0, &tool);
        assert!(free.outer.iter().all(|f| *f == 0.0), "{free:?}");
        let t = hand.close(&objects, 0.0, &tool, 5.0);
        assert_eq!(hand.held.map(|h| h.0), Some(1));
        // The tool's y lies along world -y for tool_down(yaw 0): the fingers close on the 4 cm side.
        assert!((hand.aperture - 0.04).abs() < 0.0011, "{}", hand.aperture);
        assert!(t.inner.iter().all(|f| *f == 5.0));
        // Shifted 3.5 cm along y the thumb lands on the box's top: an outer contact.
        let mut h2 = HandState::new(HandModel::default());
        h2.aperture = 0.06;
        let off = retrieval_geometry::puma560::tool_down(Vec3::new(0.0, 0.035, 0.2), 0.0);
        let bump = h2.touch(&objects, 0.0, &off);
        assert!(bump.outer.iter().any(|f| *f > 0.5), "{bump:?}");
        assert!(bump.outer_objects.contains(&1));
        // Too low: the fingertips in the table.
        let low = retrieval_geometry::puma560::tool_down(Vec3::new(0.3, 0.0, 0.18), 0.0);
        assert!(h2.touch(&objects, 0.0, &low).outer_objects.contains(&0));
    }
}
