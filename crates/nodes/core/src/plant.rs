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

pub use crate::link::{CommandLink, Latencies};
use crate::report::kv;
use crate::{DiagLevel, Diagnostic, DriveCommand, Outbox, PairedOperator, Recent, RunConfig, Rx};
use crate::{SourceLock, Stamp, StateSample, Throttle, Twist};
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

/// The world's state as the state topics carry it, taken when it goes
/// out (a composed run publishes it on DDS after the world moved on).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSnapshot {
    /// Simulated time.
    pub t_s: f64,
    /// The plant state.
    pub state: wl_model::PlantState,
    /// The outputs of the last step.
    pub output: wl_model::PlantOutput,
    /// Wheel angles.
    pub wheel_angle_rad: [f64; 4],
    /// Articulation angle.
    pub articulation_rad: f64,
    /// Articulation rate over the last step.
    pub articulation_rate_rad_s: f64,
    /// Swash-plate rate over the last step, fraction of stroke per second.
    pub swash_rate_per_s: f64,
    /// Terrain elevation under the machine.
    pub elevation_m: f64,
    /// The true pitch (grade) of the machine.
    pub pitch_rad: f64,
    /// Yaw rate.
    pub yaw_rate_rad_s: f64,
}

/// The world's state now, as the state topics carry it.
pub fn snapshot(w: &World) -> PlantSnapshot {
    let x = w.state();
    let (_, yaw_per_m) = wl_model::wheel_speed_ratios(w.plant(), w.input().articulation_rad);
    PlantSnapshot {
        t_s: w.time_s(),
        state: x.clone(),
        output: w.output().clone(),
        wheel_angle_rad: w.wheel_angle_rad(),
        articulation_rad: w.input().articulation_rad,
        articulation_rate_rad_s: w.articulation_rate_rad_s(),
        swash_rate_per_s: w.swash_rate_per_s(),
        elevation_m: w.scenario().terrain.elevation_m(x.distance_m),
        pitch_rad: w.pitch_rad(),
        yaw_rate_rad_s: yaw_per_m * x.speed_mps,
    }
}

/// What `/odom` carries that the other nodes read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomSample {
    /// The state's stamp.
    pub stamp: Stamp,
    /// Speed along the path.
    pub speed_mps: f64,
    /// The true grade under the machine.
    pub grade_rad: f64,
    /// Heading.
    pub yaw_rad: f64,
}

/// The world's state as the controllers read it from `/joint_states`
/// (wheel-motor, engine speed, Δp and stroke; the rest filled in by them).
pub fn state_sample(w: &World) -> StateSample {
    let x = w.state();
    let stamp = Stamp::from_secs(w.time_s());
    StateSample {
        stamp,
        input: Some(wl_sim::PlantReading {
            t_s: stamp.secs(),
            setpoint: (),
            motor_speed_rad_s: x.wheel_speed_rad_s,
            engine_speed_rad_s: x.engine_speed_rad_s,
            dp_pa: w.output().dp_pa,
            pitch_rad: 0.0,
            distance_m: f64::NAN,
            stroke: x.stroke,
            imu_age_s: 0.0,
            state_fresh: true,
        })
        .filter(|u| {
            u.motor_speed_rad_s.iter().all(|v| v.is_finite())
                && [u.engine_speed_rad_s, u.dp_pa, u.stroke]
                    .iter()
                    .all(|v| v.is_finite())
        }),
    }
}

/// The world's state as `/odom` carries it.
pub fn odom_sample(w: &World) -> OdomSample {
    OdomSample {
        stamp: Stamp::from_secs(w.time_s()),
        speed_mps: w.state().speed_mps,
        grade_rad: w.pitch_rad(),
        yaw_rad: w.state().yaw_rad,
    }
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

    fn diagnostic(&mut self, now: Duration) -> Diagnostic {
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
