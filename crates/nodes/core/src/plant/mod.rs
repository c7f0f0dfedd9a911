//! The `plant_sim` core: the world ([`wl_sim::World`], the plant on the
//! scenario's terrain) stepped by commands and ticks.
//!
//! - On the wall clock every [`PlantCore::on_tick`] (a control period)
//!   steps the world to the tick's time and publishes its state; a command
//!   first steps the world up to *now* with the old command, then puts the
//!   new one in force, so the actuation delay is the node set's real
//!   latency, rounded up to the plant step. The latency (state published →
//!   the command that answers it) is measured on the node's time.
//! - In lockstep there is no wall clock: the first tick publishes t_0; the
//!   command answering exactly the state out now (equal stamps) puts it in
//!   force and steps one control period, then t_k+1 goes out — the batch
//!   simulator's order (observe, command, step).
//! - On the wall clock, no command for the controller's
//!   `guard.state_timeout_s` is an ERROR while the last command stays in
//!   force, and a WARN with the gap's length when commands come again.
//!
//! With a scenario the run ends at its duration: the last state goes out,
//! the log says so and `/diagnostics` reports `finished` from then on.

mod diagnostic;
mod state;

pub use crate::link::{CommandLink, Latencies};
use crate::{DriveCommand, Outbox, PairedOperator, Recent, RunConfig, Rx};
use crate::{SourceLock, Stamp, StateSample, Throttle, Twist};
pub use state::{odom_sample, snapshot, state_sample, OdomSample, PlantSnapshot};
use std::time::Duration;
use wl_sim::world::Recorded;
use wl_sim::{Command, ControlTerms, World};

/// What the plant publishes.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantMsg {
    /// The world's state now: `/clock`, `/odom`, `/joint_states` (from its
    /// snapshot), and the samples recorded since the last state
    /// (`/plant_sim/sample`).
    State {
        /// Its stamp.
        stamp: Stamp,
        /// Everything `/joint_states` and `/odom` carry of it.
        snapshot: Box<PlantSnapshot>,
        /// What the controllers read of it (in memory, as `/joint_states`
        /// carries it).
        sample: StateSample,
        /// What `/odom` carries of it.
        odom: OdomSample,
        /// The recorded samples to publish.
        recorded: Vec<Recorded>,
    },
}

/// The plant's state between events.
#[derive(Debug)]
pub struct PlantCore {
    run: RunConfig,
    world: World,
    ctrl_every: u64,
    n_steps: u64,
    k: u64,
    start: Duration,
    /// When each recent state was published.
    sent: Recent<(Stamp, Duration)>,
    lat: Latencies,
    late: u64,
    unmatched: u64,
    bad: u64,
    finished: bool,
    lockstep_start: Option<Duration>,
    /// Lockstep: the command answering the state out now.
    held: Option<Command>,
    paired: Option<PairedOperator>,
    link: CommandLink,
    commands: SourceLock,
    /// The largest yaw rate `/cmd_vel` may ask for.
    max_yaw_rate_rad_s: f64,
    bad_cmd_vel: u64,
    warn_input: Throttle,
    out: Outbox<PlantMsg>,
}

/// The yaw rate of the machine at full articulation and its top speed (the
/// guard's largest setpoint either way): what the steering can make.
pub fn max_yaw_rate_rad_s(c: &wl_params::MachineConfig) -> f64 {
    let (_, yaw_per_m) = wl_model::wheel_speed_ratios(&c.plant.plant, c.plant.max_articulation_rad);
    let g = &c.cruise.params.guard;
    yaw_per_m.abs() * g.setpoint_max_mps.abs().max(g.setpoint_min_mps.abs())
}

impl PlantCore {
    /// The world of the run `run` at t = 0.
    pub fn new(run: RunConfig) -> Self {
        let pc = &run.config.plant;
        let world = World::new(run.scenario.clone(), pc.plant.clone(), pc.step_s)
            .with_max_articulation(pc.max_articulation_rad)
            .with_max_steer_rate(pc.max_articulation_rate_rad_s);
        let dt = pc.step_s;
        let ctrl_every = ((run.period_s() / dt).round() as u64).max(1);
        let n_steps = if run.scripted {
            (run.scenario.duration_s / dt).round() as u64
        } else {
            u64::MAX
        };
        Self {
            ctrl_every,
            n_steps,
            k: 0,
            start: Duration::ZERO,
            sent: Recent::new(16),
            lat: Latencies::default(),
            late: 0,
            unmatched: 0,
            bad: 0,
            finished: false,
            lockstep_start: None,
            held: None,
            paired: run.paired_operator(),
            link: CommandLink::new(run.config.cruise.params.guard.state_timeout_s),
            commands: run.source_lock(0, "/cruise_controller/command", false),
            max_yaw_rate_rad_s: max_yaw_rate_rad_s(&run.config),
            bad_cmd_vel: 0,
            warn_input: Throttle::per_second(),
            out: Outbox::default(),
            world,
            run,
        }
    }

    /// The world (at the state last published, until the next event).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The run.
    pub fn run_config(&self) -> &RunConfig {
        &self.run
    }

    /// The latencies measured.
    pub fn latencies(&self) -> &Latencies {
        &self.lat
    }

    /// Whether the scenario's last state is out.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// Whether the shell's control-period timer is needed: always on the
    /// wall clock; in lockstep only for the first state.
    pub fn wants_ticks(&self) -> bool {
        !self.run.lockstep || self.k == 0
    }

    /// What it said since the last drain.
    pub fn outbox(&mut self) -> &mut Outbox<PlantMsg> {
        &mut self.out
    }

    /// The clock starts (after the wait for the graph): t = 0 is `now`.
    pub fn on_start(&mut self, now: Duration) {
        self.start = now;
    }

    /// A `/cruise_controller/command` (`None`: it could not be read).
    pub fn on_command(&mut self, rx: Rx, cmd: Option<DriveCommand>) {
        let Some(c) = cmd else {
            self.bad += 1;
            return;
        };
        let now = rx.now;
        let foreign = self.commands.foreign_writers();
        if !self.commands.admit(rx, &mut self.out) {
            if self.commands.foreign_writers() > foreign {
                self.on_report(now);
            }
            return;
        }
        if let Some(gap) = self.link.arrived(now) {
            self.out.warn(format!(
                "commands on /cruise_controller/command again after {gap:.2} s without one"
            ));
        }
        match self.sent.iter().position(|(s, _)| *s == c.stamp) {
            Some(i) => {
                let at = self.sent.iter().nth(i).map_or(now, |s| s.1);
                self.lat.add(now.saturating_sub(at));
                if i + 1 < self.sent.len() {
                    self.late += 1;
                }
            }
            None => self.unmatched += 1,
        }
        if self.finished {
            return;
        }
        let cmd = Command {
            engine_speed_rad_s: c.engine_speed_rad_s,
            stroke: c.stroke,
            service_brake_nm: c.service_brake_nm,
            terms: ControlTerms::default(),
        };
        if self.run.lockstep {
            // Only the answer to the state out now moves the world.
            if c.stamp == Stamp::from_secs(self.world.time_s()) {
                self.held = Some(cmd);
            }
        } else {
            // Step to now (not beyond the next tick) with the old command.
            let next_tick = self.k as f64 * self.run.period_s();
            let t_now = now
                .saturating_sub(self.start)
                .as_secs_f64()
                .min(next_tick)
                .min(self.run.duration_s());
            self.world.advance_to(t_now);
            self.world.set_command(cmd, c.stamp.secs());
        }
        self.settle(now);
    }

    /// A `/cmd_vel` message; `source_stamp` is its DDS source timestamp
    /// (a lockstep replay pairs by it).
    pub fn on_cmd_vel(&mut self, rx: Rx, tw: Twist, source_stamp: Option<Stamp>) {
        let (w, max) = (tw.yaw_rate_rad_s, self.max_yaw_rate_rad_s);
        if !(w.is_finite() && w.abs() <= max) {
            self.bad_cmd_vel += 1;
            let msg = format!(
                "/cmd_vel refused: angular.z = {w} rad/s is not within ±{max:.3} rad/s (full articulation at the top speed)"
            );
            self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
            return;
        }
        if let Some(p) = self.paired.as_mut() {
            p.push(tw, source_stamp);
        } else if self.run.scripted {
            self.world.set_yaw_rate(tw.yaw_rate_rad_s);
        } else {
            self.world.set_operator(tw.speed_mps, tw.yaw_rate_rad_s);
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
    pub fn on_writer_lost(&mut self, source: crate::SourceId) {
        self.commands.lost(source);
    }

    /// A parameter set took effect.
    pub fn on_parameters(&mut self, c: &wl_params::MachineConfig) {
        self.world = self
            .world
            .clone()
            .with_max_articulation(c.plant.max_articulation_rad)
            .with_max_steer_rate(c.plant.max_articulation_rate_rad_s);
        self.max_yaw_rate_rad_s = max_yaw_rate_rad_s(c);
    }

    /// The diagnostics period.
    pub fn on_report(&mut self, now: Duration) {
        let d = self.diagnostic(now);
        self.out.diagnostic(d);
    }

    /// The control period's timer.
    pub fn on_tick(&mut self, now: Duration) {
        if self.finished || !self.wants_ticks() {
            return;
        }
        if self.run.lockstep {
            // The first state; each command moves the world on from here.
            self.k = 1;
            self.lockstep_start = Some(now);
            self.publish_state(now);
            return;
        }
        if let Some(silent) = self.link.check(now) {
            self.out.error(format!(
                "no command on /cruise_controller/command for {silent:.2} s: the last one stays in force"
            ));
            // Reported at once, not only with the next second's health.
            self.on_report(now);
        }
        let t = (self.k as f64 * self.run.period_s()).min(self.run.duration_s());
        self.world.advance_to(t);
        self.k += 1;
        self.publish_state(now);
        if self.world.time_s() >= self.run.duration_s() - 1e-9 {
            self.finish(now);
        }
    }

    /// The node stops: its summary line.
    pub fn on_stop(&mut self) {
        let lat = &self.lat;
        self.out.info(format!(
            "stopping at t = {:.2} s: {} commands, latency p50 {} µs, p99 {} µs, max {} µs; {} late, {} unmatched, {} bad",
            self.world.time_s(),
            lat.len(),
            lat.quantile(0.5).unwrap_or(0),
            lat.quantile(0.99).unwrap_or(0),
            lat.quantile(1.0).unwrap_or(0),
            self.late,
            self.unmatched,
            self.bad,
        ));
    }

    fn publish_state(&mut self, now: Duration) {
        let stamp = Stamp::from_secs(self.world.time_s());
        let recorded = self.world.take_recorded();
        self.out.publish(PlantMsg::State {
            stamp,
            snapshot: Box::new(snapshot(&self.world)),
            sample: state_sample(&self.world),
            odom: odom_sample(&self.world),
            recorded,
        });
        self.sent.push((stamp, now));
    }

    fn finish(&mut self, now: Duration) {
        self.finished = true;
        let name = &self.run.scenario.name;
        let t = self.world.time_s();
        match self.lockstep_start {
            Some(t0) => {
                let periods = self.k - 1;
                let wall = now.saturating_sub(t0).as_secs_f64();
                self.out.info(format!(
                    "scenario {name} finished at {t:.2} s; lockstep: {periods} periods in {wall:.3} s wall ({:.3} ms a period)",
                    1e3 * wall / periods.max(1) as f64
                ));
            }
            None => self
                .out
                .info(format!("scenario {name} finished at {t:.2} s")),
        }
        // Its peers and tools learn it from /diagnostics at once.
        self.on_report(now);
    }

    /// Lockstep: the command for the state out now (and, in a replay, the
    /// operator's message for it) moves the world one control period.
    fn settle(&mut self, now: Duration) {
        let Some(cmd) = self.held else { return };
        let t = self.world.time_s();
        let operator_ready = match self.paired.as_mut() {
            Some(p) => match p.for_state(Stamp::from_secs(t)) {
                Some(tw) => {
                    self.world.set_operator(tw.speed_mps, tw.yaw_rate_rad_s);
                    true
                }
                None => false,
            },
            None => true,
        };
        if !operator_ready {
            return;
        }
        self.held = None;
        self.world.set_command(cmd, t);
        for _ in 0..self.ctrl_every {
            if self.world.steps() >= self.n_steps {
                break;
            }
            self.world.step_once();
        }
        self.k += 1;
        let finished = self.world.steps() >= self.n_steps;
        self.publish_state(now);
        if finished {
            self.finish(now);
        }
    }
}
