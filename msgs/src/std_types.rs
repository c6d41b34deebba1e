//! Hand-written mirrors of the standard ROS 2 Jazzy types the project uses.
//! Field order, names and types follow the Jazzy interface files; the
//! Python interop tests compare each with rclpy's introspection.
#![allow(missing_docs)]

use crate::{TypeSchema, schema_of};

/// `builtin_interfaces`
pub mod builtin_interfaces {
    crate::ros_message! {
        /// A point in time: seconds and nanoseconds since the Unix epoch (or
        /// since the start of simulated time).
        "builtin_interfaces/msg/Time" => pub struct Time {
            sec: i32 = "int32",
            nanosec: u32 = "uint32",
        }
    }
    crate::ros_message! {
        "builtin_interfaces/msg/Duration" => pub struct Duration {
            sec: i32 = "int32",
            nanosec: u32 = "uint32",
        }
    }

    impl Time {
        /// The current time of the process's clock ([`crate::set_clock`]):
        /// the node's clock (simulated under `use_sim_time`), else the system
        /// time.
        pub fn now() -> Self {
            Self::from_nanos(crate::clock_nanos())
        }
        /// From nanoseconds since the epoch.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        pub fn from_nanos(nanos: i64) -> Self {
            Self {
                sec: nanos.div_euclid(1_000_000_000) as i32,
                nanosec: nanos.rem_euclid(1_000_000_000) as u32,
            }
        }
        /// Nanoseconds since the epoch.
        pub fn to_nanos(&self) -> i64 {
            i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
        }
    }

    impl Duration {
        /// From seconds (non-finite or negative values give zero).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        pub fn from_secs_f64(s: f64) -> Self {
            if !s.is_finite() || s <= 0.0 {
                return Self::default();
            }
            Self {
                sec: s.trunc().min(f64::from(i32::MAX)) as i32,
                nanosec: (s.fract() * 1e9) as u32,
            }
        }
    }
}

/// `std_msgs`
pub mod std_msgs {
    use super::builtin_interfaces::Time;
    crate::ros_message! {
        /// Standard metadata: acquisition time and coordinate frame.
        "std_msgs/msg/Header" => pub struct Header {
            stamp: Time = "builtin_interfaces/Time",
            frame_id: String = "string",
        }
    }
    crate::ros_message! {
        "std_msgs/msg/ColorRGBA" => pub struct ColorRGBA {
            r: f32 = "float",
            g: f32 = "float",
            b: f32 = "float",
            a: f32 = "float",
        }
    }
    crate::ros_message! {
        "std_msgs/msg/String" => pub struct StringMsg {
            data: String = "string",
        }
    }

    impl Header {
        /// A header stamped now in `frame_id`.
        pub fn now(frame_id: &str) -> Self {
            Self {
                stamp: Time::now(),
                frame_id: frame_id.to_string(),
            }
        }
    }

    impl ColorRGBA {
        /// An opaque or translucent colour.
        pub fn rgba(r: f32, g: f32, b: f32, a: f32) -> Self {
            Self { r, g, b, a }
        }
    }
}

/// `geometry_msgs`
pub mod geometry_msgs {
    use super::std_msgs::Header;
    crate::ros_message! {
        "geometry_msgs/msg/Point" => pub struct Point {
            x: f64 = "double",
            y: f64 = "double",
            z: f64 = "double",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/Vector3" => pub struct Vector3 {
            x: f64 = "double",
            y: f64 = "double",
            z: f64 = "double",
        }
    }
    crate::ros_message! {
        @custom_default
        /// A rotation as a unit quaternion (default: identity, as rosidl's).
        "geometry_msgs/msg/Quaternion" => pub struct Quaternion {
            x: f64 = "double",
            y: f64 = "double",
            z: f64 = "double",
            w: f64 = "double",
        }
    }
    impl Default for Quaternion {
        fn default() -> Self {
            Self {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/Pose" => pub struct Pose {
            position: Point = "geometry_msgs/Point",
            orientation: Quaternion = "geometry_msgs/Quaternion",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/PoseStamped" => pub struct PoseStamped {
            header: Header = "std_msgs/Header",
            pose: Pose = "geometry_msgs/Pose",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/PoseArray" => pub struct PoseArray {
            header: Header = "std_msgs/Header",
            poses: Vec<Pose> = "sequence<geometry_msgs/Pose>",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/Transform" => pub struct Transform {
            translation: Vector3 = "geometry_msgs/Vector3",
            rotation: Quaternion = "geometry_msgs/Quaternion",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/Twist" => pub struct Twist {
            linear: Vector3 = "geometry_msgs/Vector3",
            angular: Vector3 = "geometry_msgs/Vector3",
        }
    }
    crate::ros_message! {
        "geometry_msgs/msg/TransformStamped" => pub struct TransformStamped {
            header: Header = "std_msgs/Header",
            child_frame_id: String = "string",
            transform: Transform = "geometry_msgs/Transform",
        }
    }
}

/// `sensor_msgs`
pub mod sensor_msgs {
    use super::std_msgs::Header;
    crate::ros_message! {
        /// An uncompressed image (REP-117/118 for depth: 32FC1 metres, NaN = no return).
        "sensor_msgs/msg/Image" => pub struct Image {
            header: Header = "std_msgs/Header",
            height: u32 = "uint32",
            width: u32 = "uint32",
            encoding: String = "string",
            is_bigendian: u8 = "uint8",
            step: u32 = "uint32",
            #[serde(with = "serde_bytes")]
            data: Vec<u8> = "sequence<uint8>",
        }
    }
    crate::ros_message! {
        "sensor_msgs/msg/CompressedImage" => pub struct CompressedImage {
            header: Header = "std_msgs/Header",
            format: String = "string",
            #[serde(with = "serde_bytes")]
            data: Vec<u8> = "sequence<uint8>",
        }
    }
    crate::ros_message! {
        /// The state of a set of joints (rad, rad/s, N m for revolute ones).
        "sensor_msgs/msg/JointState" => pub struct JointState {
            header: Header = "std_msgs/Header",
            name: Vec<String> = "sequence<string>",
            position: Vec<f64> = "sequence<double>",
            velocity: Vec<f64> = "sequence<double>",
            effort: Vec<f64> = "sequence<double>",
        }
    }
    crate::ros_message! {
        "sensor_msgs/msg/PointField" => pub struct PointField {
            name: String = "string",
            offset: u32 = "uint32",
            datatype: u8 = "uint8",
            count: u32 = "uint32",
        }
    }
    impl PointField {
        pub const INT8: u8 = 1;
        pub const UINT8: u8 = 2;
        pub const INT16: u8 = 3;
        pub const UINT16: u8 = 4;
        pub const INT32: u8 = 5;
        pub const UINT32: u8 = 6;
        pub const FLOAT32: u8 = 7;
        pub const FLOAT64: u8 = 8;
    }
    crate::ros_message! {
        "sensor_msgs/msg/PointCloud2" => pub struct PointCloud2 {
            header: Header = "std_msgs/Header",
            height: u32 = "uint32",
            width: u32 = "uint32",
            fields: Vec<PointField> = "sequence<sensor_msgs/PointField>",
            is_bigendian: bool = "boolean",
            point_step: u32 = "uint32",
            row_step: u32 = "uint32",
            #[serde(with = "serde_bytes")]
            data: Vec<u8> = "sequence<uint8>",
            is_dense: bool = "boolean",
        }
    }
}

/// `trajectory_msgs`
pub mod trajectory_msgs {
    use super::builtin_interfaces::Duration;
    use super::geometry_msgs::{Transform, Twist};
    use super::std_msgs::Header;
    crate::ros_message! {
        /// One point of a joint trajectory: per joint, in the order of the
        /// trajectory's `joint_names` (empty arrays: not given).
        "trajectory_msgs/msg/JointTrajectoryPoint" => pub struct JointTrajectoryPoint {
            positions: Vec<f64> = "sequence<double>",
            velocities: Vec<f64> = "sequence<double>",
            accelerations: Vec<f64> = "sequence<double>",
            effort: Vec<f64> = "sequence<double>",
            time_from_start: Duration = "builtin_interfaces/Duration",
        }
    }
    crate::ros_message! {
        /// A joint trajectory: points timed from `header.stamp` (zero: now).
        "trajectory_msgs/msg/JointTrajectory" => pub struct JointTrajectory {
            header: Header = "std_msgs/Header",
            joint_names: Vec<String> = "sequence<string>",
            points: Vec<JointTrajectoryPoint> = "sequence<trajectory_msgs/JointTrajectoryPoint>",
        }
    }
    crate::ros_message! {
        "trajectory_msgs/msg/MultiDOFJointTrajectoryPoint" => pub struct MultiDOFJointTrajectoryPoint {
            transforms: Vec<Transform> = "sequence<geometry_msgs/Transform>",
            velocities: Vec<Twist> = "sequence<geometry_msgs/Twist>",
            accelerations: Vec<Twist> = "sequence<geometry_msgs/Twist>",
            time_from_start: Duration = "builtin_interfaces/Duration",
        }
    }
    crate::ros_message! {
        "trajectory_msgs/msg/MultiDOFJointTrajectory" => pub struct MultiDOFJointTrajectory {
            header: Header = "std_msgs/Header",
            joint_names: Vec<String> = "sequence<string>",
            points: Vec<MultiDOFJointTrajectoryPoint> = "sequence<trajectory_msgs/MultiDOFJointTrajectoryPoint>",
        }
    }
}

/// `control_msgs` (the `FollowJointTrajectory` action of arm drivers and
/// ros2_control's `joint_trajectory_controller`, and its tolerances).
pub mod control_msgs {
    use super::builtin_interfaces::Duration;
    use super::std_msgs::Header;
    use super::trajectory_msgs::{
        JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory,
        MultiDOFJointTrajectoryPoint,
    };
    crate::ros_message! {
        /// How far a joint may be from its trajectory: 0 leaves the
        /// controller's default, a negative value means no limit.
        "control_msgs/msg/JointTolerance" => pub struct JointTolerance {
            name: String = "string",
            position: f64 = "double",
            velocity: f64 = "double",
            acceleration: f64 = "double",
        }
    }
    crate::ros_message! {
        "control_msgs/msg/JointComponentTolerance" => pub struct JointComponentTolerance {
            joint_name: String = "string",
            component: u16 = "uint16",
            position: f64 = "double",
            velocity: f64 = "double",
            acceleration: f64 = "double",
        }
    }
    impl JointComponentTolerance {
        pub const X_AXIS: u16 = 1;
        pub const Y_AXIS: u16 = 2;
        pub const Z_AXIS: u16 = 3;
        pub const TRANSLATION: u16 = 4;
        pub const ROTATION: u16 = 5;
    }
    crate::ros_message! {
        "control_msgs/action/FollowJointTrajectory_Goal" => pub struct FollowJointTrajectoryGoal {
            trajectory: JointTrajectory = "trajectory_msgs/JointTrajectory",
            multi_dof_trajectory: MultiDOFJointTrajectory = "trajectory_msgs/MultiDOFJointTrajectory",
            path_tolerance: Vec<JointTolerance> = "sequence<control_msgs/JointTolerance>",
            component_path_tolerance: Vec<JointComponentTolerance> = "sequence<control_msgs/JointComponentTolerance>",
            goal_tolerance: Vec<JointTolerance> = "sequence<control_msgs/JointTolerance>",
            component_goal_tolerance: Vec<JointComponentTolerance> = "sequence<control_msgs/JointComponentTolerance>",
            goal_time_tolerance: Duration = "builtin_interfaces/Duration",
        }
    }
    crate::ros_message! {
        "control_msgs/action/FollowJointTrajectory_Result" => pub struct FollowJointTrajectoryResult {
            error_code: i32 = "int32",
            error_string: String = "string",
        }
    }
    impl FollowJointTrajectoryResult {
        pub const SUCCESSFUL: i32 = 0;
        pub const INVALID_GOAL: i32 = -1;
        pub const INVALID_JOINTS: i32 = -2;
        pub const OLD_HEADER_TIMESTAMP: i32 = -3;
        pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
        pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
    }
    crate::ros_message! {
        "control_msgs/action/FollowJointTrajectory_Feedback" => pub struct FollowJointTrajectoryFeedback {
            header: Header = "std_msgs/Header",
            joint_names: Vec<String> = "sequence<string>",
            desired: JointTrajectoryPoint = "trajectory_msgs/JointTrajectoryPoint",
            actual: JointTrajectoryPoint = "trajectory_msgs/JointTrajectoryPoint",
            error: JointTrajectoryPoint = "trajectory_msgs/JointTrajectoryPoint",
            multi_dof_joint_names: Vec<String> = "sequence<string>",
            multi_dof_desired: MultiDOFJointTrajectoryPoint = "trajectory_msgs/MultiDOFJointTrajectoryPoint",
            multi_dof_actual: MultiDOFJointTrajectoryPoint = "trajectory_msgs/MultiDOFJointTrajectoryPoint",
            multi_dof_error: MultiDOFJointTrajectoryPoint = "trajectory_msgs/MultiDOFJointTrajectoryPoint",
        }
    }
    crate::ros_action!(
        "control_msgs",
        FollowJointTrajectory,
        FollowJointTrajectoryGoal,
        FollowJointTrajectoryResult,
        FollowJointTrajectoryFeedback
    );
}

/// `visualization_msgs`
pub mod visualization_msgs {
    use super::builtin_interfaces::Duration;
    use super::geometry_msgs::{Point, Pose, Vector3};
    use super::sensor_msgs::CompressedImage;
    use super::std_msgs::{ColorRGBA, Header};
    crate::ros_message! {
        "visualization_msgs/msg/UVCoordinate" => pub struct UVCoordinate {
            u: f32 = "float",
            v: f32 = "float",
        }
    }
    crate::ros_message! {
        "visualization_msgs/msg/MeshFile" => pub struct MeshFile {
            filename: String = "string",
            #[serde(with = "serde_bytes")]
            data: Vec<u8> = "sequence<uint8>",
        }
    }
    crate::ros_message! {
        /// An RViz marker.
        "visualization_msgs/msg/Marker" => pub struct Marker {
            header: Header = "std_msgs/Header",
            ns: String = "string",
            id: i32 = "int32",
            r#type: i32 = "int32",
            action: i32 = "int32",
            pose: Pose = "geometry_msgs/Pose",
            scale: Vector3 = "geometry_msgs/Vector3",
            color: ColorRGBA = "std_msgs/ColorRGBA",
            lifetime: Duration = "builtin_interfaces/Duration",
            frame_locked: bool = "boolean",
            points: Vec<Point> = "sequence<geometry_msgs/Point>",
            colors: Vec<ColorRGBA> = "sequence<std_msgs/ColorRGBA>",
            texture_resource: String = "string",
            texture: CompressedImage = "sensor_msgs/CompressedImage",
            uv_coordinates: Vec<UVCoordinate> = "sequence<visualization_msgs/UVCoordinate>",
            text: String = "string",
            mesh_resource: String = "string",
            mesh_file: MeshFile = "visualization_msgs/MeshFile",
            mesh_use_embedded_materials: bool = "boolean",
        }
    }
    impl Marker {
        pub const ARROW: i32 = 0;
        pub const CUBE: i32 = 1;
        pub const SPHERE: i32 = 2;
        pub const CYLINDER: i32 = 3;
        pub const LINE_STRIP: i32 = 4;
        pub const LINE_LIST: i32 = 5;
        pub const CUBE_LIST: i32 = 6;
        pub const SPHERE_LIST: i32 = 7;
        pub const POINTS: i32 = 8;
        pub const TEXT_VIEW_FACING: i32 = 9;
        pub const MESH_RESOURCE: i32 = 10;
        pub const TRIANGLE_LIST: i32 = 11;
        pub const ARROW_STRIP: i32 = 12;
        pub const ADD: i32 = 0;
        pub const MODIFY: i32 = 0;
        pub const DELETE: i32 = 2;
        pub const DELETEALL: i32 = 3;
    }
    crate::ros_message! {
        "visualization_msgs/msg/MarkerArray" => pub struct MarkerArray {
            markers: Vec<Marker> = "sequence<visualization_msgs/Marker>",
        }
    }
}

/// `tf2_msgs`
pub mod tf2_msgs {
    use super::geometry_msgs::TransformStamped;
    crate::ros_message! {
        /// The message of `/tf` and `/tf_static`.
        "tf2_msgs/msg/TFMessage" => pub struct TFMessage {
            transforms: Vec<TransformStamped> = "sequence<geometry_msgs/TransformStamped>",
        }
    }
}

/// `rosgraph_msgs`
pub mod rosgraph_msgs {
    use super::builtin_interfaces::Time;
    crate::ros_message! {
        /// The message of `/clock`: the simulated time.
        "rosgraph_msgs/msg/Clock" => pub struct Clock {
            clock: Time = "builtin_interfaces/Time",
        }
    }
}

/// `diagnostic_msgs`
pub mod diagnostic_msgs {
    use super::std_msgs::Header;
    crate::ros_message! {
        "diagnostic_msgs/msg/KeyValue" => pub struct KeyValue {
            key: String = "string",
            value: String = "string",
        }
    }
    crate::ros_message! {
        "diagnostic_msgs/msg/DiagnosticStatus" => pub struct DiagnosticStatus {
            level: u8 = "octet",
            name: String = "string",
            message: String = "string",
            hardware_id: String = "string",
            values: Vec<KeyValue> = "sequence<diagnostic_msgs/KeyValue>",
        }
    }
    impl DiagnosticStatus {
        pub const OK: u8 = 0;
        pub const WARN: u8 = 1;
        pub const ERROR: u8 = 2;
        pub const STALE: u8 = 3;
    }
    crate::ros_message! {
        "diagnostic_msgs/msg/DiagnosticArray" => pub struct DiagnosticArray {
            header: Header = "std_msgs/Header",
            status: Vec<DiagnosticStatus> = "sequence<diagnostic_msgs/DiagnosticStatus>",
        }
    }
}

/// Schemas of all hand-written standard mirrors.
pub(crate) fn schemas() -> Vec<TypeSchema> {
    vec![
        schema_of::<builtin_interfaces::Time>(),
        schema_of::<builtin_interfaces::Duration>(),
        schema_of::<std_msgs::Header>(),
        schema_of::<std_msgs::ColorRGBA>(),
        schema_of::<std_msgs::StringMsg>(),
        schema_of::<geometry_msgs::Point>(),
        schema_of::<geometry_msgs::Vector3>(),
        schema_of::<geometry_msgs::Quaternion>(),
        schema_of::<geometry_msgs::Pose>(),
        schema_of::<geometry_msgs::PoseStamped>(),
        schema_of::<geometry_msgs::PoseArray>(),
        schema_of::<geometry_msgs::Transform>(),
        schema_of::<geometry_msgs::TransformStamped>(),
        schema_of::<geometry_msgs::Twist>(),
        schema_of::<sensor_msgs::JointState>(),
        schema_of::<trajectory_msgs::JointTrajectoryPoint>(),
        schema_of::<trajectory_msgs::JointTrajectory>(),
        schema_of::<trajectory_msgs::MultiDOFJointTrajectoryPoint>(),
        schema_of::<trajectory_msgs::MultiDOFJointTrajectory>(),
        schema_of::<control_msgs::JointTolerance>(),
        schema_of::<control_msgs::JointComponentTolerance>(),
        schema_of::<control_msgs::FollowJointTrajectoryGoal>(),
        schema_of::<control_msgs::FollowJointTrajectoryResult>(),
        schema_of::<control_msgs::FollowJointTrajectoryFeedback>(),
        schema_of::<sensor_msgs::Image>(),
        schema_of::<sensor_msgs::CompressedImage>(),
        schema_of::<sensor_msgs::PointField>(),
        schema_of::<sensor_msgs::PointCloud2>(),
        schema_of::<visualization_msgs::UVCoordinate>(),
        schema_of::<visualization_msgs::MeshFile>(),
        schema_of::<visualization_msgs::Marker>(),
        schema_of::<visualization_msgs::MarkerArray>(),
        schema_of::<tf2_msgs::TFMessage>(),
        schema_of::<diagnostic_msgs::KeyValue>(),
        schema_of::<diagnostic_msgs::DiagnosticStatus>(),
        schema_of::<diagnostic_msgs::DiagnosticArray>(),
    ]
}
