"""Backwards, as teleop_twist_keyboard's "back" drives it: a Cyclone DDS peer
publishes `/cmd_vel` `linear.x = +1.0` and then `-1.0` (as `ros2 topic pub
--rate 10` does) and reads `/odom`, `/joint_states` and the controller's
command as `ros2 topic echo` would (REP 103 signs: backwards is negative).

Its own node set on a domain of its own, with the tuned gains
(config/tuned/gains.yaml), about 17 s of driving. That the shuttle passes
through standstill without a stroke jump is tested in the batch simulator
(tests/scenario_reverse.rs) and, in a loaded host's message orders, on the
node cores on virtual time (crates/nodes/core/tests/virtual_time.rs), where
it does not depend on the load.
The machine starts on the level run-up of tests/interop/slope.yaml and
backs off its start, where the ground is level too.
"""

from __future__ import annotations

import harness
import peer
from harness import ROOT

DOMAIN = (harness.DOMAIN + 80) % 230
FORWARD_MPS, FORWARD_S = 1.0, 5.0
BACK_MPS, BACK_S = -1.0, 12.0
WHEELS = ["wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right"]


def shuttle(out):
    out.mkdir(parents=True, exist_ok=True)
    p = peer.Peer(DOMAIN)
    best_effort = peer.qos(False, False, depth=1000)
    odom = p.reader("/odom", "nav_msgs/msg/Odometry", best_effort)
    states = p.reader("/joint_states", "sensor_msgs/msg/JointState", best_effort)
    cmds = p.reader("/cruise_controller/command", "sensor_msgs/msg/JointState", best_effort)
    writer = p.writer("/cmd_vel", "geometry_msgs/msg/Twist", peer.qos(True, False, depth=10))
    nodes = harness.NodeSet(extra_args=["--params-file", str(ROOT / "config/tuned/gains.yaml")],
                            log_dir=out, domain=DOMAIN)
    try:
        started_ns = harness.drive(
            nodes, p, writer, lambda t: BACK_MPS if t >= FORWARD_S else FORWARD_MPS,
            FORWARD_S + BACK_S, (odom, states, cmds))
    finally:
        codes = nodes.stop()
    return {
        "codes": codes,
        "odom": [(s.time_ns, m) for s, m in zip(odom.samples, odom.decoded())],
        "states": states.decoded(),
        "cmds": cmds.decoded(),
        "reversed_at_ns": started_ns + int(FORWARD_S * 1e9),
    }


def test_a_negative_twist_from_a_stock_peer_drives_backwards_through_standstill(tmp_path):
    r = shuttle(tmp_path)
    assert r["codes"] == [0, 0, 0, 0], r["codes"]
    odom = r["odom"]
    assert odom, "no /odom"
    # `ros2 topic echo /odom`: the machine holds -1.0 m/s within 3 %.
    tail = [m.twist.twist.linear.x for _, m in odom[-150:]]
    held = sum(tail) / len(tail)
    print(f"/odom over the last 1.5 s: {held:.3f} m/s for {BACK_MPS} m/s")
    assert abs(held - BACK_MPS) <= 0.03 * abs(BACK_MPS), f"held {held:.3f} m/s"
    # It went forwards first, then the pose moved backwards past where it was.
    before = [m for t, m in odom if t < r["reversed_at_ns"]]
    assert before and max(m.twist.twist.linear.x for m in before) > 0.9 * FORWARD_MPS
    x_turn = max(m.pose.pose.position.x for _, m in odom)
    x_end = odom[-1][1].pose.pose.position.x
    print(f"pose x: furthest {x_turn:.2f} m, at the end {x_end:.2f} m")
    assert x_end < x_turn - 5.0, "the pose did not move backwards"
    # Decelerate, stop, reverse: the speed changes sign once.
    v = [m.twist.twist.linear.x for _, m in odom]
    changes = sum(1 for a, b in zip(v, v[1:]) if a * b < 0)
    assert changes == 1, f"the speed changed sign {changes} times"
    # `ros2 topic echo /joint_states`: every wheel turns backwards at the end.
    last = r["states"][-1]
    for w in WHEELS:
        assert last.velocity[last.name.index(w)] < 0, f"{w} at {last.velocity[last.name.index(w)]} rad/s"
    # The controller's command went over centre: a negative stroke at the end.
    strokes = [c.position[c.name.index("pump_swash")] for c in r["cmds"]]
    assert strokes and strokes[-1] < 0, f"stroke at the end {strokes[-1] if strokes else None}"
    step = harness.largest_stroke_step(r["cmds"])
    if step:
        print("largest stroke step between consecutive commands: {:.3f} at {:.2f} s".format(*step))
