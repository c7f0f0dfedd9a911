//! Safety supervision of the control stack, as pure state machines: what
//! the controller does when its inputs go wrong (docs/safety.md lists each
//! fault, its detection, reaction, recovery and test).
//!
//! - [`SetpointGuard`]: `/cmd_vel` values that are not finite or outside
//!   the configured limits are rejected (the last valid setpoint stands);
//!   no valid setpoint for `deadman_timeout_s` trips the deadman (setpoint
//!   0, so the shaped reference ramps to standstill); only a fresh valid
//!   setpoint clears it. Both halves of the stack run one, fed alike.
//! - [`CruiseGuard`]: IMU staleness fades the feed-forward out and back in,
//!   plant-state loss holds a safe stroke (reached by a ramp), engine droop
//!   backs the stroke off before a stall, a relief valve open for too long
//!   is flagged.
//! - [`overspeed_decel_scale`]: the pump drives the engine while the machine
//!   decelerates (engine braking); above a threshold the reference's
//!   deceleration is cut, to zero at the hold speed, so the engine speed
//!   stays below its limit.
//!
//! Time is passed in (`now_s`): the batch simulator's time, or the state
//! stamps in the nodes, so both take the same decisions.

mod cruise_guard;
mod overspeed;
mod safe_stop;
mod setpoint;
#[cfg(test)]
mod tests;

pub use cruise_guard::{CruiseGuard, GuardDecision, GuardInput};
pub use overspeed::overspeed_decel_scale;
pub use safe_stop::{safe_stop_step, safe_stop_stroke};
pub use setpoint::{check_setpoint, SetpointGuard, SetpointRejected};

use serde::{Deserialize, Serialize};

/// Supervision settings (SI), from `cruise_controller.guard` in the parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuardParams {
    /// Lowest accepted speed setpoint.
    pub setpoint_min_mps: f64,
    /// Highest accepted speed setpoint.
    pub setpoint_max_mps: f64,
    /// No valid setpoint for this long trips the deadman.
    pub deadman_timeout_s: f64,
    /// An IMU reading older than this is stale.
    pub imu_timeout_s: f64,
    /// The feed-forward fades out (and back in) over this time.
    pub ff_fade_time_s: f64,
    /// No fresh plant state for this long: state lost.
    pub state_timeout_s: f64,
    /// Stroke held while the state is lost.
    pub safe_stroke: f64,
    /// Rate at which the stroke moves to the safe stroke.
    pub safe_stroke_rate_per_s: f64,
    /// The safe stop eases out over this time: the stroke's rate falls
    /// from `safe_stroke_rate_per_s` to zero as it reaches the safe stroke
    /// (at a constant stroke deceleration), so the hydrostatic braking fades
    /// out as the machine comes to rest instead of ending at full braking
    /// pressure, which the closed circuit's oil spring then returns as a
    /// roll back. 0: a plain ramp.
    #[serde(default)]
    pub safe_stroke_ease_s: f64,
    /// Engine speed below its expected value by this fraction: droop.
    pub droop_fraction: f64,
    /// Rate at which the stroke is backed off while the engine droops
    /// (and released afterwards).
    pub droop_backoff_per_s: f64,
    /// The engine's largest rate of speed change (expected speed follows
    /// the command at this rate).
    pub engine_rate_limit_rad_s2: f64,
    /// The governor's first-order lag behind its rate-limited command (the
    /// plant's `machine.engine.governor_lag_s`): the expected speed lags so
    /// too, or a commanded rise at the rate limit reads as droop (the engine
    /// is `rate × lag` behind the rate-limited command, 75 rpm at 500 rpm/s
    /// and 0.15 s). 0: no lag.
    #[serde(default)]
    pub engine_lag_s: f64,
    /// Pressure at which the relief valve opens.
    pub relief_pressure_pa: f64,
    /// The relief counts as open within this of its pressure.
    pub relief_margin_pa: f64,
    /// Relief open for longer than this: flagged.
    pub relief_warn_s: f64,
    /// Above this engine speed the reference's deceleration is cut.
    pub overspeed_start_rad_s: f64,
    /// At this engine speed the reference does not decelerate at all.
    pub overspeed_hold_rad_s: f64,
}

impl GuardParams {
    /// Limits wide enough never to act (for tests and the thesis runs that
    /// show the bare controller).
    pub fn inactive() -> Self {
        Self {
            setpoint_min_mps: f64::NEG_INFINITY,
            setpoint_max_mps: f64::INFINITY,
            deadman_timeout_s: f64::INFINITY,
            imu_timeout_s: f64::INFINITY,
            ff_fade_time_s: 1.0,
            state_timeout_s: f64::INFINITY,
            safe_stroke: 0.0,
            safe_stroke_rate_per_s: 1.0,
            safe_stroke_ease_s: 0.0,
            droop_fraction: f64::INFINITY,
            droop_backoff_per_s: 1.0,
            engine_rate_limit_rad_s2: f64::INFINITY,
            engine_lag_s: 0.0,
            relief_pressure_pa: f64::INFINITY,
            relief_margin_pa: 0.0,
            relief_warn_s: f64::INFINITY,
            overspeed_start_rad_s: f64::INFINITY,
            overspeed_hold_rad_s: f64::INFINITY,
        }
    }
}

/// The faults the guards detect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fault {
    /// A setpoint was rejected (not finite or out of limits).
    SetpointRejected,
    /// No valid setpoint within the deadman timeout.
    Deadman,
    /// The IMU is stale or absent: feed-forward faded.
    ImuStale,
    /// The plant state is lost: safe stroke held.
    StateLost,
    /// The engine droops: stroke backed off.
    EngineDroop,
    /// The relief valve has been open too long.
    ReliefOpen,
    /// The engine overspeeds: deceleration cut.
    Overspeed,
}

/// Severity of a fault, as on `/diagnostics`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Degraded but controlled.
    Warn,
    /// The machine is being stopped or runs blind.
    Error,
}

impl Fault {
    /// Every fault, in report order.
    pub const ALL: [Fault; 7] = [
        Fault::SetpointRejected,
        Fault::Deadman,
        Fault::ImuStale,
        Fault::StateLost,
        Fault::EngineDroop,
        Fault::ReliefOpen,
        Fault::Overspeed,
    ];

    /// Name in reports and diagnostics.
    pub fn name(self) -> &'static str {
        match self {
            Fault::SetpointRejected => "setpoint_rejected",
            Fault::Deadman => "deadman",
            Fault::ImuStale => "imu_stale",
            Fault::StateLost => "state_lost",
            Fault::EngineDroop => "engine_droop",
            Fault::ReliefOpen => "relief_open",
            Fault::Overspeed => "overspeed",
        }
    }

    /// How bad it is.
    pub fn severity(self) -> Severity {
        match self {
            Fault::Deadman | Fault::StateLost => Severity::Error,
            _ => Severity::Warn,
        }
    }
}

/// The set of faults active at a tick (a bit per [`Fault`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Faults(u16);

impl Faults {
    /// Adds `f` when `on`.
    pub fn set(&mut self, f: Fault, on: bool) {
        let bit = 1 << Fault::ALL.iter().position(|g| *g == f).unwrap_or(0);
        if on {
            self.0 |= bit;
        } else {
            self.0 &= !bit;
        }
    }
    /// Is `f` active?
    pub fn has(self, f: Fault) -> bool {
        let bit = 1 << Fault::ALL.iter().position(|g| *g == f).unwrap_or(0);
        self.0 & bit != 0
    }
    /// Both sets.
    pub fn union(self, o: Faults) -> Faults {
        Faults(self.0 | o.0)
    }
    /// The active faults.
    pub fn iter(self) -> impl Iterator<Item = Fault> {
        Fault::ALL.into_iter().filter(move |f| self.has(*f))
    }
    /// No fault active.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// The worst severity, if any fault is active.
    pub fn severity(self) -> Option<Severity> {
        self.iter().map(Fault::severity).max()
    }
    /// The raw bits (for the recorded terms).
    pub fn bits(self) -> u16 {
        self.0
    }
    /// From raw bits.
    pub fn from_bits(b: u16) -> Self {
        Self(b)
    }
}
