"""A machine in a namespace, as stock ROS 2 tools meet it: the four nodes
started with `-r __ns:=/loader1` (what `launch --namespace /loader1` passes),
`ros2 topic pub /loader1/cmd_vel`, `ros2 topic echo /loader1/odom`, `ros2 node
list` and `ros2 topic list -v` (DCPSPublication) from a Cyclone DDS peer.

Its own node set on a domain of its own (the session's run is in the root
namespace), about ten seconds of driving.
"""

from __future__ import annotations

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication

import harness
import peer

NS = "/loader1"
DOMAIN = (harness.DOMAIN + 60) % 230
SPEED_MPS = 1.0
DRIVE_S = 10.0
# Topics a namespace leaves where they are (docs/machines.md).
GLOBAL = {"/rosout", "/parameter_events", "/clock"}


def run_namespaced(out):
    out.mkdir(parents=True, exist_ok=True)
    p = peer.Peer(DOMAIN)
    pubs = BuiltinDataReader(p.dp, BuiltinTopicDcpsPublication)
    info = p.reader("ros_discovery_info", "rmw_dds_common/msg/ParticipantEntitiesInfo",
                    peer.qos(True, True, depth=100), prefix="")
    odom = p.reader(NS + "/odom", "nav_msgs/msg/Odometry", peer.qos(False, False, depth=1000))
    root_odom = p.reader("/odom", "nav_msgs/msg/Odometry", peer.qos(False, False, depth=1000))
    writer = p.writer(NS + "/cmd_vel", "geometry_msgs/msg/Twist", peer.qos(True, False, depth=10))
    seen = {}
    nodes = harness.NodeSet(extra_args=["-r", f"__ns:={NS}"], log_dir=out, domain=DOMAIN)
    try:
        harness.drive(nodes, p, writer, lambda _: SPEED_MPS, DRIVE_S, (odom, root_odom, info),
                      each=lambda: harness.discovered_writers(pubs, seen))
    finally:
        codes = nodes.stop()
    return {
        "codes": codes,
        "odom": odom.decoded(),
        "root_odom": len(root_odom.samples),
        "topics": set(seen),
        "discovery": [peer.TS.deserialize_cdr(x.data, info.ros_type) for x in info.samples],
    }


def test_a_namespaced_machine_is_driven_and_seen_under_its_namespace(tmp_path):
    r = run_namespaced(tmp_path)
    assert r["codes"] == [0, 0, 0, 0], r["codes"]
    # `ros2 topic list -v`: every topic of the set under /loader1 but the global ones.
    ours = {t for t in r["topics"] if not t.startswith("/ros_discovery")}
    print("ros2 topic list:", sorted(ours))
    assert {NS + "/odom", NS + "/joint_states", NS + "/imu", NS + "/cruise_controller/command",
            NS + "/power_optimizer/command", NS + "/terrain_ahead"} <= ours
    stray = sorted(t for t in ours if not t.startswith(NS + "/") and t not in GLOBAL
                   and not t.startswith("/diagnostics") and not t.startswith("/tf"))
    assert not stray, f"topics outside {NS}: {stray}"
    assert r["root_odom"] == 0, "something published the root namespace's /odom"
    # `ros2 node list`.
    listed = {n.node_namespace + "/" + n.node_name
              for m in r["discovery"] for n in m.node_entities_info_seq}
    assert {NS + "/plant_sim", NS + "/terrain_pitch", NS + "/power_optimizer",
            NS + "/cruise_controller"} <= listed, sorted(listed)
    # `ros2 topic echo /loader1/odom`: the frames carry the namespace, and the
    # machine holds the speed published on /loader1/cmd_vel.
    odom = r["odom"]
    assert odom, "no /loader1/odom"
    assert {(m.header.frame_id, m.child_frame_id) for m in odom} == {("loader1/odom", "loader1/base_link")}
    tail = [m.twist.twist.linear.x for m in odom[-150:]]
    mean = sum(tail) / len(tail)
    print(f"{NS}/odom over the last 1.5 s: {mean:.3f} m/s for {SPEED_MPS} m/s")
    assert abs(mean - SPEED_MPS) <= 0.05 * SPEED_MPS
