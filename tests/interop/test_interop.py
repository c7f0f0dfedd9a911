"""The node set against stock ROS 2 tooling (Cyclone DDS + rosbags), one
recorded run (harness.run_session) checked from every side a ROS user sees."""

from __future__ import annotations

import math
import os
from collections import defaultdict

import pytest
from rosbags.rosbag2 import Reader
from ruamel.yaml import YAML

import harness
import peer
from harness import MATRIX, PHASES, pitch, stamp_s

TS = peer.TS
NODE_NAMES = {"/plant_sim", "/terrain_pitch", "/power_optimizer", "/cruise_controller"}
JOINTS = ["wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right",
          "articulation", "engine", "pump_swash", "hydrostat", "service_brake"]
PERIOD_S = 0.01  # the node set's 100 Hz
# Topics stamped once per control period, and where their stamp is.
PERIODIC = {
    "/joint_states": lambda m: stamp_s(m.header),
    "/odom": lambda m: stamp_s(m.header),
    "/imu": lambda m: stamp_s(m.header),
    "/power_optimizer/command": lambda m: stamp_s(m.header),
    "/cruise_controller/command": lambda m: stamp_s(m.header),
    "/plant_sim/sample": lambda m: float(m.data[0]),  # [t_s, ...]
    "/cruise_controller/terms": lambda m: float(m.data[0]),  # [stamp_s, ...]
}


def decoded(session, topic):
    r = session.topics[topic]
    return [(rec.time_ns, TS.deserialize_cdr(rec.data, r.ros_type)) for rec in r.samples]


def terrain():
    doc = YAML(typ="safe").load(harness.SCENARIO.read_text())
    segs, s0 = [], 0.0
    for seg in doc["terrain"]["segments"]:
        segs.append((s0, s0 + seg["length_m"], math.radians(seg["slope_deg"])))
        s0 += seg["length_m"]
    return segs


def odom_distance(odoms):
    """Path distance by stamp: the odometry's speed integrated over its stamps (trapezoids)."""
    out, s, prev = {}, 0.0, None
    for _, m in odoms:
        t, v = stamp_s(m.header), m.twist.twist.linear.x
        if prev is not None:
            s += 0.5 * (v + prev[1]) * (t - prev[0])
        out[round(t, 6)] = s
        prev = (t, v)
    return out


# ---------------------------------------------------------------- /cmd_vel


@pytest.mark.parametrize("phase", range(2), ids=[p[2] for p in PHASES[:2]])
def test_cmd_vel_from_ros2_topic_pub_drives_the_machine(session, phase):
    """A Twist published as `ros2 topic pub` does (rt/cmd_vel, Twist_, XCDR1,
    keep last 10), reliable and best-effort: the machine reaches the speed."""
    _, speed, kind = PHASES[phase]
    start = session.start_ns if phase == 0 else session.phase_ends_ns[phase - 1]
    end = session.phase_ends_ns[phase]
    assert any(k == kind for _, _, k in session.cmd)
    odom = [m.twist.twist.linear.x for t, m in decoded(session, "/odom") if start <= t < end]
    assert odom, "no /odom in the phase"
    last = [v for t, m in decoded(session, "/odom") if end - 1.5e9 <= t < end
            for v in [m.twist.twist.linear.x]]
    held = sum(last) / len(last)
    print(f"{kind}: speed {held:.3f} m/s over the last 1.5 s (setpoint {speed} m/s)")
    assert abs(held - speed) <= 0.03 * speed, f"{kind} /cmd_vel: held {held:.3f} m/s, wanted {speed}"
    # It moved there: earlier in the phase it was elsewhere.
    assert abs(odom[0] - speed) > 0.2


# ---------------------------------------------------------------- echo every topic


def test_every_topic_of_the_table_is_published_with_its_type(session):
    table = harness.topic_table()
    for name, ty in table.items():
        assert name in session.offered, f"{name} not discovered"
        assert {d.ros_type for d in session.offered[name]} == {ty}, name
        if name not in ("/cmd_vel", "/parameter_events"):
            assert session.topics[name].samples, f"nothing on {name}"


def test_every_sample_decodes_with_the_standard_definitions(session):
    for name, r in session.topics.items():
        for rec in r.samples:
            assert rec.data[:4] == b"\x00\x01\x00\x00", f"{name}: not XCDR1 little endian"
            TS.deserialize_cdr(rec.data, r.ros_type)  # raises on any mismatch


def test_periodic_topics_come_every_10_ms_without_gaps(session):
    for name, stamp in PERIODIC.items():
        stamps = [stamp(m) for _, m in decoded(session, name)]
        steps = {round(b - a, 6) for a, b in zip(stamps, stamps[1:])}
        assert steps == {PERIOD_S}, f"{name}: stamp steps {sorted(steps)[:5]}"


def test_joint_states_names_and_lengths_agree(session):
    js = decoded(session, "/joint_states")
    odom_stamps = {round(stamp_s(m.header), 6) for _, m in decoded(session, "/odom")}
    for _, m in js:
        assert list(m.name) == JOINTS
        assert len(m.position) == len(m.velocity) == len(m.effort) == len(JOINTS)
        if stamp_s(m.header) >= min(odom_stamps):
            assert round(stamp_s(m.header), 6) in odom_stamps
    # Moving forward: the four wheel motors turn forward, the engine runs.
    _, last = js[-1]
    assert all(v > 0 for v in last.velocity[:4])
    assert last.velocity[JOINTS.index("engine")] > 50.0  # rad/s


def test_odometry_position_grows_with_speed_times_time(session):
    odoms = decoded(session, "/odom")
    dist = odom_distance(odoms)
    (_, a), (_, b) = odoms[0], odoms[-1]
    travelled = math.dist((a.pose.pose.position.x, a.pose.pose.position.y, a.pose.pose.position.z),
                          (b.pose.pose.position.x, b.pose.pose.position.y, b.pose.pose.position.z))
    integral = dist[round(stamp_s(b.header), 6)]
    print(f"/odom: {travelled:.3f} m between first and last position, speed x time {integral:.3f} m")
    assert integral > 20.0
    assert abs(travelled - integral) <= 0.01 * integral
    for _, m in odoms:
        q = m.pose.pose.orientation
        assert abs(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0) < 1e-9


def test_imu_is_a_unit_quaternion_whose_pitch_is_the_terrain_slope(session):
    """REP 103 (x forward, z up): a nose-up grade is a negative rotation about y."""
    odoms = decoded(session, "/odom")
    # Distance counts from the first recorded /odom: the machine must still be standing there.
    assert abs(odoms[0][1].twist.twist.linear.x) < 0.01
    dist = odom_distance(odoms)
    segs = terrain()
    half_wheelbase = 1.0  # config: cog_to_front/rear_axle_m (both axles on one grade beyond it)
    seen = set()
    for _, m in decoded(session, "/imu"):
        q = m.orientation
        assert abs(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0) < 1e-9
        if round(stamp_s(m.header), 6) not in dist:  # before the recorder subscribed to /odom
            continue
        s = dist[round(stamp_s(m.header), 6)]
        for a, b, slope in segs:
            if a + half_wheelbase + 0.2 <= s <= b - half_wheelbase - 0.2 or (a == 0 and s <= b - 1.2):
                assert abs(pitch(q) + slope) < math.radians(0.01), f"at {s:.2f} m pitch {math.degrees(pitch(q)):.3f} deg"
                seen.add(slope)
    assert seen == {seg[2] for seg in segs}, "the run did not cover every grade"


def test_terrain_ahead_is_the_terrain(session):
    segs = terrain()
    paths = decoded(session, "/terrain_ahead")
    assert len(paths) >= 5
    for _, path in paths:
        xs = [p.pose.position.x for p in path.poses]
        assert all(abs((b - a) - 1.0) < 1e-9 for a, b in zip(xs, xs[1:]))
        for p0, p1 in zip(path.poses, path.poses[1:]):
            x0, x1 = p0.pose.position.x, p1.pose.position.x
            for a, b, slope in segs:
                if a <= x0 and x1 <= b:
                    dz = p1.pose.position.z - p0.pose.position.z
                    # Elevation rises by sin(grade) per metre of path.
                    assert abs(dz - math.sin(slope) * (x1 - x0)) < 1e-6
                    assert abs(pitch(p0.pose.orientation) + slope) < 1e-9


def test_commands_answer_states(session):
    js = {round(stamp_s(m.header), 6) for _, m in decoded(session, "/joint_states")}
    for topic in ("/power_optimizer/command", "/cruise_controller/command"):
        for _, m in decoded(session, topic):
            if stamp_s(m.header) < min(js):  # before the recorder subscribed to /joint_states
                continue
            assert round(stamp_s(m.header), 6) in js, topic
            i = list(m.name).index("pump_swash")
            assert 0.0 <= m.position[i] <= 1.0


def test_diagnostics_from_every_node(session):
    names = defaultdict(int)
    for _, m in decoded(session, "/diagnostics"):
        for st in m.status:
            names[st.name.split(":")[0]] += 1
            assert st.level in (0, 1, 2, 3)
            assert st.hardware_id == "iha_wheel_loader"
    assert set(names) == {n.lstrip("/") for n in NODE_NAMES}, dict(names)


def test_rosout_has_each_nodes_start_line(session):
    logs = [m for _, m in decoded(session, "/rosout")]
    assert {m.name for m in logs if m.level == 20 and "up on domain" in m.msg} == {n.lstrip("/") for n in NODE_NAMES}
    assert all(m.level in (10, 20, 30, 40, 50) for m in logs)


# ---------------------------------------------------------------- ros2 node list


def test_ros2_node_list_finds_the_four_nodes(session):
    """`ros2 node list` reads ros_discovery_info (rmw_dds_common ParticipantEntitiesInfo):
    the last message of each participant while the set ran."""
    latest = {}
    for msg, src in session.discovery:
        if src < session.phase_ends_ns[-1]:
            latest[bytes(msg.gid.data)] = msg
    listed = set()
    for msg in latest.values():
        assert len(msg.gid.data) == 16  # Jazzy's Gid
        for n in msg.node_entities_info_seq:
            listed.add(("" if n.node_namespace == "/" else n.node_namespace) + "/" + n.node_name)
            assert n.writer_gid_seq, f"{n.node_name} lists no writers"
    print("ros2 node list:", sorted(listed))
    assert NODE_NAMES <= listed


# ---------------------------------------------------------------- ros2 bag record -a


def assert_rate(topic, series):
    """(log time ns, stamp s) pairs of a 100 Hz topic: as many messages as the
    rate gives over the span of their log times (the plant runs on the wall
    clock; 20 % slack for delivery jitter of a loaded machine)."""
    series = sorted(series)
    wall_s = (series[-1][0] - series[0][0]) * 1e-9
    expected = wall_s / PERIOD_S
    assert abs(len(series) - 1 - expected) <= 0.2 * expected + 5, f"{topic}: {len(series)} in {wall_s:.2f} s"


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_ros2_bag_record_reads_back(session, storage):
    path = session.bags[storage]
    meta = YAML(typ="safe").load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == storage and meta["version"] == 9
    with Reader(path) as reader:
        counts = defaultdict(int)
        first_last = {}
        for conn, t_ns, raw in reader.messages():
            msg = TS.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] += 1
            if conn.topic in PERIODIC:
                first_last.setdefault(conn.topic, []).append((t_ns, PERIODIC[conn.topic](msg)))
        for c in reader.connections:
            assert c.msgcount == len(session.topics[c.topic].samples), c.topic
            assert c.ext.serialization_format == "cdr"
    for topic, r in session.topics.items():
        assert counts[topic] == len(r.samples), topic
    for topic, series in first_last.items():
        series.sort()
        stamps = sorted(s for _, s in series)
        n_expected = round((stamps[-1] - stamps[0]) / PERIOD_S) + 1
        assert len(stamps) == n_expected, f"{topic}: {len(stamps)} of {n_expected} between first and last"
        assert_rate(topic, series)
    # Once a second per node, and what was published on /cmd_vel.
    assert counts["/cmd_vel"] >= 0.9 * len([c for c in session.cmd if c[2] == "reliable"])


# ---------------------------------------------------------------- QoS matrix


def expected_matrix(session, topic):
    ds = session.offered[topic]
    w_rel = all(d.reliable for d in ds)
    w_tl = all(d.transient_local for d in ds)
    return {(rel, tl): (w_rel or not rel) and (w_tl or not tl) for rel, tl in MATRIX}


def test_qos_matrix_follows_the_offered_qos_and_is_the_documented_one(session):
    rows = []
    for topic, got in session.matrix.items():
        exp = expected_matrix(session, topic)
        for combo, n in got.items():
            assert (n > 0) == exp[combo], f"{topic} reader {combo}: {n} samples"
        hist = {k[1:]: v for k, v in session.late_history.items() if k[0] == topic}
        rows.append(matrix_row(topic, got, hist))
    table = MATRIX_HEADER + "\n".join(rows) + "\n"
    (harness.ROOT / "target" / "interop" / "qos_matrix.md").write_text(table)
    page = harness.ROOT / "docs" / "reference" / "qos-matrix.md"
    text = page.read_text()
    begin, end = "<!-- generated by scripts/reference-docs.sh: do not edit by hand -->\n", "<!-- end of generated block -->\n"
    start = text.index(begin) + len(begin)
    stop = text.index(end, start)
    if os.environ.get("WL_REGENERATE_DOCS"):
        page.write_text(text[:start] + table + text[stop:])
    assert text[start:stop] == table or os.environ.get("WL_REGENERATE_DOCS"), \
        "docs/reference/qos-matrix.md differs from the measured matrix:\n" + table


MATRIX_HEADER = (
    "| topic | reliable, volatile | reliable, transient-local | best-effort, volatile | best-effort, transient-local |\n"
    "| --- | --- | --- | --- | --- |\n"
)


def matrix_row(topic, got, hist):
    cells = []
    for combo in MATRIX:
        if got[combo] == 0:
            cells.append("no match")
        elif combo in hist:
            cells.append("data + last sample on joining" if hist[combo] else "data (no history)")
        else:
            cells.append("data")
    return f"| `{topic}` | " + " | ".join(cells) + " |"


def test_latched_topics_give_late_joiners_the_last_sample(session):
    for topic in ("/terrain_ahead", "/rosout"):
        assert session.late_history[(topic, True, True)] >= 1, topic
        assert session.late_history[(topic, True, False)] == 0, topic


# ---------------------------------------------------------------- wheel-loader record


def wl_bag(session):
    assert session.record_rc == 0, session.record_log
    return session.record_dir


def test_wheel_loader_record_writes_a_rosbag2_that_rosbags_reads(session):
    path = wl_bag(session)
    meta = YAML(typ="safe").load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["ros_distro"] == "jazzy"
    table = harness.topic_table()
    listed = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert set(listed) == set(table)
    for name, t in listed.items():
        tm = t["topic_metadata"]
        assert tm["type"] == table[name] and tm["serialization_format"] == "cdr"
        assert tm["type_description_hash"] == TS.hash_rihs01(tm["type"]), name
        assert tm["offered_qos_profiles"][0]["reliability"] == "reliable"
    counts = defaultdict(int)
    series = defaultdict(list)
    peer_bytes = {topic: {rec.data for rec in r.samples} for topic, r in session.topics.items()}
    with Reader(path) as reader:
        for c in reader.connections:
            full, _ = TS.generate_msgdef(c.msgtype, ros_version=2)
            assert c.msgdef.data == full, f"{c.topic}: schema differs from the standard definition"
            assert c.msgdef.format.name == "MSG"  # schema encoding ros2msg
        for conn, t_ns, raw in reader.messages():
            msg = TS.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] += 1
            if conn.topic in PERIODIC:
                series[conn.topic].append((t_ns, PERIODIC[conn.topic](msg)))
                # The same bytes the stock peer received off the wire.
                assert raw in peer_bytes[conn.topic], conn.topic
    for name, t in listed.items():
        assert t["message_count"] == counts[name], name
    assert meta["message_count"] == sum(counts.values())
    for topic, s in series.items():
        stamps = sorted(x for _, x in s)
        assert len(stamps) == round((stamps[-1] - stamps[0]) / PERIOD_S) + 1, f"{topic}: gaps"
        assert_rate(topic, s)
        # Matching takes up to a second or two on a loaded machine.
        assert len(s) >= 0.75 * harness.RECORD_S / PERIOD_S, f"{topic}: {len(s)} in {harness.RECORD_S} s"
    print("wheel-loader record:", dict(counts))


# ---------------------------------------------------------------- wheel-loader bag-plot


def bag_plot(bag, out):
    import subprocess

    r = subprocess.run([str(harness.BIN / "wheel-loader"), "bag-plot", str(bag), "--out", str(out),
                        "--scenario", str(harness.SCENARIO)], cwd=harness.ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stderr


@pytest.mark.parametrize("which", ["mcap", "sqlite3", "wheel-loader record"])
def test_bag_plot_draws_the_run_from_a_bag(session, which):
    bag = wl_bag(session) if which == "wheel-loader record" else session.bags[which]
    out = harness.ROOT / "target" / "interop" / f"plots_{which.replace(' ', '_')}"
    print(bag_plot(bag, out))
    for f in ("overview.svg", "speed.svg", "pressure.svg", "stroke.svg", "engine.svg", "wheels.svg"):
        assert (out / "plots" / f).stat().st_size > 1000, f
    # trace.csv holds exactly the bag's plant samples: compare the speed column.
    with Reader(bag) as reader:
        samples = sorted(
            (float(m.data[0]), float(m.data[12]))  # t_s, speed_mps (wl_sim::sample_codec::sample_fields)
            for conn, _, raw in reader.messages()
            if conn.topic == "/plant_sim/sample"
            for m in [TS.deserialize_cdr(raw, conn.msgtype)]
        )
    lines = (out / "trace.csv").read_text().splitlines()
    head = lines[0].split(",")
    t_col, v_col = head.index("t_s"), head.index("speed_mps")
    rows = [(float(r.split(",")[t_col]), float(r.split(",")[v_col])) for r in lines[1:]]
    assert len(rows) == len(samples)
    assert all(abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9 for a, b in zip(rows, samples))


# ---------------------------------------------------------------- msgs/definitions


def test_stored_definitions_and_hashes_are_the_standard_ones():
    """msgs/definitions (the recorder's schemas and type hashes) against the Jazzy type store."""
    here = harness.ROOT / "msgs" / "definitions"
    hashes = dict(line.split() for line in (here / "rihs01.txt").read_text().splitlines())
    msgs = sorted(here.rglob("*.msg"))
    assert len(msgs) == len(hashes) >= 20
    for f in msgs:
        ty = str(f.relative_to(here).with_suffix(""))
        full, _ = TS.generate_msgdef(ty, ros_version=2)
        assert f.read_text() == full.split("=" * 80 + "\n")[0], ty
        assert hashes[ty] == TS.hash_rihs01(ty), ty


def test_record_closes_its_bag_on_sigint_and_a_killed_one_stays_readable(session):
    path, rc = session.stopped["SIGINT"]
    assert rc == 0
    with Reader(path) as reader:  # rosbags needs the footer and summary: a finished file
        n = sum(1 for _ in reader.messages())
    assert n > 100
    path, rc = session.stopped["SIGKILL"]
    assert rc == -9
    meta = YAML(typ="safe").load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] > 0  # rewritten at each flush
    out = harness.ROOT / "target" / "interop" / "plots_killed"
    log = bag_plot(path, out)
    assert "ends early" in log
    rows = len((out / "trace.csv").read_text().splitlines()) - 1
    # At most about the last second (and the messages not yet flushed) is lost.
    print(f"killed recorder: {rows} samples readable, metadata.yaml lists {meta['message_count']} messages")
    assert rows >= 100


# ---------------------------------------------------------------- controller terms


def machine_config():
    return YAML(typ="safe").load((harness.ROOT / "config" / "iha_machine.yaml").read_text())


def configured_kp():
    """kp_per_mps of each gain region, in order (region index = position)."""
    regions = machine_config()["/**/cruise_controller"]["ros__parameters"]["regions"]
    return [r["kp_per_mps"] for r in regions.values()]


def p_terms(session, t_from_ns=0, t_to_ns=None):
    """Per controller step: (stamp, region, p, reference - speed), the speed being
    what the controller measures (mean wheel-motor speed of a /joint_states
    times the wheel radius) in the state the step answers, the error in the
    controller's error_unit (kmh: m/s times 3.6)."""
    cfg = machine_config()
    per_mps = {"kmh": 3.6, "mps": 1.0}[cfg["/**/cruise_controller"]["ros__parameters"]["error_unit"]]
    radius = cfg["/**"]["ros__parameters"]["machine"]["vehicle"]["wheel_radius_m"]
    speed = {round(stamp_s(m.header), 6): sum(m.velocity[:4]) / 4 * radius
             for _, m in decoded(session, "/joint_states")}
    out = []
    for t_ns, m in decoded(session, "/cruise_controller/terms"):
        if t_ns < t_from_ns or (t_to_ns is not None and t_ns >= t_to_ns):
            continue
        stamp, ref, _ol, p = (float(x) for x in m.data[:4])
        region = int(m.data[7])
        v = speed.get(round(stamp, 6))
        if region >= 0 and v is not None and abs(ref - v) > 1e-4:
            out.append((stamp, region, p, (ref - v) * per_mps))
    return out


def exact_share(steps, kp_of_region):
    """Share of steps whose p term is exactly the gain times the error of the
    state they answer. The others are steps where the controller did not hold
    that state (not arrived yet, or dropped from its 16-state queue because the
    optimiser's command came over 160 ms late on a loaded machine) and used its
    newest one; it counts them as `unmatched_commands` on /diagnostics."""
    exact = sum(1 for _s, r, p, e in steps if abs(p - kp_of_region(r) * e) <= 1e-9 * max(1.0, abs(p)))
    return exact / len(steps)


def test_controller_p_term_is_the_configured_gain_times_the_error(session):
    kp = configured_kp()
    steps = p_terms(session, t_to_ns=session.params.get("sent_ns"))  # before any `ros2 param set`
    assert len(steps) > 200
    share = exact_share(steps, lambda r: kp[r])
    print(f"p term = kp x error of the answered state, exactly, in {share:.1%} of {len(steps)} steps")
    assert share > 0.5
    assert {s[1] for s in steps} >= {0, 1}  # 1.5 m/s is the low band, 2.5 m/s the intermediate
