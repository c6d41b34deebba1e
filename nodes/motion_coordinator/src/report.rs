//! The run report of a retrieval: what was attempted, what happened, and
//! the time spent per stage, as markdown.

use std::fmt::Write as _;

/// One attempt of the loop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Attempt {
    /// Scene (subscan set) it was planned from.
    pub set_id: u32,
    /// Target object id in that scene.
    pub object_id: u32,
    /// Grasp and approach, as text.
    pub grasp: String,
    /// Outcome, as text.
    pub outcome: String,
    /// Detail.
    pub message: String,
    /// Why the planner chose it: stratum, group, hull layer, stability, and
    /// the candidates it turned down first with their reasons.
    pub why: String,
    /// The planner's figure of this plan, beside the report ("" = none).
    pub figure: String,
}

/// One fitted object of a scan, and in simulation how far it is from the truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObjectRow {
    /// Id in the scan's scene.
    pub id: u32,
    /// "fitted" or "unidentified".
    pub status: String,
    /// Centre, world frame, metres.
    pub centre: [f64; 3],
    /// Full sizes along its axes, millimetres.
    pub size_mm: [f64; 3],
    /// Squareness e1, e2.
    pub e: [f64; 2],
    /// Fit quality in [0, 1].
    pub quality: f64,
    /// Its region reaches the scanned area's edge.
    pub touches_border: bool,
    /// The nearest true object (simulation only).
    pub truth: Option<TruthMatch>,
}

/// A fitted object against the simulator's ground truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TruthMatch {
    /// The true object's id (the simulator numbers the scene file's objects from 1).
    pub true_id: u32,
    /// Distance between the centres, millimetres.
    pub centre_error_mm: f64,
    /// Fitted less true full sizes along the object's axes (the larger and the
    /// smaller of a1 and a2, then a3), millimetres.
    pub size_error_mm: [f64; 3],
    /// Fitted less true yaw of the longer horizontal axis, degrees in
    /// (-90, 90]; none for a footprint within 10 % of round or square.
    pub yaw_error_deg: Option<f64>,
}

/// One scan and what segmentation made of it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScanRow {
    /// Scene (subscan set) id.
    pub set_id: u32,
    /// The objects.
    pub objects: Vec<ObjectRow>,
    /// Regions too small to grasp.
    pub culled: usize,
}

/// Yaw of an object's longer horizontal axis, radians; none when its
/// footprint is within 10 % of round or square (no axis to compare).
fn major_yaw(o: &retrieval_msgs::msg::SceneObject) -> Option<f64> {
    use nalgebra::{Rotation3, Vector3};
    let (long, short) = (o.a1.max(o.a2), o.a1.min(o.a2));
    if long <= 1.1 * short {
        return None;
    }
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), o.phi)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), o.theta)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), o.psi);
    let axis = if o.a1 >= o.a2 {
        r * Vector3::x()
    } else {
        r * Vector3::y()
    };
    Some(axis.y.atan2(axis.x))
}

/// The full sizes along the object's axes: the larger and the smaller of a1
/// and a2, then a3, millimetres.
fn sizes_mm(o: &retrieval_msgs::msg::SceneObject) -> [f64; 3] {
    [2e3 * o.a1.max(o.a2), 2e3 * o.a1.min(o.a2), 2e3 * o.a3]
}

/// The report row of a fitted object, matched with the nearest true object
/// (centres within 50 mm in the plane) when the ground truth is known.
#[must_use]
pub fn object_row(
    o: &retrieval_msgs::msg::SceneObject,
    truth: Option<&[retrieval_msgs::msg::SceneObject]>,
) -> ObjectRow {
    let truth = truth.and_then(|t| {
        t.iter()
            .map(|g| (g, (g.x - o.x).hypot(g.y - o.y)))
            .filter(|(_, d)| *d <= 0.05)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(g, _)| {
                let (f, t) = (sizes_mm(o), sizes_mm(g));
                let yaw = match (major_yaw(o), major_yaw(g)) {
                    (Some(a), Some(b)) => {
                        // Modulo the half turn: an axis has no sign.
                        let d = (a - b).to_degrees().rem_euclid(180.0);
                        Some(if d > 90.0 { d - 180.0 } else { d })
                    }
                    _ => None,
                };
                TruthMatch {
                    true_id: g.id,
                    centre_error_mm: 1e3
                        * ((g.x - o.x).powi(2) + (g.y - o.y).powi(2) + (g.z - o.z).powi(2)).sqrt(),
                    size_error_mm: [f[0] - t[0], f[1] - t[1], f[2] - t[2]],
                    yaw_error_deg: yaw,
                }
            })
    });
    ObjectRow {
        id: o.id,
        status: if o.status == retrieval_msgs::msg::SceneObject::STATUS_FITTED {
            "fitted".into()
        } else {
            "unidentified".into()
        },
        centre: [o.x, o.y, o.z],
        size_mm: [2e3 * o.a1, 2e3 * o.a2, 2e3 * o.a3],
        e: [o.e1, o.e2],
        quality: o.fit_quality,
        touches_border: o.touches_border,
        truth,
    }
}

/// Of `names`, the planner's newest figure of a plan of scene `set_id`
/// (`plan_<set>_<n>.png`, the largest `n`); "" if none.
#[must_use]
pub fn newest_plan_figure(names: &[String], set_id: u32) -> String {
    let prefix = format!("plan_{set_id}_");
    names
        .iter()
        .filter_map(|n| {
            let k: u64 = n
                .strip_prefix(&prefix)?
                .strip_suffix(".png")?
                .parse()
                .ok()?;
            Some((k, n))
        })
        .max_by_key(|(k, _)| *k)
        .map(|(_, n)| n.clone())
        .unwrap_or_default()
}

/// One push to singulate.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct PushRow {
    /// Scene planned from.
    pub set_id: u32,
    /// The object pushed (the scan's id).
    pub object_id: u32,
    /// The objects it pushes along in turn (the scan's ids).
    pub along: Vec<u32>,
    /// The simulator's ids of the pushed object and of those it pushes
    /// along (the scan's objects matched to the ground truth; `None` on
    /// hardware, or where no true object lies within 50 mm).
    pub true_object_id: Option<u32>,
    /// As `true_object_id`, for `along`.
    pub true_along_ids: Vec<Option<u32>>,
    /// Unit direction in the world plane.
    pub direction: [f64; 2],
    /// Planned distance, metres.
    pub distance: f64,
    /// The gap the planner expected around the object after it, metres.
    pub expected_gap: f64,
    /// `ExecuteGrasp` outcome name.
    pub outcome: String,
    /// Outcome message.
    pub message: String,
    /// From the start of the push's motion to its end, seconds on the
    /// coordinator's clock: a contact with the pushed object in it is
    /// intended. Under `use_sim_time` (as the launcher runs the cell) that is
    /// the simulator's `/clock`, the truth's; on wall time against a
    /// simulator's scaled clock no contact falls in it, and all count as
    /// unintended.
    pub window: [f64; 2],
    /// The planner's rationale.
    pub why: String,
    /// Plan figure, relative to the report.
    pub figure: String,
}

/// The whole run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// Scene file or region, for the title.
    pub title: String,
    /// Attempts in order.
    pub attempts: Vec<Attempt>,
    /// Objects removed.
    pub removed: u32,
    /// Anomalies detected (unexpected or lost contact).
    pub anomalies: u32,
    /// Scans after the first.
    pub rescans: u32,
    /// Seconds per stage: scanning, segmenting, planning, executing.
    pub stage_seconds: [f64; 4],
    /// Objects left and why (object 0: a region too small to be an object).
    pub left: Vec<(u32, String)>,
    /// Where the scan cut an object off and the region grew to see it whole.
    pub looks: Vec<String>,
    /// Every scan with its fitted objects.
    pub scans: Vec<ScanRow>,
    /// Plans whose motions the hand arm could not follow, found before any
    /// motion (no attempt): each replanned without that approach.
    pub out_of_reach: Vec<String>,
    /// Pushes to singulate, in order.
    pub pushes: Vec<PushRow>,
    /// True collisions (simulation only: the simulator's truth log), as
    /// "object N during PHASE": the unintended contacts (a push's contact
    /// with its object, within the push's window, is not one).
    pub true_collisions: Option<Vec<String>>,
    /// The intended contacts of the pushes (the truth's), as "object N
    /// pushed (push K)".
    pub push_contacts: Option<Vec<String>>,
    /// Figures written by the nodes, relative to the report.
    pub figures: Vec<String>,
    /// How it ended.
    pub verdict: String,
}

/// A markdown list of `items`, or "none".
fn bullets(items: &[String]) -> String {
    if items.is_empty() {
        "none".to_string()
    } else {
        items
            .iter()
            .map(|x| format!("- {x}"))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The truth log's contacts with objects other than the target, split into
/// the unintended ones ("object N during PHASE") and the pushes' intended
/// ones ("object N pushed (push K, ...)"): a contact of the hand (not the
/// arm, not a carried object) with a pushed object (its true id), every span
/// of which lies in the window of a push of that object; `None` when the log
/// is not JSON with `collisions`.
pub fn split_contacts(log: &str, pushes: &[PushRow]) -> Option<(Vec<String>, Vec<String>)> {
    let v: serde_json::Value = serde_json::from_str(log).ok()?;
    let mut unintended = Vec::new();
    let mut intended = Vec::new();
    for c in v.get("collisions")?.as_array()? {
        let object = c
            .get("object")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0);
        let during = c
            .get("during")
            .and_then(serde_json::Value::as_str)
            .unwrap_or("?");
        let spans: Vec<[f64; 2]> = c
            .get("episodes")
            .and_then(serde_json::Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|s| Some([s.get(0)?.as_f64()?, s.get(1)?.as_f64()?]))
                    .collect()
            })
            .unwrap_or_default();
        let by_hand = !during.contains("by the arm") && !during.contains("carried object");
        // The push each span lies in, if any.
        let during_push: Vec<Option<usize>> = spans
            .iter()
            .map(|s| {
                pushes.iter().position(|p| {
                    p.true_object_id.map(u64::from) == Some(object)
                        && s[0] >= p.window[0]
                        && s[1] <= p.window[1]
                })
            })
            .collect();
        if by_hand && !spans.is_empty() && during_push.iter().all(Option::is_some) {
            let mut k: Vec<String> = during_push
                .iter()
                .flatten()
                .map(|k| (k + 1).to_string())
                .collect();
            k.dedup();
            intended.push(format!("object {object} pushed (push {})", k.join(", ")));
        } else {
            unintended.push(format!("object {object} during {during}"));
        }
    }
    Some((unintended, intended))
}

impl RunReport {
    /// The true id of object `id` of scan `set_id`, as the scan's row matched it.
    pub fn true_id(&self, set_id: u32, id: u32) -> Option<u32> {
        self.scans
            .iter()
            .filter(|s| s.set_id == set_id)
            .flat_map(|s| s.objects.iter())
            .find(|o| o.id == id)
            .and_then(|o| o.truth.as_ref().map(|t| t.true_id))
    }

    /// The report as JSON (for programs: the clutter benchmark reads it).
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }).to_string())
    }

    /// The report as markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Retrieval run: {}\n", self.title);
        let _ = writeln!(s, "**{}**\n", self.verdict);
        let _ = writeln!(
            s,
            "| objects removed | attempts | anomalies | rescans |\n|---|---|---|---|\n| {} | {} | {} | {} |\n",
            self.removed,
            self.attempts.len(),
            self.anomalies,
            self.rescans
        );
        let _ = writeln!(
            s,
            "## Time per stage\n\n| scanning | segmenting | planning | executing |\n|---|---|---|---|"
        );
        let [a, b, c, d] = self.stage_seconds;
        let _ = writeln!(s, "| {a:.1} s | {b:.1} s | {c:.2} s | {d:.1} s |\n");
        let _ = writeln!(
            s,
            "## Attempts\n\n| # | scene | object | grasp | outcome | detail |\n|---|---|---|---|---|---|"
        );
        for (i, t) in self.attempts.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                i + 1,
                t.set_id,
                t.object_id,
                t.grasp,
                t.outcome,
                t.message.replace('|', "/")
            );
        }
        for (i, t) in self.attempts.iter().enumerate() {
            let _ = writeln!(
                s,
                "\n### Attempt {}: object {} of scene {}, {}: {}\n",
                i + 1,
                t.object_id,
                t.set_id,
                t.grasp,
                t.outcome
            );
            if !t.why.is_empty() {
                let _ = writeln!(s, "Chosen: {}\n", t.why);
            }
            let _ = writeln!(s, "Outcome: {}\n", t.message);
            if !t.figure.is_empty() {
                let _ = writeln!(s, "![plan of attempt {}]({})", i + 1, t.figure);
            }
        }
        if !self.scans.is_empty() {
            let _ = writeln!(s, "\n## Scans");
        }
        for scan in &self.scans {
            let _ = writeln!(
                s,
                "\n### Scene {}: {} object(s){}\n",
                scan.set_id,
                scan.objects.len(),
                if scan.culled > 0 {
                    format!(", {} region(s) too small to grasp", scan.culled)
                } else {
                    String::new()
                }
            );
            let truth = scan.objects.iter().any(|o| o.truth.is_some());
            let _ = write!(
                s,
                "| object | status | centre (m) | size (mm) | e1 / e2 | quality | at the edge |"
            );
            if truth {
                let _ = write!(
                    s,
                    " true object | centre error (mm) | size error (mm) | yaw error (deg) |"
                );
            }
            let _ = writeln!(
                s,
                "\n|---|---|---|---|---|---|---|{}",
                if truth { "---|---|---|---|" } else { "" }
            );
            for o in &scan.objects {
                let [x, y, z] = o.centre;
                let [a, b, c] = o.size_mm;
                let _ = write!(
                    s,
                    "| {} | {} | ({x:.3}, {y:.3}, {z:.3}) | {a:.0} x {b:.0} x {c:.0} | {:.2} / {:.2} | {:.2} | {} |",
                    o.id,
                    o.status,
                    o.e[0],
                    o.e[1],
                    o.quality,
                    if o.touches_border { "yes" } else { "" }
                );
                if truth {
                    match &o.truth {
                        Some(t) => {
                            let [da, db, dc] = t.size_error_mm;
                            let _ = write!(
                                s,
                                " {} | {:.1} | {da:+.1} / {db:+.1} / {dc:+.1} | {} |",
                                t.true_id,
                                t.centre_error_mm,
                                t.yaw_error_deg
                                    .map_or("–".to_string(), |d| format!("{d:+.1}"))
                            );
                        }
                        None => {
                            let _ = write!(s, " none within 50 mm | | | |");
                        }
                    }
                }
                let _ = writeln!(s);
            }
            for f in [
                format!("merged_range_image_{}.png", scan.set_id),
                format!("superquadrics_{}.png", scan.set_id),
            ] {
                if self.figures.contains(&f) {
                    let _ = writeln!(s, "\n![{f}]({f})");
                }
            }
        }
        if !self.pushes.is_empty() {
            let _ = writeln!(
                s,
                "\n## Pushes to singulate\n\n| # | scene | object | direction | distance | expected gap | outcome | detail |\n|---|---|---|---|---|---|---|---|"
            );
            for (i, t) in self.pushes.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | ({:.2}, {:.2}) | {:.0} mm | {:.0} mm | {} | {} |",
                    i + 1,
                    t.set_id,
                    t.object_id,
                    t.direction[0],
                    t.direction[1],
                    t.distance * 1e3,
                    t.expected_gap * 1e3,
                    t.outcome,
                    t.message.replace('|', "/")
                );
            }
            for (i, t) in self.pushes.iter().enumerate() {
                if !t.figure.is_empty() {
                    let _ = writeln!(s, "\n![plan of push {}]({})", i + 1, t.figure);
                }
            }
        }
        if let Some(c) = &self.push_contacts {
            let _ = writeln!(s, "\n## The pushes' contacts (intended)\n\n{}", bullets(c));
        }
        if let Some(c) = &self.true_collisions {
            let _ = writeln!(
                s,
                "\n## True collisions (the simulator's truth)\n\n{}",
                bullets(c)
            );
        }
        if !self.out_of_reach.is_empty() {
            let _ = writeln!(
                s,
                "\n## Plans out of the hand arm's reach (not attempted)\n"
            );
            for l in &self.out_of_reach {
                let _ = writeln!(s, "- {l}");
            }
        }
        if !self.looks.is_empty() {
            let _ = writeln!(s, "\n## Looking again\n");
            for l in &self.looks {
                let _ = writeln!(s, "- {l}");
            }
        }
        if !self.left.is_empty() {
            let _ = writeln!(
                s,
                "\n## Left on the table\n\n| object | reason |\n|---|---|"
            );
            for (id, why) in &self.left {
                let id = if *id == 0 {
                    "-".to_string()
                } else {
                    id.to_string()
                };
                let _ = writeln!(s, "| {id} | {} |", why.replace('|', "/"));
            }
        }
        // Figures not shown with their attempt or scan.
        let shown = |f: &String| {
            self.attempts.iter().any(|a| &a.figure == f)
                || self.scans.iter().any(|sc| {
                    f == &format!("merged_range_image_{}.png", sc.set_id)
                        || f == &format!("superquadrics_{}.png", sc.set_id)
                })
        };
        let rest: Vec<&String> = self.figures.iter().filter(|f| !shown(f)).collect();
        if !rest.is_empty() {
            let _ = writeln!(s, "\n## Other figures\n");
            for f in rest {
                let _ = writeln!(s, "![{f}]({f})\n");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_msgs::msg::SceneObject;

    fn object(id: u32, x: f64, yaw: f64, a: [f64; 3]) -> SceneObject {
        SceneObject {
            id,
            x,
            z: a[2],
            psi: yaw,
            a1: a[0],
            a2: a[1],
            a3: a[2],
            e1: 0.1,
            e2: 0.1,
            fit_quality: 0.95,
            ..Default::default()
        }
    }

    #[test]
    fn a_pushs_contacts_with_its_object_in_its_window_are_intended_and_no_others() {
        let push = |object_id, window| PushRow {
            true_object_id: Some(object_id),
            window,
            ..Default::default()
        };
        let pushes = [push(3, [10.0, 12.0]), push(3, [20.0, 22.0])];
        let log = serde_json::json!({ "collisions": [
            // Two episodes, each in one of the pushes of object 3.
            { "object": 3, "during": "trajectory", "episodes": [[10.5, 10.7], [20.1, 20.3]] },
            // Object 3 again, later: not in a push.
            { "object": 3, "during": "close", "episodes": [[30.0, 30.1]] },
            // Another object during a push.
            { "object": 4, "during": "trajectory", "episodes": [[11.0, 11.2]] },
            // The arm on the pushed object: never intended.
            { "object": 3, "during": "trajectory, by the arm", "episodes": [[11.0, 11.2]] },
            // No times: unintended.
            { "object": 3, "during": "open" }
        ]})
        .to_string();
        let (unintended, intended) = split_contacts(&log, &pushes).expect("json");
        assert_eq!(intended, ["object 3 pushed (push 1, 2)"]);
        assert_eq!(
            unintended,
            [
                "object 3 during close",
                "object 4 during trajectory",
                "object 3 during trajectory, by the arm",
                "object 3 during open"
            ]
        );
        assert!(split_contacts("not json", &pushes).is_none());
    }

    #[test]
    fn the_newest_plan_figure_is_the_largest_plan_number() {
        let names: Vec<String> = [
            "plan_7_999.png",
            "plan_7_1000.png",
            "plan_70_2000.png",
            "plan_7_x.png",
            "superquadrics_7.png",
        ]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
        assert_eq!(newest_plan_figure(&names, 7), "plan_7_1000.png");
        assert_eq!(newest_plan_figure(&names, 8), "");
    }

    #[test]
    fn a_fit_is_compared_with_the_nearest_true_object() {
        let truth = [
            object(1, 0.0, 0.3, [0.03, 0.02, 0.04]),
            object(2, 0.2, 0.0, [0.02, 0.02, 0.02]),
        ];
        // Fitted 2 mm off, its axes swapped (a2 the longer, yaw a quarter
        // turn on): the same box, 1 mm larger across.
        let fit = object(
            7,
            0.002,
            0.3 + std::f64::consts::FRAC_PI_2 + 0.01,
            [0.0205, 0.03, 0.04],
        );
        let row = object_row(&fit, Some(&truth));
        let t = row.truth.expect("matched");
        assert_eq!(t.true_id, 1);
        assert!((t.centre_error_mm - 2.0).abs() < 1e-9);
        assert!(t.size_error_mm[0].abs() < 1e-9 && (t.size_error_mm[1] - 1.0).abs() < 1e-9);
        assert!((t.yaw_error_deg.expect("a long axis") - 0.01f64.to_degrees()).abs() < 1e-6);
        // A square footprint has no yaw to compare; nothing within 50 mm: no match.
        assert_eq!(
            object_row(&object(8, 0.2, 0.5, [0.02, 0.02, 0.02]), Some(&truth))
                .truth
                .expect("matched")
                .yaw_error_deg,
            None
        );
        assert!(
            object_row(&object(9, 0.5, 0.0, [0.02, 0.02, 0.02]), Some(&truth))
                .truth
                .is_none()
        );
        assert!(object_row(&fit, None).truth.is_none());
    }

    #[test]
    fn report_lists_attempts_and_what_was_left() {
        let r = RunReport {
            title: "demo".into(),
            attempts: vec![Attempt {
                set_id: 3,
                object_id: 1,
                grasp: "cylindrical, top".into(),
                outcome: "succeeded".into(),
                message: "ok".into(),
                why: "stratum 0, group 0, hull layer 0".into(),
                figure: "plan_3_001.png".into(),
            }],
            scans: vec![ScanRow {
                set_id: 3,
                objects: vec![ObjectRow {
                    id: 1,
                    status: "fitted".into(),
                    centre: [0.1, 0.0, 0.02],
                    size_mm: [40.0, 40.0, 80.0],
                    e: [0.1, 1.0],
                    quality: 0.97,
                    touches_border: false,
                    truth: Some(TruthMatch {
                        true_id: 2,
                        centre_error_mm: 1.5,
                        size_error_mm: [-1.0, 0.5, 2.0],
                        yaw_error_deg: None,
                    }),
                }],
                culled: 0,
            }],
            true_collisions: Some(vec![]),
            figures: vec![
                "plan_3_001.png".into(),
                "superquadrics_3.png".into(),
                "other.png".into(),
            ],
            removed: 1,
            left: vec![(2, "too large for the hand".into())],
            verdict: "region clear of graspable objects".into(),
            ..Default::default()
        };
        let md = r.markdown();
        assert!(md.contains("| 1 | 3 | 1 | cylindrical, top | succeeded | ok |"));
        assert!(md.contains("| 2 | too large for the hand |"));
        assert!(md.contains("Chosen: stratum 0, group 0, hull layer 0"));
        assert!(md.contains("![plan of attempt 1](plan_3_001.png)"));
        assert!(md.contains("| 1 | fitted | (0.100, 0.000, 0.020) | 40 x 40 x 80 | 0.10 / 1.00 | 0.97 |  | 2 | 1.5 | -1.0 / +0.5 / +2.0 | – |"), "{md}");
        assert!(md.contains("![superquadrics_3.png](superquadrics_3.png)"));
        assert!(md.contains("## True collisions (the simulator's truth)\n\nnone"));
        // Shown once: with its attempt or scan; the rest at the end.
        assert_eq!(md.matches("plan_3_001.png)").count(), 1);
        assert!(md.contains("## Other figures\n\n![other.png](other.png)"));
    }
}
