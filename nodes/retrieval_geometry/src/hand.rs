//! The PENN hand (Ulrich, Paul & Bajcsy 1988): a thumb opposing two coupled
//! fingers that spread symmetrically about it, on a palm at a fixed distance
//! from the PUMA's wrist centre.

use serde::{Deserialize, Serialize};

/// Geometry of the three-fingered hand, metres and radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandModel {
    /// Finger length from the palm to the fingertip, metres.
    pub finger_length: f64,
    /// Finger width (across the closing direction), metres.
    pub finger_width: f64,
    /// Finger thickness (along the closing direction), metres.
    pub finger_thickness: f64,
    /// Largest opening between opposing fingertips, metres.
    pub max_aperture: f64,
    /// Smallest object width a cylindrical or spherical enclosure holds; below it a pinch, metres.
    pub min_enclosure_width: f64,
    /// Smallest object width a pinch holds, metres.
    pub min_pinch_width: f64,
    /// Distance between the two coupled fingers at zero spread, metres.
    pub finger_spacing: f64,
    /// Largest spread of the coupled fingers, radians.
    pub max_spread: f64,
    /// Radius of the palm, metres.
    pub palm_radius: f64,
    /// Palm to wrist centre, metres.
    pub palm_to_wrist: f64,
    /// Clearance kept around the object while the fingers open, metres.
    pub clearance: f64,
    /// Largest horizontal aspect ratio that still takes a spherical grasp.
    pub spherical_aspect: f64,
}

impl Default for HandModel {
    fn default() -> Self {
        Self {
            finger_length: 0.09,
            finger_width: 0.02,
            finger_thickness: 0.015,
            max_aperture: 0.13,
            min_enclosure_width: 0.02,
            min_pinch_width: 0.004,
            finger_spacing: 0.04,
            max_spread: std::f64::consts::FRAC_PI_2,
            palm_radius: 0.045,
            palm_to_wrist: 0.10,
            clearance: 0.01,
            spherical_aspect: 1.3,
        }
    }
}

impl HandModel {
    /// Checks the geometry.
    pub fn validate(&self) -> Result<(), String> {
        for (n, v) in [
            ("hand.finger_length", self.finger_length),
            ("hand.finger_width", self.finger_width),
            ("hand.finger_thickness", self.finger_thickness),
            ("hand.max_aperture", self.max_aperture),
            ("hand.min_enclosure_width", self.min_enclosure_width),
            ("hand.min_pinch_width", self.min_pinch_width),
            ("hand.finger_spacing", self.finger_spacing),
            ("hand.max_spread", self.max_spread),
            ("hand.palm_radius", self.palm_radius),
            ("hand.palm_to_wrist", self.palm_to_wrist),
            ("hand.spherical_aspect", self.spherical_aspect),
        ] {
            crate::require_positive(n, v)?;
        }
        if !(self.clearance >= 0.0
            && self.min_pinch_width < self.min_enclosure_width
            && self.min_enclosure_width < self.max_aperture)
        {
            return Err(
                "hand: clearance >= 0 and min_pinch_width < min_enclosure_width < max_aperture"
                    .into(),
            );
        }
        Ok(())
    }
}
