//! The setpoint's guard: values not finite or outside the limits are
//! rejected (the last valid one stands), and the deadman stops the machine
//! when no valid setpoint comes for `deadman_timeout_s`. A controller that
//! starts before the operator's first setpoint reaches it (a respawned
//! node, whose reader has not yet discovered the operator's writer) holds
//! the speed it measured at its first tick for one deadman timeout, as if
//! the operator had just spoken, instead of braking towards 0.

use super::{Fault, Faults, GuardParams};

/// Why a setpoint was rejected.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SetpointRejected {
    /// NaN or ±inf.
    #[error("setpoint {0} m/s is not finite")]
    NotFinite(f64),
    /// Outside `[setpoint_min_mps, setpoint_max_mps]`.
    #[error("setpoint {value} m/s outside the limits [{min}, {max}] m/s")]
    OutOfLimits {
        /// The value.
        value: f64,
        /// Lowest accepted.
        min: f64,
        /// Highest accepted.
        max: f64,
    },
}

/// Setpoint validation and the deadman (see the module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SetpointGuard {
    valid_mps: f64,
    last_valid_s: Option<f64>,
    tripped: bool,
    rejected: u64,
    rejected_since_tick: bool,
    /// Before any setpoint: (first tick's time, measured speed held).
    unheard: Option<(f64, f64)>,
}

impl SetpointGuard {
    /// A setpoint message with value `v` arrived at `now_s`. Rejected ones
    /// leave the last valid setpoint (and the deadman timer) as they were.
    pub fn receive(&mut self, p: &GuardParams, v: f64, now_s: f64) -> Result<(), SetpointRejected> {
        let verdict = check_setpoint(p, v);
        match verdict {
            Ok(()) => {
                self.valid_mps = v;
                self.last_valid_s = Some(now_s);
                self.tripped = false;
            }
            Err(_) => {
                self.rejected += 1;
                self.rejected_since_tick = true;
            }
        }
        verdict
    }

    /// The setpoint the controller acts on at `now_s`: the last valid one,
    /// or 0 while the deadman is tripped. Before any setpoint came: the
    /// speed `measured_mps` at the first tick that gave one (inside the
    /// limits) until one deadman timeout has passed, then 0 (not a trip:
    /// nobody has spoken yet). `None` reads without starting that hold (a
    /// diagnostic's look).
    pub fn tick(&mut self, p: &GuardParams, now_s: f64, measured_mps: Option<f64>) -> f64 {
        let Some(t) = self.last_valid_s else {
            if self.unheard.is_none() {
                self.unheard = measured_mps.map(|v| (now_s, hold_speed(p, v)));
            }
            return match self.unheard {
                Some((t0, v)) if now_s - t0 <= p.deadman_timeout_s => v,
                _ => 0.0,
            };
        };
        if now_s - t > p.deadman_timeout_s {
            self.tripped = true;
        }
        if self.tripped {
            0.0
        } else {
            self.valid_mps
        }
    }

    /// The plant's clock was taken anew at `now_s` (a node's first state, or
    /// a restarted plant's new timeline): a setpoint heard before counts as
    /// heard now. Its time was on no clock or on the old one, where the
    /// deadman would trip at once (a respawned controller braked for its
    /// first 50 ms of commands) or stay blind until the new clock caught up.
    /// A tripped deadman stays tripped.
    pub fn rebase(&mut self, now_s: f64) {
        if let (Some(t), false) = (self.last_valid_s.as_mut(), self.tripped) {
            *t = now_s;
        }
    }

    /// New limits from now on (a run-time parameter set): later setpoints
    /// are checked against them, and the standing one is brought inside
    /// them (a lowered top speed holds at once; the reference shaper makes
    /// the change smooth). The deadman keeps its timer and reads its
    /// timeout at the next tick.
    pub fn retune(&mut self, p: &GuardParams) {
        if self.last_valid_s.is_some() && check_setpoint(p, self.valid_mps).is_err() {
            self.valid_mps = self.valid_mps.clamp(p.setpoint_min_mps, p.setpoint_max_mps);
        }
    }

    /// Faults at the last tick; clears the "rejected since" mark.
    pub fn take_faults(&mut self) -> Faults {
        let mut f = Faults::default();
        f.set(Fault::Deadman, self.tripped);
        f.set(Fault::SetpointRejected, self.rejected_since_tick);
        self.rejected_since_tick = false;
        f
    }

    /// Is the deadman tripped?
    pub fn deadman(&self) -> bool {
        self.tripped
    }

    /// Setpoints rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// The measured speed `v` as a setpoint to hold: inside the limits, 0 if
/// it is not finite.
fn hold_speed(p: &GuardParams, v: f64) -> f64 {
    if v.is_finite() {
        v.clamp(p.setpoint_min_mps, p.setpoint_max_mps)
    } else {
        0.0
    }
}

/// Is `v` an acceptable setpoint?
pub fn check_setpoint(p: &GuardParams, v: f64) -> Result<(), SetpointRejected> {
    if !v.is_finite() {
        Err(SetpointRejected::NotFinite(v))
    } else if v < p.setpoint_min_mps || v > p.setpoint_max_mps {
        Err(SetpointRejected::OutOfLimits {
            value: v,
            min: p.setpoint_min_mps,
            max: p.setpoint_max_mps,
        })
    } else {
        Ok(())
    }
}
