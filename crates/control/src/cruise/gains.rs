//! The gain sets as configured (Table 4's rows, by form and error unit),
//! their SI parallel form, and the scheduling regions they apply in.

use super::CruiseParams;
use serde::{Deserialize, Serialize};

/// How a gain set's three numbers combine (the thesis's Table 4 heads its
/// columns "Kp, Ti, Td", but its numbers are the parallel form's: the zeros
/// of that C(s) are the closed-loop zeros it lists).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PidForm {
    /// `C(s) = Kp + Ki/s + Kd s/(Tf s + 1)`, MATLAB's `pid(Kp, Ki, Kd, Tf)`:
    /// the second number is Ki, the third Kd.
    Parallel,
    /// `C(s) = Kp (1 + 1/(Ti s) + Td s/(Tf s + 1))`: the second number is Ti
    /// in s, the third Td in s.
    Standard,
}

/// The unit the speed error is taken in before the gains act on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedErrorUnit {
    /// km/h (the thesis: its plant gains, ≈ 8.8 and 15.4 per unit stroke,
    /// only fit a speed in km/h).
    Kmh,
    /// m/s.
    Mps,
}

impl SpeedErrorUnit {
    /// Error units per m/s of speed error.
    pub fn per_mps(self) -> f64 {
        match self {
            Self::Kmh => 3.6,
            Self::Mps => 1.0,
        }
    }
}

/// One gain set as configured: Table 4's row, read by [`PidForm`] on the
/// error in [`SpeedErrorUnit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain, stroke per unit of speed error.
    pub kp: f64,
    /// Table 4's "Ti" column: Ki (stroke per unit error and second) in
    /// parallel form, the integral time Ti in s in standard form.
    pub ti: f64,
    /// Table 4's "Td" column: Kd (stroke·s per unit error) in parallel form,
    /// the derivative time Td in s in standard form.
    pub td: f64,
    /// Derivative filter time constant (thesis: "filter coefficient" 0.04).
    pub tf_s: f64,
}

/// A gain set in SI, parallel form on the error in m/s:
/// `C(s) = kp + ki/s + kd s/(tf s + 1)`. What the controller computes with,
/// whatever form and unit the configuration states.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ParallelGains {
    /// Stroke per m/s of error.
    pub kp_per_mps: f64,
    /// Stroke per m of integrated error (per m/s and second).
    pub ki_per_m: f64,
    /// Stroke per m/s² of error rate (stroke·s per m/s).
    pub kd_s2_per_m: f64,
    /// Derivative filter time constant.
    pub tf_s: f64,
}

impl PidGains {
    /// The gains in SI parallel form. A standard-form Ti of 0 or below
    /// gives no integral action rather than an infinite one.
    pub fn parallel(&self, form: PidForm, unit: SpeedErrorUnit) -> ParallelGains {
        let k = unit.per_mps();
        let (kp, ki, kd) = match form {
            PidForm::Parallel => (self.kp, self.ti, self.td),
            PidForm::Standard => (
                self.kp,
                if self.ti > 0.0 {
                    self.kp / self.ti
                } else {
                    0.0
                },
                self.kp * self.td,
            ),
        };
        ParallelGains {
            kp_per_mps: kp * k,
            ki_per_m: ki * k,
            kd_s2_per_m: kd * k,
            tf_s: self.tf_s,
        }
    }
}

/// A scheduling region: gains used while the motor speed is in `[lo, hi)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Lower edge of the band (motor speed).
    pub lo_rad_s: f64,
    /// Upper edge of the band (motor speed).
    pub hi_rad_s: f64,
    /// Gains.
    pub gains: PidGains,
    /// Thesis-style feed-forward constant: stroke per radian of pitch.
    pub ff_per_rad: f64,
}

impl CruiseParams {
    /// Region `i`'s gains in SI parallel form (none outside the table).
    pub fn gains(&self, i: usize) -> ParallelGains {
        self.regions.get(i).map_or(
            ParallelGains {
                tf_s: 1.0,
                ..Default::default()
            },
            |r| r.gains.parallel(self.pid_form, self.error_unit),
        )
    }
}

/// Region index for motor speed `n`, keeping `current` inside its band
/// widened by the hysteresis.
pub fn region_for(p: &CruiseParams, current: usize, n: f64) -> usize {
    let n = n.abs();
    if let Some(r) = p.regions.get(current) {
        let h = p.region_hysteresis_rad_s;
        let lo_ok = current == 0 || n >= r.lo_rad_s - h;
        let hi_ok = current + 1 == p.regions.len() || n < r.hi_rad_s + h;
        if lo_ok && hi_ok {
            return current;
        }
    }
    p.regions
        .iter()
        .position(|r| n < r.hi_rad_s)
        .unwrap_or(p.regions.len().saturating_sub(1))
}
