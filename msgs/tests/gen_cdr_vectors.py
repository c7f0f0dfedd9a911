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

    python3 -m venv /tmp/msgs-venv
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
from rosbags.typesys import Stores, get_typestore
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

# --------------------------------------------------------------------------
# Convert a cyclonedds sample into a rosbags message, driven by rosbags' own
# Jazzy field definitions (a field-name mismatch fails here).

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

NUMPY_DTYPES = {"float64": np.float64, "uint8": np.uint8, "int32": np.int32, "uint32": np.uint32}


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
