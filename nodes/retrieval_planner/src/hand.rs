//! The PENN hand's geometry, shared with the simulator and the motion
//! coordinator: see [`retrieval_geometry::hand`].

pub use retrieval_geometry::hand::HandModel;
