//! The plant's `/diagnostics` status: foreign command writers, a stalled
//! engine, the end of the scenario, the command link's silence, the relief
//! valve; with the state, the energy and the command latencies.

use super::PlantCore;
use crate::report::kv;
use crate::{DiagLevel, Diagnostic};
use std::time::Duration;

impl PlantCore {
    pub(super) fn diagnostic(&mut self, now: Duration) -> Diagnostic {
        let w = &self.world;
        let o = w.output();
        let x = w.state();
        let link = self.link.report(now);
        let foreign = self.commands.take_alarm();
        let (level, message) = if let Some(f) = foreign {
            f
        } else if x.engine_stalled {
            (DiagLevel::Error, "engine stalled".to_string())
        } else if self.finished {
            (
                DiagLevel::Ok,
                format!(
                    "finished: scenario {} ended at {:.2} s, no more states",
                    self.run.scenario.name,
                    w.time_s()
                ),
            )
        } else if let Some(l) = link {
            l
        } else if o.relief_open {
            (DiagLevel::Warn, "relief valve open".into())
        } else {
            (DiagLevel::Ok, "running".into())
        };
        let lat = &self.lat;
        Diagnostic {
            stamp_s: w.time_s(),
            level,
            message,
            values: vec![
                kv("t_s", w.time_s()),
                kv("speed_mps", x.speed_mps),
                kv("distance_m", x.distance_m),
                kv("dp_pa", o.dp_pa),
                kv("p_a_pa", x.p_a_pa),
                kv("p_b_pa", x.p_b_pa),
                kv("engine_power_w", o.engine_power_w),
                kv("engine_energy_j", w.engine_energy_j()),
                kv("relief_open", o.relief_open),
                kv("finished", self.finished),
                kv("commands", lat.len()),
                kv("latency_p50_us", lat.quantile(0.5).unwrap_or(0)),
                kv("latency_p99_us", lat.quantile(0.99).unwrap_or(0)),
                kv("latency_max_us", lat.quantile(1.0).unwrap_or(0)),
                kv("late_commands", self.late),
                kv("unmatched_commands", self.unmatched),
                kv("bad_commands", self.bad),
                kv("foreign_commands_refused", self.commands.refused()),
                kv("foreign_writers", self.commands.foreign_writers()),
                kv("bad_cmd_vel", self.bad_cmd_vel),
            ],
        }
    }
}
