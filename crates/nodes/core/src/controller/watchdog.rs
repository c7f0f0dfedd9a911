//! The watchdog on the wall clock: a state unanswered past
//! `guard.state_timeout_s` is lost, and each control period without one
//! runs the safe stop ([`wl_sim::CruiseHalf::step_without_state`]); after
//! the scenario's last state the silence is its end, not a loss.

use super::{ControllerCore, WATCHDOG_PERIODS};
use crate::Stamp;
use std::time::Duration;
use wl_control::Fault;

impl ControllerCore {
    /// The watchdog's period on the wall clock (the shell calls it every
    /// control period; never in lockstep, where the plant waits for this node).
    pub fn on_tick(&mut self, now: Duration) {
        if self.run.lockstep {
            return;
        }
        // A command that waited for its state long enough is answered now.
        self.settle(now);
        let period = self.run.period_s();
        let grace = Duration::from_secs_f64(WATCHDOG_PERIODS * period);
        let prev = self.last_watchdog.replace(now);
        // This node itself stalled (a loaded host): what arrived meanwhile
        // may not be read yet, so look again next period.
        if prev.is_some_and(|p| now.saturating_sub(p) > grace) {
            return;
        }
        // No state answered for a while: a period without a state, on the
        // plant's time as this node last saw it plus the wall time since.
        // Only once the state counts as lost: until then the last command
        // stands at the plant as it is, and the command stream stays the
        // answers to states.
        let Some((at, t_tick)) = self.last_answer else {
            return;
        };
        let waited = now.saturating_sub(at).as_secs_f64();
        if waited <= self.operator.guard.state_timeout_s {
            return;
        }
        if self.near_the_end(t_tick) {
            if !self.ended {
                self.ended = true;
                self.out.info(format!(
                    "scenario {} ended at {t_tick:.2} s: no more states, the last command stands",
                    self.run.scenario.name
                ));
            }
            return;
        }
        let t = t_tick + waited;
        let Some(cmd) = self.half.step_without_state(t) else {
            return;
        };
        self.seen = self.seen.union(self.half.faults());
        self.blind_ticks += 1;
        if self.half.faults().has(Fault::StateLost) && !self.blind {
            self.blind = true;
            self.report_due = true;
            let missing = match self.states.back() {
                Some(j) if j.stamp.secs() > t_tick + 1e-9 => "/power_optimizer/command",
                _ => "/joint_states",
            };
            let g = &self.run.config.cruise.params.guard;
            self.out.error(format!(
                "state_lost: no {missing} for {waited:.2} s; stroke ramps from {:.3} to the safe stroke {} at {} /s",
                self.last.as_ref().map_or(cmd.stroke, |l| l.1.stroke),
                g.safe_stroke,
                g.safe_stroke_rate_per_s
            ));
        }
        self.send(Stamp::from_secs(t), t, cmd);
        self.settle(now);
    }

    /// Whether a state at `t_s` is within a period and a half of the
    /// scenario's end (its last state, or the one before when that was lost).
    pub(super) fn near_the_end(&self, t_s: f64) -> bool {
        self.run.scripted && t_s >= self.run.duration_s() - 1.5 * self.run.period_s() - 1e-9
    }
}
