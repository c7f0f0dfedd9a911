//! ROS 2 Jazzy message types for the wheel-loader nodes, as plain serde
//! structs whose CDR bytes are identical to what rclcpp/rmw_cyclonedds put
//! on the wire.
//!
//! Every struct is laid out field for field, in `.msg` order and with the
//! `.msg` field names, because CDR (XCDR1, as ROS 2 uses it) is positional:
//! the bytes are the fields in declaration order with natural alignment and
//! nothing else. Fixed arrays (`float64[36]`, `float64[9]`) are Rust arrays
//! and go out without a length; unbounded ones (`float64[]`, `string[]`) are
//! `Vec`s and get a `uint32` count. The 4-byte encapsulation header
//! (`00 01 00 00`) belongs to the DDS layer, not to these types. The tests
//! check each type against bytes made by two independent CDR implementations
//! (see `tests/gen_cdr_vectors.py`).
//!
//! Modules are named after the ROS packages (`geometry_msgs::Twist` is
//! `geometry_msgs/msg/Twist`), and [`RosType`] gives each struct's package
//! and type name for `ros2_client::MessageTypeName`.
//!
//! # What this crate must not depend on
//!
//! Nothing of the machine: not the model, the controller, the simulator nor
//! the parameters. It is the wire contract between nodes (and with ROS tools
//! such as `ros2 topic echo` or rosbag), so it depends only on `serde`,
//! `serde-big-array`, `ros2-client` (for the [`ros2_client::Message`]
//! trait and `MessageTypeName`) and `wl-attitude` (tf2's quaternion
//! formulas, `std` only, which the simulator shares so that it reads a grade
//! with the bits a node decodes from a quaternion). It opens no DDS
//! participant and does no I/O.
//!
//! # Example
//!
//! ```
//! use wl_msgs::builtin_interfaces::Time;
//! use wl_msgs::geometry_msgs::{Twist, TwistStamped, Vector3};
//! use wl_msgs::std_msgs::Header;
//! use wl_msgs::RosType;
//!
//! let cmd = TwistStamped {
//!     header: Header::new(Time::from_secs_f64(12.25), "base_link"),
//!     twist: Twist {
//!         linear: Vector3 { x: 1.5, y: 0.0, z: 0.0 },
//!         ..Twist::default()
//!     },
//! };
//! assert_eq!(cmd.header.stamp, Time::new(12, 250_000_000));
//!
//! // The name a node gives ros2-client when it creates the topic.
//! let type_name = TwistStamped::message_type_name();
//! assert_eq!(type_name.package_name(), "geometry_msgs");
//! assert_eq!(type_name.type_name(), "TwistStamped");
//! assert_eq!(type_name.dds_msg_type(), "geometry_msgs::msg::dds_::TwistStamped_");
//! ```

#![deny(missing_docs)]

use ros2_client::MessageTypeName;

pub mod builtin_interfaces;
pub mod definitions;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rcl_interfaces;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod topics;

/// The ROS interface name of a message type, so that a node can name the
/// topic type without spelling strings at each call site.
///
/// `PACKAGE` and `NAME` are exactly the parts of `PACKAGE/msg/NAME`.
pub trait RosType: ros2_client::Message {
    /// ROS package, e.g. `"geometry_msgs"`.
    const PACKAGE: &'static str;
    /// Message type name inside the package, e.g. `"Twist"`.
    const NAME: &'static str;

    /// The `ros2_client` name for creating topics of this type.
    fn message_type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// `PACKAGE/msg/NAME`, the form ROS tools print (`ros2 topic info`).
    fn ros_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

/// Implements [`ros2_client::Message`] and [`RosType`] for a struct, so the
/// two can never be forgotten separately.
macro_rules! ros_type {
    ($ty:ty, $package:literal, $name:literal) => {
        impl ::ros2_client::Message for $ty {}
        impl $crate::RosType for $ty {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_type;
