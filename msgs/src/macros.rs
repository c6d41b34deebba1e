//! The one macro that defines every mirrored ROS type, generated or
//! hand-written: the wire struct (fields in .msg order), its
//! [`RosType`](crate::RosType) schema, [`Sample`](crate::Sample) and
//! `Default` (rosidl's defaults: zeros, empty strings and sequences).

/// Defines a ROS message mirror. `@custom_default` leaves `Default` to the
/// caller (for types whose rosidl default is not all-zero, such as
/// `geometry_msgs/Quaternion` with w = 1).
#[macro_export]
macro_rules! ros_message {
    (
        $(#[$meta:meta])*
        $ros_name:literal => pub struct $name:ident {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty = $rosty:literal ),* $(,)?
        }
    ) => {
        $crate::ros_message! { @custom_default $(#[$meta])* $ros_name => pub struct $name {
            $( $(#[$fmeta])* $field : $ty = $rosty ),*
        } }
        impl ::core::default::Default for $name {
            fn default() -> Self {
                Self { $( $field: ::core::default::Default::default(), )* }
            }
        }
    };
    (
        @custom_default
        $(#[$meta:meta])*
        $ros_name:literal => pub struct $name:ident {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty = $rosty:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }
        impl ::ros2_client::Message for $name {}
        impl $crate::RosType for $name {
            const ROS_NAME: &'static str = $ros_name;
            fn fields() -> &'static [$crate::Field] {
                &[ $( $crate::Field { rust_name: stringify!($field), ros_type: $rosty } ),* ]
            }
        }
        impl $crate::Sample for $name {
            #[allow(unused_assignments, unused_variables, unused_mut)]
            fn sample(seed: u64) -> Self {
                let mut k = 0u64;
                Self {
                    $( $field: { k += 1; <$ty as $crate::Sample>::sample($crate::child_seed(seed, k)) }, )*
                }
            }
        }
    };
}

/// Defines a ROS service: the request/response mirrors are defined
/// separately; this ties them to the service name.
#[macro_export]
macro_rules! ros_service {
    ($package:literal, $name:ident, $req:ty, $resp:ty) => {
        #[doc = concat!("The `", $package, "/srv/", stringify!($name), "` service.")]
        #[derive(Debug, Clone, Copy)]
        pub struct $name;
        impl $crate::RosService for $name {
            type Request = $req;
            type Response = $resp;
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = stringify!($name);
        }
    };
}

/// Defines a ROS action: ties goal, result and feedback to the action name.
#[macro_export]
macro_rules! ros_action {
    ($package:literal, $name:ident, $goal:ty, $result:ty, $feedback:ty) => {
        #[doc = concat!("The `", $package, "/action/", stringify!($name), "` action.")]
        #[derive(Debug, Clone, Copy)]
        pub struct $name;
        impl $crate::RosAction for $name {
            type Goal = $goal;
            type Result = $result;
            type Feedback = $feedback;
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = stringify!($name);
        }
    };
}
