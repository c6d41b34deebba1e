//! The QoS profiles of the node set, defined once.
//!
//! | profile | used for | policy |
//! |---|---|---|
//! | [`commands`] | triggers, commands, service and action plumbing | reliable, volatile, keep last 10 |
//! | [`results`] | subscan sets, scene objects, plans, height maps, markers | reliable, transient local, keep last 1: a late subscriber (RViz, a test, rclpy) still gets the latest |
//! | [`sensor_stream`] | stripe frames, tactile readings | reliable, volatile, keep last 64: a lost camera frame would be a hole in the range image, so frames are not best effort; a best-effort subscriber (`qos_profile_sensor_data`) still matches |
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

/// Sensor streams that must not lose samples: reliable, volatile, keep last 64.
pub fn sensor_stream() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 64 })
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
