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
    /// or 0 while the deadman is tripped (and before any setpoint came).
    pub fn tick(&mut self, p: &GuardParams, now_s: f64) -> f64 {
        if let Some(t) = self.last_valid_s {
            if now_s - t > p.deadman_timeout_s {
                self.tripped = true;
            }
        }
        if self.tripped || self.last_valid_s.is_none() {
            0.0
        } else {
            self.valid_mps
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

/// Fraction (0..=1) of the reference's deceleration limit allowed at engine
/// speed `engine_speed_rad_s`: 1 below the start speed, 0 at the hold speed.
pub fn overspeed_decel_scale(p: &GuardParams, engine_speed_rad_s: f64) -> f64 {
    let span = p.overspeed_hold_rad_s - p.overspeed_start_rad_s;
    if !engine_speed_rad_s.is_finite() || engine_speed_rad_s <= p.overspeed_start_rad_s {
        1.0
    } else if span <= 0.0 {
        0.0
    } else {
        ((p.overspeed_hold_rad_s - engine_speed_rad_s) / span).clamp(0.0, 1.0)
    }
}

/// The safe stop's stroke deceleration (1/s²): the rate falls from
/// `safe_stroke_rate_per_s` to zero over `safe_stroke_ease_s`.
fn safe_stop_decel(p: &GuardParams) -> f64 {
    if p.safe_stroke_ease_s > 0.0 {
        p.safe_stroke_rate_per_s / p.safe_stroke_ease_s
    } else {
        f64::INFINITY
    }
}

/// How far the safe stop moves the stroke in `dt` when it is `remaining`
/// from the safe stroke: at the safe-stroke rate, and within the last
/// `rate × ease / 2` at the rate that stops it exactly there at the stop's
/// deceleration (`sqrt(2 a remaining)`); the last small step lands on it.
pub fn safe_stop_step(p: &GuardParams, remaining: f64, dt: f64) -> f64 {
    // (NaN counts as nothing to move.)
    if remaining.is_nan() || dt.is_nan() || remaining <= 0.0 || dt <= 0.0 {
        return 0.0;
    }
    let a = safe_stop_decel(p);
    let ramp = p.safe_stroke_rate_per_s * dt;
    if !a.is_finite() {
        ramp.min(remaining)
    } else if remaining <= 2.0 * a * dt * dt {
        remaining
    } else {
        ramp.min((2.0 * a * remaining).sqrt() * dt).min(remaining)
    }
}

/// The stroke the safe stop has reached `elapsed_s` after it started at
/// `from` (the continuous profile [`safe_stop_step`] follows tick by tick).
pub fn safe_stop_stroke(p: &GuardParams, from: f64, elapsed_s: f64) -> f64 {
    let rem0 = (from - p.safe_stroke).abs();
    let t = elapsed_s.max(0.0);
    let a = safe_stop_decel(p);
    let rate = p.safe_stroke_rate_per_s;
    // Where the ease starts (remaining stroke) and when.
    let eased = if a.is_finite() {
        rate * rate / (2.0 * a)
    } else {
        0.0
    };
    let t1 = ((rem0 - eased) / rate).max(0.0);
    let rem = if t <= t1 {
        rem0 - rate * t
    } else if a.is_finite() {
        let root = rem0.min(eased).sqrt() - (a / 2.0).sqrt() * (t - t1);
        root.max(0.0).powi(2)
    } else {
        0.0
    };
    p.safe_stroke + (from - p.safe_stroke).signum() * rem.max(0.0)
}

/// What [`CruiseGuard::tick`] reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardInput {
    /// Time now.
    pub now_s: f64,
    /// Age of the newest IMU reading (∞: none yet).
    pub imu_age_s: f64,
    /// This tick's plant state is a fresh measurement.
    pub state_fresh: bool,
    /// Measured engine speed.
    pub engine_speed_rad_s: f64,
    /// Engine speed commanded (the optimiser's).
    pub engine_cmd_rad_s: f64,
    /// Measured differential pressure.
    pub dp_pa: f64,
}

/// What the cruise-side guard decided for this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardDecision {
    /// Multiply the feed-forward by this (0..=1).
    pub ff_weight: f64,
    /// Skip the controller and command this stroke (state lost).
    pub hold_stroke: Option<f64>,
    /// The state just came back (or the controller just started): restart
    /// the controller from the measured state (bumpless).
    pub restart: bool,
    /// Cap on |stroke command| (droop back-off, either direction).
    pub stroke_cap: f64,
    /// Active faults.
    pub faults: Faults,
}

/// The cruise-side supervisor (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CruiseGuard {
    ff_weight: f64,
    last_fresh_s: Option<f64>,
    lost: bool,
    /// The droop check's expected engine speed: the command rate-limited,
    /// then lagged (as the plant's governor).
    expected_engine_rad_s: Option<(f64, f64)>,
    stroke_cap: f64,
    relief_since_s: Option<f64>,
    last_now_s: Option<f64>,
}

impl Default for CruiseGuard {
    fn default() -> Self {
        Self {
            ff_weight: 1.0,
            last_fresh_s: None,
            lost: false,
            expected_engine_rad_s: None,
            stroke_cap: f64::INFINITY,
            relief_since_s: None,
            last_now_s: None,
        }
    }
}

impl CruiseGuard {
    /// One tick; `last_stroke` is the stroke command in force.
    pub fn tick(&mut self, p: &GuardParams, u: &GuardInput, last_stroke: f64) -> GuardDecision {
        let dt = self.last_now_s.map_or(0.0, |t| (u.now_s - t).max(0.0));
        self.last_now_s = Some(u.now_s);
        let mut faults = Faults::default();

        // Plant state: fresh, or lost after the timeout (a gap between two
        // fresh states longer than the timeout counts as a loss too, and so
        // does a jump back by more: a restarted plant's new timeline).
        let mut restart = false;
        if u.state_fresh {
            let gap = self
                .last_fresh_s
                .map_or(f64::INFINITY, |t| (u.now_s - t).abs());
            restart = self.lost || gap > p.state_timeout_s;
            self.lost = false;
            self.last_fresh_s = Some(u.now_s);
        } else if self
            .last_fresh_s
            .is_none_or(|t| u.now_s - t > p.state_timeout_s)
        {
            self.lost = true;
        }
        faults.set(Fault::StateLost, self.lost);
        if self.lost || !u.state_fresh {
            // The ramp starts at the timeout, also when a tick (late)
            // straddles it.
            let lost_for = self
                .last_fresh_s
                .map_or(dt, |t| u.now_s - t - p.state_timeout_s);
            let target = if self.lost {
                p.safe_stroke
            } else {
                last_stroke
            };
            let step = safe_stop_step(p, (target - last_stroke).abs(), dt.min(lost_for.max(0.0)));
            let hold = last_stroke + (target - last_stroke).clamp(-step, step);
            return GuardDecision {
                ff_weight: self.ff_weight,
                hold_stroke: Some(hold),
                restart: false,
                stroke_cap: self.stroke_cap,
                faults,
            };
        }

        // IMU: fade out while stale, back in when fresh.
        // NaN age counts as stale.
        let stale = u.imu_age_s.is_nan() || u.imu_age_s > p.imu_timeout_s;
        let fade = if p.ff_fade_time_s > 0.0 {
            dt / p.ff_fade_time_s
        } else {
            1.0
        };
        self.ff_weight = if stale {
            (self.ff_weight - fade).max(0.0)
        } else {
            (self.ff_weight + fade).min(1.0)
        };
        faults.set(Fault::ImuStale, stale);

        // Engine droop: measured speed against the command followed as the
        // governor follows it, at the engine's rate limit and through its
        // lag (so a commanded rise is not taken for droop).
        let (limited, expected) = match self.expected_engine_rad_s {
            Some((limited, lagged)) => {
                let step = p.engine_rate_limit_rad_s2 * dt;
                let limited = limited + (u.engine_cmd_rad_s - limited).clamp(-step, step);
                let decay = if p.engine_lag_s > 0.0 {
                    (-dt / p.engine_lag_s).exp()
                } else {
                    0.0
                };
                (limited, limited + (lagged - limited) * decay)
            }
            None => (u.engine_speed_rad_s, u.engine_speed_rad_s),
        };
        self.expected_engine_rad_s = Some((limited, expected));
        let droop = expected > 0.0 && u.engine_speed_rad_s < expected * (1.0 - p.droop_fraction);
        // Released only once the engine is back within half the droop
        // band, so the back-off does not cycle at the edge of a stall.
        let recovered = u.engine_speed_rad_s >= expected * (1.0 - 0.5 * p.droop_fraction);
        let back = p.droop_backoff_per_s * dt;
        self.stroke_cap = if droop {
            // A cap on |stroke|: it backs off the pump in either direction.
            (self.stroke_cap.min(last_stroke.abs()) - back).max(0.0)
        } else if !recovered {
            self.stroke_cap
        } else if self.stroke_cap.is_finite() {
            let c = self.stroke_cap + back;
            if c >= 1.0 {
                f64::INFINITY
            } else {
                c
            }
        } else {
            f64::INFINITY
        };
        faults.set(Fault::EngineDroop, droop);

        // Relief valve open too long.
        if u.dp_pa.abs() >= p.relief_pressure_pa - p.relief_margin_pa {
            let since = *self.relief_since_s.get_or_insert(u.now_s);
            faults.set(Fault::ReliefOpen, u.now_s - since > p.relief_warn_s);
        } else {
            self.relief_since_s = None;
        }

        faults.set(
            Fault::Overspeed,
            overspeed_decel_scale(p, u.engine_speed_rad_s) < 1.0,
        );
        GuardDecision {
            ff_weight: self.ff_weight,
            hold_stroke: None,
            restart,
            stroke_cap: self.stroke_cap,
            faults,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> GuardParams {
        GuardParams {
            setpoint_min_mps: 0.0,
            setpoint_max_mps: 7.0,
            deadman_timeout_s: 0.5,
            imu_timeout_s: 0.1,
            ff_fade_time_s: 1.0,
            state_timeout_s: 0.1,
            safe_stroke: 0.0,
            safe_stroke_rate_per_s: 0.25,
            safe_stroke_ease_s: 0.0,
            droop_fraction: 0.15,
            droop_backoff_per_s: 0.5,
            engine_rate_limit_rad_s2: 52.0,
            engine_lag_s: 0.0,
            relief_pressure_pa: 350e5,
            relief_margin_pa: 10e5,
            relief_warn_s: 1.0,
            overspeed_start_rad_s: 235.0,
            overspeed_hold_rad_s: 241.0,
        }
    }

    fn healthy(now_s: f64) -> GuardInput {
        GuardInput {
            now_s,
            imu_age_s: 0.0,
            state_fresh: true,
            engine_speed_rad_s: 150.0,
            engine_cmd_rad_s: 150.0,
            dp_pa: 100e5,
        }
    }

    #[test]
    fn bad_setpoints_are_rejected_and_the_last_valid_one_stands() {
        let p = params();
        let mut g = SetpointGuard::default();
        assert_eq!(g.tick(&p, 0.0), 0.0, "nothing received: standstill");
        g.receive(&p, 3.0, 0.0).expect("valid");
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.1, 7.1, 1e300] {
            assert!(g.receive(&p, bad, 0.1).is_err(), "{bad} accepted");
        }
        assert_eq!(g.tick(&p, 0.2), 3.0);
        assert_eq!(g.rejected(), 6);
        assert!(g.take_faults().has(Fault::SetpointRejected));
        assert!(!g.take_faults().has(Fault::SetpointRejected), "cleared");
    }

    #[test]
    fn deadman_stops_and_only_a_fresh_setpoint_recovers() {
        let p = params();
        let mut g = SetpointGuard::default();
        g.receive(&p, 3.0, 0.0).expect("valid");
        assert_eq!(g.tick(&p, 0.5), 3.0, "at the timeout: still valid");
        assert_eq!(g.tick(&p, 0.51), 0.0);
        assert!(g.take_faults().has(Fault::Deadman));
        // A rejected message does not recover it.
        let _ = g.receive(&p, f64::NAN, 0.6);
        assert_eq!(g.tick(&p, 0.6), 0.0);
        g.receive(&p, 2.0, 0.7).expect("valid");
        assert_eq!(g.tick(&p, 0.7), 2.0);
        assert!(!g.take_faults().has(Fault::Deadman));
    }

    #[test]
    fn new_limits_hold_at_once_for_new_and_standing_setpoints() {
        let mut p = params();
        let mut g = SetpointGuard::default();
        g.receive(&p, 5.0, 0.0).expect("valid");
        p.setpoint_max_mps = 3.0;
        g.retune(&p);
        assert_eq!(g.tick(&p, 0.1), 3.0, "standing setpoint brought inside");
        assert!(g.receive(&p, 4.0, 0.2).is_err(), "above the new max");
        assert_eq!(g.tick(&p, 0.3), 3.0);
        p.deadman_timeout_s = 0.1;
        assert_eq!(g.tick(&p, 0.35), 0.0, "the new timeout, at once");
    }

    #[test]
    fn overspeed_scale_falls_from_one_to_zero() {
        let p = params();
        assert_eq!(overspeed_decel_scale(&p, 200.0), 1.0);
        assert!((overspeed_decel_scale(&p, 238.0) - 0.5).abs() < 1e-12);
        assert_eq!(overspeed_decel_scale(&p, 300.0), 0.0);
        assert_eq!(overspeed_decel_scale(&p, f64::NAN), 1.0);
    }

    #[test]
    fn stale_imu_fades_feed_forward_out_and_back_in() {
        let p = params();
        let mut g = CruiseGuard::default();
        let mut t = 0.0;
        let mut w = Vec::new();
        for k in 0..300 {
            t = k as f64 * 0.01;
            let mut u = healthy(t);
            if (1.0..2.5).contains(&t) {
                u.imu_age_s = t - 1.0 + 0.011;
            }
            let d = g.tick(&p, &u, 0.5);
            w.push((t, d.ff_weight, d.faults.has(Fault::ImuStale)));
        }
        let at = |s: f64| {
            w.iter()
                .find(|x| x.0 >= s - 1e-9)
                .copied()
                .unwrap_or((t, 0.0, false))
        };
        assert_eq!(at(0.9).1, 1.0);
        assert!(at(1.2).2, "stale flagged after the timeout");
        assert!((at(1.6).1 - 0.5).abs() < 0.03, "half faded: {:?}", at(1.6));
        assert_eq!(at(2.4).1, 0.0);
        assert!(!at(2.6).2);
        assert!(
            at(2.9).1 > 0.3 && at(2.9).1 < 0.5,
            "fading back: {:?}",
            at(2.9)
        );
        // Never a step: at most one fade increment a tick.
        assert!(w.windows(2).all(|p| (p[1].1 - p[0].1).abs() <= 0.0101));
    }

    #[test]
    fn lost_state_ramps_to_the_safe_stroke_and_restarts_when_back() {
        let p = params();
        let mut g = CruiseGuard::default();
        let mut stroke = 0.6;
        assert!(
            g.tick(&p, &healthy(0.0), stroke).restart,
            "first tick starts"
        );
        let mut lost_seen = false;
        for k in 1..=300 {
            let t = k as f64 * 0.01;
            let mut u = healthy(t);
            u.state_fresh = t > 2.0;
            let d = g.tick(&p, &u, stroke);
            if let Some(h) = d.hold_stroke {
                assert!((h - stroke).abs() <= 0.25 * 0.01 + 1e-12, "a jump");
                stroke = h;
                lost_seen |= d.faults.has(Fault::StateLost);
            } else {
                assert_eq!(d.restart, (t - 2.01).abs() < 1e-9, "restart at {t}");
                assert!(!d.faults.has(Fault::StateLost));
            }
        }
        assert!(lost_seen);
        assert!((stroke - (0.6 - 0.25 * 1.9)).abs() < 0.02, "{stroke}");
        // A restarted plant's states start again near 0: a new timeline,
        // the controller restarts from the stroke in force.
        assert!(!g.tick(&p, &healthy(3.01), stroke).restart);
        assert!(g.tick(&p, &healthy(0.01), stroke).restart, "new timeline");
        assert!(!g.tick(&p, &healthy(0.02), stroke).restart);
    }

    #[test]
    fn the_safe_stop_eases_out_onto_the_safe_stroke() {
        let mut p = params();
        p.safe_stroke_ease_s = 1.6;
        let dt = 0.01;
        let (mut s, mut steps) = (0.7, Vec::new());
        for k in 1..=600 {
            let step = safe_stop_step(&p, (s - p.safe_stroke).abs(), dt);
            s -= step;
            steps.push(step);
            let t = k as f64 * dt;
            let profile = safe_stop_stroke(&p, 0.7, t);
            assert!((s - profile).abs() < 0.005, "{s} vs {profile} at {t}");
        }
        // The plain ramp until 0.2 from the end, then eased: 2.0 s + 1.6 s.
        assert!(steps.iter().all(|&d| d <= 0.25 * dt + 1e-12));
        let landed = steps.iter().rposition(|&d| d > 0.0).expect("moved") + 1;
        assert!(
            (landed as f64 * dt - 3.6).abs() < 0.05,
            "landed at {landed}"
        );
        assert_eq!(s, p.safe_stroke);
        // The rate falls to zero: the last steps are a small part of the ramp's.
        assert!(steps[landed - 5..landed]
            .iter()
            .all(|&d| d < 0.1 * 0.25 * dt));
        assert!((safe_stop_stroke(&p, 0.7, 1.0) - 0.45).abs() < 1e-12);
        assert!(
            (safe_stop_stroke(&p, -0.7, 1.0) + 0.45).abs() < 1e-12,
            "reverse"
        );
        p.safe_stroke_ease_s = 0.0;
        assert_eq!(safe_stop_stroke(&p, 0.7, 2.8), 0.0);
        assert_eq!(safe_stop_step(&p, 0.7, dt), 0.25 * dt);
    }

    #[test]
    fn droop_backs_the_stroke_off_and_releases_it() {
        let p = params();
        let mut g = CruiseGuard::default();
        let mut caps = Vec::new();
        for k in 0..400 {
            let t = k as f64 * 0.01;
            let mut u = healthy(t);
            if (1.0..2.0).contains(&t) {
                u.engine_speed_rad_s = 110.0; // 27 % below 150
            }
            let d = g.tick(&p, &u, 0.7);
            caps.push((t, d.stroke_cap, d.faults.has(Fault::EngineDroop)));
        }
        let at = |s: f64| caps[(s * 100.0).round() as usize];
        assert!(at(0.5).1.is_infinite() && !at(0.5).2);
        assert!(at(1.5).2);
        assert!(
            (at(1.5).1 - (0.7 - 0.5 * 0.5)).abs() < 0.02,
            "{:?}",
            at(1.5)
        );
        assert!(!at(2.5).2 && at(2.5).1 < 0.7, "releasing: {:?}", at(2.5));
        assert!(at(3.9).1.is_infinite(), "released: {:?}", at(3.9));
    }

    #[test]
    fn a_commanded_engine_speed_rise_is_not_droop() {
        let p = params();
        let mut g = CruiseGuard::default();
        let mut n: f64 = 105.0;
        for k in 0..300 {
            let mut u = healthy(k as f64 * 0.01);
            u.engine_cmd_rad_s = 230.0;
            n = (n + 52.0 * 0.01).min(230.0);
            u.engine_speed_rad_s = n;
            assert!(
                !g.tick(&p, &u, 0.5).faults.has(Fault::EngineDroop),
                "at {k}"
            );
        }
    }

    /// The droop flags, from the step on, of an engine steady at 1000 rpm
    /// for 1 s that then follows a step of its command to 2200 rpm as the
    /// plant's governor does (rate limit, then `lag_s`) and reads
    /// `shortfall` below that.
    fn droop_on_a_commanded_rise(p: &GuardParams, lag_s: f64, shortfall: f64) -> Vec<bool> {
        let mut g = CruiseGuard::default();
        let dt = 0.01;
        let (mut limited, mut lagged) = (105.0_f64, 105.0_f64);
        (0..500)
            .filter_map(|k| {
                let mut u = healthy(k as f64 * dt);
                let rising = k >= 100;
                u.engine_cmd_rad_s = if rising { 230.0 } else { 105.0 };
                limited += (u.engine_cmd_rad_s - limited).min(p.engine_rate_limit_rad_s2 * dt);
                lagged = limited + (lagged - limited) * (-dt / lag_s).exp();
                u.engine_speed_rad_s = lagged * if rising { 1.0 - shortfall } else { 1.0 };
                let droop = g.tick(p, &u, 0.5).faults.has(Fault::EngineDroop);
                rising.then_some(droop)
            })
            .collect()
    }

    #[test]
    fn a_rise_through_the_governor_lag_is_not_droop_and_a_real_droop_still_is() {
        let mut p = params();
        p.droop_fraction = 0.1;
        p.engine_lag_s = 0.15;
        // The governor lag (7.8 rad/s behind the rate limit) and a load
        // droop of 5 %: within the 10 %, so no droop.
        assert!(!droop_on_a_commanded_rise(&p, 0.15, 0.05).contains(&true));
        // The same engine against an expectation without the lag: flagged.
        let mut no_lag = p.clone();
        no_lag.engine_lag_s = 0.0;
        assert!(droop_on_a_commanded_rise(&no_lag, 0.15, 0.05).contains(&true));
        // A real droop (12 % below the lagged command) still is one, all the
        // way up.
        let flags = droop_on_a_commanded_rise(&p, 0.15, 0.12);
        assert!(flags.iter().all(|&f| f), "{:?}", &flags[..10]);
    }

    #[test]
    fn relief_open_too_long_is_flagged() {
        let p = params();
        let mut g = CruiseGuard::default();
        let mut first = None;
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let mut u = healthy(t);
            if t >= 0.5 {
                u.dp_pa = 345e5;
            }
            if g.tick(&p, &u, 0.5).faults.has(Fault::ReliefOpen) && first.is_none() {
                first = Some(t);
            }
        }
        let t = first.expect("flagged");
        assert!((t - 1.51).abs() < 0.011, "flagged at {t}");
    }
}
