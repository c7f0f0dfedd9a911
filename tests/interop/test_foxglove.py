"""`wheel-loader launch --foxglove` seen by a Foxglove client.

A short wall-clock run of the node set (the suite's slope, 12 s, the
launcher driving /cmd_vel at the scenario's 9 km/h) with the bridge on, and
an independent client of the Foxglove WebSocket protocol (foxglove_client.py,
from the published specification) connected to it: it lists the channels,
subscribes to /odom and /joint_states, and decodes the CDR payloads with
rosbags' standard Jazzy definitions. The speed it sees must be the run's
trace.csv at the same stamps.
"""

from __future__ import annotations

import asyncio
import os
import signal
import socket
import subprocess

import pytest
from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsSubscription

import foxglove_client
import harness
import peer

TS = peer.TS
BRIDGE_DOMAIN = (harness.DOMAIN + 70) % 230
DURATION_S = 12


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("isolated", [False, True], ids=["same_namespace", "isolated"])
def test_foxglove_client_lists_every_topic_and_sees_the_traces_speed(isolated):
    """With `--isolated` the nodes and the bridge run in a namespace of their
    own, and the client reaches them through the launcher's forwarding."""
    out = harness.ROOT / "target" / "interop" / ("foxglove_isolated" if isolated else "foxglove")
    out.mkdir(parents=True, exist_ok=True)
    scn = out / "foxglove.yaml"
    text = harness.SCENARIO.read_text().replace("duration_s: 120", f"duration_s: {DURATION_S}")
    assert f"duration_s: {DURATION_S}" in text
    scn.write_text(text.replace("name: interop_slope", "name: interop_foxglove"))
    port = free_port()
    env = dict(os.environ, ROS_DISTRO="jazzy", ROS_DOMAIN_ID=str(BRIDGE_DOMAIN))
    log = out / "launch.log"
    with log.open("w") as f:
        proc = subprocess.Popen(
            [str(harness.BIN / "wheel-loader"), "launch", "--scenario", str(scn), "--out", str(out / "run"),
             "--foxglove", f"127.0.0.1:{port}"] + (["--isolated"] if isolated else []),
            cwd=harness.ROOT, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=f)
    want = ["/odom", "/joint_states"]
    # `ros2 topic info -v /clock`: every reader on the domain, from DCPSSubscription.
    p = peer.Peer(BRIDGE_DOMAIN)  # sees nothing of an isolated launch
    subs = BuiltinDataReader(p.dp, BuiltinTopicDcpsSubscription)
    clock_readers: list[str] = []

    def done() -> bool:
        for ep in subs.take(N=256):
            if getattr(ep, "topic_name", None) == "rt/clock":
                clock_readers.append(ep.type_name)
        return proc.poll() is not None

    try:
        s = asyncio.run(foxglove_client.run(f"ws://127.0.0.1:{port}", want, until=done))
        rc = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
    launch_log = log.read_text()
    assert rc == 0, f"launch failed:\n{launch_log[-4000:]}"
    for line in s.log:
        print("client:", line)

    # No node advertises ros2-client's wrongly typed /clock reader
    # (builtin_interfaces/Time): the only /clock readers are of the standard
    # type (here the bridge's; the nodes read /clock only with use_sim_time).
    print(f"/clock readers on the domain: {sorted(set(clock_readers))}")
    if not isolated:
        assert clock_readers and set(clock_readers) == {"rosgraph_msgs::msg::dds_::Clock_"}, clock_readers

    # Every topic of the node set that has a writer is a channel, typed as
    # the graph table says, with its ros2msg schema: the standard definition.
    table = harness.topic_table()
    channels = {c.topic: c for c in s.channels.values()}
    print(f"client: {len(channels)} channels: " + ", ".join(f"{t} ({c.schema_name})" for t, c in sorted(channels.items())))
    expected = set(table) - {"/parameter_events"}  # only at start-up, maybe before the bridge looked
    assert expected <= set(channels), f"not advertised: {expected - set(channels)}"
    for topic, c in channels.items():
        assert c.encoding == "cdr" and c.schema_encoding == "ros2msg", c
        if topic in table:
            assert c.schema_name == table[topic], (topic, c.schema_name)
        full, _ = TS.generate_msgdef(c.schema_name, ros_version=2)
        assert c.schema == full, f"{topic}: schema differs from the standard definition"

    # /odom decoded with the standard definitions; its speed is the trace's.
    odoms = [TS.deserialize_cdr(m.payload, "nav_msgs/msg/Odometry") for m in s.messages if m.channel.topic == "/odom"]
    joints = [TS.deserialize_cdr(m.payload, "sensor_msgs/msg/JointState") for m in s.messages
              if m.channel.topic == "/joint_states"]
    lines = (out / "run" / "trace.csv").read_text().splitlines()
    head = lines[0].split(",")
    t_col, v_col = head.index("t_s"), head.index("speed_mps")
    trace = {round(float(r.split(",")[t_col]), 6): float(r.split(",")[v_col]) for r in lines[1:]}
    matched = [(harness.stamp_s(o.header), o.twist.twist.linear.x) for o in odoms
               if round(harness.stamp_s(o.header), 6) in trace]
    diffs = [abs(v - trace[round(t, 6)]) for t, v in matched]
    print(f"client: {len(odoms)} /odom and {len(joints)} /joint_states messages decoded; "
          f"{len(matched)} /odom stamps in trace.csv, speed max |diff| {max(diffs, default=float('nan')):.3g} m/s; "
          f"top speed {max((v for _, v in matched), default=float('nan')) * 3.6:.2f} km/h")
    # Subscribed a few seconds into a 12 s run at 100 Hz: most of it comes.
    assert len(odoms) > 300 and len(joints) > 300, (len(odoms), len(joints))
    # Every /odom within the trace's span is one of its rows (the plant also
    # publishes its state at t = 0 and at the end, which the trace starts
    # after and ends before).
    lo, hi = min(trace), max(trace)
    stray = [harness.stamp_s(o.header) for o in odoms if round(harness.stamp_s(o.header), 6) not in trace]
    assert all(t < lo or t > hi for t in stray), f"/odom stamps that are not trace rows: {stray[:10]}"
    assert max(diffs) <= 1e-9 * max(1.0, max(abs(v) for _, v in matched)), max(diffs)
    assert max(v for _, v in matched) > 2.0, "the machine did not drive"
    assert all(j.name[7] == "hydrostat" for j in joints)  # the shipped layout's pressure path
