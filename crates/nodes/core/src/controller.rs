//! The `cruise_controller` core: the gain-scheduled PID with pitch
//! feed-forward ([`wl_sim::CruiseHalf`]) answering each optimiser command
//! with the `/joint_states` sample it answers (matched by stamp), the
//! latest `/imu` grade and `/cmd_vel` setpoint.
//!
//! On the wall clock (not in lockstep) its watchdog stands in for a lost
//! plant: once no state has been answered for `guard.state_timeout_s`,
//! every [`ControllerCore::on_tick`] runs a period without a state
//! ([`wl_sim::CruiseHalf::step_without_state`]), which holds the stroke,
//! then ramps it to the guard's safe stroke, and reports `state_lost`
//! (docs/safety.md). The end of a scenario is not a loss: after the
//! scenario's last state the plant has nothing more to say, and the core
//! says so at INFO instead.

use crate::lockstep::Operator;
use crate::report::{fault_names, kv};
use crate::{
    check_physical, fault_report, Diagnostic, DriveCommand, Locks, LockstepSetpoint, Outbox,
    Recent, RunConfig, Rx, SourceId, Stamp, StampCheck, StateSample, Throttle, Twist,
};
use std::time::Duration;
use wl_control::{ElevationProfile, Fault, Faults};
use wl_sim::imu::Odometer;
use wl_sim::sample_codec::encode_terms;
use wl_sim::{Command, CruiseHalf, Mode};

/// How many recent states (and pending commands) are kept to find the one
/// a command answers.
pub const KEEP: usize = 16;

/// A watchdog tick this many control periods after the last one means this
/// node itself was stalled: what arrived meanwhile is read before any state
/// is taken for lost.
pub const WATCHDOG_PERIODS: f64 = 5.0;

/// What the controller publishes.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerMsg {
    /// `/cruise_controller/command`.
    Command(DriveCommand),
    /// `/cruise_controller/terms` (the `wl_sim::sample_codec` terms layout).
    Terms(Vec<f64>),
}

/// The controller's state between events.
#[derive(Debug)]
pub struct ControllerCore {
    run: RunConfig,
    half: CruiseHalf,
    operator: Operator,
    odometer: Odometer,
    states: Recent<StateSample>,
    /// Lockstep: the plant's own pitch of each state (its `/odom`).
    grades: Recent<(Stamp, f64)>,
    pending: Recent<DriveCommand>,
    state_stamps: StampCheck,
    /// The newest state's time (s): the guards' clock.
    plant_now_s: f64,
    grade_rad: f64,
    imu_at_s: Option<f64>,
    ticks: u64,
    unmatched: u64,
    bad: u64,
    seen: Faults,
    last: Option<(f64, Command)>,
    /// When (node time) the last state was answered, and its time.
    last_answer: Option<(Duration, f64)>,
    last_watchdog: Option<Duration>,
    blind: bool,
    blind_ticks: u64,
    ended: bool,
    report_due: bool,
    locks: Locks,
    lock_states: usize,
    lock_commands: usize,
    lock_imu: usize,
    lock_odom: usize,
    warn_input: Throttle,
    out: Outbox<ControllerMsg>,
}

impl ControllerCore {
    /// A controller for the run `run`.
    pub fn new(run: RunConfig) -> Self {
        let c = &run.config;
        let half = CruiseHalf::new(
            run.mode,
            &c.plant.plant,
            &c.optimizer.params,
            &c.cruise.params,
            c.cruise.period_s,
        );
        let mut locks = Locks::default();
        let lock_states = locks.add(run.source_lock(2, "/joint_states", false));
        let lock_commands = locks.add(run.source_lock(2, "/power_optimizer/command", false));
        let lock_imu = locks.add(run.source_lock(2, "/imu", false));
        let lock_odom = locks.add(run.source_lock(2, "/odom", false));
        Self {
            half,
            operator: Operator::new(&run),
            odometer: Odometer::default(),
            states: Recent::new(KEEP),
            grades: Recent::new(KEEP),
            pending: Recent::new(KEEP),
            state_stamps: StampCheck::new(run.stamp_margins(2)),
            locks,
            lock_states,
            lock_commands,
            lock_imu,
            lock_odom,
            plant_now_s: 0.0,
            grade_rad: 0.0,
            imu_at_s: None,
            ticks: 0,
            unmatched: 0,
            bad: 0,
            seen: Faults::default(),
            last: None,
            last_answer: None,
            last_watchdog: None,
            blind: false,
            blind_ticks: 0,
            ended: false,
            report_due: false,
            warn_input: Throttle::per_second(),
            out: Outbox::default(),
            run,
        }
    }

    /// Whether the mode reads the look-ahead's map (`/terrain_ahead`, `/odom`).
    pub fn predictive(&self) -> bool {
        self.half.mode() == Mode::Predictive
    }

    /// Whether it reads `/odom` (predictive, or lockstep for the true pitch).
    pub fn reads_odom(&self) -> bool {
        self.predictive() || self.run.lockstep
    }

    /// The run.
    pub fn run_config(&self) -> &RunConfig {
        &self.run
    }

    /// The stamp of the last command (s): the stamp of parameter events.
    pub fn last_stamp_s(&self) -> f64 {
        self.last.as_ref().map_or(0.0, |l| l.0)
    }

    /// States answered so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// What it said since the last drain.
    pub fn outbox(&mut self) -> &mut Outbox<ControllerMsg> {
        &mut self.out
    }

    /// A `/cmd_vel` message; `source_stamp` is its DDS source timestamp
    /// (a lockstep replay pairs by it).
    pub fn on_cmd_vel(&mut self, rx: Rx, tw: Twist, source_stamp: Option<Stamp>) {
        let t = self.plant_now_s;
        let (run, out) = (&self.run, &mut self.out);
        self.operator
            .on_cmd_vel(run, out, rx.now, tw, source_stamp, t);
        self.settle(rx.now);
    }

    /// An `/imu` sample: its stamp and its grade (or why the orientation
    /// cannot give one).
    pub fn on_imu(&mut self, rx: Rx, stamp: Stamp, grade: Result<f64, String>) {
        if !self.admit(self.lock_imu, rx) {
            return;
        }
        let t = stamp.secs();
        let checked = grade.and_then(|q| {
            if self.ticks > 0 && (t - self.plant_now_s).abs() > 1.0 {
                Err(format!(
                    "stamp {t:.3} s is {:.3} s off the state's",
                    t - self.plant_now_s
                ))
            } else {
                Ok(q)
            }
        });
        match checked {
            Ok(q) => {
                self.grade_rad = q;
                self.imu_at_s = Some(self.plant_now_s);
            }
            Err(e) => {
                self.bad += 1;
                let msg = format!("/imu refused: {e}");
                self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
            }
        }
        self.settle(rx.now);
    }

    /// An `/odom` sample: stamp, speed along the path, the plant's grade.
    pub fn on_odom(&mut self, rx: Rx, stamp: Stamp, speed_mps: f64, grade_rad: f64) {
        if !self.admit(self.lock_odom, rx) {
            return;
        }
        self.odometer.observe(stamp.secs(), speed_mps);
        if self.run.lockstep {
            self.grades.push((stamp, grade_rad));
        }
        self.settle(rx.now);
    }

    /// The latched `/terrain_ahead` map (`None`: the path had fewer than two
    /// increasing poses).
    pub fn on_path(&mut self, rx: Rx, map: Option<ElevationProfile>) {
        if map.is_none() {
            let msg = "/terrain_ahead: fewer than two increasing poses, map dropped";
            self.out.warn_limited(&mut self.warn_input, rx.now, msg);
        }
        self.half.set_map(map);
        self.settle(rx.now);
    }

    /// A `/joint_states` sample.
    pub fn on_state(&mut self, rx: Rx, s: StateSample) {
        if !self.admit(self.lock_states, rx) {
            return;
        }
        let checked = check_physical(&s, &self.run.config.plant.limits)
            .and_then(|()| self.state_stamps.check(s.stamp));
        match checked {
            Ok(()) => {
                // A stamp far back is a restarted plant's (the check took
                // its new timeline): the clock goes with it, and the old
                // timeline's states must not stand in for it.
                let t = s.stamp.secs();
                if t < self.plant_now_s - 1.0 {
                    self.states.clear();
                    self.plant_now_s = t;
                } else {
                    self.plant_now_s = self.plant_now_s.max(t);
                }
                self.states.push(s);
            }
            Err(e) => {
                self.bad += 1;
                let msg = format!("/joint_states refused: {e}");
                self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
            }
        }
        self.settle(rx.now);
    }

    /// A `/power_optimizer/command` (`None`: it could not be read).
    pub fn on_optimizer_command(&mut self, rx: Rx, cmd: Option<DriveCommand>) {
        if !self.admit(self.lock_commands, rx) {
            return;
        }
        match cmd {
            Some(c) => {
                if self.pending.push(c).is_some() {
                    self.unmatched += 1;
                }
            }
            None => self.bad += 1,
        }
        self.settle(rx.now);
    }

    /// A sample of `topic` that could not be decoded.
    pub fn on_undecodable(&mut self, rx: Rx, topic: &str, err: &str) {
        self.bad += 1;
        let msg = format!("bad {topic} sample: {err}");
        self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
    }

    /// Discovery says the writer `source` is gone.
    pub fn on_writer_lost(&mut self, source: SourceId) {
        self.locks.lost(source);
    }

    /// Whether the sample received `rx` on input `lock` is to be used; a
    /// new foreign writer is reported on `/diagnostics` at once.
    fn admit(&mut self, lock: usize, rx: Rx) -> bool {
        let (ok, new_foreign) = self.locks.admit(lock, rx, &mut self.out);
        if new_foreign {
            self.report_due = true;
            self.settle(rx.now);
        }
        ok
    }

    /// A parameter set took effect: at once and bumplessly, `guard.*` too.
    pub fn on_parameters(&mut self, now: Duration, c: &wl_params::MachineConfig) {
        self.half.set_params(&c.cruise.params);
        self.operator.retune(&c.cruise.params.guard);
        self.run.config = c.clone();
        self.settle(now);
    }

    /// The diagnostics period: a `/diagnostics` status goes out.
    pub fn on_report(&mut self, now: Duration) {
        self.report_due = true;
        self.settle(now);
    }

    /// The watchdog's period on the wall clock (the shell calls it every
    /// control period; never in lockstep, where the plant waits for this node).
    pub fn on_tick(&mut self, now: Duration) {
        if self.run.lockstep {
            return;
        }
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
    fn near_the_end(&self, t_s: f64) -> bool {
        self.run.scripted && t_s >= self.run.duration_s() - 1.5 * self.run.period_s() - 1e-9
    }

    /// The node stops: its summary line.
    pub fn on_stop(&mut self) {
        self.out.info(format!(
            "stopping after {} ticks ({} unmatched, {} bad)",
            self.ticks, self.unmatched, self.bad
        ));
    }

    fn send(&mut self, stamp: Stamp, t_s: f64, cmd: Command) {
        self.out
            .publish(ControllerMsg::Terms(encode_terms(t_s, &cmd.terms)));
        self.out.publish(ControllerMsg::Command(DriveCommand {
            stamp,
            stroke: cmd.stroke,
            engine_speed_rad_s: cmd.engine_speed_rad_s,
        }));
        self.last = Some((t_s, cmd));
    }

    /// After every event: the report if due, then the answers to the
    /// optimiser's commands, in order, each with the state it answers (and,
    /// in lockstep, that state's pitch) once they are here.
    fn settle(&mut self, now: Duration) {
        if std::mem::take(&mut self.report_due) {
            let d = self.diagnostic();
            self.out.diagnostic(d);
        }
        while let Some(&oc) = self.pending.front() {
            let lockstep = self.run.lockstep;
            let js = self.states.iter().rev().find(|j| j.stamp == oc.stamp);
            let pitch = if lockstep {
                self.grades
                    .iter()
                    .rev()
                    .find(|g| g.0 == oc.stamp)
                    .map(|g| g.1)
            } else {
                Some(self.grade_rad)
            };
            let (js, pitch) = match (js, pitch) {
                (Some(j), Some(p)) => (*j, p),
                // Lockstep waits for the state and its pitch; on the wall
                // clock the newest state stands in for a lost one.
                _ if lockstep => break,
                (None, _) => {
                    self.unmatched += 1;
                    // Not across timelines (a restarted plant's, or one
                    // this node has not taken yet).
                    match self
                        .states
                        .back()
                        .filter(|j| (j.stamp.secs() - oc.stamp.secs()).abs() <= 1.0)
                    {
                        Some(j) => (*j, self.grade_rad),
                        None => {
                            self.pending.pop_front();
                            continue;
                        }
                    }
                }
                (Some(j), None) => (*j, self.grade_rad),
            };
            let operator = self.operator.for_state(&self.run, js.stamp);
            if operator == LockstepSetpoint::Wait {
                break;
            }
            self.pending.pop_front();
            let Some(mut u) = js.input else {
                self.bad += 1;
                let msg = "/joint_states refused: a joint is missing, its arrays disagree or a value is not finite";
                self.out.warn_limited(&mut self.warn_input, now, msg);
                continue;
            };
            u.pitch_rad = pitch;
            // The plant's own count of its time (the stamp loses the last bits).
            u.t_s = self.run.state_time_s(js.stamp);
            u.imu_age_s = if lockstep {
                0.0
            } else {
                self.imu_at_s
                    .map_or(f64::INFINITY, |a| (js.stamp.secs() - a).max(0.0))
            };
            if self.odometer.started() {
                u.distance_m = self.odometer.distance_m();
            }
            // In lockstep: the operator's setpoint and the scenario's
            // faults, read at the state's time as the batch runner reads
            // them (a lost state is the last one again, marked stale; the
            // answer still carries the fresh stamp, so the plant steps on).
            let u = self.operator.input(u, operator, &mut self.out, now);
            let opt = wl_control::OptimizerOutput {
                stroke: oc.stroke,
                engine_speed_rad_s: oc.engine_speed_rad_s,
                ..Default::default()
            };
            let mut cmd = self.half.step(&u, &opt);
            cmd.terms.faults = cmd.terms.faults.union(self.operator.setpoint.take_faults());
            self.seen = self.seen.union(cmd.terms.faults);
            self.ticks += 1;
            if let Some((at, t_tick)) = self.last_answer.filter(|_| self.blind) {
                self.blind = false;
                self.out.warn(format!(
                    "state back after {:.2} s without one: resuming bumpless from the stroke in force ({:.3} -> {:.3})",
                    now.saturating_sub(at).as_secs_f64().max(u.t_s - t_tick),
                    self.last.as_ref().map_or(cmd.stroke, |l| l.1.stroke),
                    cmd.stroke
                ));
            }
            self.ended = false;
            self.last_answer = Some((now, u.t_s));
            self.send(oc.stamp, oc.stamp.secs(), cmd);
        }
    }

    fn diagnostic(&mut self) -> Diagnostic {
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
