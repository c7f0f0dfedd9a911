#!/usr/bin/env python3
"""Generate the known-good CDR vectors used by msgs/tests/cdr_vectors.rs.

Two independent Python CDR implementations serialize the same sample of every
message type, and the script refuses to print anything unless both agree byte
for byte:

* rosbags (pure Python; its ROS 2 Jazzy type store carries the real .msg
  definitions, so field names and order are checked against Jazzy too), and
* cyclonedds-python's IDL layer (the data classes below are transcribed by
  hand from the Jazzy .msg files, the way rosidl turns them into IDL).

Both write XCDR1 (plain CDR), little endian, with the 4-byte encapsulation
header 00 01 00 00 in front, which is what rmw_cyclonedds_cpp puts on the
wire for these (final, non-optional) ROS 2 types.

How it was run (no network needed past the pip install, no DDS participant is
created; only the pure-Python serializers are used):

    python3 -m venv /tmp/msgs-venv   # (rcl_interfaces added with the same venv)
    /tmp/msgs-venv/bin/pip install cyclonedds==11.0.1 rosbags==0.11.9
    /tmp/msgs-venv/bin/python msgs/tests/gen_cdr_vectors.py > /tmp/vectors.rs

(Python 3.11.7.) The output is a block of Rust `Vector` constants; paste it
unchanged between the GENERATED markers in msgs/tests/cdr_vectors.rs. The sample values
here and in that file must stay the same: the Rust test builds the same
structs by hand and checks serialize == bytes and deserialize(bytes) == struct.
"""

import sys
from dataclasses import dataclass, fields, is_dataclass

import cyclonedds.idl.types as t
import numpy as np
from cyclonedds.idl import IdlStruct
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

# --------------------------------------------------------------------------
# cyclonedds IDL data classes, transcribed from the Jazzy .msg files.
# Type names follow rosidl's DDS mangling (pkg::msg::dds_::Name_).


def _tn(pkg: str, name: str) -> str:
    return f"{pkg}::msg::dds_::{name}_"


@dataclass
class Time(IdlStruct, typename=_tn("builtin_interfaces", "Time")):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Duration(IdlStruct, typename=_tn("builtin_interfaces", "Duration")):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Header(IdlStruct, typename=_tn("std_msgs", "Header")):
    stamp: Time
    frame_id: str


@dataclass
class Float64(IdlStruct, typename=_tn("std_msgs", "Float64")):
    data: t.float64


@dataclass
class MultiArrayDimension(IdlStruct, typename=_tn("std_msgs", "MultiArrayDimension")):
    label: str
    size: t.uint32
    stride: t.uint32


@dataclass
class MultiArrayLayout(IdlStruct, typename=_tn("std_msgs", "MultiArrayLayout")):
    dim: t.sequence[MultiArrayDimension]
    data_offset: t.uint32


@dataclass
class Float64MultiArray(IdlStruct, typename=_tn("std_msgs", "Float64MultiArray")):
    layout: MultiArrayLayout
    data: t.sequence[t.float64]


@dataclass
class Vector3(IdlStruct, typename=_tn("geometry_msgs", "Vector3")):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Point(IdlStruct, typename=_tn("geometry_msgs", "Point")):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Quaternion(IdlStruct, typename=_tn("geometry_msgs", "Quaternion")):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
class Pose(IdlStruct, typename=_tn("geometry_msgs", "Pose")):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename=_tn("geometry_msgs", "PoseStamped")):
    header: Header
    pose: Pose


@dataclass
class PoseWithCovariance(IdlStruct, typename=_tn("geometry_msgs", "PoseWithCovariance")):
    pose: Pose
    covariance: t.array[t.float64, 36]


@dataclass
class Twist(IdlStruct, typename=_tn("geometry_msgs", "Twist")):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename=_tn("geometry_msgs", "TwistStamped")):
    header: Header
    twist: Twist


@dataclass
class TwistWithCovariance(IdlStruct, typename=_tn("geometry_msgs", "TwistWithCovariance")):
    twist: Twist
    covariance: t.array[t.float64, 36]


@dataclass
class Accel(IdlStruct, typename=_tn("geometry_msgs", "Accel")):
    linear: Vector3
    angular: Vector3


@dataclass
class Imu(IdlStruct, typename=_tn("sensor_msgs", "Imu")):
    header: Header
    orientation: Quaternion
    orientation_covariance: t.array[t.float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: t.array[t.float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: t.array[t.float64, 9]


@dataclass
class JointState(IdlStruct, typename=_tn("sensor_msgs", "JointState")):
    header: Header
    name: t.sequence[str]
    position: t.sequence[t.float64]
    velocity: t.sequence[t.float64]
    effort: t.sequence[t.float64]


@dataclass
class Odometry(IdlStruct, typename=_tn("nav_msgs", "Odometry")):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class Path(IdlStruct, typename=_tn("nav_msgs", "Path")):
    header: Header
    poses: t.sequence[PoseStamped]


@dataclass
class Clock(IdlStruct, typename=_tn("rosgraph_msgs", "Clock")):
    clock: Time


@dataclass
class KeyValue(IdlStruct, typename=_tn("diagnostic_msgs", "KeyValue")):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename=_tn("diagnostic_msgs", "DiagnosticStatus")):
    level: t.uint8  # .msg `byte` is IDL `octet`
    name: str
    message: str
    hardware_id: str
    values: t.sequence[KeyValue]


@dataclass
class DiagnosticArray(IdlStruct, typename=_tn("diagnostic_msgs", "DiagnosticArray")):
    header: Header
    status: t.sequence[DiagnosticStatus]



# rcl_interfaces (messages, and the parameter services' request/reply
# structs, which rosidl names <Service>_Request / <Service>_Response).


def _srv(name: str) -> str:
    return f"rcl_interfaces::srv::dds_::{name}_"


@dataclass
class ParameterValue(IdlStruct, typename=_tn("rcl_interfaces", "ParameterValue")):
    type: t.uint8
    bool_value: bool
    integer_value: t.int64
    double_value: t.float64
    string_value: str
    byte_array_value: t.sequence[t.uint8]
    bool_array_value: t.sequence[bool]
    integer_array_value: t.sequence[t.int64]
    double_array_value: t.sequence[t.float64]
    string_array_value: t.sequence[str]


@dataclass
class Parameter(IdlStruct, typename=_tn("rcl_interfaces", "Parameter")):
    name: str
    value: ParameterValue


@dataclass
class FloatingPointRange(IdlStruct, typename=_tn("rcl_interfaces", "FloatingPointRange")):
    from_value: t.float64
    to_value: t.float64
    step: t.float64


@dataclass
class IntegerRange(IdlStruct, typename=_tn("rcl_interfaces", "IntegerRange")):
    from_value: t.int64
    to_value: t.int64
    step: t.uint64


@dataclass
class ParameterDescriptor(IdlStruct, typename=_tn("rcl_interfaces", "ParameterDescriptor")):
    name: str
    type: t.uint8
    description: str
    additional_constraints: str
    read_only: bool
    dynamic_typing: bool
    floating_point_range: t.sequence[FloatingPointRange, 1]
    integer_range: t.sequence[IntegerRange, 1]


@dataclass
class SetParametersResult(IdlStruct, typename=_tn("rcl_interfaces", "SetParametersResult")):
    successful: bool
    reason: str


@dataclass
class ListParametersResult(IdlStruct, typename=_tn("rcl_interfaces", "ListParametersResult")):
    names: t.sequence[str]
    prefixes: t.sequence[str]


@dataclass
class ParameterEvent(IdlStruct, typename=_tn("rcl_interfaces", "ParameterEvent")):
    stamp: Time
    node: str
    new_parameters: t.sequence[Parameter]
    changed_parameters: t.sequence[Parameter]
    deleted_parameters: t.sequence[Parameter]


@dataclass
class Log(IdlStruct, typename=_tn("rcl_interfaces", "Log")):
    stamp: Time
    level: t.uint8
    name: str
    msg: str
    file: str
    function: str
    line: t.uint32


@dataclass
class GetParameters_Request(IdlStruct, typename=_srv("GetParameters_Request")):
    names: t.sequence[str]


@dataclass
class GetParameters_Response(IdlStruct, typename=_srv("GetParameters_Response")):
    values: t.sequence[ParameterValue]


@dataclass
class GetParameterTypes_Request(IdlStruct, typename=_srv("GetParameterTypes_Request")):
    names: t.sequence[str]


@dataclass
class GetParameterTypes_Response(IdlStruct, typename=_srv("GetParameterTypes_Response")):
    types: t.sequence[t.uint8]


@dataclass
class SetParameters_Request(IdlStruct, typename=_srv("SetParameters_Request")):
    parameters: t.sequence[Parameter]


@dataclass
class SetParameters_Response(IdlStruct, typename=_srv("SetParameters_Response")):
    results: t.sequence[SetParametersResult]


@dataclass
class SetParametersAtomically_Request(IdlStruct, typename=_srv("SetParametersAtomically_Request")):
    parameters: t.sequence[Parameter]


@dataclass
class SetParametersAtomically_Response(IdlStruct, typename=_srv("SetParametersAtomically_Response")):
    result: SetParametersResult


@dataclass
class ListParameters_Request(IdlStruct, typename=_srv("ListParameters_Request")):
    prefixes: t.sequence[str]
    depth: t.uint64


@dataclass
class ListParameters_Response(IdlStruct, typename=_srv("ListParameters_Response")):
    result: ListParametersResult


@dataclass
class DescribeParameters_Request(IdlStruct, typename=_srv("DescribeParameters_Request")):
    names: t.sequence[str]


@dataclass
class DescribeParameters_Response(IdlStruct, typename=_srv("DescribeParameters_Response")):
    descriptors: t.sequence[ParameterDescriptor]


# --------------------------------------------------------------------------
# Samples. Strings have lengths chosen so that padding before the next 4- or
# 8-byte field is exercised; sequences have several elements (and one is
# empty). Keep in sync with cdr_vectors.rs.

STAMP = Time(sec=1_700_000_123, nanosec=456_789_012)
HDR_BASE = Header(stamp=STAMP, frame_id="base_link")  # 9 chars -> 2 pad bytes
HDR_ODOM = Header(stamp=Time(sec=42, nanosec=7), frame_id="odom")  # 7 pad bytes
HDR_MAP = Header(stamp=Time(sec=-5, nanosec=999_999_999), frame_id="map")
POSE = Pose(
    position=Point(x=12.5, y=-3.25, z=0.1),
    orientation=Quaternion(x=0.0, y=0.19866933079506122, z=0.0, w=0.9800665778412416),
)
TWIST = Twist(
    linear=Vector3(x=2.75, y=-0.0, z=1e-9),
    angular=Vector3(x=-0.125, y=0.3, z=-7.0),
)
COV36 = [i * 0.5 - 3.0 for i in range(36)]
COV36_B = [float(i * i) - 100.0 for i in range(36)]


def cov9(k: float) -> list[float]:
    return [k * (i + 1) for i in range(9)]


STATUS_WARN = DiagnosticStatus(
    level=1,
    name="wl_drive: hydrostat",
    message="pressure high",
    hardware_id="",
    values=[KeyValue(key="p_bar", value="312.5"), KeyValue(key="mode", value="cruise")],
)
STATUS_STALE = DiagnosticStatus(
    level=3, name="imu", message="no data", hardware_id="imu0", values=[]
)
DIM_ROWS = MultiArrayDimension(label="rows", size=2, stride=6)
DIM_COLS = MultiArrayDimension(label="cols", size=3, stride=3)
LAYOUT = MultiArrayLayout(dim=[DIM_ROWS, DIM_COLS], data_offset=7)

SAMPLES: list[tuple[str, str, IdlStruct]] = [
    ("TIME", "builtin_interfaces/msg/Time", Time(sec=-1_234_567, nanosec=987_654_321)),
    ("DURATION", "builtin_interfaces/msg/Duration", Duration(sec=-3, nanosec=250_000_000)),
    ("HEADER", "std_msgs/msg/Header", HDR_BASE),
    ("FLOAT64", "std_msgs/msg/Float64", Float64(data=-12.375)),
    ("MULTI_ARRAY_DIMENSION", "std_msgs/msg/MultiArrayDimension", DIM_ROWS),
    ("MULTI_ARRAY_LAYOUT", "std_msgs/msg/MultiArrayLayout", LAYOUT),
    (
        "FLOAT64_MULTI_ARRAY",
        "std_msgs/msg/Float64MultiArray",
        Float64MultiArray(layout=LAYOUT, data=[1.0, 2.5, -3.0, 4.125, 5.0, 6.75]),
    ),
    ("VECTOR3", "geometry_msgs/msg/Vector3", Vector3(x=1.5, y=-2.25, z=3.0e10)),
    ("POINT", "geometry_msgs/msg/Point", Point(x=-0.5, y=1e-3, z=123.456)),
    ("QUATERNION", "geometry_msgs/msg/Quaternion", POSE.orientation),
    ("POSE", "geometry_msgs/msg/Pose", POSE),
    ("POSE_STAMPED", "geometry_msgs/msg/PoseStamped", PoseStamped(header=HDR_ODOM, pose=POSE)),
    (
        "POSE_WITH_COVARIANCE",
        "geometry_msgs/msg/PoseWithCovariance",
        PoseWithCovariance(pose=POSE, covariance=COV36),
    ),
    ("TWIST", "geometry_msgs/msg/Twist", TWIST),
    ("TWIST_STAMPED", "geometry_msgs/msg/TwistStamped", TwistStamped(header=HDR_BASE, twist=TWIST)),
    (
        "TWIST_WITH_COVARIANCE",
        "geometry_msgs/msg/TwistWithCovariance",
        TwistWithCovariance(twist=TWIST, covariance=COV36_B),
    ),
    (
        "ACCEL",
        "geometry_msgs/msg/Accel",
        Accel(linear=Vector3(x=0.0, y=0.0, z=-9.81), angular=Vector3(x=0.01, y=-0.02, z=0.03)),
    ),
    (
        "IMU",
        "sensor_msgs/msg/Imu",
        Imu(
            header=Header(stamp=STAMP, frame_id="imu_link"),
            orientation=POSE.orientation,
            orientation_covariance=cov9(0.25),
            angular_velocity=Vector3(x=0.001, y=-0.002, z=0.5),
            angular_velocity_covariance=cov9(-1.0),
            linear_acceleration=Vector3(x=0.3, y=0.0, z=9.80665),
            linear_acceleration_covariance=cov9(0.125),
        ),
    ),
    (
        "JOINT_STATE",
        "sensor_msgs/msg/JointState",
        JointState(
            header=HDR_BASE,
            name=["boom", "bucket_tilt", "steer"],
            position=[0.1, -0.2, 0.3],
            velocity=[1.5],
            effort=[],
        ),
    ),
    (
        "ODOMETRY",
        "nav_msgs/msg/Odometry",
        Odometry(
            header=HDR_ODOM,
            child_frame_id="base_link",
            pose=PoseWithCovariance(pose=POSE, covariance=COV36),
            twist=TwistWithCovariance(twist=TWIST, covariance=COV36_B),
        ),
    ),
    (
        "PATH",
        "nav_msgs/msg/Path",
        Path(
            header=HDR_MAP,
            poses=[PoseStamped(header=HDR_MAP, pose=POSE), PoseStamped(header=HDR_ODOM, pose=POSE)],
        ),
    ),
    ("CLOCK", "rosgraph_msgs/msg/Clock", Clock(clock=STAMP)),
    ("KEY_VALUE", "diagnostic_msgs/msg/KeyValue", KeyValue(key="gear", value="F2")),
    ("DIAGNOSTIC_STATUS", "diagnostic_msgs/msg/DiagnosticStatus", STATUS_WARN),
    (
        "DIAGNOSTIC_ARRAY",
        "diagnostic_msgs/msg/DiagnosticArray",
        DiagnosticArray(header=HDR_BASE, status=[STATUS_WARN, STATUS_STALE]),
    ),
]


PV_DOUBLE = ParameterValue(
    type=3, bool_value=False, integer_value=0, double_value=0.7267, string_value="",
    byte_array_value=[], bool_array_value=[], integer_array_value=[],
    double_array_value=[], string_array_value=[],
)
PV_MIXED = ParameterValue(
    type=9, bool_value=True, integer_value=-5, double_value=-1.5, string_value="feedback_ff",
    byte_array_value=[1, 255], bool_array_value=[True, False, True], integer_array_value=[7, -8],
    double_array_value=[0.5, 1e300], string_array_value=["a", "bc"],
)
P_KP = Parameter(name="regions.low.kp_per_mps", value=PV_DOUBLE)
P_MODE = Parameter(name="feed_forward", value=PV_MIXED)
DESC = ParameterDescriptor(
    name="regions.low.kp_per_mps", type=3, description="thesis Table 4 (stroke per m/s)",
    additional_constraints="", read_only=False, dynamic_typing=False,
    floating_point_range=[FloatingPointRange(from_value=0.0, to_value=100.0, step=0.0)],
    integer_range=[],
)
DESC_INT = ParameterDescriptor(
    name="seed", type=2, description="", additional_constraints="integer >= 0",
    read_only=True, dynamic_typing=False, floating_point_range=[],
    integer_range=[IntegerRange(from_value=0, to_value=9223372036854775807, step=1)],
)
RESULT_BAD = SetParametersResult(successful=False, reason="kp_per_mps = -1: must be in [0, 100]")
RCL_SAMPLES: list[tuple[str, str, IdlStruct]] = [
    ("PARAMETER_VALUE", "rcl_interfaces/msg/ParameterValue", PV_MIXED),
    ("PARAMETER", "rcl_interfaces/msg/Parameter", P_KP),
    ("FLOATING_POINT_RANGE", "rcl_interfaces/msg/FloatingPointRange", FloatingPointRange(from_value=-1.0, to_value=1.0, step=0.25)),
    ("INTEGER_RANGE", "rcl_interfaces/msg/IntegerRange", IntegerRange(from_value=-3, to_value=3, step=2)),
    ("PARAMETER_DESCRIPTOR", "rcl_interfaces/msg/ParameterDescriptor", DESC),
    ("SET_PARAMETERS_RESULT", "rcl_interfaces/msg/SetParametersResult", RESULT_BAD),
    ("LIST_PARAMETERS_RESULT", "rcl_interfaces/msg/ListParametersResult", ListParametersResult(names=["a.b", "c"], prefixes=["a"])),
    (
        "PARAMETER_EVENT",
        "rcl_interfaces/msg/ParameterEvent",
        ParameterEvent(stamp=STAMP, node="/cruise_controller", new_parameters=[], changed_parameters=[P_KP, P_MODE], deleted_parameters=[]),
    ),
    (
        "LOG",
        "rcl_interfaces/msg/Log",
        Log(stamp=STAMP, level=30, name="fleet.cruise_controller", msg="parameter set refused",
            file="params.rs", function="wl_node::params", line=412),
    ),
    ("GET_PARAMETERS_REQUEST", "rcl_interfaces/srv/GetParameters_Request", GetParameters_Request(names=["a", "regions.low.ti_s"])),
    ("GET_PARAMETERS_RESPONSE", "rcl_interfaces/srv/GetParameters_Response", GetParameters_Response(values=[PV_DOUBLE, PV_MIXED])),
    ("GET_PARAMETER_TYPES_REQUEST", "rcl_interfaces/srv/GetParameterTypes_Request", GetParameterTypes_Request(names=["x"])),
    ("GET_PARAMETER_TYPES_RESPONSE", "rcl_interfaces/srv/GetParameterTypes_Response", GetParameterTypes_Response(types=[3, 0, 9])),
    ("SET_PARAMETERS_REQUEST", "rcl_interfaces/srv/SetParameters_Request", SetParameters_Request(parameters=[P_KP, P_MODE])),
    (
        "SET_PARAMETERS_RESPONSE",
        "rcl_interfaces/srv/SetParameters_Response",
        SetParameters_Response(results=[SetParametersResult(successful=True, reason=""), RESULT_BAD]),
    ),
    ("SET_PARAMETERS_ATOMICALLY_REQUEST", "rcl_interfaces/srv/SetParametersAtomically_Request", SetParametersAtomically_Request(parameters=[P_KP])),
    ("SET_PARAMETERS_ATOMICALLY_RESPONSE", "rcl_interfaces/srv/SetParametersAtomically_Response", SetParametersAtomically_Response(result=RESULT_BAD)),
    ("LIST_PARAMETERS_REQUEST", "rcl_interfaces/srv/ListParameters_Request", ListParameters_Request(prefixes=["regions"], depth=2)),
    (
        "LIST_PARAMETERS_RESPONSE",
        "rcl_interfaces/srv/ListParameters_Response",
        ListParameters_Response(result=ListParametersResult(names=["regions.low.ti_s"], prefixes=["regions.low"])),
    ),
    ("DESCRIBE_PARAMETERS_REQUEST", "rcl_interfaces/srv/DescribeParameters_Request", DescribeParameters_Request(names=["seed"])),
    ("DESCRIBE_PARAMETERS_RESPONSE", "rcl_interfaces/srv/DescribeParameters_Response", DescribeParameters_Response(descriptors=[DESC, DESC_INT])),
]
SAMPLES += RCL_SAMPLES

# --------------------------------------------------------------------------
# Convert a cyclonedds sample into a rosbags message, driven by rosbags' own
# Jazzy field definitions (a field-name mismatch fails here).

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# rosbags' store has the messages but not the services: register each
# service's request and reply from the Jazzy .srv text.
SRV_DEFS = {
    "GetParameters": ("string[] names", "ParameterValue[] values"),
    "GetParameterTypes": ("string[] names", "uint8[] types"),
    "SetParameters": ("Parameter[] parameters", "SetParametersResult[] results"),
    "SetParametersAtomically": ("Parameter[] parameters", "SetParametersResult result"),
    "ListParameters": ("string[] prefixes\nuint64 depth", "ListParametersResult result"),
    "DescribeParameters": ("string[] names", "ParameterDescriptor[] descriptors"),
}
for _name, (_req, _resp) in SRV_DEFS.items():
    for _part, _text in (("Request", _req), ("Response", _resp)):
        _text = "\n".join(
            ("rcl_interfaces/msg/" + line if line.split()[0][0].isupper() else line)
            for line in _text.split("\n")
        )
        # rosbags files a name under <pkg>/<kind>/msg/<Name>; keep the srv form.
        _defs = get_types_from_msg(_text, f"rcl_interfaces/srv/{_name}_{_part}")
        TYPESTORE.register({k.replace("/srv/msg/", "/srv/"): v for k, v in _defs.items()})

NUMPY_DTYPES = {
    "float64": np.float64,
    "uint8": np.uint8,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "bool": np.bool_,
    "byte": np.uint8,
}


def to_rosbags(typename: str, obj: object) -> object:
    _consts, fdefs = TYPESTORE.fielddefs[typename]
    py_fields = [f.name for f in fields(obj)]  # type: ignore[arg-type]
    ros_fields = [name for name, _ in fdefs]
    if py_fields != ros_fields:
        raise SystemExit(f"{typename}: fields {py_fields} != Jazzy {ros_fields}")
    kwargs = {}
    for name, (nodetype, desc) in fdefs:
        value = getattr(obj, name)
        if nodetype == Nodetype.NAME:
            kwargs[name] = to_rosbags(desc, value)
        elif nodetype == Nodetype.BASE:
            kwargs[name] = value
        elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (elem_type, elem_desc), _size = desc
            if elem_type == Nodetype.NAME:
                kwargs[name] = [to_rosbags(elem_desc, v) for v in value]
            elif elem_desc[0] == "string":
                kwargs[name] = list(value)
            else:
                kwargs[name] = np.array(value, dtype=NUMPY_DTYPES[elem_desc[0]])
        else:
            raise SystemExit(f"{typename}.{name}: unhandled node type {nodetype}")
    return TYPESTORE.types[typename](**kwargs)


def rust_hex_literal(data: bytes) -> str:
    """A concat!() of 32-byte hex lines, readable in a diff (a plain string
    literal when one line is enough)."""
    hexs = data.hex()
    lines = [hexs[i : i + 64] for i in range(0, len(hexs), 64)]
    if len(lines) == 1:
        return f'"{lines[0]}"'
    return "concat!(\n" + "".join(f'            "{line}",\n' for line in lines) + "        )"


def main() -> None:
    out = []
    for const, typename, sample in SAMPLES:
        assert is_dataclass(sample)
        dds = bytes(sample.serialize(use_version_2=False))
        bag = bytes(TYPESTORE.serialize_cdr(to_rosbags(typename, sample), typename))
        if dds != bag:
            raise SystemExit(f"{typename}: cyclonedds and rosbags disagree\n{dds.hex()}\n{bag.hex()}")
        if bag[:4] != b"\x00\x01\x00\x00":
            raise SystemExit(f"{typename}: unexpected encapsulation header {bag[:4].hex()}")
        # Round trip through rosbags too, so a deserializer also agrees.
        TYPESTORE.deserialize_cdr(bag, typename)
        # Indented for the `mod vectors` it is pasted into.
        out.append(
            f"    /// `{typename}`, {len(bag)} bytes with the header.\n"
            f"    pub const {const}: Vector = Vector {{\n"
            f'        type_name: "{typename}",\n'
            f"        hex: {rust_hex_literal(bag)},\n"
            f"    }};\n"
        )
    sys.stdout.write("\n".join(out))


if __name__ == "__main__":
    main()
