//! A scenario's fault schedule: the `faults:` windows, their kinds, and the
//! set of kinds injected at a time as the trace records it. A leaf; the
//! [`FaultInjector`](crate::injector::FaultInjector) applies the windows.
//!
//! ```yaml
//! faults:
//!   - {kind: imu_dropout, from_s: 10, to_s: 12}      # no /imu: pitch held, age grows
//!   - {kind: setpoint_loss, from_s: 20, to_s: 21}    # no /cmd_vel at all
//!   - {kind: setpoint_invalid, from_s: 30, to_s: 31, value_kmh: .nan}  # every setpoint bad
//!   - {kind: state_loss, from_s: 40, to_s: 40.5}     # no /joint_states: last one held
//! ```

use serde::{Deserialize, Serialize};

/// What goes wrong in a window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The IMU stops: the pitch seen is the last reading, ageing.
    ImuDropout,
    /// No setpoint messages arrive.
    SetpointLoss,
    /// Every setpoint message carries `value_kmh` (NaN by default).
    SetpointInvalid,
    /// No plant state arrives: the last one is seen again, marked stale.
    StateLoss,
}

impl FaultKind {
    /// Every kind, in bit order of [`Injected`].
    pub const ALL: [FaultKind; 4] = [
        FaultKind::ImuDropout,
        FaultKind::SetpointLoss,
        FaultKind::SetpointInvalid,
        FaultKind::StateLoss,
    ];

    /// Name as in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::ImuDropout => "imu_dropout",
            FaultKind::SetpointLoss => "setpoint_loss",
            FaultKind::SetpointInvalid => "setpoint_invalid",
            FaultKind::StateLoss => "state_loss",
        }
    }
}

/// One fault, active for `from_s <= t < to_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultWindow {
    /// What goes wrong.
    pub kind: FaultKind,
    /// Start.
    pub from_s: f64,
    /// End (excluded).
    pub to_s: f64,
    /// For `setpoint_invalid`: the value sent, m/s (may be NaN or ±inf).
    pub value_mps: f64,
}

impl FaultWindow {
    /// Is it active at `t_s`?
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s < self.to_s
    }
}

/// The kinds of fault injected at a time (a bit per [`FaultKind`], in
/// [`FaultKind::ALL`] order: 1 `imu_dropout`, 2 `setpoint_loss`,
/// 4 `setpoint_invalid`, 8 `state_loss`), as recorded in the trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Injected(u8);

impl Injected {
    /// The kinds whose window holds `t_s`.
    pub fn at(windows: &[FaultWindow], t_s: f64) -> Self {
        let mut bits = 0;
        for w in windows.iter().filter(|w| w.active(t_s)) {
            bits |= Self::bit(w.kind);
        }
        Self(bits)
    }

    fn bit(k: FaultKind) -> u8 {
        1 << FaultKind::ALL.iter().position(|g| *g == k).unwrap_or(0)
    }

    /// Is `k` injected?
    pub fn has(self, k: FaultKind) -> bool {
        self.0 & Self::bit(k) != 0
    }

    /// None injected.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The raw bits (for the recorded samples).
    pub fn bits(self) -> u8 {
        self.0
    }

    /// From raw bits.
    pub fn from_bits(b: u8) -> Self {
        Self(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(kind: FaultKind, from_s: f64, to_s: f64) -> FaultWindow {
        FaultWindow {
            kind,
            from_s,
            to_s,
            value_mps: f64::NAN,
        }
    }

    #[test]
    fn the_open_windows_are_a_bit_per_kind() {
        let w = [
            window(FaultKind::ImuDropout, 1.0, 2.0),
            window(FaultKind::StateLoss, 1.5, 3.0),
        ];
        assert!(Injected::at(&w, 0.5).is_empty());
        assert_eq!(Injected::at(&w, 1.0).bits(), 1);
        let both = Injected::at(&w, 1.75);
        assert_eq!(both.bits(), 0b1001);
        assert!(both.has(FaultKind::StateLoss) && !both.has(FaultKind::SetpointLoss));
        assert_eq!(Injected::at(&w, 2.0).bits(), 8, "the end is excluded");
        assert_eq!(Injected::from_bits(both.bits()), both);
    }
}
