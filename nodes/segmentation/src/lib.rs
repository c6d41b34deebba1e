//! Segmentation and superquadric fitting: merges a subscan set into one height map, thresholds, grows 8-connected regions and fits a superquadric to each.
//!
//! The node's pure core: its parameters (defaults from the paper), knowing
//! nothing of DDS. `main.rs` wires it to the graph.
#![warn(missing_docs)]

use retrieval_kit::NodeParams;
use serde::{Deserialize, Serialize};

/// Parameters of the `segmentation` node (`config/segmentation.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Height above the support plane a pixel needs to belong to an object, metres (the paper's 5 mm).
    pub height_threshold: f64,
    /// Regions with fewer map cells are dropped (the paper's 500 pixels).
    pub min_region_area: i64,
    /// Regions dropped by the area cut are reported (culled) from this area on, cells;
    /// smaller ones are noise.
    pub min_reported_area: i64,
    /// A region within this distance of the scanned area's edge touches it (the
    /// object may extend beyond the scan), metres.
    pub border_tolerance: f64,
    /// Radius of the erosion of the thresholded mask, cells (0 = none).
    pub erosion_radius: i64,
    /// Largest range image accepted, pixels.
    pub max_pixels: i64,
    /// Cell size of the merged height map, metres.
    pub merge_resolution: f64,
    /// Margin of the merged map around the region, metres.
    pub map_margin: f64,
    /// A return differing from its neighbours by more than this is unsupported, metres.
    pub speckle_tolerance: f64,
    /// Supporting neighbours (of 8) a return needs to be kept.
    pub speckle_support: i64,
    /// Radial distance under which a point is explained by its superquadric, metres.
    pub inlier_distance: f64,
    /// Explained fraction below which a fit is poor (split, else an unidentified obstacle).
    pub min_fit_quality: f64,
    /// Height step that separates objects in contact when a poor region is split, metres.
    pub split_edge_height: f64,
    /// Explained fraction below which a split of the region is tried (kept
    /// only when the parts explain more; at least `min_fit_quality`).
    pub split_below_quality: f64,
    /// Try to split poor regions holding touching objects (false: never, the
    /// benchmark's ablation).
    pub split_touching: bool,
    /// Points the fit uses at most (a deterministic subsample).
    pub max_fit_points: i64,
    /// Directory for the merged range image and superquadric PNGs; empty = none.
    pub figure_dir: String,
    /// World rectangle every figure shows, `[x_min, y_min, x_max, y_max]`, metres
    /// (the same in all figures of a run: the table).
    pub figure_extent: Vec<f64>,
    /// Names the run in the figures' titles (the launcher sets the scene), empty = none.
    pub figure_label: String,
}

impl Params {
    /// The options of the node's fits: the defaults with this node's inlier
    /// distance and point budget.
    #[must_use]
    #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
    pub fn fit_options(&self) -> superquadric_fit::FitOptions {
        superquadric_fit::FitOptions {
            inlier_distance: self.inlier_distance,
            max_points: self.max_fit_points.max(1) as usize,
            ..superquadric_fit::FitOptions::default()
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            height_threshold: 0.005,
            min_region_area: 500,
            min_reported_area: 40,
            border_tolerance: 0.004,
            erosion_radius: 1,
            max_pixels: 16777216,
            merge_resolution: 0.0005,
            map_margin: 0.01,
            speckle_tolerance: 0.003,
            speckle_support: 3,
            inlier_distance: 0.002,
            min_fit_quality: 0.8,
            split_edge_height: 0.008,
            split_below_quality: 0.95,
            split_touching: true,
            max_fit_points: 800,
            figure_dir: String::new(),
            figure_extent: vec![-0.3, -0.3, 0.3, 0.3],
            figure_label: String::new(),
        }
    }
}

impl NodeParams for Params {
    fn validate(&self) -> Result<(), String> {
        retrieval_figures::Extent::from_corners(&self.figure_extent)
            .map_err(|e| format!("parameter figure_extent: {e}"))?;
        if self.split_below_quality < self.min_fit_quality {
            return Err(format!(
                "parameter split_below_quality = {} must be >= min_fit_quality ({})",
                self.split_below_quality, self.min_fit_quality
            ));
        }
        Ok(())
    }

    fn bounds() -> Vec<(&'static str, retrieval_kit::describe::Bound)> {
        use retrieval_kit::describe::Bound::*;
        vec![
            ("height_threshold", AtLeast(0.0)),
            ("min_region_area", IntAtLeast(1)),
            ("min_reported_area", IntAtLeast(1)),
            ("border_tolerance", AtLeast(0.0)),
            ("erosion_radius", IntAtLeast(0)),
            ("max_pixels", IntAtLeast(1)),
            ("speckle_support", IntRange(0, 8)),
            ("min_fit_quality", Range(0.0, 1.0)),
            ("split_below_quality", Range(0.0, 1.0)),
            ("max_fit_points", IntAtLeast(20)),
            ("merge_resolution", Positive),
            ("speckle_tolerance", Positive),
            ("inlier_distance", Positive),
            ("split_edge_height", Positive),
            ("map_margin", AtLeast(0.0)),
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
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/segmentation.yaml");
        assert_eq!(
            retrieval_kit::params::check_shipped_config::<Params>("segmentation", &file),
            Ok(())
        );
    }
}

mod input_check;
pub use input_check::{InputError, check_subscan_set};

pub mod bitmask;
pub mod convert;
pub mod erosion;
pub mod figures;
pub mod free_fit;
pub mod front_end;
pub mod height_map;
pub mod merge;
pub mod pipeline;
pub mod region_growing;
pub mod sparse_filter;
pub mod superquadric_fit;
