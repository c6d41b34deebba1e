//! The motion queue of one grasp plan (paper section 3.6): preshape; approach
//! to the pre-grasp pose and the guarded enclosure line to the grasp pose;
//! close; lift to the transport height; carry above the drop-off and down;
//! release; retreat to the safe position. Before any motion the plan is
//! checked (finite poses, something to grasp) and every pose of the queue is
//! checked against the hand arm's inverse kinematics (joint limits, no wrist
//! singularity), so an unreachable grasp is reported before the arm moves.

use retrieval_geometry::puma560::{Joints, Puma560};
use retrieval_geometry::{Iso3, Vec3, iso_from_pose, pose_is_finite};
use retrieval_msgs::msg::GraspPlan;

/// One step of the queue.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Open the fingers to the preshape.
    Preshape {
        /// Aperture, metres.
        aperture: f64,
        /// Spread, radians.
        spread: f64,
        /// `GraspPlan.GRASP_*`.
        grasp_type: u8,
    },
    /// A free move to `from`, then a straight line to `to`.
    Line {
        /// Phase name (approach, lift, transport, ...).
        phase: &'static str,
        /// Start pose.
        from: Iso3,
        /// End pose.
        to: Iso3,
        /// Speed, m/s.
        speed: f64,
        /// Stop at the first outer contact.
        guarded: bool,
        /// The target must stay held (inner contacts) during this line.
        holding: bool,
    },
    /// Close on the target.
    Close,
    /// Release.
    Open,
    /// Return to the safe position.
    Retreat,
}

impl Step {
    /// The phase name for feedback.
    pub fn phase(&self) -> &'static str {
        match self {
            Self::Preshape { .. } => "preshape",
            Self::Line { phase, .. } => phase,
            Self::Close => "enclose",
            Self::Open => "release",
            Self::Retreat => "retreat",
        }
    }
}

/// Why a plan was not executed.
#[derive(Debug, Clone, PartialEq)]
pub enum QueueError {
    /// The plan itself is invalid.
    Rejected(String),
    /// A pose is out of the arm's reach.
    Unreachable(String),
}

/// The hand arm's model.
pub fn hand_arm(base: &[f64]) -> Puma560 {
    Puma560::new(
        Iso3::from_parts(
            nalgebra::Translation3::new(base[0], base[1], base[2]),
            nalgebra::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), base[3]),
        ),
        0.0,
    )
}

/// The queue of `plan`, checked against `arm`.
pub fn motion_queue(
    plan: &GraspPlan,
    drop_off: Vec3,
    arm: &Puma560,
    p: &crate::Params,
) -> Result<Vec<Step>, QueueError> {
    if plan.push {
        return push_queue(plan, arm, p);
    }
    if !plan.graspable {
        return Err(QueueError::Rejected("the plan has nothing to grasp".into()));
    }
    let pre = checked_poses(plan, ["pre_grasp_pose", "grasp_pose", "lift_pose"])?;
    if !(plan.transport_height.is_finite()) {
        return Err(QueueError::Rejected(
            "transport height is not finite".into(),
        ));
    }
    let (pre_grasp, grasp, lift) = (
        iso_from_pose(&plan.pre_grasp_pose),
        iso_from_pose(&plan.grasp_pose),
        iso_from_pose(&plan.lift_pose),
    );
    // At the transport height (above everything) the wrist turns to the
    // carrying posture, the tool pointing down as at the safe position, which
    // the PUMA holds along the whole way to the drop-off; the grasp's own
    // orientation may not be (a lateral grasp's horizontal tool, a top
    // grasp's yaw near a joint limit).
    let carry = retrieval_geometry::puma560::tool_down(drop_off, 0.0).rotation;
    let turned = Iso3::from_parts(lift.translation, carry);
    let above_drop = Iso3::from_parts(
        nalgebra::Translation3::new(drop_off.x, drop_off.y, lift.translation.z.max(drop_off.z)),
        carry,
    );
    let drop = Iso3::from_parts(drop_off.into(), carry);
    // The hand arrives high, above the pre-grasp pose at the transport height,
    // and comes down in a straight guarded line: a joint-interpolated move
    // straight to the pre-grasp pose could sweep through a tall neighbour.
    let high = pre_grasp.translation.z.max(lift.translation.z);
    let above_pre = Iso3::from_parts(
        nalgebra::Translation3::new(pre_grasp.translation.x, pre_grasp.translation.y, high),
        pre_grasp.rotation,
    );
    // The lift's horizontal offset (the planner's draw-away from a neighbour
    // the object touches) is made as the object leaves the table, within
    // `DRAW_AWAY_RISE`; then straight up.
    let drawn = drawn_away(&grasp, &lift);
    let lines: [(&str, &Iso3, &Iso3); 6] = [
        ("approach", &above_pre, &pre_grasp),
        ("enclosure", &pre_grasp, &grasp),
        ("lift", &grasp, &drawn),
        ("lift", &drawn, &lift),
        ("transport", &turned, &above_drop),
        ("descent to the drop-off", &above_drop, &drop),
    ];
    check_lines(&lines, arm, p)?;
    let lift_lines = if drawn == grasp {
        vec![(grasp, lift)]
    } else {
        vec![(grasp, drawn), (drawn, lift)]
    };
    Ok([
        Step::Preshape {
            aperture: pre,
            spread: plan.preshape.spread,
            grasp_type: plan.grasp_type,
        },
        Step::Line {
            phase: "approach",
            from: above_pre,
            to: pre_grasp,
            speed: p.transport_speed,
            guarded: true,
            holding: false,
        },
        Step::Line {
            phase: "enclose",
            from: pre_grasp,
            to: grasp,
            speed: p.approach_speed,
            guarded: true,
            holding: false,
        },
        Step::Close,
    ]
    .into_iter()
    .chain(lift_lines.into_iter().map(|(from, to)| Step::Line {
        phase: "lift",
        from,
        to,
        speed: p.approach_speed,
        guarded: true,
        holding: true,
    }))
    .chain([
        Step::Line {
            phase: "transport",
            from: turned,
            to: above_drop,
            speed: p.transport_speed,
            guarded: true,
            holding: true,
        },
        Step::Line {
            phase: "transport",
            from: above_drop,
            to: drop,
            speed: p.transport_speed,
            guarded: false,
            holding: true,
        },
        Step::Open,
        Step::Retreat,
    ])
    .collect())
}

/// Height, metres, within which a lift's horizontal offset (a draw-away) is
/// made as the object leaves the table.
pub const DRAW_AWAY_RISE: f64 = 0.003;

/// Where a lift from `grasp` to `lift` ends its draw-away: `lift`'s
/// horizontal offset from `grasp` made `DRAW_AWAY_RISE` up (at most as high
/// as `lift`), in `grasp`'s rotation; `grasp` itself when `lift` stands
/// straight above it (within 0.1 mm).
pub fn drawn_away(grasp: &Iso3, lift: &Iso3) -> Iso3 {
    let (g, l) = (grasp.translation.vector, lift.translation.vector);
    if (l - g).xy().norm() <= 1e-4 {
        return *grasp;
    }
    let z = g.z + DRAW_AWAY_RISE.min((l.z - g.z).max(0.0));
    Iso3::from_parts(nalgebra::Translation3::new(l.x, l.y, z), grasp.rotation)
}

/// The plan's three poses (named `names` in the reasons) checked finite,
/// and its preshape aperture positive; the aperture.
fn checked_poses(plan: &GraspPlan, names: [&str; 3]) -> Result<f64, QueueError> {
    for (name, pose) in
        names
            .into_iter()
            .zip([&plan.pre_grasp_pose, &plan.grasp_pose, &plan.lift_pose])
    {
        if !pose_is_finite(pose) {
            return Err(QueueError::Rejected(format!("{name} is not a finite pose")));
        }
    }
    let aperture = plan.preshape.aperture;
    if !(aperture.is_finite() && aperture > 0.0) {
        return Err(QueueError::Rejected(format!(
            "preshape aperture {aperture} must be a positive number"
        )));
    }
    Ok(aperture)
}

/// A line that holds nothing (a push's, a recovery's).
fn line(phase: &'static str, from: &Iso3, to: &Iso3, speed: f64, guarded: bool) -> Step {
    Step::Line {
        phase,
        from: *from,
        to: *to,
        speed,
        guarded,
        holding: false,
    }
}

/// The queue of a push to singulate (`plan.push`): the closed hand (the
/// preshape's small aperture), a guarded line down from above the sweep's
/// start, the sweep itself (its contact with the object is the push, so it
/// is not guarded), back off along the sweep by the distance between the
/// start and the object, up to the lift pose, and the safe position.
pub fn push_queue(
    plan: &GraspPlan,
    arm: &Puma560,
    p: &crate::Params,
) -> Result<Vec<Step>, QueueError> {
    let aperture = checked_poses(
        plan,
        [
            "pre_grasp_pose (the sweep's start)",
            "grasp_pose (the sweep's end)",
            "lift_pose",
        ],
    )?;
    let (start, end, lift) = (
        iso_from_pose(&plan.pre_grasp_pose),
        iso_from_pose(&plan.grasp_pose),
        iso_from_pose(&plan.lift_pose),
    );
    let rise = lift.translation.z - end.translation.z;
    if rise <= 0.0 || (start.translation.z - end.translation.z).abs() > 1e-6 {
        return Err(QueueError::Rejected(
            "a push sweeps level (its start and end at one height) and lifts above it".into(),
        ));
    }
    let above_start = Iso3::from_parts(
        (start.translation.vector + Vec3::z() * rise).into(),
        start.rotation,
    );
    let backed = Iso3::from_parts(
        nalgebra::Translation3::new(lift.translation.x, lift.translation.y, end.translation.z),
        end.rotation,
    );
    check_lines(
        &[
            ("push descent", &above_start, &start),
            ("push", &start, &end),
            ("push back-off", &end, &backed),
            ("push lift", &backed, &lift),
        ],
        arm,
        p,
    )?;
    Ok(vec![
        Step::Preshape {
            aperture,
            spread: plan.preshape.spread,
            grasp_type: plan.grasp_type,
        },
        line(
            "push: descent",
            &above_start,
            &start,
            p.approach_speed,
            true,
        ),
        line("push", &start, &end, p.push_speed, false),
        line("push: back-off", &end, &backed, p.approach_speed, false),
        line("push: lift", &backed, &lift, p.approach_speed, false),
        Step::Retreat,
    ])
}

/// Every line of `lines` (name, from, to) checked against `arm`'s inverse
/// kinematics at its ends and at eight points between.
fn check_lines(
    lines: &[(&str, &Iso3, &Iso3)],
    arm: &Puma560,
    p: &crate::Params,
) -> Result<(), QueueError> {
    let mut q: Joints = [0.0, 0.8, -0.8, 0.0, 0.8, 0.0];
    for (name, from, to) in lines {
        for k in 0..=9 {
            let s = f64::from(k) / 9.0;
            let pose = Iso3::from_parts(
                (from.translation.vector * (1.0 - s) + to.translation.vector * s).into(),
                from.rotation,
            );
            q = arm.inverse(&pose, &q, p.wrist_margin).map_err(|e| {
                QueueError::Unreachable(format!("the {name} line at {:.0} % is {e}", s * 100.0))
            })?;
        }
    }
    Ok(())
}

/// The queue that brings the hand back from `at`, where a goal found it
/// away from its safe position (a coordinator started again after dying
/// mid-motion): `back_off` straight up, the wrist turned to the carrying
/// posture, a guarded line across to above the drop-off at that height (or
/// the drop-off's, when higher), down, release, and the safe position. The
/// hand is released at the drop-off whatever it holds: its driver reports
/// no state to ask, and an empty hand opens there harmlessly.
pub fn recovery_queue(
    at: &Iso3,
    drop_off: Vec3,
    arm: &Puma560,
    p: &crate::Params,
) -> Result<Vec<Step>, QueueError> {
    if !(at.translation.vector.iter().all(|v| v.is_finite())) {
        return Err(QueueError::Rejected("the hand's pose is not finite".into()));
    }
    let high = (at.translation.z + p.back_off).max(drop_off.z);
    let up = Iso3::from_parts(
        nalgebra::Translation3::new(at.translation.x, at.translation.y, high),
        at.rotation,
    );
    let carry = retrieval_geometry::puma560::tool_down(drop_off, 0.0).rotation;
    let turned = Iso3::from_parts(up.translation, carry);
    let above_drop = Iso3::from_parts(
        nalgebra::Translation3::new(drop_off.x, drop_off.y, high),
        carry,
    );
    let drop = Iso3::from_parts(drop_off.into(), carry);
    check_lines(
        &[
            ("back-off", at, &up),
            ("transport", &turned, &above_drop),
            ("descent to the drop-off", &above_drop, &drop),
        ],
        arm,
        p,
    )?;
    Ok(vec![
        line("recovery: back-off", at, &up, p.approach_speed, false),
        line(
            "recovery: transport",
            &turned,
            &above_drop,
            p.transport_speed,
            true,
        ),
        line(
            "recovery: descent",
            &above_drop,
            &drop,
            p.transport_speed,
            false,
        ),
        Step::Open,
        Step::Retreat,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::pose_from_iso;
    use retrieval_geometry::puma560::tool_down;

    fn plan(x: f64, y: f64) -> GraspPlan {
        let g = tool_down(Vec3::new(x, y, 0.2), 0.3);
        let mut p = GraspPlan {
            graspable: true,
            grasp_type: GraspPlan::GRASP_CYLINDRICAL,
            transport_height: 0.35,
            ..Default::default()
        };
        p.pre_grasp_pose = pose_from_iso(&tool_down(Vec3::new(x, y, 0.3), 0.3));
        p.grasp_pose = pose_from_iso(&g);
        p.lift_pose = pose_from_iso(&tool_down(Vec3::new(x, y, 0.35), 0.3));
        p.preshape.aperture = 0.06;
        p
    }

    #[test]
    fn a_reachable_plan_becomes_the_queue_of_the_paper() {
        let p = crate::Params::default();
        let arm = hand_arm(&p.hand_arm_base);
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        let q = motion_queue(&plan(0.05, 0.0), drop, &arm, &p).expect("reachable");
        let phases: Vec<&str> = q.iter().map(Step::phase).collect();
        assert_eq!(
            phases,
            [
                "preshape",
                "approach",
                "enclose",
                "enclose",
                "lift",
                "transport",
                "transport",
                "release",
                "retreat"
            ]
        );
        assert!(matches!(
            q[1],
            Step::Line {
                guarded: true,
                holding: false,
                ..
            }
        ));
    }

    #[test]
    fn a_lift_drawn_away_makes_its_offset_as_the_object_leaves_the_table_then_rises() {
        let p = crate::Params::default();
        let arm = hand_arm(&p.hand_arm_base);
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        let mut drawn = plan(0.05, 0.0);
        drawn.lift_pose = pose_from_iso(&tool_down(Vec3::new(0.048, 0.0, 0.35), 0.3));
        let q = motion_queue(&drawn, drop, &arm, &p).expect("reachable");
        let lifts: Vec<(Iso3, Iso3)> = q
            .iter()
            .filter_map(|s| match s {
                Step::Line {
                    phase: "lift",
                    from,
                    to,
                    holding: true,
                    guarded: true,
                    ..
                } => Some((*from, *to)),
                _ => None,
            })
            .collect();
        assert_eq!(lifts.len(), 2, "the draw-away, then straight up");
        let (a, b) = (lifts[0].1.translation.vector, lifts[1].1.translation.vector);
        assert!(
            (a - Vec3::new(0.048, 0.0, 0.2 + DRAW_AWAY_RISE)).norm() < 1e-12,
            "{a}"
        );
        assert!((b - Vec3::new(0.048, 0.0, 0.35)).norm() < 1e-12, "{b}");
        assert_eq!(lifts[0].0, iso_from_pose(&drawn.grasp_pose));
        // A lift straight above the grasp stays one line.
        let q = motion_queue(&plan(0.05, 0.0), drop, &arm, &p).expect("reachable");
        assert_eq!(q.iter().filter(|s| s.phase() == "lift").count(), 1);
    }

    #[test]
    fn a_hand_found_mid_motion_is_brought_up_to_the_drop_off_and_home() {
        let p = crate::Params::default();
        let arm = hand_arm(&p.hand_arm_base);
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        let at = tool_down(Vec3::new(0.05, 0.0, 0.12), 0.3);
        let q = recovery_queue(&at, drop, &arm, &p).expect("reachable");
        let phases: Vec<&str> = q.iter().map(Step::phase).collect();
        assert_eq!(
            phases,
            [
                "recovery: back-off",
                "recovery: transport",
                "recovery: descent",
                "release",
                "retreat"
            ]
        );
        let Step::Line { to, guarded, .. } = &q[0] else {
            panic!("{q:?}")
        };
        assert!(!guarded);
        assert!(
            (to.translation.z - 0.3).abs() < 1e-12,
            "up to the drop-off's height: {to:?}"
        );
        let Step::Line {
            from, to, guarded, ..
        } = &q[1]
        else {
            panic!("{q:?}")
        };
        assert!(guarded);
        assert!((from.translation.z - to.translation.z).abs() < 1e-12);
        // High already: straight up by the back-off distance.
        let high = tool_down(Vec3::new(0.05, 0.0, 0.4), 0.3);
        let q = recovery_queue(&high, drop, &arm, &p).expect("reachable");
        let Step::Line { to, .. } = &q[0] else {
            panic!("{q:?}")
        };
        assert!((to.translation.z - (0.4 + p.back_off)).abs() < 1e-12);
        // Out of reach: refused with the line that is.
        let far = tool_down(Vec3::new(1.5, 0.0, 0.2), 0.0);
        assert!(
            matches!(recovery_queue(&far, drop, &arm, &p), Err(QueueError::Unreachable(m)) if m.contains("back-off"))
        );
    }

    #[test]
    fn a_push_becomes_descent_sweep_back_off_lift_and_retreat() {
        let p = crate::Params::default();
        let arm = hand_arm(&p.hand_arm_base);
        let mut push = GraspPlan {
            push: true,
            grasp_type: GraspPlan::GRASP_PINCH,
            ..Default::default()
        };
        push.pre_grasp_pose = pose_from_iso(&tool_down(Vec3::new(0.0, 0.0, 0.2), 0.3));
        push.grasp_pose = pose_from_iso(&tool_down(Vec3::new(0.05, 0.0, 0.2), 0.3));
        push.lift_pose = pose_from_iso(&tool_down(Vec3::new(0.042, 0.0, 0.3), 0.3));
        push.preshape.aperture = 0.008;
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        let q = motion_queue(&push, drop, &arm, &p).expect("reachable");
        let phases: Vec<&str> = q.iter().map(Step::phase).collect();
        assert_eq!(
            phases,
            [
                "preshape",
                "push: descent",
                "push",
                "push: back-off",
                "push: lift",
                "retreat"
            ]
        );
        let Step::Line {
            from,
            to,
            guarded,
            speed,
            ..
        } = &q[2]
        else {
            panic!("{q:?}")
        };
        assert!(!guarded, "the sweep touches the object on purpose");
        assert!((speed - p.push_speed).abs() < 1e-12);
        assert!((to.translation.x - from.translation.x - 0.05).abs() < 1e-12);
        let Step::Line { from, guarded, .. } = &q[1] else {
            panic!("{q:?}")
        };
        assert!(guarded);
        assert!(
            (from.translation.z - 0.3).abs() < 1e-12,
            "down from above the start"
        );
        // A sweep that is not level is refused.
        let mut slanted = push.clone();
        slanted.grasp_pose.position.z = 0.1;
        assert!(matches!(
            motion_queue(&slanted, drop, &arm, &p),
            Err(QueueError::Rejected(m)) if m.contains("level")
        ));
    }

    #[test]
    fn bad_and_unreachable_plans_are_refused_with_reasons() {
        let p = crate::Params::default();
        let arm = hand_arm(&p.hand_arm_base);
        let drop = Vec3::new(p.drop_off[0], p.drop_off[1], p.drop_off[2]);
        let mut nan = plan(0.0, 0.0);
        nan.grasp_pose.position.x = f64::NAN;
        assert!(
            matches!(motion_queue(&nan, drop, &arm, &p), Err(QueueError::Rejected(m)) if m.contains("grasp_pose"))
        );
        let mut none = plan(0.0, 0.0);
        none.graspable = false;
        assert!(matches!(
            motion_queue(&none, drop, &arm, &p),
            Err(QueueError::Rejected(_))
        ));
        assert!(
            matches!(motion_queue(&plan(1.5, 0.0), drop, &arm, &p), Err(QueueError::Unreachable(m)) if m.contains("out of reach"))
        );
    }
}
