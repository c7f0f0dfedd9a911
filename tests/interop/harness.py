"""The node set as a ROS 2 user meets it: four processes started like
`ros2 launch` would, and stock tools around them (a `ros2 topic pub`, a
`ros2 bag record -a`, a `ros2 node list`), all built from peer.py.

The whole run is done once per test session (run_session) and every test
asserts on what it recorded, so the suite costs one node-set start-up plus
about half a minute of driving.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import Policy
from rosbags.interfaces import Qos as BagQos
from rosbags.interfaces import QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

import peer

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("WL_BIN_DIR", ROOT / "target" / "debug"))
NODES = ["plant_sim", "terrain_pitch", "power_optimizer", "cruise_controller"]
SCENARIO = ROOT / "tests" / "interop" / "slope.yaml"
DOMAIN = int(os.environ.get("ROS_DOMAIN_ID", "0"))

# Driving phases: (seconds, speed m/s, publisher QoS as `ros2 topic pub --qos-reliability`).
PHASES = [(14.0, 2.5, "reliable"), (12.0, 1.5, "best_effort"), (5.0, 1.5, "best_effort")]
# `ros2 param set /cruise_controller regions.low.kp_per_mps 0.9` one second into the last phase
# (Table 4's 0.7267 raised 1.9 dB: inside the region's gain margin on either model, which rule
# gain-stability keeps at least 0.5 dB; 1.5 is refused on the elaborated model).
PARAM_NODE = "/cruise_controller"
PARAM_NAME = "regions.low.kp_per_mps"
PARAM_VALUE = 0.9
CMD_RATE_HZ = 10.0  # `ros2 topic pub --rate 10`
RECORD_S = 8.0  # `wheel-loader record --duration`


def now_ns() -> int:
    return time.time_ns()


def drive(nodes: "NodeSet", p: "peer.Peer", writer, speed_mps, seconds: float, readers,
          each=None, until=None) -> int:
    """An operator's `/cmd_vel` for `seconds` (or until `until()` holds): `linear.x =
    speed_mps(elapsed_s)` published at CMD_RATE_HZ (as `ros2 topic pub --rate 10` whose
    value the operator changes), the `readers` polled meanwhile (and `each()` called),
    failing if a node dies. Returns when it started (time_ns)."""
    start, start_ns = time.monotonic(), now_ns()
    next_pub = start
    while time.monotonic() < start + seconds and not (until is not None and until()):
        assert nodes.alive(), "a node died; see " + ", ".join(str(x) for x in nodes.logs.values())
        now = time.monotonic()
        if now >= next_pub:
            msg = p.message("geometry_msgs/msg/Twist", linear={"x": speed_mps(now - start)})
            peer.write_raw(writer, msg)
            next_pub += 1.0 / CMD_RATE_HZ
        for r in readers:
            r.poll(now_ns())
        if each is not None:
            each()
        time.sleep(0.004)
    return start_ns


def largest_stroke_step(cmds) -> tuple[float, float] | None:
    """The largest change of `pump_swash` between consecutive `/cruise_controller/command`s
    (by stamp) and the stamp it came at; printed by the shuttle tests, not asserted: on the
    wall clock it depends on the load (crates/nodes/core/tests/virtual_time.rs holds it)."""
    strokes = sorted((stamp_s(c.header), c.position[c.name.index("pump_swash")]) for c in cmds)
    steps = [(abs(b - a), t) for (_, a), (t, b) in zip(strokes, strokes[1:])]
    return max(steps) if steps else None


class NodeSet:
    """The four node executables, each its own process, stopped with SIGINT by PID."""

    def __init__(self, extra_args: list[str] | None = None, log_dir: Path | None = None,
                 domain: int = DOMAIN, scenario: Path = SCENARIO):
        self.procs: list[subprocess.Popen] = []
        self.logs: dict[str, Path] = {}
        env = dict(os.environ, ROS_DISTRO="jazzy", ROS_DOMAIN_ID=str(domain))
        for n in NODES:
            exe = BIN / n
            if not exe.is_file():
                raise FileNotFoundError(f"{exe} missing: build with `cargo build` (or set WL_BIN_DIR)")
            log = (log_dir or Path("/tmp")) / f"{n}.log"
            self.logs[n] = log
            # Project options, then the ROS arguments in rcl form (extra_args are ROS arguments).
            args = [str(exe), "--scenario", str(scenario),
                    "--ros-args", "--params-file", str(ROOT / "config/iha_machine.yaml")]
            self.procs.append(
                subprocess.Popen(args + (extra_args or []), cwd=ROOT, env=env,
                                 stdin=subprocess.DEVNULL, stdout=log.open("w"), stderr=subprocess.STDOUT)
            )

    def alive(self) -> bool:
        return all(p.poll() is None for p in self.procs)

    def stop(self) -> list[int]:
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = []
        for p in self.procs:
            try:
                codes.append(p.wait(timeout=10))
            except subprocess.TimeoutExpired:
                p.kill()
                codes.append(p.wait())
        return codes


@dataclass
class Discovered:
    """A remote or local writer seen on DCPSPublication (what `ros2 topic list -v` shows)."""

    topic: str  # ROS name, /cmd_vel
    ros_type: str
    reliable: bool
    transient_local: bool
    depth: int


def discovered_writers(reader: BuiltinDataReader, seen: dict[str, list[Discovered]]) -> None:
    for ep in reader.take(N=256):
        name = getattr(ep, "topic_name", None)
        if not name or not name.startswith("rt/"):
            continue
        ros_type = peer.ros_type_name(ep.type_name)
        if ros_type is None or ros_type not in peer.TS.fielddefs:
            continue
        q = ep.qos
        rel = q[Policy.Reliability]
        dur = q[Policy.Durability]
        hist = q[Policy.History]
        d = Discovered(
            ep.topic_name[2:], ros_type,
            isinstance(rel, Policy.Reliability.Reliable),
            dur == Policy.Durability.TransientLocal,
            getattr(hist, "depth", 0),
        )
        seen.setdefault(d.topic, []).append(d)


def bag_qos(d: Discovered) -> BagQos:
    """An offered QoS profile as rosbag2 stores it."""
    return BagQos(
        QosHistory.KEEP_LAST, d.depth,
        QosReliability.RELIABLE if d.reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if d.transient_local else QosDurability.VOLATILE,
        QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False,
    )


@dataclass
class Session:
    """Everything one run recorded."""

    topics: dict[str, peer.RawReader] = field(default_factory=dict)  # the `ros2 bag record -a` readers
    offered: dict[str, list[Discovered]] = field(default_factory=dict)
    matrix: dict[str, dict[tuple[bool, bool], int]] = field(default_factory=dict)
    # Latched topics: per (topic, reliable, transient_local) of a reader made
    # 6 s in, how many samples it got that were sent before it existed.
    late_history: dict[tuple[str, bool, bool], int] = field(default_factory=dict)
    discovery: list = field(default_factory=list)  # (ParticipantEntitiesInfo, source ns)
    cmd: list[tuple[int, float, str]] = field(default_factory=list)  # (wall ns, speed, qos)
    phase_ends_ns: list[int] = field(default_factory=list)
    bags: dict[str, Path] = field(default_factory=dict)
    record_dir: Path | None = None
    record_rc: int | None = None
    record_log: str = ""
    # `wheel-loader record` without --duration, stopped by SIGINT / killed by SIGKILL.
    stopped: dict[str, tuple[Path, int]] = field(default_factory=dict)
    # The parameter calls: get before, set, get after, and when the set was answered.
    params: dict = field(default_factory=dict)
    node_codes: list[int] = field(default_factory=list)
    start_ns: int = 0


MATRIX = [(True, False), (True, True), (False, False), (False, True)]  # (reliable, transient_local)


def run_session(out: Path) -> Session:
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    s = Session()
    p = peer.Peer(DOMAIN)
    pubs = BuiltinDataReader(p.dp, BuiltinTopicDcpsPublication)
    info = p.reader("ros_discovery_info", "rmw_dds_common/msg/ParticipantEntitiesInfo",
                    peer.qos(True, True, depth=100), prefix="")
    # The QoS matrix: four readers on every topic of the node set, made before it starts.
    table = topic_table()
    qreaders = {
        (name, rel, tl): p.reader(name, ty, peer.qos(rel, tl, depth=1000))
        # /parameter_events carries a sample only when a node starts (before
        # these readers match) or a parameter is set (the run sets none).
        for name, ty in table.items() if name not in ("/cmd_vel", "/parameter_events")
        for rel, tl in MATRIX
    }
    get_client = peer.ServiceClient(p, PARAM_NODE + "/get_parameters", "rcl_interfaces/srv/GetParameters")
    set_client = peer.ServiceClient(p, PARAM_NODE + "/set_parameters", "rcl_interfaces/srv/SetParameters")
    nodes = NodeSet(log_dir=out)
    s.start_ns = now_ns()
    recorder = None
    record_started = False
    stoppable: dict[str, subprocess.Popen] = {}
    try:
        writer = None
        late = {}
        t0 = time.monotonic()
        for phase, (dur, speed, kind) in enumerate(PHASES):
            if writer is not None:
                del writer  # the reliable publisher goes away, as when `ros2 topic pub` is stopped
            writer = p.writer("/cmd_vel", "geometry_msgs/msg/Twist",
                              peer.qos(kind == "reliable", False, depth=10))
            msg = p.message("geometry_msgs/msg/Twist", linear={"x": speed})
            end = time.monotonic() + dur
            next_pub = time.monotonic()
            while time.monotonic() < end:
                if not nodes.alive():
                    raise RuntimeError("a node died; see " + ", ".join(str(x) for x in nodes.logs.values()))
                tnow = time.monotonic()
                if tnow >= next_pub:
                    peer.write_raw(writer, msg)
                    s.cmd.append((now_ns(), speed, kind))
                    next_pub += 1.0 / CMD_RATE_HZ
                discovered_writers(pubs, s.offered)
                # `ros2 bag record -a`: subscribe to each topic once seen, with rosbag2's adapted QoS.
                for name, ds in s.offered.items():
                    if name not in s.topics:
                        rel = all(d.reliable for d in ds)
                        tl = all(d.transient_local for d in ds)
                        s.topics[name] = p.reader(name, ds[0].ros_type, peer.qos(rel, tl, depth=1000))
                for r in s.topics.values():
                    r.poll(now_ns())
                for r in qreaders.values():
                    r.poll(now_ns())
                info.poll(now_ns())
                if not record_started and tnow - t0 > 3.0:
                    recorder = start_record(out / "wl_record")
                    s.record_dir = out / "wl_record"
                    record_started = True
                    stoppable = {sig: start_record(out / f"wl_record_{sig}", None) for sig in ("SIGINT", "SIGKILL")}
                if stoppable and tnow - t0 > 7.5:
                    for sig, proc in stoppable.items():
                        proc.send_signal(getattr(signal, sig))
                        s.stopped[sig] = (out / f"wl_record_{sig}", proc.wait(timeout=10))
                    stoppable = {}
                if not late and tnow - t0 > 6.0:
                    # Latched topics: does a reader that joins late get the last sample?
                    late_ns = now_ns()
                    late = {(n, rel, tl): p.reader(n, table[n], peer.qos(rel, tl, depth=10))
                            for n in ("/terrain_ahead", "/rosout") for rel, tl in MATRIX}
                for r in late.values():
                    r.poll(now_ns())
                if phase == len(PHASES) - 1 and not s.params and end - time.monotonic() < dur - 1.0:
                    s.params = call_parameters(get_client, set_client)
                time.sleep(0.004)
            s.phase_ends_ns.append(now_ns())
        s.late_history = {k: sum(1 for x in r.samples if x.source_ns < late_ns) for k, r in late.items()}
    finally:
        if recorder is not None:
            try:
                s.record_rc = recorder.wait(timeout=20)
            except subprocess.TimeoutExpired:
                recorder.send_signal(signal.SIGINT)
                s.record_rc = recorder.wait(timeout=10)
            s.record_log = (out / "wl_record.log").read_text()
        for proc in stoppable.values():
            proc.kill()
            proc.wait()
        s.node_codes = nodes.stop()
        # The nodes' last words (/rosout, /diagnostics) and the final samples.
        for _ in range(50):
            for r in list(s.topics.values()) + list(qreaders.values()):
                r.poll(now_ns())
            time.sleep(0.01)
    for (name, rel, tl), r in qreaders.items():
        s.matrix.setdefault(name, {})[(rel, tl)] = len(r.samples)
    s.discovery = [(peer.TS.deserialize_cdr(x.data, info.ros_type), x.source_ns) for x in info.samples]
    s.bags = write_bags(s, out)
    return s


def call_parameters(get_client: peer.ServiceClient, set_client: peer.ServiceClient) -> dict:
    """`ros2 param get`, `ros2 param set`, `ros2 param get` over rmw_cyclonedds' service mapping."""
    if not (get_client.ready() and set_client.ready()):
        return {"missing": f"no {PARAM_NODE} get_parameters/set_parameters service (Cyclone mapping) matched"}
    try:
        before = get_client.call(names=[PARAM_NAME])
    except TimeoutError as e:
        return {"missing": f"{e}: the server does not answer rmw_cyclonedds' service mapping"}
    sent_ns = now_ns()
    result = set_client.call(parameters=[{"name": PARAM_NAME, "value": {"type": 3, "double_value": PARAM_VALUE}}])
    answered_ns = now_ns()
    after = get_client.call(names=[PARAM_NAME])
    return {"before": before, "set": result, "after": after, "sent_ns": sent_ns, "answered_ns": answered_ns}


def start_record(out: Path, duration: float | None = RECORD_S) -> subprocess.Popen:
    exe = BIN / "wheel-loader"
    env = dict(os.environ, ROS_DISTRO="jazzy", ROS_DOMAIN_ID=str(DOMAIN))
    log = out.with_name(out.name + ".log").open("w")
    extra = ["--duration", str(duration)] if duration else []
    return subprocess.Popen([str(exe), "record", "--out", str(out)] + extra,
                            cwd=ROOT, env=env, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)


def write_bags(s: Session, out: Path) -> dict[str, Path]:
    """The recording as `ros2 bag record -a -s mcap` and `-s sqlite3` would store it (rosbags' Writer)."""
    bags = {}
    for plugin, name in ((StoragePlugin.MCAP, "mcap"), (StoragePlugin.SQLITE3, "sqlite3")):
        path = out / f"bag_{name}"
        with Writer(path, version=9, storage_plugin=plugin) as w:
            conns = {
                topic: w.add_connection(topic, r.ros_type, typestore=peer.TS,
                                        offered_qos_profiles=[bag_qos(d) for d in s.offered[topic]])
                for topic, r in s.topics.items()
            }
            msgs = sorted(((rec.time_ns, topic, rec.data) for topic, r in s.topics.items() for rec in r.samples))
            for ts, topic, data in msgs:
                w.write(conns[topic], ts, data)
        bags[name] = path
    return bags


def topic_table() -> dict[str, str]:
    """The node set's topics and types, as the generated topic table lists them."""
    rows = {}
    text = (ROOT / "docs" / "reference" / "topics.md").read_text()
    start = text.index("| topic | type | publisher |")
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip().strip("`") for c in line.strip("|").split("|")]
        # Relative names resolve in the root namespace here (`odom` is `/odom`).
        name = cells[0] if cells[0].startswith("/") else "/" + cells[0]
        rows[name] = cells[1]
    return rows


def pitch(q) -> float:
    """Rotation about y of a quaternion (ZYX Euler, as tf2's getRPY)."""
    n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z
    return math.asin(max(-1.0, min(1.0, 2.0 * (q.w * q.y - q.z * q.x) / n2)))


def stamp_s(h) -> float:
    return h.stamp.sec + 1e-9 * h.stamp.nanosec
