//! The node set's topic table: one entry per topic with its name, message
//! type, QoS, publisher and subscribers. Nodes, the launcher, the tests and
//! the generated docs/reference/topics.md all come from here, so a topic cannot be renamed or
//! re-typed in one place only.
//!
//! QoS follows what stock ROS 2 tools match:
//! - user input (`/cmd_vel`) is read **best-effort**, so both reliable
//!   (`ros2 topic pub` default) and best-effort publishers match;
//! - sensor and state topics are published **reliable, volatile**;
//! - latched data (the terrain ahead) is **reliable, transient-local**, so a
//!   late subscriber gets the last one.
//!
//! ```
//! use wl_msgs::topics::{Durability, CMD_VEL, TERRAIN_AHEAD};
//! assert_eq!(CMD_VEL.name, "/cmd_vel");
//! assert_eq!(CMD_VEL.ros_type(), "geometry_msgs/msg/Twist");
//! assert_eq!(TERRAIN_AHEAD.qos.durability, Durability::TransientLocal);
//! ```

use ros2_client::qos::{self, History, WhenFull};
use ros2_client::{MessageTypeName, QosProfile};

use crate::RosType;

/// Delivery guarantee of a topic's endpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// Samples may be lost; matches reliable and best-effort writers (readers only).
    BestEffort,
    /// Lost samples are resent.
    Reliable,
}

/// Whether late joiners get earlier samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// Only samples sent while the reader exists.
    Volatile,
    /// The last `depth` samples are kept for late joiners ("latched").
    TransientLocal,
}

/// The QoS of one topic: reliability, durability and keep-last depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Reliability of the readers (writers are always reliable).
    pub reliability: Reliability,
    /// Durability of writers and readers.
    pub durability: Durability,
    /// Keep-last depth of writer and reader history.
    pub depth: usize,
}

impl Qos {
    /// Reliable, volatile: sensor and state topics, commands.
    pub const fn state(depth: usize) -> Self {
        Self {
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            depth,
        }
    }

    /// Best-effort reader, volatile: user input, so any publisher matches.
    pub const fn user_input(depth: usize) -> Self {
        Self {
            reliability: Reliability::BestEffort,
            durability: Durability::Volatile,
            depth,
        }
    }

    /// Reliable, transient-local, depth 1: latched data.
    pub const fn latched() -> Self {
        Self {
            reliability: Reliability::Reliable,
            durability: Durability::TransientLocal,
            depth: 1,
        }
    }

    /// The profile a reader of this topic uses.
    pub fn reader_profile(&self) -> QosProfile {
        self.profile(self.reliability)
    }

    /// The profile a writer of this topic uses: always reliable, which
    /// best-effort and reliable readers both match.
    pub fn writer_profile(&self) -> QosProfile {
        self.profile(Reliability::Reliable)
    }

    fn profile(&self, reliability: Reliability) -> QosProfile {
        let p = QosProfile::subscription_default()
            .history(History::KeepLast { depth: self.depth })
            .durability(match self.durability {
                Durability::Volatile => qos::Durability::Volatile,
                Durability::TransientLocal => qos::Durability::TransientLocal,
            });
        match reliability {
            Reliability::BestEffort => p.reliability_best_effort(),
            Reliability::Reliable => p.reliability_reliable(WhenFull::DEFAULT),
        }
    }
}

/// One topic of the node set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// Absolute ROS name (`/cmd_vel`; on the wire `rt/cmd_vel`).
    pub name: &'static str,
    /// ROS package of the message type.
    pub package: &'static str,
    /// Message type inside the package.
    pub type_name: &'static str,
    /// QoS.
    pub qos: Qos,
    /// Node that publishes it (`user` for operator input).
    pub publisher: &'static str,
    /// Nodes that subscribe to it.
    pub subscribers: &'static [&'static str],
    /// Publication rate, as text for the topic table (`100 Hz`, `on change`).
    pub rate: &'static str,
    /// What it carries.
    pub what: &'static str,
}

impl Topic {
    /// `package/msg/Type`, as `ros2 topic info` prints it.
    pub fn ros_type(&self) -> String {
        format!("{}/msg/{}", self.package, self.type_name)
    }

    /// The name ros2-client needs to create the topic.
    pub fn message_type_name(&self) -> MessageTypeName {
        MessageTypeName::new(self.package, self.type_name)
    }

    /// Does message type `M` belong on this topic?
    pub fn carries<M: RosType>(&self) -> bool {
        M::PACKAGE == self.package && M::NAME == self.type_name
    }

    /// The base name without the leading `/` (`cmd_vel`, `cruise_controller/command`).
    pub fn relative_name(&self) -> &'static str {
        self.name.trim_start_matches('/')
    }

    /// One per domain whatever the namespace, as in ROS 2: `/rosout`,
    /// `/parameter_events`, `/clock` (one simulated clock per domain).
    pub fn is_global(&self) -> bool {
        matches!(self.name, "/rosout" | "/parameter_events" | "/clock")
    }

    /// The name as a node declares it: relative, so that a namespace
    /// (`-r __ns:=/loader1`) moves it, or absolute for a global topic.
    /// `name` is the fully qualified name in the root namespace.
    pub fn declared_name(&self) -> &'static str {
        if self.is_global() {
            self.name
        } else {
            self.relative_name()
        }
    }

    /// The fully qualified name in namespace `ns` (`/` or `/a/b`):
    /// `/loader1/cmd_vel`; a global topic's name is the same everywhere.
    pub fn in_namespace(&self, ns: &str) -> String {
        if self.is_global() || ns == "/" || ns.is_empty() {
            self.name.to_owned()
        } else {
            format!("{}{}", ns.trim_end_matches('/'), self.name)
        }
    }
}

/// Node names, as in the parameter file and the executables.
pub mod nodes {
    /// The plant (the world): steps the physics.
    pub const PLANT_SIM: &str = "plant_sim";
    /// The power-management optimiser.
    pub const POWER_OPTIMIZER: &str = "power_optimizer";
    /// The gain-scheduled cruise controller.
    pub const CRUISE_CONTROLLER: &str = "cruise_controller";
    /// The terrain-pitch IMU.
    pub const TERRAIN_PITCH: &str = "terrain_pitch";
    /// The four nodes, in start order.
    pub const ALL: [&str; 4] = [PLANT_SIM, TERRAIN_PITCH, POWER_OPTIMIZER, CRUISE_CONTROLLER];
    /// The operator or the launcher driving a scenario.
    pub const USER: &str = "user (or launch --scenario)";
    /// `wheel-loader launch` recording a scenario run.
    pub const RECORDER: &str = "launch (recorder)";
}

use nodes::{CRUISE_CONTROLLER, PLANT_SIM, POWER_OPTIMIZER, RECORDER, TERRAIN_PITCH, USER};

/// Joint names of `/joint_states` and of the command topics.
pub mod joints {
    /// The four wheel motors, in `wl_model::WHEEL_NAMES` order.
    pub const WHEELS: [&str; 4] = [
        "wheel_front_left",
        "wheel_front_right",
        "wheel_rear_left",
        "wheel_rear_right",
    ];
    /// The articulation (steering) joint: position rad, velocity rad/s.
    pub const ARTICULATION: &str = "articulation";
    /// The engine: velocity rad/s, effort N·m (crank angle not modelled: NaN).
    pub const ENGINE: &str = "engine";
    /// The pump swash plate: position stroke fraction, velocity 1/s, effort pump shaft torque N·m.
    pub const PUMP_SWASH: &str = "pump_swash";
    /// The hydrostat as a bond-graph port: velocity pump flow m³/s, effort Δp Pa.
    pub const HYDROSTAT: &str = "hydrostat";
    /// The service brakes of all four wheels as one joint: effort the brake
    /// torque in N·m, the four wheels together (in `/joint_states` the
    /// torque applied, in a command the torque asked for; position and
    /// velocity not used: NaN).
    pub const SERVICE_BRAKE: &str = "service_brake";
}

/// Operator input: `linear.x` desired speed m/s, `angular.z` yaw rate rad/s (steers).
pub const CMD_VEL: Topic = Topic {
    name: "/cmd_vel",
    package: "geometry_msgs",
    type_name: "Twist",
    qos: Qos::user_input(10),
    publisher: USER,
    subscribers: &[PLANT_SIM, POWER_OPTIMIZER, CRUISE_CONTROLLER],
    rate: "any (launch: 100 Hz)",
    what: "linear.x desired speed (m/s), angular.z yaw rate (rad/s)",
};

/// The plant's joints: wheel motors, articulation, engine, swash, hydrostat.
pub const JOINT_STATES: Topic = Topic {
    name: "/joint_states",
    package: "sensor_msgs",
    type_name: "JointState",
    qos: Qos::state(10),
    publisher: PLANT_SIM,
    subscribers: &[POWER_OPTIMIZER, CRUISE_CONTROLLER],
    rate: "100 Hz",
    what: "4 wheel motors, articulation, engine, pump_swash, hydrostat (Δp as effort), service_brake (applied brake torque N·m as effort)",
};

/// The machine's pose and velocity.
pub const ODOM: Topic = Topic {
    name: "/odom",
    package: "nav_msgs",
    type_name: "Odometry",
    qos: Qos::state(10),
    publisher: PLANT_SIM,
    subscribers: &[TERRAIN_PITCH, CRUISE_CONTROLLER],
    rate: "100 Hz",
    what: "pose (x, y, yaw) in odom, speed along the path and yaw rate in base_link",
};

/// The measured pitch of the terrain under the machine.
pub const IMU: Topic = Topic {
    name: "/imu",
    package: "sensor_msgs",
    type_name: "Imu",
    qos: Qos::state(10),
    publisher: TERRAIN_PITCH,
    subscribers: &[CRUISE_CONTROLLER],
    rate: "100 Hz (one per /odom)",
    what: "orientation: measured pitch (noise, bias, delay); rates and accelerations not provided",
};

/// The terrain profile ahead of the machine (latched).
pub const TERRAIN_AHEAD: Topic = Topic {
    name: "/terrain_ahead",
    package: "nav_msgs",
    type_name: "Path",
    qos: Qos::latched(),
    publisher: TERRAIN_PITCH,
    subscribers: &[CRUISE_CONTROLLER],
    rate: "1 Hz, latched",
    what: "poses every 1 m along the path ahead: x = path position, z = elevation, pitch = grade",
};

/// Optimiser → controller: open-loop stroke and engine speed.
pub const OPTIMIZER_COMMAND: Topic = Topic {
    name: "/power_optimizer/command",
    package: "sensor_msgs",
    type_name: "JointState",
    qos: Qos::state(10),
    publisher: POWER_OPTIMIZER,
    subscribers: &[CRUISE_CONTROLLER],
    rate: "100 Hz (one per /joint_states)",
    what: "pump_swash position = open-loop stroke, engine velocity = engine speed (rad/s), service_brake effort = 0; stamp = the state answered",
};

/// Controller → plant: the actuator command.
pub const CRUISE_COMMAND: Topic = Topic {
    name: "/cruise_controller/command",
    package: "sensor_msgs",
    type_name: "JointState",
    qos: Qos::state(10),
    publisher: CRUISE_CONTROLLER,
    subscribers: &[PLANT_SIM],
    rate: "100 Hz (one per optimiser command)",
    what: "pump_swash position = stroke command, engine velocity = governor setpoint (rad/s), service_brake effort = brake torque (N·m, all four wheels together; 0 released); stamp = the state answered",
};

/// The controller's internal terms, for recording and tuning.
pub const CRUISE_TERMS: Topic = Topic {
    name: "/cruise_controller/terms",
    package: "std_msgs",
    type_name: "Float64MultiArray",
    qos: Qos::state(100),
    publisher: CRUISE_CONTROLLER,
    subscribers: &[RECORDER],
    rate: "100 Hz",
    what: "[stamp_s, reference_mps, open_loop_stroke, p, i, d, ff, region, faults] (wl_sim::sample_codec::TERMS_FIELDS; faults: the guards' report, bits as in trace.csv's faults_reported)",
};

/// Every value of the plant at each output sample (a trace.csv row).
pub const PLANT_SAMPLE: Topic = Topic {
    name: "/plant_sim/sample",
    package: "std_msgs",
    type_name: "Float64MultiArray",
    qos: Qos::state(200),
    publisher: PLANT_SIM,
    subscribers: &[RECORDER],
    rate: "100 Hz (the scenario's output period)",
    what: "every value of a trace sample, in wl_sim::sample_codec::sample_fields() order (state, flows, torques, powers, energies, inputs, injected fault bits, command stamp)",
};

/// Health of each node.
pub const DIAGNOSTICS: Topic = Topic {
    name: "/diagnostics",
    package: "diagnostic_msgs",
    type_name: "DiagnosticArray",
    qos: Qos::state(10),
    publisher: "every node",
    subscribers: &[],
    rate: "1 Hz",
    what: "per node: level, message and key values (pressures, late commands, ...)",
};

/// Simulated time: the plant's clock, for nodes with `use_sim_time`.
pub const CLOCK: Topic = Topic {
    name: "/clock",
    package: "rosgraph_msgs",
    type_name: "Clock",
    qos: Qos::user_input(10),
    publisher: PLANT_SIM,
    subscribers: &["nodes with use_sim_time", RECORDER],
    rate: "100 Hz (lockstep: once per step)",
    what: "the world's time: the stamp of the state published next",
};

/// Parameter changes (rclcpp's parameter-events QoS: reliable, depth 1000).
pub const PARAMETER_EVENTS: Topic = Topic {
    name: "/parameter_events",
    package: "rcl_interfaces",
    type_name: "ParameterEvent",
    qos: Qos::state(1000),
    publisher: "every node",
    subscribers: &[POWER_OPTIMIZER],
    rate: "at start and on each accepted set",
    what: "new (at start) and changed parameters of a node (power_optimizer follows cruise_controller's guard.*)",
};

/// The whole table, in the order of docs/reference/topics.md.
pub const TOPICS: [Topic; 13] = [
    CMD_VEL,
    JOINT_STATES,
    ODOM,
    IMU,
    TERRAIN_AHEAD,
    OPTIMIZER_COMMAND,
    CRUISE_COMMAND,
    CRUISE_TERMS,
    PLANT_SAMPLE,
    DIAGNOSTICS,
    ROSOUT,
    CLOCK,
    PARAMETER_EVENTS,
];

/// ros2-client's log topic (created by ros2-client itself; listed for the graph).
pub const ROSOUT: Topic = Topic {
    name: "/rosout",
    package: "rcl_interfaces",
    type_name: "Log",
    qos: Qos::latched(),
    publisher: "every node",
    subscribers: &[],
    rate: "on each log line",
    what: "log lines (also on stderr)",
};

/// The topic table of docs/reference/topics.md (Markdown). Names are as
/// the nodes declare them: relative ones resolve in the node's namespace
/// (`odom` is `/odom`, or `/loader1/odom` under `-r __ns:=/loader1`).
pub fn markdown_table() -> String {
    let mut s = String::from(
        "| topic | type | publisher | subscribers | rate | QoS | carries |\n| --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for t in TOPICS {
        let q = t.qos;
        let qos = format!(
            "{}, {}, depth {}",
            match q.reliability {
                Reliability::BestEffort => "reader best-effort (writers reliable)",
                Reliability::Reliable => "reliable",
            },
            match q.durability {
                Durability::Volatile => "volatile",
                Durability::TransientLocal => "transient-local",
            },
            q.depth
        );
        let subs = if t.subscribers.is_empty() {
            "(tools)".to_string()
        } else {
            t.subscribers.join(", ")
        };
        s.push_str(&format!(
            "| `{}` | `{}` | {} | {} | {} | {} | {} |\n",
            t.declared_name(),
            t.ros_type(),
            t.publisher,
            subs,
            t.rate,
            qos,
            t.what
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry_msgs::Twist;
    use crate::sensor_msgs::JointState;

    #[test]
    fn names_are_unique_absolute_and_valid_ros_names() {
        let mut names: Vec<&str> = TOPICS.iter().map(|t| t.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), TOPICS.len());
        for t in TOPICS {
            assert!(t.name.starts_with('/'), "{}", t.name);
            assert!(!t.name.contains("__"), "{}", t.name);
            assert!(
                t.relative_name()
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/'),
                "{}",
                t.name
            );
            assert!(ros2_client::Name::parse(t.name).is_ok(), "{}", t.name);
        }
    }

    #[test]
    fn types_match_the_message_structs() {
        assert!(CMD_VEL.carries::<Twist>());
        assert!(!CMD_VEL.carries::<JointState>());
        assert!(JOINT_STATES.carries::<JointState>());
        assert_eq!(
            CMD_VEL.message_type_name().dds_msg_type(),
            "geometry_msgs::msg::dds_::Twist_"
        );
    }

    #[test]
    fn user_input_is_read_best_effort_and_state_is_reliable() {
        use ros2_client::qos::Reliability as R;
        assert_eq!(
            CMD_VEL.qos.reader_profile().reliability,
            R::BestEffort,
            "a best-effort reader matches every publisher"
        );
        assert!(matches!(
            CMD_VEL.qos.writer_profile().reliability,
            R::Reliable { .. }
        ));
        for t in [JOINT_STATES, ODOM, IMU] {
            let p = t.qos.reader_profile();
            assert!(matches!(p.reliability, R::Reliable { .. }), "{}", t.name);
            assert_eq!(p.durability, ros2_client::qos::Durability::Volatile);
        }
        assert_eq!(
            TERRAIN_AHEAD.qos.writer_profile().durability,
            ros2_client::qos::Durability::TransientLocal
        );
        assert_eq!(
            JOINT_STATES.qos.reader_profile().history,
            History::KeepLast { depth: 10 }
        );
    }

    #[test]
    fn the_table_lists_every_topic() {
        let md = markdown_table();
        for t in TOPICS {
            assert!(
                md.contains(&format!("`{}`", t.declared_name())),
                "{}",
                t.name
            );
        }
    }

    #[test]
    fn a_namespace_moves_every_topic_but_the_global_ones() {
        assert_eq!(CMD_VEL.in_namespace("/"), "/cmd_vel");
        assert_eq!(CMD_VEL.in_namespace("/loader1"), "/loader1/cmd_vel");
        assert_eq!(
            CRUISE_COMMAND.in_namespace("/site/loader2"),
            "/site/loader2/cruise_controller/command"
        );
        assert_eq!(CMD_VEL.declared_name(), "cmd_vel");
        for t in [CLOCK, ROSOUT, PARAMETER_EVENTS] {
            assert!(t.is_global());
            assert_eq!(t.in_namespace("/loader1"), t.name);
            assert_eq!(t.declared_name(), t.name);
        }
        let global = TOPICS.iter().filter(|t| t.is_global()).count();
        assert_eq!(global, 3, "only /rosout, /parameter_events and /clock");
    }
}
