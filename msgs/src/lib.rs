//! Rust mirror of the `retrieval_msgs` ROS 2 interface package.
//!
//! The `.msg`, `.srv` and `.action` files beside this crate are the single
//! source of truth: `build.rs` parses them and generates [`msg`], [`srv`] and
//! [`action`], so a field can never drift in name, type or order (CDR is
//! positional). The standard types the project uses (`std_msgs`,
//! `geometry_msgs`, `sensor_msgs`, ...) are mirrored by hand in
//! [`std_types`] with the same [`ros_message!`] macro; the Python interop
//! tests compare every mirror's [`RosType::fields`] with rclpy's own type
//! introspection, so those cannot drift silently either.
//!
//! Every mirrored type implements [`Sample`], a deterministic filling of all
//! fields from a seed, which the interop tests reproduce in Python to check
//! every field in both directions.
#![warn(missing_docs)]

mod macros;
mod sample;
pub mod std_types;
mod type_hashes;

pub use type_hashes::TYPE_HASHES;

type ClockFn = dyn Fn() -> i64 + Send + Sync;

/// The clock [`set_clock`] set, if any.
static CLOCK: std::sync::RwLock<Option<std::sync::Arc<ClockFn>>> = std::sync::RwLock::new(None);

/// Sets the clock that stamps messages ([`builtin_interfaces::Time::now`],
/// `Header::now`): nanoseconds since the epoch of the node's time, which is
/// the simulated time of `/clock` when the node has `use_sim_time` set.
pub fn set_clock(clock: impl Fn() -> i64 + Send + Sync + 'static) {
    let mut slot = CLOCK
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    *slot = Some(std::sync::Arc::new(clock));
}

/// Nanoseconds since the epoch on the process's clock ([`set_clock`]), else
/// the system time.
pub fn clock_nanos() -> i64 {
    let clock = CLOCK
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    match clock {
        Some(f) => f(),
        None => ros2_client::builtin_interfaces::Time::now().to_nanos(),
    }
}

/// Registers with ros2-client the RIHS01 hash of every type in
/// [`TYPE_HASHES`], so that every endpoint the process creates afterwards
/// announces its type hash in discovery, as a Jazzy rmw does (`ros2 topic
/// info -v` shows it). Idempotent.
pub fn register_type_hashes() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for (name, hash) in TYPE_HASHES {
            // The table is generated from rosidl's output: every entry is well formed
            // (a unit test checks it), so an error here cannot happen.
            let _ = ros2_client::register_type_hash(name, hash);
        }
    });
}

pub use sample::{Sample, child_seed};
pub use std_types::{
    builtin_interfaces, control_msgs, diagnostic_msgs, geometry_msgs, rosgraph_msgs, sensor_msgs,
    std_msgs, tf2_msgs, trajectory_msgs, visualization_msgs,
};

/// One field of a mirrored ROS type, as the interface file declares it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Field name as written in Rust (`r#type` for the ROS field `type`).
    pub rust_name: &'static str,
    /// The ROS type as rosidl's Python introspection spells it
    /// (`float64`, `sequence<uint8>`, `float64[9]`, `std_msgs/Header`).
    pub ros_type: &'static str,
}

impl Field {
    /// The ROS field name.
    pub fn name(&self) -> &'static str {
        self.rust_name.trim_start_matches("r#")
    }
}

/// A Rust type that mirrors one ROS 2 message type (or one part of a service
/// or action).
pub trait RosType {
    /// Full ROS name, e.g. `retrieval_msgs/msg/Subscan` or
    /// `retrieval_msgs/srv/PlanGrasp_Request`.
    const ROS_NAME: &'static str;
    /// The fields in declaration order.
    fn fields() -> &'static [Field];

    /// The type name ros2-client uses to create topics of this type.
    fn message_type_name() -> ros2_client::MessageTypeName {
        let mut parts = Self::ROS_NAME.split('/');
        let package = parts.next().unwrap_or_default();
        let _kind = parts.next();
        let name = parts.next().unwrap_or_default();
        ros2_client::MessageTypeName::new(package, name)
    }
}

/// A ROS 2 service of this package: its request and response types.
pub trait RosService {
    /// The request type.
    type Request: ros2_client::Message + Clone + RosType + 'static;
    /// The response type.
    type Response: ros2_client::Message + RosType + 'static;
    /// Package name.
    const PACKAGE: &'static str;
    /// Service name within the package.
    const NAME: &'static str;
    /// The service type name for ros2-client.
    fn service_type_name() -> ros2_client::ServiceTypeName {
        ros2_client::ServiceTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// A ROS 2 action of this package: its goal, result and feedback types.
pub trait RosAction {
    /// The goal type.
    type Goal: ros2_client::Message + Clone + RosType + 'static;
    /// The result type.
    type Result: ros2_client::Message + Clone + RosType + 'static;
    /// The feedback type.
    type Feedback: ros2_client::Message + RosType + 'static;
    /// Package name.
    const PACKAGE: &'static str;
    /// Action name within the package.
    const NAME: &'static str;
    /// The action type name for ros2-client.
    fn action_type_name() -> ros2_client::ActionTypeName {
        ros2_client::ActionTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// Schema of one mirrored type, for the drift tests.
#[derive(Debug, Clone)]
pub struct TypeSchema {
    /// Full ROS name.
    pub ros_name: &'static str,
    /// Fields in order.
    pub fields: &'static [Field],
}

fn schema_of<T: RosType>() -> TypeSchema {
    TypeSchema {
        ros_name: T::ROS_NAME,
        fields: T::fields(),
    }
}

/// Messages of `retrieval_msgs` (generated from `msg/*.msg`).
#[allow(missing_docs)]
pub mod msg {
    include!(concat!(env!("OUT_DIR"), "/msg.rs"));
}

/// Services of `retrieval_msgs` (generated from `srv/*.srv`).
#[allow(missing_docs)]
pub mod srv {
    include!(concat!(env!("OUT_DIR"), "/srv.rs"));
}

/// Actions of `retrieval_msgs` (generated from `action/*.action`).
#[allow(missing_docs)]
pub mod action {
    include!(concat!(env!("OUT_DIR"), "/action.rs"));
}

include!(concat!(env!("OUT_DIR"), "/registry.rs"));

/// Every mirrored type: this package's and the standard ones.
pub fn all_schemas() -> Vec<TypeSchema> {
    let mut all = package_schemas();
    all.extend(std_types::schemas());
    all
}

/// The schemas as JSON: `{ "pkg/msg/Name": [["field", "type"], ...], ... }`.
pub fn schemas_json() -> String {
    let map: serde_json::Map<String, serde_json::Value> = all_schemas()
        .into_iter()
        .map(|s| {
            let fields = s
                .fields
                .iter()
                .map(|f| serde_json::json!([f.name(), f.ros_type]))
                .collect();
            (s.ros_name.to_string(), serde_json::Value::Array(fields))
        })
        .collect();
    serde_json::Value::Object(map).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_package_file_is_mirrored() {
        let names: Vec<_> = package_schemas().iter().map(|s| s.ros_name).collect();
        for expected in [
            "retrieval_msgs/msg/Subscan",
            "retrieval_msgs/msg/SceneObject",
            "retrieval_msgs/msg/GraspPlan",
            "retrieval_msgs/srv/PlanGrasp_Request",
            "retrieval_msgs/srv/PlanGrasp_Response",
            "retrieval_msgs/action/ScanRegion_Goal",
            "retrieval_msgs/action/ScanRegion_Result",
            "retrieval_msgs/action/ScanRegion_Feedback",
        ] {
            assert!(
                names.contains(&expected),
                "{expected} missing from {names:?}"
            );
        }
    }

    #[test]
    fn field_order_follows_the_msg_file() {
        let fields: Vec<_> = msg::SceneObject::fields()
            .iter()
            .map(|f| f.name())
            .collect();
        assert_eq!(
            &fields[..14],
            &[
                "id",
                "status",
                "x",
                "y",
                "z",
                "phi",
                "theta",
                "psi",
                "a1",
                "a2",
                "a3",
                "e1",
                "e2",
                "fit_residual"
            ]
        );
        assert_eq!(msg::SceneObject::STATUS_UNIDENTIFIED, 1);
        assert_eq!(msg::GraspPlan::GRASP_PINCH, 3);
    }

    #[test]
    fn constants_and_keywords() {
        let f = visualization_msgs::Marker::fields();
        assert_eq!(f[3].name(), "type");
        assert_eq!(f[3].ros_type, "int32");
        assert_eq!(visualization_msgs::Marker::TRIANGLE_LIST, 11);
    }

    #[test]
    fn sample_is_deterministic_and_seed_dependent() {
        let a = msg::Subscan::sample(1);
        assert_eq!(a, msg::Subscan::sample(1));
        assert_ne!(a, msg::Subscan::sample(2));
        assert_eq!(a.range_image.data.len(), 2);
    }

    #[test]
    fn schemas_json_is_valid() {
        let v: serde_json::Value = serde_json::from_str(&schemas_json()).expect("json");
        let image = &v["sensor_msgs/msg/Image"];
        assert_eq!(image[6], serde_json::json!(["data", "sequence<uint8>"]));
    }

    #[test]
    fn every_mirrored_type_has_a_well_formed_hash() {
        for (name, hash) in TYPE_HASHES {
            assert_eq!(name.split('/').count(), 3, "{name}");
            assert!(
                hash.len() == 71
                    && hash.starts_with("RIHS01_")
                    && hash[7..].bytes().all(|b| b.is_ascii_hexdigit()),
                "{name}: {hash}"
            );
        }
        let names = std::collections::BTreeSet::from_iter(TYPE_HASHES.iter().map(|(n, _)| *n));
        for needed in [
            msg::SubscanSet::ROS_NAME,
            sensor_msgs::Image::ROS_NAME,
            "retrieval_msgs/action/ScanRegion_FeedbackMessage",
            "retrieval_msgs/srv/PlanGrasp_Response",
        ] {
            assert!(names.contains(needed), "{needed} has no type hash");
        }
    }
}
