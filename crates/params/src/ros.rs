//! The keys every node has because it is a ROS 2 node (not because of the
//! machine): simulated time, lockstep, how its parameter services are
//! mapped onto DDS, and how it checks who sends its inputs and when.

use crate::error::ParamError;
use crate::reader::{Range, Reader};

/// How request and reply of a service are told apart on DDS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServiceMapping {
    /// The request header (client GUID, sequence number) in the payload, as
    /// rmw_cyclonedds_cpp (and a Python cyclonedds client) does.
    Cyclone,
    /// The header in DDS inline QoS (related sample identity), as
    /// rmw_fastrtps_cpp does; ros2-client's built-in services use it.
    Enhanced,
}

/// Where the operator's input comes from in lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LockstepOperator {
    /// The scenario's setpoint profile, read at each state's time.
    Scenario,
    /// `/cmd_vel`, each message for the state its DDS source timestamp names
    /// (`launch --lockstep --cmd-vel-bag`): a Twist has no stamp of its own.
    CmdVel,
}

/// What a node does with a sample from a second writer of an input it
/// has locked onto (docs/safety.md, "foreign publishers").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForeignPublishers {
    /// Refused and reported (ERROR).
    Refuse,
    /// Accepted and reported (WARN): for a graph that has two writers on purpose.
    Warn,
}

/// A node's ROS-level settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeRosConfig {
    /// Stamps and timers follow `/clock` instead of the system clock.
    pub use_sim_time: bool,
    /// The node set runs in lockstep (the plant waits for each command).
    pub lockstep: bool,
    /// The operator in lockstep.
    pub lockstep_operator: LockstepOperator,
    /// Mapping of the node's parameter services.
    pub service_mapping: ServiceMapping,
    /// Second writers of a locked input.
    pub foreign_publishers: ForeignPublishers,
    /// A state stamped further ahead of the stream's newest than this is refused (s).
    pub stamp_ahead_s: f64,
    /// A state stamped further back than this from the stream's newest is refused (s).
    pub stamp_back_s: f64,
}

/// Reads `use_sim_time`, `lockstep`, `lockstep_operator`,
/// `parameter_service_mapping`, `foreign_publishers` and the stamp margins.
pub fn read_node_ros(r: &Reader) -> Result<NodeRosConfig, ParamError> {
    Ok(NodeRosConfig {
        use_sim_time: r.bool("use_sim_time")?,
        lockstep: r.bool("lockstep")?,
        lockstep_operator: r.choice(
            "lockstep_operator",
            &[
                ("scenario", LockstepOperator::Scenario),
                ("cmd_vel", LockstepOperator::CmdVel),
            ],
        )?,
        service_mapping: r.choice(
            "parameter_service_mapping",
            &[
                ("cyclone", ServiceMapping::Cyclone),
                ("enhanced", ServiceMapping::Enhanced),
            ],
        )?,
        foreign_publishers: r.choice(
            "foreign_publishers",
            &[
                ("refuse", ForeignPublishers::Refuse),
                ("warn", ForeignPublishers::Warn),
            ],
        )?,
        stamp_ahead_s: r.f64("stamp_ahead_s", Range::positive(60.0))?,
        stamp_back_s: r.f64("stamp_back_s", Range::positive(60.0))?,
    })
}
