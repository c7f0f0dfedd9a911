#!/usr/bin/env python3
"""Writes the .msg texts and RIHS01 type hashes of the node set's message
types (and their dependencies) from rosbags' Jazzy type store:

    target/interop-venv/bin/python msgs/definitions/generate.py

Each `<pkg>/msg/<Type>.msg` is the definition as rosbag2 stores it (fields
only, comments stripped, nested types as `pkg/Type`); `rihs01.txt` has one
`pkg/msg/Type RIHS01_<sha256>` line per type. wl_msgs::definitions builds
the MCAP schemas from these; tests/interop checks them against the type
store again, so they cannot drift.
"""

from pathlib import Path

from rosbags.typesys import Stores, get_typestore

# The node set's topic types (msgs/src/topics.rs).
TOP = [
    "geometry_msgs/msg/Twist",
    "sensor_msgs/msg/JointState",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Imu",
    "nav_msgs/msg/Path",
    "std_msgs/msg/Float64MultiArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "rcl_interfaces/msg/Log",
    "rosgraph_msgs/msg/Clock",
    "rcl_interfaces/msg/ParameterEvent",
]
SEP = "=" * 80 + "\n"


def split(full: str, top: str) -> dict[str, str]:
    parts = full.split(SEP)
    out = {top: parts[0]}
    for p in parts[1:]:
        head, text = p.split("\n", 1)
        pkg, name = head.removeprefix("MSG: ").split("/")
        out[f"{pkg}/msg/{name}"] = text
    return out


def main() -> None:
    ts = get_typestore(Stores.ROS2_JAZZY)
    here = Path(__file__).parent
    texts: dict[str, str] = {}
    for t in TOP:
        full, _ = ts.generate_msgdef(t, ros_version=2)
        texts.update(split(full, t))
    for t, text in sorted(texts.items()):
        p = here / f"{t}.msg"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    (here / "rihs01.txt").write_text("".join(f"{t} {ts.hash_rihs01(t)}\n" for t in sorted(texts)))


if __name__ == "__main__":
    main()
