"""`ros2 bag play` of the recorded /cmd_vel into a fresh node set, in lockstep.

The session's `ros2 bag record -a` bags (rosbags' writer, mcap and sqlite3)
hold the /cmd_vel that the suite's `ros2 topic pub` sent and the plant's
/clock. `wheel-loader launch --lockstep --cmd-vel-bag` replays the former on
the latter's timeline into four new nodes; `wheel-loader simulate
--cmd-vel-bag` runs the same bag in the batch simulator. The two must give the
same trace, and both the recorded run's speed.
"""

from __future__ import annotations

import math
import os
import subprocess

from rosbags.rosbag2 import Reader

import harness
import peer
from harness import stamp_s

TS = peer.TS
REPLAY_DOMAIN = (harness.DOMAIN + 50) % 230


def wheel_loader(log, *args) -> str:
    """Runs `wheel-loader args`; its stderr goes to `log` (printed on failure)."""
    env = dict(os.environ, ROS_DISTRO="jazzy", ROS_DOMAIN_ID=str(REPLAY_DOMAIN))
    with log.open("w") as f:
        r = subprocess.run([str(harness.BIN / "wheel-loader"), *map(str, args)], cwd=harness.ROOT, env=env,
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=f, timeout=900)
    text = log.read_text()
    assert r.returncode == 0, f"wheel-loader {args} failed (log {log}):\n{text[-4000:]}"
    return text


def trace(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:]]


def recorded(bag):
    """The bag's /cmd_vel log times, its /clock (log time, sim s) and its /odom speeds by stamp."""
    cmd, clock, odom = [], [], {}
    with Reader(bag) as reader:
        for conn, t_ns, raw in reader.messages():
            if conn.topic not in ("/cmd_vel", "/clock", "/odom"):
                continue
            m = TS.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/cmd_vel":
                cmd.append(t_ns)
            elif conn.topic == "/clock":
                clock.append((t_ns, m.clock.sec + 1e-9 * m.clock.nanosec))
            else:
                odom[round(stamp_s(m.header), 6)] = m.twist.twist.linear.x
    clock.sort()
    return sorted(cmd), clock, odom


def sim_time(clock, t_ns):
    before = [s for t, s in clock if t <= t_ns]
    return before[-1] if before else 0.0


def test_ros2_bag_play_of_the_recorded_cmd_vel_in_lockstep_is_the_batch_replay_and_the_run(session):
    mcap, sqlite = session.bags["mcap"], session.bags["sqlite3"]
    cmd, clock, odom = recorded(mcap)
    assert len(cmd) > 50 and clock, "the bag holds no /cmd_vel or no /clock"
    first_s, last_s = sim_time(clock, cmd[0]), sim_time(clock, cmd[-1])
    # The suite's world, as long as the recorded /cmd_vel (ros2 bag record's
    # reliable reader took the reliable `ros2 topic pub` only: the first phase).
    out = harness.ROOT / "target" / "interop" / "replay"
    out.mkdir(parents=True, exist_ok=True)
    scn = out / "replay.yaml"
    duration = math.floor(last_s)
    text = harness.SCENARIO.read_text().replace("duration_s: 120", f"duration_s: {duration}")
    assert f"duration_s: {duration}" in text
    scn.write_text(text.replace("name: interop_slope", "name: interop_replay"))

    log = wheel_loader(out / "lockstep.log", "launch", "--lockstep", "--scenario", scn, "--cmd-vel-bag", mcap, "--out", out / "lockstep")
    assert "placed by its /clock" in log, log
    wheel_loader(out / "batch.log", "simulate", scn, "--cmd-vel-bag", sqlite, "--out", out / "batch", "--quiet")
    head, ls = trace(out / "lockstep" / "trace.csv")
    head_b, batch = trace(out / "batch" / "trace.csv")
    assert head == head_b and len(ls) == len(batch) == round(duration / 0.01)

    # The node set in lockstep = the batch simulator, bit for bit, as for a
    # scenario (the batch run reads the pitch through /odom's quaternion, as
    # the controller node does).
    worst = {}
    for a, b in zip(ls, batch):
        for col, x, y in zip(head, a, b):
            if x != y:
                worst[col] = max(worst.get(col, 0.0), abs(float(x) - float(y)))
    print(f"lockstep replay vs batch replay: {len(ls)} rows, differing columns {worst}")
    assert not worst, worst

    # And the replay drives as the recorded run did. Not from the same
    # instant: the bag holds what the recorder got, the recorded run did what
    # the nodes got, and these start apart (the recorder subscribes when it
    # discovers the publisher and may miss its first messages; the nodes may
    # still be matching when it already records, which the replay then
    # obeys from t = 0). So the two are compared from the start of motion on,
    # and unshifted once the speed has settled.
    t_col, v_col, sp_col = head.index("t_s"), head.index("speed_mps"), head.index("setpoint_mps")
    replay = {round(float(r[t_col]), 6): float(r[v_col]) for r in ls}
    moving = lambda series: min(t for t, v in series if v > 0.1)
    rec = sorted((t, v) for t, v in odom.items() if t <= last_s)
    shift = round(moving(replay.items()) - moving(rec), 2)
    print(f"motion starts {shift:+.2f} s later in the replay than in the recorded run "
          f"(recorded /cmd_vel from {first_s:.2f} s)")
    errs = [abs(replay[round(t + shift, 6)] - v) for t, v in rec if round(t + shift, 6) in replay]
    settled = [abs(replay[round(t, 6)] - v) for t, v in rec if t >= last_s - 5.0 and round(t, 6) in replay]
    assert len(errs) > 0.8 * len(rec) and len(settled) > 400, (len(errs), len(rec), len(settled))
    print(f"replay vs recorded run ({len(errs)} stamps, shifted {shift:.2f} s): speed max |diff| "
          f"{max(errs):.4f} m/s, mean {sum(errs) / len(errs):.5f} m/s; last 5 s unshifted: max {max(settled):.5f} m/s")
    setpoints = {float(r[sp_col]) for r in ls if float(r[t_col]) > first_s + 0.5}
    assert setpoints == {harness.PHASES[0][1]}, setpoints
    # The recorded run is the wall-clock node set, whose own tracking depends
    # on the machine's load (late commands, up to 150 ms on a loaded 2-core
    # VM, dip the speed); the replay is exact. So the pointwise figures above
    # are reported, and held is what the suite holds for the recorded run
    # (test_cmd_vel_from_ros2_topic_pub_drives_the_machine): the speed over
    # the phase's last 1.5 s, here the same within 3 % in both.
    tail = lambda series: [v for t, v in series if last_s - 1.5 <= t <= last_s]
    held_rec = sum(tail(rec)) / len(tail(rec))
    held_replay = sum(tail(sorted(replay.items()))) / len(tail(sorted(replay.items())))
    print(f"held over the last 1.5 s: replay {held_replay:.4f} m/s, recorded run {held_rec:.4f} m/s")
    assert abs(held_replay - held_rec) <= 0.03 * held_rec
