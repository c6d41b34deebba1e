//! Checks of an incoming subscan set before segmentation runs on it.

use retrieval_kit::image::{ImageError, height_image};
use retrieval_msgs::msg::{Subscan, SubscanSet};
use thiserror::Error;

use crate::Params;

/// Why a subscan set was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum InputError {
    /// No subscans at all.
    #[error("the set holds no subscans")]
    Empty,
    /// A subscan's range image is malformed.
    #[error("subscan {index}: range image: {source}")]
    Image {
        /// Index of the subscan in the set.
        index: usize,
        /// What is wrong with the image.
        source: ImageError,
    },
    /// A number that must be finite (and positive) is not.
    #[error("subscan {index}: {field} = {value} is not a finite positive number")]
    NotFinite {
        /// Index of the subscan in the set.
        index: usize,
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The image pose is not a finite pose.
    #[error("subscan {index}: world_from_image is not a finite pose")]
    Pose {
        /// Index of the subscan in the set.
        index: usize,
    },
    /// Every pixel is a no-return.
    #[error("subscan {index}: no pixel has a return (all NaN)")]
    NoReturns {
        /// Index of the subscan in the set.
        index: usize,
    },
}

fn check_subscan(index: usize, s: &Subscan, params: &Params) -> Result<usize, InputError> {
    #[allow(clippy::cast_sign_loss)]
    let img = height_image(&s.range_image, params.max_pixels as u64)
        .map_err(|source| InputError::Image { index, source })?;
    for (field, value) in [
        ("resolution_x", s.resolution_x),
        ("resolution_y", s.resolution_y),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(InputError::NotFinite {
                index,
                field,
                value,
            });
        }
    }
    if !retrieval_geometry::pose_is_finite(&s.world_from_image) {
        return Err(InputError::Pose { index });
    }
    if img.valid_fraction() == 0.0 {
        return Err(InputError::NoReturns { index });
    }
    Ok(img.data.len())
}

/// Checks every subscan of a set; returns the number of pixels.
pub fn check_subscan_set(set: &SubscanSet, params: &Params) -> Result<usize, InputError> {
    if set.subscans.is_empty() {
        return Err(InputError::Empty);
    }
    set.subscans
        .iter()
        .enumerate()
        .map(|(i, s)| check_subscan(i, s, params))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_kit::image::to_image;

    fn good() -> SubscanSet {
        let s = Subscan {
            range_image: to_image(Default::default(), 2, 2, &[0.01, f32::NAN, 0.0, 0.02]),
            resolution_x: 0.00023,
            resolution_y: 0.000485,
            ..Default::default()
        };
        SubscanSet {
            subscans: vec![s],
            ..Default::default()
        }
    }

    #[test]
    fn good_set_passes() {
        assert_eq!(check_subscan_set(&good(), &Params::default()), Ok(4));
    }

    #[test]
    fn each_fault_has_its_reason() {
        let p = Params::default();
        assert_eq!(
            check_subscan_set(&SubscanSet::default(), &p),
            Err(InputError::Empty)
        );
        let mut s = good();
        s.subscans[0].range_image.data.truncate(3);
        assert!(matches!(
            check_subscan_set(&s, &p),
            Err(InputError::Image { index: 0, .. })
        ));
        let mut s = good();
        s.subscans[0].resolution_y = f64::NAN;
        assert!(matches!(
            check_subscan_set(&s, &p),
            Err(InputError::NotFinite {
                field: "resolution_y",
                ..
            })
        ));
        let mut s = good();
        s.subscans[0].world_from_image.position.z = f64::INFINITY;
        assert_eq!(
            check_subscan_set(&s, &p),
            Err(InputError::Pose { index: 0 })
        );
        let mut s = good();
        s.subscans[0].range_image = to_image(Default::default(), 1, 1, &[f32::NAN]);
        assert_eq!(
            check_subscan_set(&s, &p),
            Err(InputError::NoReturns { index: 0 })
        );
    }
}
