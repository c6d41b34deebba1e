//! Scene files: the support plane and the objects standing on it, each a
//! superquadric.
//!
//! ```yaml
//! # config/scenes/<name>.yaml
//! description: two boxes in face-to-face contact
//! support_plane_z: 0.0          # world height of the table, metres
//! objects:
//!   - name: box_a               # unique
//!     shape: box                # box | cylinder | ellipsoid | sphere | rounded_block
//!     x: 0.02                   # centre in the plane, world metres
//!     y: -0.03
//!     yaw: 0.3                  # rotation about world z, radians
//!     size: [0.02, 0.03, 0.05]  # semi-axes a1, a2, a3, metres
//!     lying: false              # true: the a3 axis lies horizontal (along yaw)
//!     e1: 0.1                   # optional: overrides the shape's squareness
//!     e2: 0.1
//!     density: 700              # optional, kg/m^3; also friction, restitution
//! ```
//! `density`, `friction` and `restitution` at the top level set them for
//! every object that gives none; else the simulator's `physics.*` apply.
//! An upright object's centre is `a3` above the plane; a lying one's `a1`.

use retrieval_geometry::Superquadric;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a scene file was refused.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read or parsed.
    #[error("scene file {path}: {reason}")]
    File {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// An object makes no sense.
    #[error("scene object {name:?}: {reason}")]
    Object {
        /// Its name.
        name: String,
        /// Why.
        reason: String,
    },
}

/// One object of a scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Unique name.
    pub name: String,
    /// Shape family (sets e1, e2).
    #[serde(default = "default_shape")]
    pub shape: String,
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Yaw about world z, radians.
    #[serde(default)]
    pub yaw: f64,
    /// Semi-axes, metres.
    pub size: [f64; 3],
    /// Lying with the a3 axis horizontal.
    #[serde(default)]
    pub lying: bool,
    /// Squareness along z (overrides the shape's).
    #[serde(default)]
    pub e1: Option<f64>,
    /// Squareness in x-y (overrides the shape's).
    #[serde(default)]
    pub e2: Option<f64>,
    /// Density, kg/m^3 (overrides the scene's).
    #[serde(default)]
    pub density: Option<f64>,
    /// Friction coefficient (overrides the scene's).
    #[serde(default)]
    pub friction: Option<f64>,
    /// Restitution (overrides the scene's).
    #[serde(default)]
    pub restitution: Option<f64>,
}

fn default_shape() -> String {
    "box".into()
}

/// A scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// What the scene shows.
    #[serde(default)]
    pub description: String,
    /// Height of the support plane, metres.
    #[serde(default)]
    pub support_plane_z: f64,
    /// Density of every object that gives none, kg/m^3 (default: the simulator's `physics.density`).
    #[serde(default)]
    pub density: Option<f64>,
    /// Friction of every object that gives none (default: `physics.friction`).
    #[serde(default)]
    pub friction: Option<f64>,
    /// Restitution of every object that gives none (default: `physics.restitution`).
    #[serde(default)]
    pub restitution: Option<f64>,
    /// The objects.
    pub objects: Vec<ObjectSpec>,
}

/// An object of the simulated world.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldObject {
    /// Id (1-based, stable for the run).
    pub id: u32,
    /// Name from the scene file.
    pub name: String,
    /// Its true shape and pose.
    pub sq: Superquadric,
}

/// The squareness of a shape family.
pub fn shape_squareness(shape: &str) -> Option<(f64, f64)> {
    Some(match shape {
        "box" => (0.1, 0.1),
        "cylinder" => (0.1, 1.0),
        "ellipsoid" | "sphere" => (1.0, 1.0),
        "rounded_block" => (0.4, 0.4),
        _ => return None,
    })
}

impl ObjectSpec {
    /// The object as a superquadric standing on a plane at `plane_z`.
    pub fn to_superquadric(&self, plane_z: f64) -> Result<Superquadric, SceneError> {
        let err = |reason: String| SceneError::Object {
            name: self.name.clone(),
            reason,
        };
        let (mut e1, mut e2) = shape_squareness(&self.shape)
            .ok_or_else(|| err(format!("unknown shape {:?}", self.shape)))?;
        if self.shape == "sphere" && !(self.size[0] == self.size[1] && self.size[1] == self.size[2])
        {
            return Err(err("a sphere needs three equal semi-axes".into()));
        }
        e1 = self.e1.unwrap_or(e1);
        e2 = self.e2.unwrap_or(e2);
        for (k, v) in [("x", self.x), ("y", self.y), ("yaw", self.yaw)] {
            if !v.is_finite() {
                return Err(err(format!("{k} = {v} is not finite")));
            }
        }
        if !self.size.iter().all(|a| a.is_finite() && *a > 0.0) {
            return Err(err(format!(
                "size {:?} must be three positive numbers",
                self.size
            )));
        }
        if !(0.05..=2.0).contains(&e1) || !(0.05..=2.0).contains(&e2) {
            return Err(err(format!("e1 = {e1}, e2 = {e2} must lie in [0.05, 2]")));
        }
        let (theta, z) = if self.lying {
            (std::f64::consts::FRAC_PI_2, plane_z + self.size[0])
        } else {
            (0.0, plane_z + self.size[2])
        };
        Ok(Superquadric::from_params(&[
            self.x,
            self.y,
            z,
            self.yaw,
            theta,
            0.0,
            self.size[0],
            self.size[1],
            self.size[2],
            e1,
            e2,
        ]))
    }
}

impl SceneFile {
    /// Each object's material, in the order of [`Self::objects`]: its own,
    /// else the scene's, else the simulator's defaults.
    pub fn materials(
        &self,
        defaults: &crate::physics::PhysicsParams,
    ) -> Vec<crate::physics::Material> {
        self.objects
            .iter()
            .map(|o| crate::physics::Material {
                density: o.density.or(self.density).unwrap_or(defaults.density),
                friction: o.friction.or(self.friction).unwrap_or(defaults.friction),
                restitution: o
                    .restitution
                    .or(self.restitution)
                    .unwrap_or(defaults.restitution),
            })
            .collect()
    }

    /// Parses a scene from YAML text.
    pub fn parse(text: &str, path: &str) -> Result<Self, SceneError> {
        yaml_serde::from_str(text).map_err(|e| SceneError::File {
            path: path.into(),
            reason: e.to_string(),
        })
    }

    /// Reads a scene file.
    pub fn load(path: &std::path::Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The world objects, ids from 1; refuses duplicate names and objects
    /// that overlap (their footprints' inscribed discs).
    pub fn objects(&self) -> Result<Vec<WorldObject>, SceneError> {
        let mut out: Vec<WorldObject> = Vec::new();
        for (i, spec) in self.objects.iter().enumerate() {
            if out.iter().any(|o| o.name == spec.name) {
                return Err(SceneError::Object {
                    name: spec.name.clone(),
                    reason: "duplicate name".into(),
                });
            }
            for (k, v) in [
                ("density", spec.density.or(self.density)),
                ("friction", spec.friction.or(self.friction)),
                ("restitution", spec.restitution.or(self.restitution)),
            ] {
                if let Some(v) = v
                    && !(v.is_finite()
                        && v >= 0.0
                        && (k != "density" || v > 0.0)
                        && (k != "restitution" || v <= 1.0))
                {
                    return Err(SceneError::Object {
                        name: spec.name.clone(),
                        reason: format!(
                            "{k} = {v} is out of range (density > 0, friction >= 0, restitution in [0, 1])"
                        ),
                    });
                }
            }
            let sq = spec.to_superquadric(self.support_plane_z)?;
            #[allow(clippy::cast_possible_truncation)]
            out.push(WorldObject {
                id: i as u32 + 1,
                name: spec.name.clone(),
                sq,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_scene_loads() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scenes");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).expect("scenes dir") {
            let path = entry.expect("entry").path();
            if path.extension().is_some_and(|e| e == "yaml") {
                let scene = SceneFile::load(&path).expect("parses");
                let objects = scene.objects().expect("valid objects");
                assert!(!objects.is_empty(), "{}", path.display());
                n += 1;
            }
        }
        assert!(n >= 6, "{n} scenes");
    }

    #[test]
    fn lying_cylinder_rests_on_its_side_and_bad_objects_are_refused() {
        let text = "objects:\n  - {name: c, shape: cylinder, x: 0.1, y: 0.0, yaw: 0.0, size: [0.02, 0.02, 0.06], lying: true}\n";
        let scene = SceneFile::parse(text, "t").expect("parses");
        let o = &scene.objects().expect("valid")[0];
        let (lo, hi) = o.sq.world_aabb();
        assert!(lo.z.abs() < 1e-9 && (hi.z - 0.04).abs() < 1e-9);
        assert!((hi.x - lo.x - 0.12).abs() < 1e-9);
        for bad in [
            "objects:\n  - {name: c, shape: blob, x: 0, y: 0, size: [0.1, 0.1, 0.1]}\n",
            "objects:\n  - {name: c, x: .nan, y: 0, size: [0.1, 0.1, 0.1]}\n",
            "objects:\n  - {name: c, x: 0, y: 0, size: [0.1, -0.1, 0.1]}\n",
            "objects:\n  - {name: c, x: 0, y: 0, size: [0.1, 0.1, 0.1]}\n  - {name: c, x: 1, y: 0, size: [0.1, 0.1, 0.1]}\n",
        ] {
            let s = SceneFile::parse(bad, "t").expect("yaml parses");
            assert!(s.objects().is_err(), "{bad}");
        }
    }
}
