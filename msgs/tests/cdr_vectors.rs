//! Every message type against CDR bytes made by independent implementations.
//!
//! The vectors below come from `gen_cdr_vectors.py` (rosbags 0.11.9 and
//! cyclonedds-python 11.0.1, which agree byte for byte; see the script for
//! how to run it). The samples built here must match the script's samples
//! value for value. For each type the test checks, with cdr-encoding (the
//! codec RustDDS uses), that our serialization equals the bytes after the
//! 4-byte encapsulation header, that deserializing the bytes gives back the
//! sample and consumes all of them, and that `RosType` names the same type
//! as the vector.

use std::fmt::Debug;

use byteorder::LittleEndian;
use wl_msgs::builtin_interfaces::{Duration, Time};
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::geometry_msgs::{
    Accel, Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistStamped,
    TwistWithCovariance, Vector3,
};
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::rcl_interfaces::*;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::sensor_msgs::{Imu, JointState};
use wl_msgs::std_msgs::{
    Float64, Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout,
};
use wl_msgs::RosType;

/// One generated vector: the ROS type and its CDR bytes, header included.
pub struct Vector {
    type_name: &'static str,
    hex: &'static str,
}

/// XCDR1 ("CDR_LE"), options 0: what the generators (and ROS 2) write.
const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

fn unhex(hex: &str) -> Vec<u8> {
    assert!(hex.len().is_multiple_of(2), "odd hex length");
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).expect("hex digit"))
        .collect()
}

/// The payload of a vector, after checking its encapsulation header.
fn payload(v: &Vector) -> Vec<u8> {
    let bytes = unhex(v.hex);
    assert_eq!(bytes[..4], ENCAPSULATION_CDR_LE, "{}", v.type_name);
    bytes[4..].to_vec()
}

fn check<T: RosType + PartialEq + Debug>(v: &Vector, sample: &T) {
    assert_eq!(T::ros_name(), v.type_name, "RosType names another type");
    check_bytes(v, sample);
}

/// A service's request or reply: `S`'s name with the `_Request`/`_Response` suffix.
fn check_srv<
    S: RosService,
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + Debug,
>(
    v: &Vector,
    part: &str,
    sample: &T,
) {
    assert_eq!(
        format!("{}/srv/{}_{part}", S::PACKAGE, S::NAME),
        v.type_name,
        "RosService names another type"
    );
    check_bytes(v, sample);
}

fn check_bytes<T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + Debug>(
    v: &Vector,
    sample: &T,
) {
    let expected = payload(v);

    let ours = cdr_encoding::to_vec::<T, LittleEndian>(sample).expect("serialize");
    assert_eq!(
        hex(&ours),
        hex(&expected),
        "{}: our bytes differ from the reference",
        v.type_name
    );

    let (decoded, consumed) =
        cdr_encoding::from_bytes::<T, LittleEndian>(&expected).expect("deserialize");
    assert_eq!(&decoded, sample, "{}: decoded value differs", v.type_name);
    assert_eq!(consumed, expected.len(), "{}: bytes left over", v.type_name);
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

// ---- samples, the same as SAMPLES in gen_cdr_vectors.py -------------------

fn stamp() -> Time {
    Time::new(1_700_000_123, 456_789_012)
}

fn hdr_base() -> Header {
    Header::new(stamp(), "base_link")
}

fn hdr_odom() -> Header {
    Header::new(Time::new(42, 7), "odom")
}

fn hdr_map() -> Header {
    Header::new(Time::new(-5, 999_999_999), "map")
}

fn pose() -> Pose {
    Pose {
        position: Point::new(12.5, -3.25, 0.1),
        orientation: Quaternion {
            x: 0.0,
            y: 0.198_669_330_795_061_22,
            z: 0.0,
            w: 0.980_066_577_841_241_6,
        },
    }
}

fn twist() -> Twist {
    Twist {
        linear: Vector3::new(2.75, -0.0, 1e-9),
        angular: Vector3::new(-0.125, 0.3, -7.0),
    }
}

fn cov36() -> [f64; 36] {
    std::array::from_fn(|i| i as f64 * 0.5 - 3.0)
}

fn cov36_b() -> [f64; 36] {
    std::array::from_fn(|i| (i * i) as f64 - 100.0)
}

fn cov9(k: f64) -> [f64; 9] {
    std::array::from_fn(|i| k * (i + 1) as f64)
}

fn status_warn() -> DiagnosticStatus {
    DiagnosticStatus {
        level: DiagnosticStatus::WARN,
        name: "wl_drive: hydrostat".into(),
        message: "pressure high".into(),
        hardware_id: String::new(),
        values: vec![
            KeyValue::new("p_bar", "312.5"),
            KeyValue::new("mode", "cruise"),
        ],
    }
}

fn status_stale() -> DiagnosticStatus {
    DiagnosticStatus {
        level: DiagnosticStatus::STALE,
        name: "imu".into(),
        message: "no data".into(),
        hardware_id: "imu0".into(),
        values: vec![],
    }
}

fn dim_rows() -> MultiArrayDimension {
    MultiArrayDimension {
        label: "rows".into(),
        size: 2,
        stride: 6,
    }
}

fn layout() -> MultiArrayLayout {
    MultiArrayLayout {
        dim: vec![
            dim_rows(),
            MultiArrayDimension {
                label: "cols".into(),
                size: 3,
                stride: 3,
            },
        ],
        data_offset: 7,
    }
}

// ---- one test per type ----------------------------------------------------

#[test]
fn time() {
    check(&vectors::TIME, &Time::new(-1_234_567, 987_654_321));
}

#[test]
fn duration() {
    check(&vectors::DURATION, &Duration::new(-3, 250_000_000));
}

#[test]
fn header() {
    check(&vectors::HEADER, &hdr_base());
}

#[test]
fn float64() {
    check(&vectors::FLOAT64, &Float64 { data: -12.375 });
}

#[test]
fn multi_array_dimension() {
    check(&vectors::MULTI_ARRAY_DIMENSION, &dim_rows());
}

#[test]
fn multi_array_layout() {
    check(&vectors::MULTI_ARRAY_LAYOUT, &layout());
}

#[test]
fn float64_multi_array() {
    let sample = Float64MultiArray {
        layout: layout(),
        data: vec![1.0, 2.5, -3.0, 4.125, 5.0, 6.75],
    };
    check(&vectors::FLOAT64_MULTI_ARRAY, &sample);
}

#[test]
fn vector3() {
    check(&vectors::VECTOR3, &Vector3::new(1.5, -2.25, 3.0e10));
}

#[test]
fn point() {
    check(&vectors::POINT, &Point::new(-0.5, 1e-3, 123.456));
}

#[test]
fn quaternion() {
    check(&vectors::QUATERNION, &pose().orientation);
    // The sample is a pure pitch of 0.4 rad.
    assert!((pose().orientation.pitch() - 0.4).abs() < 1e-15);
}

#[test]
fn pose_msg() {
    check(&vectors::POSE, &pose());
}

#[test]
fn pose_stamped() {
    let sample = PoseStamped {
        header: hdr_odom(),
        pose: pose(),
    };
    check(&vectors::POSE_STAMPED, &sample);
}

#[test]
fn pose_with_covariance() {
    let sample = PoseWithCovariance {
        pose: pose(),
        covariance: cov36(),
    };
    check(&vectors::POSE_WITH_COVARIANCE, &sample);
    // A fixed array: 7 doubles of pose + 36 doubles, no length word.
    assert_eq!(payload(&vectors::POSE_WITH_COVARIANCE).len(), (7 + 36) * 8);
}

#[test]
fn twist_msg() {
    check(&vectors::TWIST, &twist());
}

#[test]
fn twist_stamped() {
    let sample = TwistStamped {
        header: hdr_base(),
        twist: twist(),
    };
    check(&vectors::TWIST_STAMPED, &sample);
}

#[test]
fn twist_with_covariance() {
    let sample = TwistWithCovariance {
        twist: twist(),
        covariance: cov36_b(),
    };
    check(&vectors::TWIST_WITH_COVARIANCE, &sample);
}

#[test]
fn accel() {
    let sample = Accel {
        linear: Vector3::new(0.0, 0.0, -9.81),
        angular: Vector3::new(0.01, -0.02, 0.03),
    };
    check(&vectors::ACCEL, &sample);
}

#[test]
fn imu() {
    let sample = Imu {
        header: Header::new(stamp(), "imu_link"),
        orientation: pose().orientation,
        orientation_covariance: cov9(0.25),
        angular_velocity: Vector3::new(0.001, -0.002, 0.5),
        angular_velocity_covariance: cov9(-1.0),
        linear_acceleration: Vector3::new(0.3, 0.0, 9.80665),
        linear_acceleration_covariance: cov9(0.125),
    };
    check(&vectors::IMU, &sample);
}

#[test]
fn joint_state() {
    let sample = JointState {
        header: hdr_base(),
        name: vec!["boom".into(), "bucket_tilt".into(), "steer".into()],
        position: vec![0.1, -0.2, 0.3],
        velocity: vec![1.5],
        effort: vec![],
    };
    check(&vectors::JOINT_STATE, &sample);
}

#[test]
fn odometry() {
    let sample = Odometry {
        header: hdr_odom(),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: pose(),
            covariance: cov36(),
        },
        twist: TwistWithCovariance {
            twist: twist(),
            covariance: cov36_b(),
        },
    };
    check(&vectors::ODOMETRY, &sample);
}

#[test]
fn path() {
    let sample = Path {
        header: hdr_map(),
        poses: vec![
            PoseStamped {
                header: hdr_map(),
                pose: pose(),
            },
            PoseStamped {
                header: hdr_odom(),
                pose: pose(),
            },
        ],
    };
    check(&vectors::PATH, &sample);
}

#[test]
fn clock() {
    check(&vectors::CLOCK, &Clock { clock: stamp() });
}

#[test]
fn key_value() {
    check(&vectors::KEY_VALUE, &KeyValue::new("gear", "F2"));
}

#[test]
fn diagnostic_status() {
    check(&vectors::DIAGNOSTIC_STATUS, &status_warn());
}

#[test]
fn diagnostic_array() {
    let sample = DiagnosticArray {
        header: hdr_base(),
        status: vec![status_warn(), status_stale()],
    };
    check(&vectors::DIAGNOSTIC_ARRAY, &sample);
}

// ---- rcl_interfaces ------------------------------------------------------

fn pv_double() -> ParameterValue {
    ParameterValue {
        type_: parameter_type::DOUBLE,
        double_value: 0.7267,
        ..ParameterValue::default()
    }
}

fn pv_mixed() -> ParameterValue {
    ParameterValue {
        type_: parameter_type::STRING_ARRAY,
        bool_value: true,
        integer_value: -5,
        double_value: -1.5,
        string_value: "feedback_ff".into(),
        byte_array_value: vec![1, 255],
        bool_array_value: vec![true, false, true],
        integer_array_value: vec![7, -8],
        double_array_value: vec![0.5, 1e300],
        string_array_value: vec!["a".into(), "bc".into()],
    }
}

fn p_kp() -> Parameter {
    Parameter {
        name: "regions.low.kp_per_mps".into(),
        value: pv_double(),
    }
}

fn p_mode() -> Parameter {
    Parameter {
        name: "feed_forward".into(),
        value: pv_mixed(),
    }
}

fn desc() -> ParameterDescriptor {
    ParameterDescriptor {
        name: "regions.low.kp_per_mps".into(),
        type_: parameter_type::DOUBLE,
        description: "thesis Table 4 (stroke per m/s)".into(),
        floating_point_range: vec![FloatingPointRange {
            from_value: 0.0,
            to_value: 100.0,
            step: 0.0,
        }],
        ..ParameterDescriptor::default()
    }
}

fn desc_int() -> ParameterDescriptor {
    ParameterDescriptor {
        name: "seed".into(),
        type_: parameter_type::INTEGER,
        additional_constraints: "integer >= 0".into(),
        read_only: true,
        integer_range: vec![IntegerRange {
            from_value: 0,
            to_value: i64::MAX,
            step: 1,
        }],
        ..ParameterDescriptor::default()
    }
}

fn result_bad() -> SetParametersResult {
    SetParametersResult {
        successful: false,
        reason: "kp_per_mps = -1: must be in [0, 100]".into(),
    }
}

#[test]
fn rcl_interfaces_messages() {
    check(&vectors::PARAMETER_VALUE, &pv_mixed());
    check(&vectors::PARAMETER, &p_kp());
    check(
        &vectors::FLOATING_POINT_RANGE,
        &FloatingPointRange {
            from_value: -1.0,
            to_value: 1.0,
            step: 0.25,
        },
    );
    check(
        &vectors::INTEGER_RANGE,
        &IntegerRange {
            from_value: -3,
            to_value: 3,
            step: 2,
        },
    );
    check(&vectors::PARAMETER_DESCRIPTOR, &desc());
    check(&vectors::SET_PARAMETERS_RESULT, &result_bad());
    check(
        &vectors::LIST_PARAMETERS_RESULT,
        &ListParametersResult {
            names: vec!["a.b".into(), "c".into()],
            prefixes: vec!["a".into()],
        },
    );
    check(
        &vectors::LOG,
        &Log {
            stamp: stamp(),
            level: 30,
            name: "fleet.cruise_controller".into(),
            msg: "parameter set refused".into(),
            file: "params.rs".into(),
            function: "wl_node::params".into(),
            line: 412,
        },
    );
    check(
        &vectors::PARAMETER_EVENT,
        &ParameterEvent {
            stamp: stamp(),
            node: "/cruise_controller".into(),
            new_parameters: vec![],
            changed_parameters: vec![p_kp(), p_mode()],
            deleted_parameters: vec![],
        },
    );
}

#[test]
fn rcl_interfaces_parameter_services() {
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    check_srv::<GetParameters, _>(
        &vectors::GET_PARAMETERS_REQUEST,
        "Request",
        &GetParametersRequest {
            names: names(&["a", "regions.low.ti_s"]),
        },
    );
    check_srv::<GetParameters, _>(
        &vectors::GET_PARAMETERS_RESPONSE,
        "Response",
        &GetParametersResponse {
            values: vec![pv_double(), pv_mixed()],
        },
    );
    check_srv::<GetParameterTypes, _>(
        &vectors::GET_PARAMETER_TYPES_REQUEST,
        "Request",
        &GetParameterTypesRequest {
            names: names(&["x"]),
        },
    );
    check_srv::<GetParameterTypes, _>(
        &vectors::GET_PARAMETER_TYPES_RESPONSE,
        "Response",
        &GetParameterTypesResponse {
            types: vec![3, 0, 9],
        },
    );
    check_srv::<SetParameters, _>(
        &vectors::SET_PARAMETERS_REQUEST,
        "Request",
        &SetParametersRequest {
            parameters: vec![p_kp(), p_mode()],
        },
    );
    check_srv::<SetParameters, _>(
        &vectors::SET_PARAMETERS_RESPONSE,
        "Response",
        &SetParametersResponse {
            results: vec![
                SetParametersResult {
                    successful: true,
                    reason: String::new(),
                },
                result_bad(),
            ],
        },
    );
    check_srv::<SetParametersAtomically, _>(
        &vectors::SET_PARAMETERS_ATOMICALLY_REQUEST,
        "Request",
        &SetParametersAtomicallyRequest {
            parameters: vec![p_kp()],
        },
    );
    check_srv::<SetParametersAtomically, _>(
        &vectors::SET_PARAMETERS_ATOMICALLY_RESPONSE,
        "Response",
        &SetParametersAtomicallyResponse {
            result: result_bad(),
        },
    );
    check_srv::<ListParameters, _>(
        &vectors::LIST_PARAMETERS_REQUEST,
        "Request",
        &ListParametersRequest {
            prefixes: names(&["regions"]),
            depth: 2,
        },
    );
    check_srv::<ListParameters, _>(
        &vectors::LIST_PARAMETERS_RESPONSE,
        "Response",
        &ListParametersResponse {
            result: ListParametersResult {
                names: names(&["regions.low.ti_s"]),
                prefixes: names(&["regions.low"]),
            },
        },
    );
    check_srv::<DescribeParameters, _>(
        &vectors::DESCRIBE_PARAMETERS_REQUEST,
        "Request",
        &DescribeParametersRequest {
            names: names(&["seed"]),
        },
    );
    check_srv::<DescribeParameters, _>(
        &vectors::DESCRIBE_PARAMETERS_RESPONSE,
        "Response",
        &DescribeParametersResponse {
            descriptors: vec![desc(), desc_int()],
        },
    );
}

// ---- wire details worth pinning down -------------------------------------

/// A writer may pad the payload to a multiple of 4 and record the pad count
/// in the encapsulation options (DDS-XTypes 1.3, 7.6.3.1.2; Cyclone DDS C
/// does this, the Python generators do not), so a reader must ignore
/// trailing bytes.
#[test]
fn trailing_padding_is_ignored() {
    let mut bytes = payload(&vectors::HEADER);
    let len = bytes.len();
    assert_ne!(len % 4, 0, "sample should end unaligned");
    bytes.resize(len.next_multiple_of(4), 0);
    let (decoded, consumed) =
        cdr_encoding::from_bytes::<Header, LittleEndian>(&bytes).expect("deserialize");
    assert_eq!(decoded, hdr_base());
    assert_eq!(consumed, len);
}

/// A truncated message is an error, not a panic or a silent default.
#[test]
fn truncated_input_is_an_error() {
    let bytes = payload(&vectors::ODOMETRY);
    for cut in [0, 1, 7, 20, bytes.len() - 1] {
        assert!(cdr_encoding::from_bytes::<Odometry, LittleEndian>(&bytes[..cut]).is_err());
    }
}

/// Padding is relative to the payload start: `frame_id` "odom" (length 5)
/// ends at offset 17, so the first double of the pose starts at 24.
#[test]
fn alignment_after_odd_string() {
    let sample = PoseStamped {
        header: hdr_odom(),
        pose: pose(),
    };
    let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&sample).expect("serialize");
    assert_eq!(&bytes[8..12], &5u32.to_le_bytes());
    assert_eq!(&bytes[12..17], b"odom\0");
    assert_eq!(&bytes[17..24], &[0u8; 7]);
    assert_eq!(&bytes[24..32], &12.5f64.to_le_bytes());
}

/// Every type's DDS name follows rosidl's mangling.
#[test]
fn dds_type_names() {
    assert_eq!(
        Odometry::message_type_name().dds_msg_type(),
        "nav_msgs::msg::dds_::Odometry_"
    );
    assert_eq!(
        Clock::message_type_name().dds_msg_type(),
        "rosgraph_msgs::msg::dds_::Clock_"
    );
    assert_eq!(
        DiagnosticArray::ros_name(),
        "diagnostic_msgs/msg/DiagnosticArray"
    );
}

// ---- generated -----------------------------------------------------------

/// Output of `gen_cdr_vectors.py`, pasted unchanged.
#[rustfmt::skip]
mod vectors {
    use super::Vector;

    // BEGIN GENERATED by gen_cdr_vectors.py
    /// `builtin_interfaces/msg/Time`, 12 bytes with the header.
    pub const TIME: Vector = Vector {
        type_name: "builtin_interfaces/msg/Time",
        hex: "000100007929edffb168de3a",
    };

    /// `builtin_interfaces/msg/Duration`, 12 bytes with the header.
    pub const DURATION: Vector = Vector {
        type_name: "builtin_interfaces/msg/Duration",
        hex: "00010000fdffffff80b2e60e",
    };

    /// `std_msgs/msg/Header`, 26 bytes with the header.
    pub const HEADER: Vector = Vector {
        type_name: "std_msgs/msg/Header",
        hex: "000100007bf15365140c3a1b0a000000626173655f6c696e6b00",
    };

    /// `std_msgs/msg/Float64`, 12 bytes with the header.
    pub const FLOAT64: Vector = Vector {
        type_name: "std_msgs/msg/Float64",
        hex: "000100000000000000c028c0",
    };

    /// `std_msgs/msg/MultiArrayDimension`, 24 bytes with the header.
    pub const MULTI_ARRAY_DIMENSION: Vector = Vector {
        type_name: "std_msgs/msg/MultiArrayDimension",
        hex: "0001000005000000726f7773000000000200000006000000",
    };

    /// `std_msgs/msg/MultiArrayLayout`, 52 bytes with the header.
    pub const MULTI_ARRAY_LAYOUT: Vector = Vector {
        type_name: "std_msgs/msg/MultiArrayLayout",
        hex: concat!(
            "000100000200000005000000726f777300000000020000000600000005000000",
            "636f6c7300000000030000000300000007000000",
        ),
    };

    /// `std_msgs/msg/Float64MultiArray`, 108 bytes with the header.
    pub const FLOAT64_MULTI_ARRAY: Vector = Vector {
        type_name: "std_msgs/msg/Float64MultiArray",
        hex: concat!(
            "000100000200000005000000726f777300000000020000000600000005000000",
            "636f6c7300000000030000000300000007000000060000000000000000000000",
            "0000f03f000000000000044000000000000008c0000000000080104000000000",
            "000014400000000000001b40",
        ),
    };

    /// `geometry_msgs/msg/Vector3`, 28 bytes with the header.
    pub const VECTOR3: Vector = Vector {
        type_name: "geometry_msgs/msg/Vector3",
        hex: "00010000000000000000f83f00000000000002c0000000b08ef01b42",
    };

    /// `geometry_msgs/msg/Point`, 28 bytes with the header.
    pub const POINT: Vector = Vector {
        type_name: "geometry_msgs/msg/Point",
        hex: "00010000000000000000e0bffca9f1d24d62503f77be9f1a2fdd5e40",
    };

    /// `geometry_msgs/msg/Quaternion`, 36 bytes with the header.
    pub const QUATERNION: Vector = Vector {
        type_name: "geometry_msgs/msg/Quaternion",
        hex: concat!(
            "000100000000000000000000bcd23d23ff6dc93f00000000000000007a627795",
            "b45cef3f",
        ),
    };

    /// `geometry_msgs/msg/Pose`, 60 bytes with the header.
    pub const POSE: Vector = Vector {
        type_name: "geometry_msgs/msg/Pose",
        hex: concat!(
            "0001000000000000000029400000000000000ac09a9999999999b93f00000000",
            "00000000bcd23d23ff6dc93f00000000000000007a627795b45cef3f",
        ),
    };

    /// `geometry_msgs/msg/PoseStamped`, 84 bytes with the header.
    pub const POSE_STAMPED: Vector = Vector {
        type_name: "geometry_msgs/msg/PoseStamped",
        hex: concat!(
            "000100002a00000007000000050000006f646f6d000000000000000000000000",
            "000029400000000000000ac09a9999999999b93f0000000000000000bcd23d23",
            "ff6dc93f00000000000000007a627795b45cef3f",
        ),
    };

    /// `geometry_msgs/msg/PoseWithCovariance`, 348 bytes with the header.
    pub const POSE_WITH_COVARIANCE: Vector = Vector {
        type_name: "geometry_msgs/msg/PoseWithCovariance",
        hex: concat!(
            "0001000000000000000029400000000000000ac09a9999999999b93f00000000",
            "00000000bcd23d23ff6dc93f00000000000000007a627795b45cef3f00000000",
            "000008c000000000000004c000000000000000c0000000000000f8bf00000000",
            "0000f0bf000000000000e0bf0000000000000000000000000000e03f00000000",
            "0000f03f000000000000f83f0000000000000040000000000000044000000000",
            "000008400000000000000c400000000000001040000000000000124000000000",
            "00001440000000000000164000000000000018400000000000001a4000000000",
            "00001c400000000000001e400000000000002040000000000000214000000000",
            "0000224000000000000023400000000000002440000000000000254000000000",
            "0000264000000000000027400000000000002840000000000000294000000000",
            "00002a400000000000002b400000000000002c400000000000002d40",
        ),
    };

    /// `geometry_msgs/msg/Twist`, 52 bytes with the header.
    pub const TWIST: Vector = Vector {
        type_name: "geometry_msgs/msg/Twist",
        hex: concat!(
            "000100000000000000000640000000000000008095d626e80b2e113e00000000",
            "0000c0bf333333333333d33f0000000000001cc0",
        ),
    };

    /// `geometry_msgs/msg/TwistStamped`, 76 bytes with the header.
    pub const TWIST_STAMPED: Vector = Vector {
        type_name: "geometry_msgs/msg/TwistStamped",
        hex: concat!(
            "000100007bf15365140c3a1b0a000000626173655f6c696e6b00000000000000",
            "00000640000000000000008095d626e80b2e113e000000000000c0bf33333333",
            "3333d33f0000000000001cc0",
        ),
    };

    /// `geometry_msgs/msg/TwistWithCovariance`, 340 bytes with the header.
    pub const TWIST_WITH_COVARIANCE: Vector = Vector {
        type_name: "geometry_msgs/msg/TwistWithCovariance",
        hex: concat!(
            "000100000000000000000640000000000000008095d626e80b2e113e00000000",
            "0000c0bf333333333333d33f0000000000001cc000000000000059c000000000",
            "00c058c000000000000058c00000000000c056c000000000000055c000000000",
            "00c052c000000000000050c000000000008049c000000000000042c000000000",
            "000033c000000000000000000000000000003540000000000000464000000000",
            "0040514000000000000058400000000000405f40000000000080634000000000",
            "00a067400000000000006c4000000000005070400000000000c0724000000000",
            "0050754000000000000078400000000000d07a400000000000c07d4000000000",
            "0068804000000000000082400000000000a88340000000000060854000000000",
            "0028874000000000000089400000000000e88a400000000000e08c4000000000",
            "00e88e4000000000008090400000000000949140",
        ),
    };

    /// `geometry_msgs/msg/Accel`, 52 bytes with the header.
    pub const ACCEL: Vector = Vector {
        type_name: "geometry_msgs/msg/Accel",
        hex: concat!(
            "00010000000000000000000000000000000000001f85eb51b89e23c07b14ae47",
            "e17a843f7b14ae47e17a94bfb81e85eb51b89e3f",
        ),
    };

    /// `sensor_msgs/msg/Imu`, 324 bytes with the header.
    pub const IMU: Vector = Vector {
        type_name: "sensor_msgs/msg/Imu",
        hex: concat!(
            "000100007bf15365140c3a1b09000000696d755f6c696e6b0000000000000000",
            "00000000bcd23d23ff6dc93f00000000000000007a627795b45cef3f00000000",
            "0000d03f000000000000e03f000000000000e83f000000000000f03f00000000",
            "0000f43f000000000000f83f000000000000fc3f000000000000004000000000",
            "00000240fca9f1d24d62503ffca9f1d24d6260bf000000000000e03f00000000",
            "0000f0bf00000000000000c000000000000008c000000000000010c000000000",
            "000014c000000000000018c00000000000001cc000000000000020c000000000",
            "000022c0333333333333d33f000000000000000005a3923a019d234000000000",
            "0000c03f000000000000d03f000000000000d83f000000000000e03f00000000",
            "0000e43f000000000000e83f000000000000ec3f000000000000f03f00000000",
            "0000f23f",
        ),
    };

    /// `sensor_msgs/msg/JointState`, 120 bytes with the header.
    pub const JOINT_STATE: Vector = Vector {
        type_name: "sensor_msgs/msg/JointState",
        hex: concat!(
            "000100007bf15365140c3a1b0a000000626173655f6c696e6b00000003000000",
            "05000000626f6f6d000000000c0000006275636b65745f74696c740006000000",
            "7374656572000000030000009a9999999999b93f9a9999999999c9bf33333333",
            "3333d33f0100000000000000000000000000f83f00000000",
        ),
    };

    /// `nav_msgs/msg/Odometry`, 724 bytes with the header.
    pub const ODOMETRY: Vector = Vector {
        type_name: "nav_msgs/msg/Odometry",
        hex: concat!(
            "000100002a00000007000000050000006f646f6d000000000a00000062617365",
            "5f6c696e6b0000000000000000000000000029400000000000000ac09a999999",
            "9999b93f0000000000000000bcd23d23ff6dc93f00000000000000007a627795",
            "b45cef3f00000000000008c000000000000004c000000000000000c000000000",
            "0000f8bf000000000000f0bf000000000000e0bf000000000000000000000000",
            "0000e03f000000000000f03f000000000000f83f000000000000004000000000",
            "0000044000000000000008400000000000000c40000000000000104000000000",
            "0000124000000000000014400000000000001640000000000000184000000000",
            "00001a400000000000001c400000000000001e40000000000000204000000000",
            "0000214000000000000022400000000000002340000000000000244000000000",
            "0000254000000000000026400000000000002740000000000000284000000000",
            "000029400000000000002a400000000000002b400000000000002c4000000000",
            "00002d400000000000000640000000000000008095d626e80b2e113e00000000",
            "0000c0bf333333333333d33f0000000000001cc000000000000059c000000000",
            "00c058c000000000000058c00000000000c056c000000000000055c000000000",
            "00c052c000000000000050c000000000008049c000000000000042c000000000",
            "000033c000000000000000000000000000003540000000000000464000000000",
            "0040514000000000000058400000000000405f40000000000080634000000000",
            "00a067400000000000006c4000000000005070400000000000c0724000000000",
            "0050754000000000000078400000000000d07a400000000000c07d4000000000",
            "0068804000000000000082400000000000a88340000000000060854000000000",
            "0028874000000000000089400000000000e88a400000000000e08c4000000000",
            "00e88e4000000000008090400000000000949140",
        ),
    };

    /// `nav_msgs/msg/Path`, 180 bytes with the header.
    pub const PATH: Vector = Vector {
        type_name: "nav_msgs/msg/Path",
        hex: concat!(
            "00010000fbffffffffc99a3b040000006d61700002000000fbffffffffc99a3b",
            "040000006d6170000000000000000000000029400000000000000ac09a999999",
            "9999b93f0000000000000000bcd23d23ff6dc93f00000000000000007a627795",
            "b45cef3f2a00000007000000050000006f646f6d000000000000000000000000",
            "000029400000000000000ac09a9999999999b93f0000000000000000bcd23d23",
            "ff6dc93f00000000000000007a627795b45cef3f",
        ),
    };

    /// `rosgraph_msgs/msg/Clock`, 12 bytes with the header.
    pub const CLOCK: Vector = Vector {
        type_name: "rosgraph_msgs/msg/Clock",
        hex: "000100007bf15365140c3a1b",
    };

    /// `diagnostic_msgs/msg/KeyValue`, 23 bytes with the header.
    pub const KEY_VALUE: Vector = Vector {
        type_name: "diagnostic_msgs/msg/KeyValue",
        hex: "0001000005000000676561720000000003000000463200",
    };

    /// `diagnostic_msgs/msg/DiagnosticStatus`, 111 bytes with the header.
    pub const DIAGNOSTIC_STATUS: Vector = Vector {
        type_name: "diagnostic_msgs/msg/DiagnosticStatus",
        hex: concat!(
            "000100000100000014000000776c5f64726976653a20687964726f7374617400",
            "0e00000070726573737572652068696768000000010000000000000002000000",
            "06000000705f626172000000060000003331322e35000000050000006d6f6465",
            "000000000700000063727569736500",
        ),
    };

    /// `diagnostic_msgs/msg/DiagnosticArray`, 176 bytes with the header.
    pub const DIAGNOSTIC_ARRAY: Vector = Vector {
        type_name: "diagnostic_msgs/msg/DiagnosticArray",
        hex: concat!(
            "000100007bf15365140c3a1b0a000000626173655f6c696e6b00000002000000",
            "0100000014000000776c5f64726976653a20687964726f73746174000e000000",
            "7072657373757265206869676800000001000000000000000200000006000000",
            "705f626172000000060000003331322e35000000050000006d6f646500000000",
            "07000000637275697365000304000000696d7500080000006e6f206461746100",
            "05000000696d75300000000000000000",
        ),
    };

    /// `rcl_interfaces/msg/ParameterValue`, 127 bytes with the header.
    pub const PARAMETER_VALUE: Vector = Vector {
        type_name: "rcl_interfaces/msg/ParameterValue",
        hex: concat!(
            "000100000901000000000000fbffffffffffffff000000000000f8bf0c000000",
            "666565646261636b5f6666000200000001ff0000030000000100010002000000",
            "000000000700000000000000f8ffffffffffffff020000000000000000000000",
            "0000e03f9c7500883ce4377e02000000020000006100000003000000626300",
        ),
    };

    /// `rcl_interfaces/msg/Parameter`, 80 bytes with the header.
    pub const PARAMETER: Vector = Vector {
        type_name: "rcl_interfaces/msg/Parameter",
        hex: concat!(
            "0001000017000000726567696f6e732e6c6f772e6b705f7065725f6d70730003",
            "000000000000000000000000371ac05b2041e73f010000000000000000000000",
            "00000000000000000000000000000000",
        ),
    };

    /// `rcl_interfaces/msg/FloatingPointRange`, 28 bytes with the header.
    pub const FLOATING_POINT_RANGE: Vector = Vector {
        type_name: "rcl_interfaces/msg/FloatingPointRange",
        hex: "00010000000000000000f0bf000000000000f03f000000000000d03f",
    };

    /// `rcl_interfaces/msg/IntegerRange`, 28 bytes with the header.
    pub const INTEGER_RANGE: Vector = Vector {
        type_name: "rcl_interfaces/msg/IntegerRange",
        hex: "00010000fdffffffffffffff03000000000000000200000000000000",
    };

    /// `rcl_interfaces/msg/ParameterDescriptor`, 112 bytes with the header.
    pub const PARAMETER_DESCRIPTOR: Vector = Vector {
        type_name: "rcl_interfaces/msg/ParameterDescriptor",
        hex: concat!(
            "0001000017000000726567696f6e732e6c6f772e6b705f7065725f6d70730003",
            "20000000746865736973205461626c65203420287374726f6b6520706572206d",
            "2f73290001000000000000000100000000000000000000000000000000000000",
            "00005940000000000000000000000000",
        ),
    };

    /// `rcl_interfaces/msg/SetParametersResult`, 49 bytes with the header.
    pub const SET_PARAMETERS_RESULT: Vector = Vector {
        type_name: "rcl_interfaces/msg/SetParametersResult",
        hex: concat!(
            "0001000000000000250000006b705f7065725f6d7073203d202d313a206d7573",
            "7420626520696e205b302c203130305d00",
        ),
    };

    /// `rcl_interfaces/msg/ListParametersResult`, 34 bytes with the header.
    pub const LIST_PARAMETERS_RESULT: Vector = Vector {
        type_name: "rcl_interfaces/msg/ListParametersResult",
        hex: concat!(
            "000100000200000004000000612e620002000000630000000100000002000000",
            "6100",
        ),
    };

    /// `rcl_interfaces/msg/ParameterEvent`, 260 bytes with the header.
    pub const PARAMETER_EVENT: Vector = Vector {
        type_name: "rcl_interfaces/msg/ParameterEvent",
        hex: concat!(
            "000100007bf15365140c3a1b130000002f6372756973655f636f6e74726f6c6c",
            "65720000000000000200000017000000726567696f6e732e6c6f772e6b705f70",
            "65725f6d70730003000000000000000000000000371ac05b2041e73f01000000",
            "0000000000000000000000000000000000000000000000000d00000066656564",
            "5f666f727761726400090100fbffffffffffffff000000000000f8bf0c000000",
            "666565646261636b5f6666000200000001ff0000030000000100010002000000",
            "000000000700000000000000f8ffffffffffffff020000000000000000000000",
            "0000e03f9c7500883ce4377e0200000002000000610000000300000062630000",
            "00000000",
        ),
    };

    /// `rcl_interfaces/msg/Log`, 112 bytes with the header.
    pub const LOG: Vector = Vector {
        type_name: "rcl_interfaces/msg/Log",
        hex: concat!(
            "000100007bf15365140c3a1b1e00000018000000666c6565742e637275697365",
            "5f636f6e74726f6c6c65720016000000706172616d6574657220736574207265",
            "66757365640000000a000000706172616d732e727300000010000000776c5f6e",
            "6f64653a3a706172616d73009c010000",
        ),
    };

    /// `rcl_interfaces/srv/GetParameters_Request`, 37 bytes with the header.
    pub const GET_PARAMETERS_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/GetParameters_Request",
        hex: concat!(
            "0001000002000000020000006100000011000000726567696f6e732e6c6f772e",
            "74695f7300",
        ),
    };

    /// `rcl_interfaces/srv/GetParameters_Response`, 175 bytes with the header.
    pub const GET_PARAMETERS_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/GetParameters_Response",
        hex: concat!(
            "0001000002000000030000000000000000000000371ac05b2041e73f01000000",
            "00000000000000000000000000000000000000000000000009010000fbffffff",
            "ffffffff000000000000f8bf0c000000666565646261636b5f66660002000000",
            "01ff0000030000000100010002000000000000000700000000000000f8ffffff",
            "ffffffff0200000000000000000000000000e03f9c7500883ce4377e02000000",
            "020000006100000003000000626300",
        ),
    };

    /// `rcl_interfaces/srv/GetParameterTypes_Request`, 14 bytes with the header.
    pub const GET_PARAMETER_TYPES_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/GetParameterTypes_Request",
        hex: "0001000001000000020000007800",
    };

    /// `rcl_interfaces/srv/GetParameterTypes_Response`, 11 bytes with the header.
    pub const GET_PARAMETER_TYPES_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/GetParameterTypes_Response",
        hex: "0001000003000000030009",
    };

    /// `rcl_interfaces/srv/SetParameters_Request`, 223 bytes with the header.
    pub const SET_PARAMETERS_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/SetParameters_Request",
        hex: concat!(
            "000100000200000017000000726567696f6e732e6c6f772e6b705f7065725f6d",
            "7073000300000000000000000000000000000000371ac05b2041e73f01000000",
            "0000000000000000000000000000000000000000000000000d00000066656564",
            "5f666f727761726400090100fbffffffffffffff000000000000f8bf0c000000",
            "666565646261636b5f6666000200000001ff0000030000000100010002000000",
            "000000000700000000000000f8ffffffffffffff020000000000000000000000",
            "0000e03f9c7500883ce4377e02000000020000006100000003000000626300",
        ),
    };

    /// `rcl_interfaces/srv/SetParameters_Response`, 61 bytes with the header.
    pub const SET_PARAMETERS_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/SetParameters_Response",
        hex: concat!(
            "0001000002000000010000000100000000000000250000006b705f7065725f6d",
            "7073203d202d313a206d75737420626520696e205b302c203130305d00",
        ),
    };

    /// `rcl_interfaces/srv/SetParametersAtomically_Request`, 88 bytes with the header.
    pub const SET_PARAMETERS_ATOMICALLY_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/SetParametersAtomically_Request",
        hex: concat!(
            "000100000100000017000000726567696f6e732e6c6f772e6b705f7065725f6d",
            "7073000300000000000000000000000000000000371ac05b2041e73f01000000",
            "000000000000000000000000000000000000000000000000",
        ),
    };

    /// `rcl_interfaces/srv/SetParametersAtomically_Response`, 49 bytes with the header.
    pub const SET_PARAMETERS_ATOMICALLY_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/SetParametersAtomically_Response",
        hex: concat!(
            "0001000000000000250000006b705f7065725f6d7073203d202d313a206d7573",
            "7420626520696e205b302c203130305d00",
        ),
    };

    /// `rcl_interfaces/srv/ListParameters_Request`, 28 bytes with the header.
    pub const LIST_PARAMETERS_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/ListParameters_Request",
        hex: "000100000100000008000000726567696f6e73000200000000000000",
    };

    /// `rcl_interfaces/srv/ListParameters_Response`, 52 bytes with the header.
    pub const LIST_PARAMETERS_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/ListParameters_Response",
        hex: concat!(
            "000100000100000011000000726567696f6e732e6c6f772e74695f7300000000",
            "010000000c000000726567696f6e732e6c6f7700",
        ),
    };

    /// `rcl_interfaces/srv/DescribeParameters_Request`, 17 bytes with the header.
    pub const DESCRIBE_PARAMETERS_REQUEST: Vector = Vector {
        type_name: "rcl_interfaces/srv/DescribeParameters_Request",
        hex: "0001000001000000050000007365656400",
    };

    /// `rcl_interfaces/srv/DescribeParameters_Response`, 188 bytes with the header.
    pub const DESCRIBE_PARAMETERS_RESPONSE: Vector = Vector {
        type_name: "rcl_interfaces/srv/DescribeParameters_Response",
        hex: concat!(
            "000100000200000017000000726567696f6e732e6c6f772e6b705f7065725f6d",
            "7073000320000000746865736973205461626c65203420287374726f6b652070",
            "6572206d2f732900010000000000000001000000000000000000000000000000",
            "0000594000000000000000000000000005000000736565640002000001000000",
            "000000000d000000696e7465676572203e3d2030000100000000000001000000",
            "000000000000000000000000ffffffffffffff7f0100000000000000",
        ),
    };

    // END GENERATED by gen_cdr_vectors.py
}
