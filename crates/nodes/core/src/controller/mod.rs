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

mod answer;
mod diagnostic;
mod watchdog;

use crate::lockstep::Operator;
use crate::{
    check_physical, DriveCommand, Locks, Outbox, Recent, RunConfig, Rx, SourceId, Stamp,
    StampCheck, StateSample, Throttle, Twist,
};
use std::time::Duration;
use wl_control::{ElevationProfile, Faults};
use wl_sim::imu::Odometer;
use wl_sim::{Command, CruiseHalf, Mode};

/// How many recent states (and pending commands) are kept to find the one
/// a command answers.
pub const KEEP: usize = 16;

/// On the wall clock an optimiser command whose state has not come yet
/// waits this many control periods for it (a loaded host delivers the
/// plant's state to this node after the optimiser's answer to it), unless
/// a later state is here, before the newest state before it stands in (as
/// stale: the stroke is held for the tick) for a lost one.
pub const STATE_WAIT_PERIODS: f64 = 2.0;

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
    /// The optimiser's commands not answered yet, and when each came.
    pending: Recent<(DriveCommand, Duration)>,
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
            // The DDS shell refuses a quaternion that gives no pitch; a
            // grade handed over in memory (the container) is held to the
            // same here.
            if !q.is_finite() {
                Err(format!("grade {q} is not finite"))
            } else if self.ticks > 0 && (t - self.plant_now_s).abs() > 1.0 {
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
                if self.pending.push((c, rx.now)).is_some() {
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

    /// The node stops: its summary line.
    pub fn on_stop(&mut self) {
        self.out.info(format!(
            "stopping after {} ticks ({} unmatched, {} bad)",
            self.ticks, self.unmatched, self.bad
        ));
    }
}
