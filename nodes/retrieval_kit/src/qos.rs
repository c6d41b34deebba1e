//! The QoS profiles of the node set, defined once.
//!
//! | profile | used for | policy |
//! |---|---|---|
//! | [`commands`] | triggers, commands, service and action plumbing | reliable, volatile, keep last 10 |
//! | [`results`] | subscan sets, scene objects, plans, height maps, markers | reliable, transient local, keep last 1: a late subscriber (RViz, a test, rclpy) still gets the latest |
//! | [`sensor_stream`] | stripe frames, tactile readings | reliable, volatile, keep last 64: a lost camera frame would be a hole in the range image, so frames are not best effort; a best-effort subscriber (`qos_profile_sensor_data`) still matches |
//! | [`inputs`] | what a node takes in of another's results: subscan sets, scene objects | reliable, volatile, keep last 1: matches every publisher, a default-QoS `ros2 topic pub` or rclpy test publisher as well as a transient-local one, and never starts on a stale sample from before the node was up |
//! | [`clock`] | `/clock` (the simulator) | reliable, volatile, keep last 1 |
//! | [`diagnostics`] | `/diagnostics` | reliable, volatile, keep last 10 |

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};

/// Commands and triggers: reliable, volatile, keep last 10.
pub fn commands() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Results a late subscriber must still get: reliable, transient local, keep last 1.
pub fn results() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Inputs taken from other nodes' results: reliable, volatile, keep last 1.
/// A volatile reader matches volatile and transient-local writers alike.
pub fn inputs() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

/// Sensor streams that must not lose samples: reliable, volatile, keep last 64.
pub fn sensor_stream() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 64 })
}

/// `/clock`: reliable, volatile, keep last 1, as [`inputs`] (a best-effort
/// subscriber, as rclcpp's `ClockQoS`, matches it too).
pub fn clock() -> QosProfile {
    inputs()
}

/// `/diagnostics`: reliable, volatile, keep last 10.
pub fn diagnostics() -> QosProfile {
    commands()
}

/// Services: reliable, volatile, keep last 10 (rmw's service default).
pub fn services() -> QosProfile {
    commands()
}

/// The QoS of the five endpoints of an action server.
pub fn action_server() -> ros2_client::action::ActionServerQosPolicies {
    ros2_client::action::ActionServerQosPolicies {
        goal_service: services(),
        result_service: services(),
        cancel_service: services(),
        feedback_publisher: commands(),
        status_publisher: results(),
    }
}

/// The QoS of the five endpoints of an action client.
pub fn action_client() -> ros2_client::action::ActionClientQosPolicies {
    ros2_client::action::ActionClientQosPolicies {
        goal_service: services(),
        result_service: services(),
        cancel_service: services(),
        feedback_subscription: commands(),
        status_subscription: results(),
    }
}
