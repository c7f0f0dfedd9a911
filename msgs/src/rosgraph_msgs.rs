//! `rosgraph_msgs`: the simulation clock.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_type;

/// `rosgraph_msgs/msg/Clock`: simulation time, published on `/clock` for
/// nodes running with `use_sim_time`.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Clock {
    /// The current simulation time.
    pub clock: Time,
}
ros_type!(Clock, "rosgraph_msgs", "Clock");
