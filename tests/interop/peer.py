"""A ROS 2 peer made of stock parts only: Eclipse Cyclone DDS (the DDS under
rmw_cyclonedds_cpp) for the wire, and the rosbags Jazzy type store for the
message definitions. Nothing of the wheel-loader project is used here: the
DDS types are generated from the type store's standard definitions, the way
rosidl turns a .msg into IDL (`pkg::msg::dds_::Name_`), and samples are
decoded from their raw CDR bytes with rosbags' own deserializer.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import cyclonedds.idl.types as t
from cyclonedds._clayer import ddspy_take
from cyclonedds.core import InstanceState, Policy, Qos, SampleState, ViewState
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

# Cyclone on loopback only (the namespace has nothing else), multicast on.
CYCLONEDDS_URI = (
    '<CycloneDDS><Domain id="any"><General><Interfaces>'
    '<NetworkInterface name="lo" multicast="true"/>'
    "</Interfaces></General></Domain></CycloneDDS>"
)
os.environ.setdefault("CYCLONEDDS_URI", CYCLONEDDS_URI)

# The rcl_interfaces parameter services, from the standard .srv files
# (rosidl splits each into _Request and _Response messages). rosbags' store
# holds messages only.
SRV_DEFINITIONS = {
    "rcl_interfaces/srv/GetParameters": (
        "string[] names",
        "rcl_interfaces/ParameterValue[] values",
    ),
    "rcl_interfaces/srv/SetParameters": (
        "rcl_interfaces/Parameter[] parameters",
        "rcl_interfaces/SetParametersResult[] results",
    ),
}


def typestore():
    """The Jazzy type store, with the parameter services' request/response types."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    extra = {}
    for srv, (req, rep) in SRV_DEFINITIONS.items():
        for text, suffix in ((req, "_Request"), (rep, "_Response")):
            (fielddef,) = get_types_from_msg(text, srv + suffix).values()
            extra[srv + suffix] = fielddef
    ts.register(extra)
    return ts


TS = typestore()

_BASE = {
    "bool": bool,
    "byte": t.uint8,
    "char": t.uint8,
    "int8": t.int8,
    "uint8": t.uint8,
    "int16": t.int16,
    "uint16": t.uint16,
    "int32": t.int32,
    "uint32": t.uint32,
    "int64": t.int64,
    "uint64": t.uint64,
    "float32": t.float32,
    "float64": t.float64,
}


def dds_type_name(ros_type: str) -> str:
    """`geometry_msgs/msg/Twist` -> `geometry_msgs::msg::dds_::Twist_` (rosidl's DDS mangling)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str | None:
    """The inverse of dds_type_name, or None for a non-ROS type."""
    parts = dds_type.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        return None
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


_classes: dict[str, type] = {}


def _field_type(node) -> Any:
    kind, spec = node
    if kind == Nodetype.BASE:
        name, bound = spec
        if name == "string":
            return t.bounded_str[bound] if bound else str
        return _BASE[name]
    if kind == Nodetype.NAME:
        return idl_class(spec)
    if kind == Nodetype.ARRAY:
        inner, n = spec
        return t.array[_field_type(inner), n]
    if kind == Nodetype.SEQUENCE:
        inner, bound = spec
        return t.sequence[_field_type(inner), bound] if bound else t.sequence[_field_type(inner)]
    raise ValueError(f"unsupported node {node}")


def idl_class(ros_type: str) -> type[IdlStruct]:
    """A Cyclone IDL struct for a ROS type, generated from the type store's definition."""
    if ros_type not in _classes:
        _consts, fields = TS.fielddefs[ros_type]
        if not fields:  # rosidl gives empty messages one dummy byte
            members = {"structure_needs_at_least_one_member": t.uint8}
        else:
            members = {name: _field_type(node) for name, node in fields}
        _classes[ros_type] = make_idl_struct(
            ros_type.replace("/", "_"), dds_type_name(ros_type), members
        )
    return _classes[ros_type]


def qos(reliable: bool, transient_local: bool = False, depth: int = 10) -> Qos:
    """Reader/writer QoS as rmw sets it; XCDR1 like every rmw (use_cdrv0_representation)."""
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        if reliable
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


# rclpy's default (`ros2 topic pub` without --qos-*): reliable, volatile, keep last 10.
RCLPY_DEFAULT = dict(reliable=True, transient_local=False, depth=10)


class Peer:
    """One DDS participant on a domain, with typed writers and raw-byte readers."""

    def __init__(self, domain: int = 0):
        self.dp = DomainParticipant(domain)
        self._topics: dict[str, Topic] = {}

    def topic(self, dds_name: str, ros_type: str) -> Topic:
        key = f"{dds_name}|{ros_type}"
        if key not in self._topics:
            self._topics[key] = Topic(self.dp, dds_name, idl_class(ros_type))
        return self._topics[key]

    def writer(self, ros_name: str, ros_type: str, q: Qos, prefix: str = "rt") -> DataWriter:
        return DataWriter(self.dp, self.topic(prefix + ros_name, ros_type), q)

    def reader(self, ros_name: str, ros_type: str, q: Qos, prefix: str = "rt") -> "RawReader":
        return RawReader(DataReader(self.dp, self.topic(prefix + ros_name, ros_type), q), ros_type)

    def message(self, ros_type: str, **values) -> bytes:
        """A sample serialized with rosbags (XCDR1, little endian), from plain
        values (nested dicts for nested messages), for write_raw."""
        return TS.serialize_cdr(build_rosbags(ros_type, values), ros_type)


def _zero(kind, spec):
    if kind == Nodetype.BASE:
        name = spec[0]
        return "" if name == "string" else (False if name == "bool" else (0.0 if name.startswith("float") else 0))
    if kind == Nodetype.ARRAY:
        inner, n = spec
        if inner[0] == Nodetype.NAME:
            return [build_rosbags(inner[1], {}) for _ in range(n)]
        return [_zero(*inner) for _ in range(n)]
    return []


@dataclass
class Received:
    """One sample: the raw CDR bytes (with the 4-byte encapsulation header) and when it came."""

    data: bytes
    time_ns: int
    source_ns: int


class RawReader:
    """A reader that hands out the serialized bytes, skipping dispose/unregister
    notifications (Cyclone reports one when a RustDDS writer goes away)."""

    MASK = SampleState.Any | ViewState.Any | InstanceState.Any

    def __init__(self, reader: DataReader, ros_type: str):
        self.reader = reader
        self.ros_type = ros_type
        self.samples: list[Received] = []

    def poll(self, now_ns: int) -> int:
        n = 0
        while True:
            got = ddspy_take(self.reader._ref, self.MASK, 256)
            if isinstance(got, int):
                raise RuntimeError(f"take failed: {got}")
            for data, info in got:
                if info.valid_data:
                    self.samples.append(Received(bytes(data), now_ns, info.source_timestamp))
                    n += 1
            if len(got) < 256:
                return n

    def decoded(self) -> list:
        """Every sample, decoded with rosbags from its CDR bytes."""
        return [TS.deserialize_cdr(s.data, self.ros_type) for s in self.samples]

    def matched(self) -> int:
        return self.reader.get_subscription_matched_status().current_count


@dataclass
class Endpoint:
    topic: str
    dds_type: str
    reliable: bool
    transient_local: bool
    participant: str
    key: str = field(default="")


def write_raw(writer: DataWriter, data: bytes) -> None:
    """Publish already-serialized CDR (with its encapsulation header), as `ros2 bag play` does."""
    from cyclonedds._clayer import ddspy_write

    data = bytes(data)
    ret = ddspy_write(writer._ref, data.ljust((len(data) + 3) & ~3, b"\0"))
    if ret is not None and ret < 0:
        raise RuntimeError(f"write failed: {ret}")


_wire: dict[str, type] = {}


def _service_wire_class(ros_type: str) -> type[IdlStruct]:
    """rmw_cyclonedds_cpp's request/reply on the wire: the 16-byte request header
    (client guid, sequence number) in the payload, then the message's fields."""
    if ros_type not in _wire:
        _consts, fields = TS.fielddefs[ros_type]
        members = {"client_guid": t.uint64, "sequence_number": t.int64}
        members.update({name: _field_type(node) for name, node in fields})
        _wire[ros_type] = make_idl_struct(
            ros_type.replace("/", "_") + "_wire", dds_type_name(ros_type), members
        )
    return _wire[ros_type]


class ServiceClient:
    """A service client as rmw_cyclonedds_cpp makes one (`ros2 param` under
    RMW_IMPLEMENTATION=rmw_cyclonedds_cpp): topics rq/<service>Request and
    rr/<service>Reply, QoS reliable/volatile/keep last 10 (rmw's services
    default), replies matched by the client guid and sequence number."""

    def __init__(self, p: Peer, service: str, srv_type: str, guid: int = 0x0123456789ABCDEF):
        self.srv_type = srv_type
        q = qos(True, False, depth=10)
        req_t, rep_t = srv_type + "_Request", srv_type + "_Response"
        self.req_topic = Topic(p.dp, f"rq{service}Request", _service_wire_class(req_t))
        self.rep_topic = Topic(p.dp, f"rr{service}Reply", _service_wire_class(rep_t))
        self.writer = DataWriter(p.dp, self.req_topic, q)
        self.reader = RawReader(DataReader(p.dp, self.rep_topic, q), rep_t)
        self.guid = guid
        self.seq = 0

    def ready(self) -> bool:
        return (self.writer.get_publication_matched_status().current_count > 0
                and self.reader.matched() > 0)

    def call(self, timeout_s: float = 5.0, **request):
        import struct
        import time

        self.seq += 1
        body = bytes(TS.serialize_cdr(build_rosbags(self.srv_type + "_Request", request), self.srv_type + "_Request"))
        data = body[:4] + struct.pack("<Qq", self.guid, self.seq) + body[4:]
        write_raw(self.writer, data)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.reader.poll(time.time_ns())
            for s in self.reader.samples:
                guid, seq = struct.unpack_from("<Qq", s.data, 4)
                if guid == self.guid and seq == self.seq:
                    return TS.deserialize_cdr(s.data[:4] + s.data[20:], self.srv_type + "_Response")
            time.sleep(0.01)
        raise TimeoutError(f"no reply from {self.req_topic.name} within {timeout_s} s")


def build_rosbags(ros_type: str, values: dict):
    """A rosbags message object from plain values (nested dicts / lists of dicts)."""
    cls = TS.types[ros_type]
    _consts, fields = TS.fielddefs[ros_type]
    kwargs = {}
    import numpy as np

    for name, (kind, spec) in fields:
        v = values.get(name)
        if kind == Nodetype.NAME:
            kwargs[name] = build_rosbags(spec, v or {})
        elif kind == Nodetype.SEQUENCE and spec[0][0] == Nodetype.NAME:
            kwargs[name] = [build_rosbags(spec[0][1], x) for x in (v or [])]
        elif kind in (Nodetype.SEQUENCE, Nodetype.ARRAY) and spec[0][0] == Nodetype.BASE and spec[0][1][0] != "string":
            dtype = {"float64": np.float64, "float32": np.float32, "bool": np.bool_, "int64": np.int64,
                     "uint8": np.uint8, "byte": np.uint8, "char": np.uint8}.get(spec[0][1][0], np.int64)
            kwargs[name] = np.array(v if v is not None else _zero(kind, spec), dtype=dtype)
        elif v is None:
            kwargs[name] = _zero(kind, spec)
        else:
            kwargs[name] = v
    return cls(**kwargs)
