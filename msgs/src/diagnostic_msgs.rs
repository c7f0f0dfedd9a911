//! `diagnostic_msgs`: health reports, as shown by `rqt_robot_monitor`.

use serde::{Deserialize, Serialize};

use crate::ros_type;
use crate::std_msgs::Header;

/// `diagnostic_msgs/msg/KeyValue`: one named value in a status report.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct KeyValue {
    /// What is measured, e.g. `"pressure_bar"`.
    pub key: String,
    /// The value, as text.
    pub value: String,
}
ros_type!(KeyValue, "diagnostic_msgs", "KeyValue");

impl KeyValue {
    /// A pair from anything printable, e.g. `KeyValue::new("gear", 2)`.
    pub fn new(key: impl Into<String>, value: impl ToString) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
        }
    }
}

/// `diagnostic_msgs/msg/DiagnosticStatus`: the state of one component.
///
/// `level` is a `.msg` `byte` (an IDL octet, one unpadded byte on the wire)
/// holding one of [`Self::OK`], [`Self::WARN`], [`Self::ERROR`],
/// [`Self::STALE`].
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// Severity: one of the level constants.
    pub level: u8,
    /// Component name, e.g. `"wl_drive: hydrostat"`.
    pub name: String,
    /// Human-readable summary of the state.
    pub message: String,
    /// Identifier of the hardware, if any.
    pub hardware_id: String,
    /// Measured values that back up the summary.
    pub values: Vec<KeyValue>,
}
ros_type!(DiagnosticStatus, "diagnostic_msgs", "DiagnosticStatus");

impl DiagnosticStatus {
    /// Working as intended.
    pub const OK: u8 = 0;
    /// Degraded, but working.
    pub const WARN: u8 = 1;
    /// Not working.
    pub const ERROR: u8 = 2;
    /// No recent data about the component.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticArray`: the statuses of several components,
/// as published on `/diagnostics`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Time of the report.
    pub header: Header,
    /// One status per component.
    pub status: Vec<DiagnosticStatus>,
}
ros_type!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");
