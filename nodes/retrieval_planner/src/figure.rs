//! A picture like the paper's figure 11, seen from above in the world frame
//! over the run's figure extent: every object's footprint coloured by its
//! height stratum (unidentified obstacles and objects passed as obstacles
//! grey), each labelled with its id, the onion hull of every group as a
//! polyline in its stratum's colour, and the chosen grasp's finger boxes
//! (black), approach (magenta arrow, from the pre-grasp to the grasp wrist
//! position) and target (cross); the legend beside it names them and the
//! choice.

use std::path::Path;

use retrieval_figures::{Extent, Figure, Key, Rgb, Shape, Side};
use retrieval_geometry::{Superquadric, Vec3};

use crate::PlannerObject;
use crate::object_frame::object_frame;
use crate::plan::PlanOutcome;

const STRATA: [Rgb; 5] = [
    (220, 70, 50),
    (240, 180, 30),
    (70, 170, 70),
    (50, 130, 220),
    (160, 90, 220),
];
const OBSTACLE: Rgb = (150, 150, 150);
const APPROACH: Rgb = (200, 0, 200);

/// An object's footprint test: the superquadric's section at its centre's
/// height (none: its bounding rectangle alone), the rectangle, the colour.
type Footprint = (Option<(Superquadric, f64)>, (f64, f64, f64, f64), Rgb);

fn darker(c: Rgb) -> Rgb {
    (c.0 / 2, c.1 / 2, c.2 / 2)
}

/// Writes the picture of `out` for `objects` to `path` (PNG), titled `title`.
pub fn write_plan_figure(
    path: &Path,
    objects: &[PlannerObject],
    out: &PlanOutcome,
    eps: f64,
    title: &str,
    extent: Extent,
) -> Result<(), String> {
    let stratum_of = |id: u32| out.strata.iter().position(|s| s.contains(&id));
    // Per object: its footprint test (the superquadric's section at its
    // centre's height, or its bounding rectangle) and colour.
    let shapes: Vec<Footprint> = objects
        .iter()
        .map(|o| {
            let colour = stratum_of(o.id)
                .filter(|_| o.obstacle.is_none())
                .map_or(OBSTACLE, |s| STRATA[s % STRATA.len()]);
            let section = object_frame(&o.params, eps)
                .filter(|_| o.fitted)
                .map(|f| (Superquadric::from_params(&o.params), f.centre.z));
            (
                section,
                (o.bbox.0.x, o.bbox.0.y, o.bbox.1.x, o.bbox.1.y),
                colour,
            )
        })
        .collect();
    let raster = |x: f64, y: f64| {
        shapes
            .iter()
            .find_map(|(section, (x0, y0, x1, y1), colour)| {
                let inside = x >= *x0 && x <= *x1 && y >= *y0 && y <= *y1;
                let inside = inside
                    && section
                        .as_ref()
                        .is_none_or(|(sq, z)| sq.inside_outside(&Vec3::new(x, y, *z)) <= 1.0);
                inside.then_some(*colour)
            })
    };
    let centre = |id: u32| {
        objects
            .iter()
            .find(|o| o.id == id)
            .map(|o| (o.params[0], o.params[1]))
    };
    let mut drawn = Vec::new();
    for (si, groups) in out.hulls.iter().enumerate() {
        for layers in groups {
            for hull in layers {
                let points: Vec<(f64, f64)> = hull.iter().filter_map(|&id| centre(id)).collect();
                if points.len() > 1 {
                    drawn.push(Shape::Line {
                        points,
                        colour: darker(STRATA[si % STRATA.len()]),
                        width: if si == 0 { 3 } else { 2 },
                        closed: true,
                    });
                }
            }
        }
    }
    let mut keys: Vec<Key> = (0..out.strata.len())
        .map(|s| {
            Key::Fill(
                STRATA[s % STRATA.len()],
                if s == 0 {
                    "stratum 0 (tallest)".to_string()
                } else {
                    format!("stratum {s}")
                },
            )
        })
        .collect();
    keys.push(Key::Fill(OBSTACLE, "obstacle".into()));
    keys.push(Key::Line(
        darker(STRATA[0]),
        "group hull (onion layer)".into(),
    ));
    if let Some(c) = &out.chosen {
        for b in &c.finger_boxes {
            drawn.push(Shape::Line {
                points: b.corners().iter().map(|p| (p.x, p.y)).collect(),
                colour: (0, 0, 0),
                width: 2,
                closed: true,
            });
        }
        // A lateral approach: from the pre-grasp wrist towards the target
        // (a top approach comes straight down: nothing to draw from above).
        let (a, g) = (
            c.pre_grasp.translation.vector,
            c.grasp_pose.translation.vector,
        );
        let lateral = (a.xy() - g.xy()).norm() > 1e-4;
        if lateral {
            let to = centre(c.object_id).unwrap_or((g.x, g.y));
            drawn.push(Shape::Arrow {
                from: (a.x, a.y),
                to,
                colour: APPROACH,
            });
        }
        if let Some(at) = centre(c.object_id) {
            drawn.push(Shape::Cross {
                at,
                colour: (0, 0, 0),
                size: 7,
            });
        }
        if !c.finger_boxes.is_empty() {
            keys.push(Key::Line((0, 0, 0), "finger boxes (sweeps)".into()));
        }
        if lateral {
            keys.push(Key::Line(APPROACH, "lateral approach".into()));
        }
        keys.push(Key::Note(String::new()));
        keys.push(Key::Note(format!(
            "next: #{}, {} from the {}",
            c.object_id,
            format!("{:?}", c.grasp).to_lowercase(),
            if c.approach == crate::Approach::Top {
                "top"
            } else {
                "side"
            }
        )));
        keys.push(Key::Note(format!(
            "stratum {}, group {}, layer {}",
            c.stratum, c.group, c.hull_layer
        )));
    } else if let Some(Ok(push)) = &out.push {
        for b in &push.sweep {
            drawn.push(Shape::Line {
                points: b.corners().iter().map(|p| (p.x, p.y)).collect(),
                colour: (0, 0, 0),
                width: 2,
                closed: true,
            });
        }
        if let Some(from) = centre(push.object_id) {
            let to = (
                from.0 + push.direction.x * push.distance,
                from.1 + push.direction.y * push.distance,
            );
            drawn.push(Shape::Arrow {
                from,
                to,
                colour: APPROACH,
            });
        }
        keys.push(Key::Line((0, 0, 0), "the hand's sweep".into()));
        keys.push(Key::Line(APPROACH, "the push".into()));
        keys.push(Key::Note(String::new()));
        keys.push(Key::Note("nothing graspable: a push".into()));
        keys.push(Key::Note(format!(
            "#{} by {:.0} mm, gap {:.0} mm",
            push.object_id,
            push.distance * 1e3,
            push.expected_gap * 1e3
        )));
        keys.push(Key::Note(format!("then #{} graspable", push.enables)));
    } else {
        keys.push(Key::Note(String::new()));
        keys.push(Key::Note("nothing graspable".into()));
    }
    keys.push(Key::Note(format!(
        "{} candidate(s) turned down",
        out.rejected.len()
    )));
    for o in objects {
        let at = (
            0.5 * (o.bbox.0.x + o.bbox.1.x),
            0.5 * (o.bbox.0.y + o.bbox.1.y),
        );
        let at = if o.fitted {
            centre(o.id).unwrap_or(at)
        } else {
            at
        };
        drawn.push(Shape::Label {
            at: (at.0, at.1 + 0.012),
            text: format!("#{}", o.id),
            colour: (0, 0, 0),
        });
    }
    retrieval_figures::write_png(
        path,
        &Figure {
            title: title.to_string(),
            extent,
            raster: Some(&raster),
            shapes: drawn,
            side: Side::Legend(keys),
        },
    )
}
