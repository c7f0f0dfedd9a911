//! `rcl_interfaces`: the log line every node sends to `/rosout`.
//!
//! ros2-client publishes `/rosout` with its own struct; this one is for
//! reading it back (the recorder), laid out like `rcl_interfaces/msg/Log`.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_type;

/// `rcl_interfaces/msg/Log`: one log line.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Log {
    /// When the line was logged.
    pub stamp: Time,
    /// Severity: 10 debug, 20 info, 30 warn, 40 error, 50 fatal.
    pub level: u8,
    /// Logger (node) name.
    pub name: String,
    /// The message.
    pub msg: String,
    /// Source file.
    pub file: String,
    /// Function.
    pub function: String,
    /// Source line.
    pub line: u32,
}
ros_type!(Log, "rcl_interfaces", "Log");
