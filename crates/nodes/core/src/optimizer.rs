//! The `power_optimizer` core: for every `/joint_states` sample it runs
//! [`wl_sim::OptimizerHalf`] on the latest `/cmd_vel` setpoint and says the
//! open-loop stroke and engine speed, stamped with the state it answers.
//! It validates `/cmd_vel` with the cruise controller's `guard.*` settings
//! and follows their run-time changes ([`OptimizerCore::on_guard`]), so
//! both halves refuse the same setpoints from the moment of the set.

use crate::lockstep::Operator;
use crate::report::{fault_names, kv};
use crate::{check_physical, Locks, RunConfig, Rx, SourceId, Stamp, StampCheck, StateSample};
use crate::{fault_report, DiagLevel, Diagnostic, DriveCommand, LockstepSetpoint, Outbox};
use crate::{Throttle, Twist};
use std::collections::VecDeque;
use std::time::Duration;
use wl_control::{Faults, GuardParams, OptimizerOutput};
use wl_sim::OptimizerHalf;

/// The optimiser's state between events.
#[derive(Debug)]
pub struct OptimizerCore {
    run: RunConfig,
    half: OptimizerHalf,
    operator: Operator,
    state_stamps: StampCheck,
    waiting: VecDeque<StateSample>,
    seen: Faults,
    ticks: u64,
    bad: u64,
    last: OptimizerOutput,
    last_stamp_s: f64,
    locks: Locks,
    states_lock: usize,
    events_lock: usize,
    warn_input: Throttle,
    out: Outbox<DriveCommand>,
}

impl OptimizerCore {
    /// An optimiser for the run `run`.
    pub fn new(run: RunConfig) -> Self {
        let c = &run.config;
        let half = OptimizerHalf::new(
            &c.plant.plant,
            &c.optimizer.params,
            &c.cruise.params,
            c.optimizer.period_s,
        );
        let mut locks = Locks::default();
        let states_lock = locks.add(run.source_lock(1, "/joint_states", false));
        let events_lock =
            locks.add(run.source_lock(1, "/parameter_events (of the followed controller)", true));
        Self {
            half,
            operator: Operator::new(&run),
            state_stamps: StampCheck::new(run.stamp_margins(1)),
            locks,
            states_lock,
            events_lock,
            waiting: VecDeque::new(),
            seen: Faults::default(),
            ticks: 0,
            bad: 0,
            last: OptimizerOutput::default(),
            last_stamp_s: 0.0,
            warn_input: Throttle::per_second(),
            out: Outbox::default(),
            run,
        }
    }

    /// What it said since the last drain.
    pub fn outbox(&mut self) -> &mut Outbox<DriveCommand> {
        &mut self.out
    }

    /// The stamp of the last state answered (s).
    pub fn last_stamp_s(&self) -> f64 {
        self.last_stamp_s
    }

    /// The guard in force (the controller's, as followed).
    pub fn guard(&self) -> &GuardParams {
        &self.operator.guard
    }

    /// A `/cmd_vel` message; `source_stamp` is its DDS source timestamp.
    pub fn on_cmd_vel(&mut self, rx: Rx, tw: Twist, source_stamp: Option<Stamp>) {
        let t = self.last_stamp_s;
        let (run, out) = (&self.run, &mut self.out);
        self.operator
            .on_cmd_vel(run, out, rx.now, tw, source_stamp, t);
        self.settle(rx.now);
    }

    /// A `/joint_states` sample.
    pub fn on_state(&mut self, rx: Rx, s: StateSample) {
        if !self.admit(self.states_lock, rx) {
            return;
        }
        let checked = check_physical(&s, &self.run.config.plant.limits)
            .and_then(|()| self.state_stamps.check(s.stamp));
        match checked {
            Ok(()) => self.waiting.push_back(s),
            Err(e) => {
                self.bad += 1;
                let msg = format!("/joint_states refused: {e}");
                self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
            }
        }
        self.settle(rx.now);
    }

    /// A sample of `topic` that could not be decoded.
    pub fn on_undecodable(&mut self, rx: Rx, topic: &str, err: &str) {
        self.bad += 1;
        let msg = format!("bad {topic} sample: {err}");
        self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
    }

    /// Whether a `/parameter_events` sample naming the followed controller,
    /// received `rx`, comes from the writer followed (the shell asks before
    /// it reads the event).
    pub fn admit_guard_event(&mut self, rx: Rx) -> bool {
        self.admit(self.events_lock, rx)
    }

    /// Discovery says the writer `source` is gone.
    pub fn on_writer_lost(&mut self, source: SourceId) {
        self.locks.lost(source);
    }

    /// Whether the sample received `rx` on input `lock` is to be used;
    /// a new foreign writer is reported on `/diagnostics` at once.
    fn admit(&mut self, lock: usize, rx: Rx) -> bool {
        let (ok, new_foreign) = self.locks.admit(lock, rx, &mut self.out);
        if new_foreign {
            self.on_report(rx.now);
        }
        ok
    }

    /// The followed controller's `guard.*` changed (`node` names it), or
    /// the change was refused (why).
    pub fn on_guard(&mut self, rx: Rx, node: &str, change: Result<GuardParams, String>) {
        match change {
            Ok(g) => {
                if g != self.operator.guard {
                    self.out
                        .info(format!("{node}'s guard.* changed: following it"));
                }
                self.half.set_guard(&g);
                self.operator.retune(&g);
            }
            Err(why) => self
                .out
                .warn(format!("{node}'s guard.* change not followed: {why}")),
        }
        self.settle(rx.now);
    }

    /// A parameter set of its own took effect.
    pub fn on_parameters(&mut self, now: Duration, c: &wl_params::MachineConfig) {
        self.half.set_params(&c.optimizer.params);
        self.settle(now);
    }

    /// The diagnostics period.
    pub fn on_report(&mut self, now: Duration) {
        let extra = if self.bad > 0 {
            Some("some /joint_states were refused")
        } else if self.last.power_limited {
            Some("engine speed raised for power")
        } else {
            None
        };
        let (mut level, mut message) = fault_report(self.seen, extra);
        if self.seen.is_empty() && self.bad == 0 {
            level = DiagLevel::Ok;
        }
        if let Some((l, m)) = self.locks.take_alarm() {
            level = level.max(l);
            message = format!("{m}; {message}");
        }
        let faults = fault_names(std::mem::take(&mut self.seen));
        let l = &self.last;
        let d = Diagnostic {
            stamp_s: self.last_stamp_s,
            level,
            message,
            values: vec![
                kv("faults", faults),
                kv("setpoints_rejected", self.operator.setpoint.rejected()),
                kv("ticks", self.ticks),
                kv("bad_joint_states", self.bad),
                kv("foreign_samples_refused", self.locks.refused()),
                kv("foreign_writers", self.locks.foreign_writers()),
                kv(
                    "setpoint_mps",
                    self.operator.setpoint_mps(self.last_stamp_s),
                ),
                kv("open_loop_stroke", l.stroke),
                kv("engine_speed_rad_s", l.engine_speed_rad_s),
                kv("flow_m3_s", l.flow_m3_s),
                kv("power_demand_w", l.power_demand_w),
            ],
        };
        self.out.diagnostic(d);
        self.settle(now);
    }

    /// The node stops: its summary line.
    pub fn on_stop(&mut self) {
        self.out.info(format!(
            "stopping after {} ticks ({} bad samples)",
            self.ticks, self.bad
        ));
    }

    /// Answers the states in order (in a lockstep replay, each once its
    /// /cmd_vel has come).
    fn settle(&mut self, now: Duration) {
        while let Some(js) = self.waiting.front().copied() {
            let operator = self.operator.for_state(&self.run, js.stamp);
            if operator == LockstepSetpoint::Wait {
                break;
            }
            self.waiting.pop_front();
            let Some(mut u) = js.input else {
                self.bad += 1;
                let msg = "/joint_states refused: a joint is missing, its arrays disagree or a value is not finite";
                self.out.warn_limited(&mut self.warn_input, now, msg);
                continue;
            };
            // The plant's own count of its time (the stamp loses the last bits).
            u.t_s = self.run.state_time_s(js.stamp);
            u.pitch_rad = 0.0;
            // In lockstep: the operator's setpoint through the scenario's
            // faults, read at the state's time as the batch runner reads them.
            let u = self.operator.input(u, operator, &mut self.out, now);
            self.last = self.half.step(&u);
            self.seen = self.seen.union(self.operator.setpoint.take_faults());
            self.last_stamp_s = js.stamp.secs();
            self.ticks += 1;
            self.out.publish(DriveCommand {
                stamp: js.stamp,
                stroke: self.last.stroke,
                engine_speed_rad_s: self.last.engine_speed_rad_s,
                service_brake_nm: 0.0,
            });
        }
    }
}
