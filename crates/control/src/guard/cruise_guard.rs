//! The cruise-side supervisor: plant-state loss (the safe stop, restart),
//! IMU staleness (the feed-forward faded), engine droop (the stroke backed
//! off), a relief valve open for too long, the overspeed flag.

use super::{overspeed_decel_scale, safe_stop_step, Fault, Faults, GuardParams};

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
