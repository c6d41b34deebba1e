//! Retrieval planner: strata, groups, convex hulls, approach and grasp selection, collision screening and transport height.
//!
//! The node's pure core, knowing nothing of DDS, one file per step of the
//! paper's section 3: [`object_frame`], [`strata`], [`groups`],
//! [`convex_hull`], [`grasp`] (with [`hand`]), [`collision`], [`lateral`],
//! and [`plan`] which composes them into the next action. `main.rs` wires it
//! to the graph.
#![warn(missing_docs)]

pub mod collision;
pub mod convert;
pub mod convex_hull;
pub mod figure;
pub mod grasp;
pub mod groups;
pub mod hand;
pub mod lateral;
pub mod object_frame;
pub mod plan;
pub mod push;
pub mod strata;

pub use hand::HandModel;
pub use object_frame::PlannerObject;
pub use plan::{Approach, PlanOutcome, plan_next};

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `retrieval_planner` node (`config/retrieval_planner.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Grouping distance between object centroids in the x-y plane, metres.
    pub d_t: f64,
    /// Neighbour distance for lateral approaches (> d_t), metres.
    pub d_a: f64,
    /// Minimum a_z / a_x and a_z / a_y for a lateral approach.
    pub rho_min: f64,
    /// Minimum a_z for a lateral approach, metres.
    pub lateral_height: f64,
    /// Smallest approach cone for a lateral approach, radians.
    pub alpha_min: f64,
    /// Length the approach cone must be free for, metres.
    pub l_min: f64,
    /// Height difference that starts a new stratum, metres.
    pub strata_gap: f64,
    /// Leeway epsilon of the vertical-axis test |r_n . z| >= 1 - epsilon.
    pub vertical_epsilon: f64,
    /// Directory for a figure (PNG) of each plan; empty = none.
    pub figure_dir: String,
    /// World rectangle every figure shows, `[x_min, y_min, x_max, y_max]`, metres
    /// (the same in all figures of a run: the table).
    pub figure_extent: Vec<f64>,
    /// Names the run in the figures' titles (the launcher sets the scene), empty = none.
    pub figure_label: String,
    /// Object order: "paper" (strata, groups, hull layers) or "random" (a
    /// seeded shuffle, for the benchmark's ablation).
    pub ordering: String,
    /// Seed of the "random" ordering (mixed with the scene's object ids).
    pub order_seed: i64,
    /// Lateral approaches for tall thin objects (false: top grasps only).
    pub lateral_approaches: bool,
    /// Collision screening of the finger boxes against the neighbours.
    pub collision_screening: bool,
    /// Opening of the fingers beyond the object's sides tried when the
    /// hand's nominal `clearance` collides, metres (0 = not tried).
    pub tight_clearance: f64,
    /// Largest difference between the reaches at which the three fingers
    /// of a spherical grasp meet the object for the grasp to be offered,
    /// metres (a large value: any, as the paper).
    pub max_spherical_reach_spread: f64,
    /// Least depth, metres, a top grasp raised above the neighbours its
    /// fingers would reach at the usual depth still grips down the
    /// target's side (0 = never raised; beyond the paper).
    pub raised_grasp_depth: f64,
    /// Height, metres, a raised grasp keeps its fingertips above the tops
    /// of the neighbours it passes over.
    pub raised_grasp_clearance: f64,
    /// The PENN hand's geometry.
    pub hand: HandModel,
    /// Pushes to singulate a boxed-in object (beyond the paper).
    pub push: push::PushParams,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            d_t: 0.12,
            d_a: 0.20,
            rho_min: 2.0,
            lateral_height: 0.06,
            alpha_min: 0.6,
            l_min: 0.15,
            strata_gap: 0.03,
            vertical_epsilon: 0.05,
            figure_dir: String::new(),
            figure_extent: vec![-0.3, -0.3, 0.3, 0.3],
            figure_label: String::new(),
            ordering: "paper".into(),
            order_seed: 0,
            lateral_approaches: true,
            collision_screening: true,
            tight_clearance: 0.004,
            max_spherical_reach_spread: collision::MAX_SPHERICAL_REACH_SPREAD,
            raised_grasp_depth: 0.02,
            raised_grasp_clearance: 0.005,
            hand: HandModel::default(),
            push: push::PushParams::default(),
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        retrieval_figures::Extent::from_corners(&self.figure_extent)
            .map_err(|e| format!("parameter figure_extent: {e}"))?;
        if self.d_a <= self.d_t {
            return Err(format!(
                "parameter d_a = {} must be > d_t ({})",
                self.d_a, self.d_t
            ));
        }
        if self.vertical_epsilon >= 1.0 {
            return Err(format!(
                "parameter vertical_epsilon = {} must be < 1",
                self.vertical_epsilon
            ));
        }
        self.hand.validate()?;
        self.push.validate()
    }

    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("d_t", Positive),
            ("d_a", Positive),
            ("rho_min", Positive),
            ("lateral_height", Positive),
            ("alpha_min", Positive),
            ("l_min", Positive),
            ("strata_gap", Positive),
            ("vertical_epsilon", Positive),
            ("ordering", OneOf(&["paper", "random"])),
            ("tight_clearance", AtLeast(0.0)),
            ("max_spherical_reach_spread", AtLeast(0.0)),
            ("raised_grasp_depth", AtLeast(0.0)),
            ("raised_grasp_clearance", AtLeast(0.0)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(Params::default().validate(), Ok(()));
    }

    #[test]
    fn shipped_config_states_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../config/retrieval_planner.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("retrieval_planner", &file),
            Ok(())
        );
    }
}
