//! The controller's `/diagnostics` status: faults seen, inputs refused or
//! unmatched, foreign writers, and the last command's terms.

use super::ControllerCore;
use crate::report::{fault_names, kv};
use crate::{fault_report, Diagnostic};

impl ControllerCore {
    pub(super) fn diagnostic(&mut self) -> Diagnostic {
        let extra = if self.imu_at_s.is_none() && self.ticks > 0 {
            Some("no /imu yet: feed-forward on level ground")
        } else if self.bad > 0 || self.unmatched > 0 {
            Some("some inputs were missing or unmatched")
        } else {
            None
        };
        let (mut level, mut message) = fault_report(self.seen, extra);
        if let Some((l, m)) = self.locks.take_alarm() {
            level = level.max(l);
            message = format!("{m}; {message}");
        }
        let faults = fault_names(std::mem::take(&mut self.seen));
        let mut values = vec![
            kv("ticks", self.ticks),
            kv("unmatched_commands", self.unmatched),
            kv("bad_samples", self.bad),
            kv("setpoint_mps", self.operator.setpoint_mps(self.plant_now_s)),
            kv("setpoints_rejected", self.operator.setpoint.rejected()),
            kv("faults", faults),
            kv("grade_rad", self.grade_rad),
            kv("distance_m", self.odometer.distance_m()),
            kv("map", self.half.map().is_some()),
            kv("blind_ticks", self.blind_ticks),
            kv("foreign_samples_refused", self.locks.refused()),
            kv("foreign_writers", self.locks.foreign_writers()),
        ];
        if let Some((_, c)) = &self.last {
            values.extend([
                kv("stroke", c.stroke),
                kv("reference_mps", c.terms.reference_mps),
                kv("gain_region", c.terms.region),
            ]);
        }
        Diagnostic {
            stamp_s: self.last_stamp_s(),
            level,
            message,
            values,
        }
    }
}
