//! ROS 2 plumbing shared by every node of the retrieval system.
//!
//! - [`args`]: the ROS command line (`--ros-args -p`, `--params-file`, `-r`,
//!   `__node`, `__ns`), parsed without a ROS install.
//! - [`params`]: one typed `Params` struct per node, loaded from
//!   `config/<node>.yaml` (`<node>: ros__parameters:`), overridden from the
//!   command line, declared as ROS parameters that rclpy can list, get and set.
//! - [`qos`]: the QoS profiles, defined once.
//! - [`log`]: logging to stderr and `/rosout`.
//! - [`node`]: [`node::RosNode`], which ties these together, honours
//!   `ROS_DOMAIN_ID`, runs the spinner and shuts down cleanly on SIGINT/SIGTERM.
//! - [`image`]: validation of incoming `sensor_msgs/Image` before any kernel
//!   sees it.
//! - [`calls`]: calls to services and actions with bounded waits.
//! - [`diagnostics`]: counters of accepted and rejected input, published on
//!   `/diagnostics`.
#![warn(missing_docs)]

pub mod args;
pub mod calls;
pub mod clock;
pub mod describe;
pub mod diagnostics;
pub mod image;
pub mod log;
pub mod node;
pub mod params;
pub mod qos;

pub use node::{NodeError, RosNode};
pub use params::{NodeParams, ParamStore};
