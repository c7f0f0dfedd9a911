"""The loading cycle driven live: a Cyclone DDS peer is the operator, publishing
each phase's speed of config/scenarios/loading_cycle.yaml on `/cmd_vel` (as
`ros2 topic pub --rate 10` whose value an operator changes), forwards to the
pile, into it, reverse out, to the truck, reverse back, and reads `/odom` as
`ros2 topic echo` would.

Its own node set on a domain of its own, with the tuned gains and the cycle's
scenario (so plant_sim builds the pile's resistance at the penetration's
time), one cycle of 30 s. The operator keeps to the machine's clock: it
publishes the phase of the time the newest `/odom` is stamped with, as a
driver watching the machine does, so the plant's pile and the operator's
phases agree however late the nodes started.
"""

from __future__ import annotations

from ruamel.yaml import YAML

import harness
import peer
from harness import ROOT, stamp_s

DOMAIN = (harness.DOMAIN + 90) % 230
SCENARIO = ROOT / "config/scenarios/loading_cycle.yaml"
# The mean of /odom over each phase's last half second, against its setpoint:
# the batch run (`simulate` with the tuned gains) ends each phase 1-8 % short
# (penetration: 2.75 km/h of 3, into the pile).
TAIL_S = 0.5
BOUND = 0.15


def phases():
    """(name, start_s, end_s, speed m/s) of the scenario's first cycle."""
    cycle = YAML(typ="safe").load(SCENARIO.read_text())["cycle"]
    out, t = [], 0.0
    for p in cycle["phases"]:
        out.append((p["name"], t, t + p["duration_s"], p["speed_kmh"] / 3.6))
        t += p["duration_s"]
    return out


def drive_one_cycle(out):
    out.mkdir(parents=True, exist_ok=True)
    plan = phases()
    period_s = plan[-1][2]
    p = peer.Peer(DOMAIN)
    odom = p.reader("/odom", "nav_msgs/msg/Odometry", peer.qos(False, False, depth=1000))
    cmds = p.reader("/cruise_controller/command", "sensor_msgs/msg/JointState",
                    peer.qos(False, False, depth=1000))
    writer = p.writer("/cmd_vel", "geometry_msgs/msg/Twist", peer.qos(True, False, depth=10))
    nodes = harness.NodeSet(extra_args=["--params-file", str(ROOT / "config/tuned/gains.yaml")],
                            log_dir=out, domain=DOMAIN, scenario=SCENARIO)
    clock = {"t": 0.0, "seen": 0}

    def machine_time():
        # The newest /odom's stamp: the plant's time.
        if len(odom.samples) > clock["seen"]:
            clock["seen"] = len(odom.samples)
            last = peer.TS.deserialize_cdr(odom.samples[-1].data, odom.ros_type)
            clock["t"] = stamp_s(last.header)

    def speed(_elapsed):
        t = clock["t"]
        return next((v for _, a, b, v in plan if a <= t < b), 0.0)

    try:
        # Start-up, then the cycle by the machine's clock and half a second after it
        # (at most a minute: the assertion below says how far the machine's clock got).
        harness.drive(nodes, p, writer, speed, period_s + 30.0, (odom, cmds), each=machine_time,
                      until=lambda: clock["t"] >= period_s + 0.5)
    finally:
        codes = nodes.stop()
    samples = [(stamp_s(m.header), m.twist.twist.linear.x) for m in odom.decoded()]
    return {"codes": codes, "odom": samples, "plan": plan,
            "step": harness.largest_stroke_step(cmds.decoded())}


def test_a_peer_drives_the_loading_cycle_live_and_odom_follows_each_phase(tmp_path):
    r = drive_one_cycle(tmp_path)
    assert r["codes"] == [0, 0, 0, 0], r["codes"]
    odom = r["odom"]
    assert odom and odom[-1][0] >= r["plan"][-1][2], f"the machine's clock reached {odom[-1][0] if odom else None} s"
    print("phase: setpoint, /odom over its last 0.5 s [km/h]")
    for name, a, b, v in r["plan"]:
        tail = [x for t, x in odom if b - TAIL_S <= t < b]
        assert tail, f"{name}: no /odom in its last {TAIL_S} s"
        mean = sum(tail) / len(tail)
        print(f"{name}: {v * 3.6:+.1f}, {mean * 3.6:+.2f} ({(mean / v - 1) * 100:+.1f} %)")
        # Sign and magnitude: every sample of the tail goes the phase's way.
        assert all(x * v > 0 for x in tail), f"{name}: /odom against the phase's direction"
        assert abs(mean - v) <= BOUND * abs(v), f"{name}: {mean:.3f} m/s for {v:.3f} m/s"
    if r["step"]:
        print("largest stroke step between consecutive commands: {:.3f} at {:.2f} s".format(*r["step"]))
    # Forwards and backwards: the speed changed sign at each of the four turns.
    changes = sum(1 for (_, a), (_, b) in zip(odom, odom[1:]) if a * b < 0)
    assert changes >= 3, f"the speed changed sign {changes} times"
