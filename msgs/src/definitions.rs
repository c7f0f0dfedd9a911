//! The `.msg` definitions and RIHS01 type hashes of the node set's message
//! types, for recorders: rosbag2 stores each topic's type with its full
//! definition (an MCAP `ros2msg` schema) and its type-description hash.
//!
//! The texts live in `msgs/definitions/` (one `.msg` per type, as rosbag2
//! stores it: fields and constants, no comments) with the hashes in
//! `msgs/definitions/rihs01.txt`. Both were written from rosbags' Jazzy type
//! store by `msgs/definitions/generate.py`, and the interop suite checks them
//! against that store again. The structs of this crate are the layouts; these
//! are the same types as text.
//!
//! ```
//! let def = wl_msgs::definitions::full_definition("nav_msgs/msg/Path").unwrap();
//! assert!(def.starts_with("std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n"));
//! assert!(def.contains("\nMSG: geometry_msgs/Quaternion\n"));
//! assert!(wl_msgs::definitions::rihs01("nav_msgs/msg/Path").unwrap().starts_with("RIHS01_"));
//! ```

/// `pkg/msg/Type` and its `.msg` text.
const MSG: &[(&str, &str)] = &[
    (
        "builtin_interfaces/msg/Time",
        include_str!("../definitions/builtin_interfaces/msg/Time.msg"),
    ),
    (
        "diagnostic_msgs/msg/DiagnosticArray",
        include_str!("../definitions/diagnostic_msgs/msg/DiagnosticArray.msg"),
    ),
    (
        "diagnostic_msgs/msg/DiagnosticStatus",
        include_str!("../definitions/diagnostic_msgs/msg/DiagnosticStatus.msg"),
    ),
    (
        "diagnostic_msgs/msg/KeyValue",
        include_str!("../definitions/diagnostic_msgs/msg/KeyValue.msg"),
    ),
    (
        "geometry_msgs/msg/Point",
        include_str!("../definitions/geometry_msgs/msg/Point.msg"),
    ),
    (
        "geometry_msgs/msg/Pose",
        include_str!("../definitions/geometry_msgs/msg/Pose.msg"),
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        include_str!("../definitions/geometry_msgs/msg/PoseStamped.msg"),
    ),
    (
        "geometry_msgs/msg/PoseWithCovariance",
        include_str!("../definitions/geometry_msgs/msg/PoseWithCovariance.msg"),
    ),
    (
        "geometry_msgs/msg/Quaternion",
        include_str!("../definitions/geometry_msgs/msg/Quaternion.msg"),
    ),
    (
        "geometry_msgs/msg/Twist",
        include_str!("../definitions/geometry_msgs/msg/Twist.msg"),
    ),
    (
        "geometry_msgs/msg/TwistWithCovariance",
        include_str!("../definitions/geometry_msgs/msg/TwistWithCovariance.msg"),
    ),
    (
        "geometry_msgs/msg/Vector3",
        include_str!("../definitions/geometry_msgs/msg/Vector3.msg"),
    ),
    (
        "nav_msgs/msg/Odometry",
        include_str!("../definitions/nav_msgs/msg/Odometry.msg"),
    ),
    (
        "nav_msgs/msg/Path",
        include_str!("../definitions/nav_msgs/msg/Path.msg"),
    ),
    (
        "rcl_interfaces/msg/Log",
        include_str!("../definitions/rcl_interfaces/msg/Log.msg"),
    ),
    (
        "rcl_interfaces/msg/Parameter",
        include_str!("../definitions/rcl_interfaces/msg/Parameter.msg"),
    ),
    (
        "rcl_interfaces/msg/ParameterEvent",
        include_str!("../definitions/rcl_interfaces/msg/ParameterEvent.msg"),
    ),
    (
        "rcl_interfaces/msg/ParameterValue",
        include_str!("../definitions/rcl_interfaces/msg/ParameterValue.msg"),
    ),
    (
        "rosgraph_msgs/msg/Clock",
        include_str!("../definitions/rosgraph_msgs/msg/Clock.msg"),
    ),
    (
        "sensor_msgs/msg/Imu",
        include_str!("../definitions/sensor_msgs/msg/Imu.msg"),
    ),
    (
        "sensor_msgs/msg/JointState",
        include_str!("../definitions/sensor_msgs/msg/JointState.msg"),
    ),
    (
        "std_msgs/msg/Float64MultiArray",
        include_str!("../definitions/std_msgs/msg/Float64MultiArray.msg"),
    ),
    (
        "std_msgs/msg/Header",
        include_str!("../definitions/std_msgs/msg/Header.msg"),
    ),
    (
        "std_msgs/msg/MultiArrayDimension",
        include_str!("../definitions/std_msgs/msg/MultiArrayDimension.msg"),
    ),
    (
        "std_msgs/msg/MultiArrayLayout",
        include_str!("../definitions/std_msgs/msg/MultiArrayLayout.msg"),
    ),
];

const HASHES: &str = include_str!("../definitions/rihs01.txt");

/// Separates the definitions of a type and its dependencies, as rosbag2 writes it.
pub const SEPARATOR: &str =
    "================================================================================\n";

/// The `.msg` text of one type (no dependencies), if the project has it.
pub fn msg_text(ros_type: &str) -> Option<&'static str> {
    MSG.iter().find(|(t, _)| *t == ros_type).map(|(_, d)| *d)
}

/// The RIHS01 type-description hash (`RIHS01_<hex>`) of a type.
pub fn rihs01(ros_type: &str) -> Option<&'static str> {
    HASHES.lines().find_map(|l| {
        let (t, h) = l.split_once(' ')?;
        (t == ros_type).then_some(h)
    })
}

/// Every type with a definition.
pub fn types() -> impl Iterator<Item = &'static str> {
    MSG.iter().map(|(t, _)| *t)
}

/// The nested message types a `.msg` text names, in field order
/// (`std_msgs/Header header` gives `std_msgs/msg/Header`).
fn dependencies(text: &str, own_package: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(|ty| ty.split('[').next().unwrap_or(ty))
        // Base types (and constants, which have one) are lower-case; nested
        // types are `Type` or `pkg/Type`.
        .filter(|ty| ty.chars().next().is_some_and(char::is_uppercase) || ty.contains('/'))
        .map(|ty| match ty.split_once('/') {
            Some((pkg, name)) => format!("{pkg}/msg/{name}"),
            None => format!("{own_package}/msg/{ty}"),
        })
        .collect()
}

/// The full definition rosbag2 stores for a topic type: the type's text,
/// then each dependency once (depth first, in field order) after a
/// [`SEPARATOR`] and a `MSG: pkg/Type` line. `None` if a type is unknown.
pub fn full_definition(ros_type: &str) -> Option<String> {
    let mut out = msg_text(ros_type)?.to_string();
    let mut seen = vec![ros_type.to_string()];
    let mut ok = true;
    add_dependencies(ros_type, &mut out, &mut seen, &mut ok);
    ok.then_some(out)
}

fn add_dependencies(ros_type: &str, out: &mut String, seen: &mut Vec<String>, ok: &mut bool) {
    let (Some(text), Some(pkg)) = (msg_text(ros_type), ros_type.split('/').next()) else {
        *ok = false;
        return;
    };
    for dep in dependencies(text, pkg) {
        if seen.contains(&dep) {
            continue;
        }
        seen.push(dep.clone());
        let Some(dep_text) = msg_text(&dep) else {
            *ok = false;
            return;
        };
        let short = dep.replacen("/msg/", "/", 1);
        out.push_str(SEPARATOR);
        out.push_str(&format!("MSG: {short}\n"));
        out.push_str(dep_text);
        add_dependencies(&dep, out, seen, ok);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topics::TOPICS;

    #[test]
    fn every_topic_type_has_a_definition_and_a_hash() {
        for t in TOPICS {
            let ty = t.ros_type();
            let def = full_definition(&ty).unwrap_or_else(|| panic!("{ty}: no definition"));
            assert!(!def.is_empty());
            let h = rihs01(&ty).unwrap_or_else(|| panic!("{ty}: no hash"));
            assert_eq!(h.len(), "RIHS01_".len() + 64, "{ty}");
        }
        for ty in types() {
            assert!(rihs01(ty).is_some(), "{ty}");
        }
    }

    #[test]
    fn every_stored_definition_is_listed() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("definitions");
        let mut files = Vec::new();
        for pkg in std::fs::read_dir(&root).into_iter().flatten().flatten() {
            for f in std::fs::read_dir(pkg.path().join("msg"))
                .into_iter()
                .flatten()
                .flatten()
            {
                let name = f
                    .file_name()
                    .to_string_lossy()
                    .trim_end_matches(".msg")
                    .to_string();
                files.push(format!("{}/msg/{name}", pkg.file_name().to_string_lossy()));
            }
        }
        files.sort();
        assert_eq!(files, types().collect::<Vec<_>>());
    }

    #[test]
    fn dependencies_follow_depth_first_once_each() {
        let def = full_definition("nav_msgs/msg/Odometry").unwrap_or_default();
        let order: Vec<&str> = def
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            order,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
            ]
        );
        // Constants are not types.
        let log = full_definition("rcl_interfaces/msg/Log").unwrap_or_default();
        assert_eq!(log.matches("MSG: ").count(), 1, "{log}");
        assert!(full_definition("no_msgs/msg/Nothing").is_none());
    }
}
