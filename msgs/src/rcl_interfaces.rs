//! `rcl_interfaces`: the `/rosout` log line; parameters, their descriptors and events, and the
//! request and reply types of the six parameter services
//! (`~/get_parameters`, `~/get_parameter_types`, `~/set_parameters`,
//! `~/set_parameters_atomically`, `~/list_parameters`,
//! `~/describe_parameters`), laid out as Jazzy's `.msg`/`.srv` files.
//!
//! ros2-client has its own copies, but serves them only with the Enhanced
//! service mapping (docs/dev/ros2-client-notes.md, "Parameters"); the nodes serve these with the one
//! rmw_cyclonedds_cpp uses, so they are defined once here.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_type;

/// `rcl_interfaces/msg/ParameterType` constants (the message itself only
/// carries them).
pub mod parameter_type {
    /// Unset (or deleted).
    pub const NOT_SET: u8 = 0;
    /// `bool`.
    pub const BOOL: u8 = 1;
    /// `int64`.
    pub const INTEGER: u8 = 2;
    /// `float64`.
    pub const DOUBLE: u8 = 3;
    /// `string`.
    pub const STRING: u8 = 4;
    /// `byte[]`.
    pub const BYTE_ARRAY: u8 = 5;
    /// `bool[]`.
    pub const BOOL_ARRAY: u8 = 6;
    /// `int64[]`.
    pub const INTEGER_ARRAY: u8 = 7;
    /// `float64[]`.
    pub const DOUBLE_ARRAY: u8 = 8;
    /// `string[]`.
    pub const STRING_ARRAY: u8 = 9;
}

/// `rcl_interfaces/msg/ParameterValue`: the type and one filled field.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    /// One of [`parameter_type`].
    #[serde(rename = "type")]
    pub type_: u8,
    /// For `BOOL`.
    pub bool_value: bool,
    /// For `INTEGER`.
    pub integer_value: i64,
    /// For `DOUBLE`.
    pub double_value: f64,
    /// For `STRING`.
    pub string_value: String,
    /// For `BYTE_ARRAY`.
    pub byte_array_value: Vec<u8>,
    /// For `BOOL_ARRAY`.
    pub bool_array_value: Vec<bool>,
    /// For `INTEGER_ARRAY`.
    pub integer_array_value: Vec<i64>,
    /// For `DOUBLE_ARRAY`.
    pub double_array_value: Vec<f64>,
    /// For `STRING_ARRAY`.
    pub string_array_value: Vec<String>,
}
ros_type!(ParameterValue, "rcl_interfaces", "ParameterValue");

/// `rcl_interfaces/msg/Parameter`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Full (dotted) name.
    pub name: String,
    /// Value.
    pub value: ParameterValue,
}
ros_type!(Parameter, "rcl_interfaces", "Parameter");

/// `rcl_interfaces/msg/FloatingPointRange`: `[from_value, to_value]`, step 0 = any.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatingPointRange {
    /// Lowest value.
    pub from_value: f64,
    /// Highest value.
    pub to_value: f64,
    /// Step (0: continuous).
    pub step: f64,
}
ros_type!(FloatingPointRange, "rcl_interfaces", "FloatingPointRange");

/// `rcl_interfaces/msg/IntegerRange`: `[from_value, to_value]`, step 0 = any.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct IntegerRange {
    /// Lowest value.
    pub from_value: i64,
    /// Highest value.
    pub to_value: i64,
    /// Step (0: any integer).
    pub step: u64,
}
ros_type!(IntegerRange, "rcl_interfaces", "IntegerRange");

/// `rcl_interfaces/msg/ParameterDescriptor`. The ranges are bounded
/// sequences of at most one element (`FloatingPointRange[<=1]`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterDescriptor {
    /// Name.
    pub name: String,
    /// One of [`parameter_type`].
    #[serde(rename = "type")]
    pub type_: u8,
    /// What it is (unit, source).
    pub description: String,
    /// Rules not expressed by the range (open bounds, choices, cross-key rules).
    pub additional_constraints: String,
    /// Cannot be changed after start-up.
    pub read_only: bool,
    /// May change type.
    pub dynamic_typing: bool,
    /// The range of a double.
    pub floating_point_range: Vec<FloatingPointRange>,
    /// The range of an integer.
    pub integer_range: Vec<IntegerRange>,
}
ros_type!(ParameterDescriptor, "rcl_interfaces", "ParameterDescriptor");

/// `rcl_interfaces/msg/SetParametersResult`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SetParametersResult {
    /// Whether the set was applied.
    pub successful: bool,
    /// Why not.
    pub reason: String,
}
ros_type!(SetParametersResult, "rcl_interfaces", "SetParametersResult");

/// `rcl_interfaces/msg/ListParametersResult`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ListParametersResult {
    /// Names found.
    pub names: Vec<String>,
    /// Their prefixes (the part before the last `.`).
    pub prefixes: Vec<String>,
}
ros_type!(
    ListParametersResult,
    "rcl_interfaces",
    "ListParametersResult"
);

/// `rcl_interfaces/msg/ParameterEvent`, on `/parameter_events`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterEvent {
    /// When.
    pub stamp: Time,
    /// Fully qualified node name.
    pub node: String,
    /// Declared.
    pub new_parameters: Vec<Parameter>,
    /// Changed.
    pub changed_parameters: Vec<Parameter>,
    /// Undeclared.
    pub deleted_parameters: Vec<Parameter>,
}
ros_type!(ParameterEvent, "rcl_interfaces", "ParameterEvent");

/// `rcl_interfaces/msg/Log`: one log line on `/rosout` (ros2-client
/// publishes it with its own struct; this one reads it back).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Log {
    /// When the line was logged.
    pub stamp: Time,
    /// Severity: 10 debug, 20 info, 30 warn, 40 error, 50 fatal.
    pub level: u8,
    /// Logger name (rclcpp: the node name, namespace dotted).
    pub name: String,
    /// The message.
    pub msg: String,
    /// Source file.
    pub file: String,
    /// Function.
    pub function: String,
    /// Source line.
    pub line: u32,
}
ros_type!(Log, "rcl_interfaces", "Log");

/// A service's request and reply, with the service's ROS name.
pub trait RosService {
    /// ROS package.
    const PACKAGE: &'static str;
    /// Service name inside the package.
    const NAME: &'static str;
    /// Request type.
    type Request: ros2_client::Message;
    /// Reply type.
    type Response: ros2_client::Message;
}

/// Declares a service's request and reply types.
macro_rules! service {
    ($srv:ident, $name:literal, $req:ident { $($rf:ident : $rt:ty),* $(,)? }, $resp:ident { $($pf:ident : $pt:ty),* $(,)? }) => {
        #[doc = concat!("`rcl_interfaces/srv/", $name, "` request.")]
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        pub struct $req {
            $(#[doc = concat!("`", stringify!($rf), "`.")] pub $rf: $rt,)*
        }
        #[doc = concat!("`rcl_interfaces/srv/", $name, "` reply.")]
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        pub struct $resp {
            $(#[doc = concat!("`", stringify!($pf), "`.")] pub $pf: $pt,)*
        }
        impl ::ros2_client::Message for $req {}
        impl ::ros2_client::Message for $resp {}
        #[doc = concat!("`rcl_interfaces/srv/", $name, "`.")]
        #[derive(Debug, Clone, Copy)]
        pub struct $srv;
        impl RosService for $srv {
            const PACKAGE: &'static str = "rcl_interfaces";
            const NAME: &'static str = $name;
            type Request = $req;
            type Response = $resp;
        }
    };
}

service!(
    GetParameters,
    "GetParameters",
    GetParametersRequest { names: Vec<String> },
    GetParametersResponse { values: Vec<ParameterValue> }
);
service!(
    GetParameterTypes,
    "GetParameterTypes",
    GetParameterTypesRequest { names: Vec<String> },
    GetParameterTypesResponse { types: Vec<u8> }
);
service!(
    SetParameters,
    "SetParameters",
    SetParametersRequest { parameters: Vec<Parameter> },
    SetParametersResponse { results: Vec<SetParametersResult> }
);
service!(
    SetParametersAtomically,
    "SetParametersAtomically",
    SetParametersAtomicallyRequest { parameters: Vec<Parameter> },
    SetParametersAtomicallyResponse { result: SetParametersResult }
);
service!(
    ListParameters,
    "ListParameters",
    ListParametersRequest { prefixes: Vec<String>, depth: u64 },
    ListParametersResponse { result: ListParametersResult }
);
service!(
    DescribeParameters,
    "DescribeParameters",
    DescribeParametersRequest { names: Vec<String> },
    DescribeParametersResponse { descriptors: Vec<ParameterDescriptor> }
);

/// `ListParameters` depth meaning "all levels".
pub const DEPTH_RECURSIVE: u64 = 0;
