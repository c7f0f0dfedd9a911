//! Fault injection: a scenario's `faults:` windows ([`crate::faults`])
//! applied to what the driver observes, so the batch simulator exercises
//! the guards of `wl_control::guard` with the scenario's schedule. The node
//! set in lockstep applies the same injector to what each controller node
//! observes (its state, pitch and scripted setpoint), so a faulted scenario
//! through `launch --lockstep` equals `simulate`.

use crate::faults::{FaultKind, FaultWindow};
use crate::signals::Observation;

/// Applies fault windows to observations, remembering the last good readings.
#[derive(Debug, Clone, Default)]
pub struct FaultInjector {
    windows: Vec<FaultWindow>,
    last_imu: Option<(f64, f64)>,
    last_state: Option<Observation>,
}

impl FaultInjector {
    /// Injects `windows`.
    pub fn new(windows: &[FaultWindow]) -> Self {
        Self {
            windows: windows.to_vec(),
            ..Self::default()
        }
    }

    /// The observation at `obs.t_s` as the faulty sensors deliver it.
    pub fn apply(&mut self, mut obs: Observation) -> Observation {
        let t = obs.t_s;
        let on = |k: FaultKind| self.windows.iter().find(|w| w.kind == k && w.active(t));
        if on(FaultKind::ImuDropout).is_some() {
            match self.last_imu {
                Some((at, pitch)) => {
                    obs.pitch_rad = pitch;
                    obs.imu_age_s = t - at;
                }
                None => {
                    obs.pitch_rad = 0.0;
                    obs.imu_age_s = f64::INFINITY;
                }
            }
        } else {
            self.last_imu = Some((t - obs.imu_age_s, obs.pitch_rad));
        }
        if on(FaultKind::SetpointLoss).is_some() {
            obs.setpoint.received = false;
        } else if let Some(w) = on(FaultKind::SetpointInvalid) {
            obs.setpoint.mps = w.value_mps;
        }
        if on(FaultKind::StateLoss).is_some() {
            if let Some(last) = &self.last_state {
                let mut stale = *last;
                stale.t_s = t;
                stale.setpoint = obs.setpoint;
                stale.pitch_rad = obs.pitch_rad;
                stale.imu_age_s = obs.imu_age_s;
                obs = stale;
            }
            obs.state_fresh = false;
        } else {
            self.last_state = Some(obs);
        }
        obs
    }
}
