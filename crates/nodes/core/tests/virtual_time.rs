//! The node set's safety behaviour on virtual time: the four cores wired in
//! memory ([`NodeSet`]), the clock a counter, so each case runs in
//! milliseconds and the same every time, whatever the host's load. The
//! wall-clock DDS tests (tests/dds, `scripts/test.sh`'s own step) only
//! check that the shells carry these cores onto DDS.

use std::path::PathBuf;
use std::time::Duration;
use wl_control::GuardParams;
use wl_node_core::composed::{Node, NodeSet, Said};
use wl_node_core::controller::{ControllerCore, ControllerMsg};
use wl_node_core::plant::PlantMsg;
use wl_node_core::report::Out;
use wl_node_core::{
    DiagLevel, Diagnostic, DriveCommand, LogLevel, RunConfig, Rx, SourceId, Stamp, StateSample,
    Twist,
};
use wl_params::{ForeignPublishers, LockstepOperator, MachineConfig};
use wl_sim::{Mode, Scenario};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../..")
}

fn config() -> MachineConfig {
    MachineConfig::load(&root().join("config/iha_machine.yaml")).expect("shipped config loads")
}

/// The shipped config with the gains retuned for this plant
/// (config/tuned/gains.yaml, docs/control.md "Tuned gains").
fn tuned() -> MachineConfig {
    MachineConfig::load_with(
        &root().join("config/iha_machine.yaml"),
        &[root().join("config/tuned/gains.yaml")],
    )
    .expect("shipped tuned overlay loads")
}

fn scenario(name: &str) -> Scenario {
    let path = root().join(format!("config/scenarios/{name}.yaml"));
    let text = std::fs::read_to_string(&path).expect("scenario readable");
    Scenario::parse(&text, &path.display().to_string()).expect("shipped scenario parses")
}

/// Level ground driven by `/cmd_vel`, on the wall clock (virtual here).
fn cmd_vel_run(c: MachineConfig) -> RunConfig {
    RunConfig {
        config: c,
        scenario: Scenario::flat("cmd_vel", f64::INFINITY),
        scripted: false,
        mode: Mode::FeedbackFf,
        lockstep: false,
        lockstep_operator: LockstepOperator::Scenario,
    }
}

/// The scenario `scn`, in lockstep or on the wall clock (virtual here).
fn scripted_run(c: &MachineConfig, scn: &Scenario, lockstep: bool) -> RunConfig {
    RunConfig {
        config: c.clone(),
        scenario: scn.clone(),
        scripted: true,
        mode: scn.mode,
        lockstep,
        lockstep_operator: LockstepOperator::Scenario,
    }
}

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn tw(v: f64) -> Twist {
    Twist {
        speed_mps: v,
        yaw_rate_rad_s: 0.0,
    }
}

/// A logged line.
#[derive(Debug, Clone)]
struct Line {
    #[allow(dead_code)] // shown in failure messages
    at: Duration,
    node: Node,
    level: LogLevel,
    text: String,
}

/// The node set on a virtual clock, and what it said.
struct Bench {
    set: NodeSet,
    now: Duration,
    period: Duration,
    /// Controller commands: (node time, command).
    cmds: Vec<(Duration, DriveCommand)>,
    /// Plant states: (node time, stamp, speed).
    states: Vec<(Duration, Stamp, f64)>,
    lines: Vec<Line>,
    diags: Vec<(Duration, Node, Diagnostic)>,
    /// The operator's setpoint, sent every 50 ms; `None`: silent.
    operator: Option<f64>,
}

/// The set for `run`, its clock started at 0, and its control period.
fn started(run: RunConfig) -> (NodeSet, Duration) {
    let period = Duration::from_secs_f64(run.period_s());
    let mut set = NodeSet::new(run);
    set.start(Duration::ZERO);
    (set, period)
}

impl Bench {
    fn new(run: RunConfig) -> Self {
        let (set, period) = started(run);
        Self {
            set,
            now: Duration::ZERO,
            period,
            cmds: Vec::new(),
            states: Vec::new(),
            lines: Vec::new(),
            diags: Vec::new(),
            operator: None,
        }
    }

    /// Runs the wall clock on for `d`: the operator's `/cmd_vel` every
    /// 50 ms, the control period's timers, the diagnostics every second.
    fn run_for(&mut self, d: Duration) {
        self.run_attacked(d, |_, _| {});
    }

    /// As [`Self::run_for`], with `attack` given the set every millisecond
    /// first (a rogue writer's samples, straight into the cores).
    fn run_attacked(&mut self, d: Duration, mut attack: impl FnMut(&mut NodeSet, Duration)) {
        let end = self.now + d;
        while self.now < end {
            attack(&mut self.set, self.now);
            let n = self.now.as_millis() as u64;
            if let (Some(v), 0) = (self.operator, n % 50) {
                self.set.cmd_vel(self.now, tw(v), None);
            }
            if self.now.as_nanos().is_multiple_of(self.period.as_nanos()) {
                self.set.tick(self.now);
            }
            if n.is_multiple_of(1000) {
                self.set.report(self.now);
            }
            self.collect();
            self.now += ms(1);
        }
    }

    fn collect(&mut self) {
        let now = self.now;
        let v = self.set.plant.world().state().speed_mps;
        let said: Vec<Said> = self.set.drain().collect();
        for s in said {
            let (node, out) = match s {
                Said::Plant(o) => {
                    if let Out::Publish(PlantMsg::State { stamp, .. }) = &o {
                        self.states.push((now, *stamp, v));
                    }
                    (Node::Plant, strip(o))
                }
                Said::Optimizer(o) => (Node::Optimizer, strip(o)),
                Said::Controller(o) => {
                    if let Out::Publish(ControllerMsg::Command(c)) = &o {
                        self.cmds.push((now, *c));
                    }
                    (Node::Controller, strip(o))
                }
                Said::Pitch(o) => (Node::Pitch, strip(o)),
            };
            match out {
                Some(Out::Log(level, text)) => self.lines.push(Line {
                    at: now,
                    node,
                    level,
                    text,
                }),
                Some(Out::Diagnostic(d)) => self.diags.push((now, node, d)),
                _ => {}
            }
        }
    }

    fn speed(&self) -> f64 {
        self.set.plant.world().state().speed_mps
    }

    fn logged(&self, node: Node, level: LogLevel, text: &str) -> Vec<&Line> {
        self.lines
            .iter()
            .filter(|l| l.node == node && l.level == level && l.text.contains(text))
            .collect()
    }

    fn worst(&self, level: LogLevel) -> Vec<&Line> {
        self.lines.iter().filter(|l| l.level <= level).collect()
    }

    /// The plant killed and, `away` later, a new one for `run` (t = 0,
    /// standstill, its writers' GUIDs `guid`) in its place; the node time
    /// it came.
    fn replace_plant(&mut self, away: Duration, run: RunConfig, guid: u8) -> Duration {
        self.set.paused.push(Node::Plant);
        self.run_for(away);
        self.set.plant = wl_node_core::plant::PlantCore::new(run);
        self.set.plant.on_start(self.now);
        self.set.sources[Node::Plant as usize] = SourceId(Some([guid; 16]));
        self.set.paused.clear();
        self.now
    }

    fn commands_since(&self, t: Duration) -> Vec<(Duration, DriveCommand)> {
        self.cmds.iter().filter(|c| c.0 >= t).copied().collect()
    }
}

/// The log records and diagnostics of `o` (its messages are dropped).
fn strip<M>(o: Out<M>) -> Option<Out<()>> {
    match o {
        Out::Publish(_) => None,
        Out::Log(l, t) => Some(Out::Log(l, t)),
        Out::Diagnostic(d) => Some(Out::Diagnostic(d)),
    }
}

/// The machine at `v` m/s after 15 s of driving.
fn cruising(c: MachineConfig, v: f64) -> Bench {
    let mut b = Bench::new(cmd_vel_run(c));
    b.operator = Some(v);
    b.run_for(Duration::from_secs(15));
    assert!((b.speed() - v).abs() < 0.1, "not at {v}: {}", b.speed());
    b
}

/// The node cores in lockstep, in memory: the batch run, bit for bit; on
/// the descents too (the 10° one held by hydrostatic braking, the 22° one
/// by the service brake, which the command carries to the plant core).
#[test]
fn lockstep_in_memory_is_the_batch_simulator_bit_for_bit() {
    let c = config();
    for name in [
        "ramp_10deg",
        "flat_steps",
        "descent_10deg",
        "descent_22deg",
        "loading_cycle",
    ] {
        let scn = scenario(name);
        let run = scripted_run(&c, &scn, true);
        let started = std::time::Instant::now();
        let mut set = NodeSet::new(run);
        set.start(Duration::ZERO);
        // One tick: the first state; every answer moves the world on.
        set.tick(Duration::ZERO);
        assert!(
            set.plant.finished(),
            "{name}: lockstep did not run to the end"
        );
        let mut rec = wl_sim::sample_codec::TraceJoiner::new();
        for s in set.drain() {
            match s {
                Said::Plant(Out::Publish(PlantMsg::State { recorded, .. })) => {
                    for r in recorded {
                        rec.add_sample(r.sample, r.command_stamp_s);
                    }
                }
                Said::Controller(Out::Publish(ControllerMsg::Terms(v))) => {
                    let (stamp, t) = wl_sim::sample_codec::decode_terms(&v).expect("terms decode");
                    rec.add_terms(stamp, t);
                }
                _ => {}
            }
        }
        let (trace, missing) = rec.into_trace(c.plant.step_s, c.cruise.period_s);
        eprintln!(
            "{name}: {} samples in memory in {:.2} s",
            trace.samples.len(),
            started.elapsed().as_secs_f64()
        );
        assert_eq!(missing, 0, "{name}: samples without terms");
        let stack = wl_sim::Stack {
            plant: &c.plant.plant,
            optimizer: &c.optimizer.params,
            cruise: &c.cruise.params,
            timing: wl_sim::Timing {
                step_s: c.plant.step_s,
                control_period_s: c.cruise.period_s,
            },
        };
        let batch = wl_sim::simulate(&scn, &stack, scn.mode, &mut |_| {}).expect("batch runs");
        assert_eq!(trace.samples.len(), batch.samples.len(), "{name}: rows");
        for (a, b) in trace.samples.iter().zip(&batch.samples) {
            assert_eq!(a, b, "{name}: lockstep in memory differs from the batch");
        }
        if name == "descent_22deg" {
            let heat = trace.samples.last().map_or(0.0, |s| s.brake_energy_j);
            assert!(heat > 1e5, "{name}: the service brake took {heat} J");
        }
    }
}

#[test]
fn a_hung_plant_holds_then_ramps_to_the_safe_stroke_and_resumes_bumpless() {
    let c = config();
    let g = c.cruise.params.guard.clone();
    let period_s = c.cruise.period_s;
    let mut b = cruising(c, 2.5);
    let last_fresh = *b.cmds.last().expect("commands while cruising");
    // SIGSTOP of the plant: neither ticks nor reads nor says anything.
    let t_stop = b.now;
    b.set.paused.push(Node::Plant);
    b.run_for(Duration::from_millis(2500));
    let blind = b.commands_since(t_stop);
    // Held for the state timeout, then one command a period on the
    // plant's time as last seen plus the wall time since.
    let held_until = last_fresh.0 + Duration::from_secs_f64(g.state_timeout_s);
    assert!(
        blind.iter().all(|c| c.0 > held_until),
        "a command before the state counted as lost: {:?} (stopped at {t_stop:?})",
        &blind[..blind.len().min(3)]
    );
    let expected = (2.5 - g.state_timeout_s) / period_s;
    assert!(
        (blind.len() as f64 - expected).abs() <= 2.0,
        "{} watchdog commands, expected about {expected}",
        blind.len()
    );
    for p in blind.windows(2) {
        let (ds, dt) = (
            p[1].1.stroke - p[0].1.stroke,
            p[1].1.stamp.secs() - p[0].1.stamp.secs(),
        );
        assert!((dt - period_s).abs() < 1e-6, "watchdog stamps {dt} s apart");
        assert!(
            ds <= 1e-12 && -ds <= g.safe_stroke_rate_per_s * dt + 1e-9,
            "stroke step {ds}"
        );
        assert_eq!(
            p[1].1.engine_speed_rad_s, last_fresh.1.engine_speed_rad_s,
            "the engine command stands"
        );
    }
    let end = blind.last().expect("watchdog commands").1;
    let ramp_s = end.stamp.secs() - last_fresh.1.stamp.secs() - g.state_timeout_s;
    let expect = wl_control::guard::safe_stop_stroke(&g, last_fresh.1.stroke, ramp_s);
    assert!(
        (end.stroke - expect).abs() <= g.safe_stroke_rate_per_s * 2.0 * period_s,
        "stroke {} after {ramp_s:.2} s of the ramp, expected {expect}",
        end.stroke
    );
    let lost = b.logged(Node::Controller, LogLevel::Error, "state_lost");
    assert_eq!(lost.len(), 1, "one ERROR state_lost: {:?}", b.lines);
    assert!(b.diags.iter().any(|d| d.1 == Node::Controller
        && d.2.level == wl_node_core::DiagLevel::Error
        && d.2.message.contains("state_lost")));

    // The plant goes on (SIGCONT): the first answer starts from the stroke
    // in force within a safe-stroke step, and the next second's steps stay
    // within the swash rate limit the guards allow.
    let t_back = b.now;
    b.set.paused.clear();
    b.run_for(Duration::from_secs(3));
    let after = b.commands_since(t_back);
    let first = after.first().expect("answers after the plant came back").1;
    let bridge = g.safe_stroke_rate_per_s * period_s;
    assert!(
        (first.stroke - end.stroke).abs() <= bridge + 1e-9,
        "the first stroke after the hang jumps by {}",
        (first.stroke - end.stroke).abs()
    );
    let mut prev = end.stroke;
    let mut max_ds = 0.0f64;
    for (_, c) in after
        .iter()
        .take_while(|c| c.0 < t_back + Duration::from_secs(1))
    {
        max_ds = max_ds.max((c.stroke - prev).abs());
        prev = c.stroke;
    }
    let swash_step = c_swash_rate(&b) * period_s;
    assert!(
        max_ds <= swash_step + 1e-9,
        "a step of {max_ds} after the hang (bound {swash_step})"
    );
    assert_eq!(
        b.logged(Node::Controller, LogLevel::Warn, "state back after")
            .len(),
        1
    );
    assert!(
        (b.speed() - 2.5).abs() < 0.3,
        "back toward 2.5 m/s: {}",
        b.speed()
    );
}

fn c_swash_rate(b: &Bench) -> f64 {
    b.set
        .controller
        .run_config()
        .config
        .plant
        .plant
        .pump
        .swash_rate_limit_per_s
}

#[test]
fn a_restarted_plant_takes_the_new_timeline_and_the_controller_starts_from_its_state() {
    let c = config();
    let mut b = cruising(c.clone(), 2.0);
    // The plant dies; a new one (t = 0, standstill; a restarted process's
    // writers have new GUIDs) comes 1 s later.
    let t_new = b.replace_plant(Duration::from_secs(1), cmd_vel_run(c), 0x51);
    b.run_for(Duration::from_secs(5));
    // Both controllers refused the old-looking stamps for a while, then
    // took the new timeline (logged, rate-limited), and answer it.
    let refused = b.logged(Node::Controller, LogLevel::Warn, "/joint_states refused");
    assert!(!refused.is_empty(), "the new timeline was not noticed");
    assert!(
        refused.len() <= 2,
        "refusals not rate-limited: {}",
        refused.len()
    );
    let answered: Vec<_> = b
        .commands_since(t_new)
        .into_iter()
        .filter(|c| c.1.stamp.secs() < 5.0)
        .collect();
    assert!(
        answered.len() > 300,
        "the new plant's states are answered: {}",
        answered.len()
    );
    // On the new timeline the stamps only go forward.
    assert!(answered.windows(2).all(|p| p[1].1.stamp > p[0].1.stamp));
    assert!(
        (b.speed() - 2.0).abs() < 0.5,
        "the new plant is driven to 2 m/s: {}",
        b.speed()
    );
}

#[test]
fn a_stale_imu_fades_the_feed_forward_out_and_a_fresh_one_back_in() {
    let c = config();
    let g = c.cruise.params.guard.clone();
    let mut b = cruising(c, 2.0);
    b.set.paused.push(Node::Pitch);
    b.run_for(Duration::from_secs_f64(
        g.imu_timeout_s + g.ff_fade_time_s + 0.5,
    ));
    let faults: Vec<String> = b
        .diags
        .iter()
        .filter(|d| d.1 == Node::Controller)
        .filter_map(|d| d.2.value("faults").map(str::to_string))
        .collect();
    assert!(
        faults.iter().any(|f| f.contains("imu_stale")),
        "no imu_stale reported: {faults:?}"
    );
    b.set.paused.clear();
    b.run_for(Duration::from_secs(3));
    let last = b
        .diags
        .iter()
        .rev()
        .find(|d| d.1 == Node::Controller)
        .expect("a controller report");
    assert!(
        !last.2.value("faults").unwrap_or("").contains("imu_stale"),
        "still stale after the IMU came back"
    );
}

#[test]
fn the_deadman_stops_the_machine_when_the_operator_falls_silent() {
    let mut b = cruising(config(), 2.0);
    b.operator = None;
    let t_silent = b.now;
    b.run_for(Duration::from_secs(8));
    let trips = b.logged(Node::Controller, LogLevel::Warn, "deadman");
    let reported = b.diags.iter().any(|d| {
        d.0 > t_silent
            && d.1 == Node::Controller
            && d.2.value("faults").is_some_and(|f| f.contains("deadman"))
    });
    assert!(
        reported || !trips.is_empty(),
        "deadman not reported: {:?}",
        b.lines
    );
    assert!(
        b.speed().abs() < 0.05,
        "the machine did not stop: {} m/s",
        b.speed()
    );
    // Only a fresh setpoint moves it again.
    b.operator = Some(1.0);
    b.run_for(Duration::from_secs(10));
    assert!(
        (b.speed() - 1.0).abs() < 0.1,
        "a fresh setpoint recovers: {}",
        b.speed()
    );
}

#[test]
fn a_flood_of_bad_setpoints_is_refused_rate_limited_and_changes_nothing() {
    let c = config();
    let g = c.cruise.params.guard.clone();
    let mut b = cruising(c, 2.0);
    let ticks = b.set.controller.ticks();
    let t0 = b.now;
    // 2 s of 10 kHz nonsense besides the operator's 2 m/s.
    for i in 0..20_000u64 {
        let now = t0 + Duration::from_micros(100 * i);
        let bad = [
            f64::NAN,
            1e308,
            g.setpoint_max_mps + 1.0,
            g.setpoint_min_mps - 1.0,
        ][(i % 4) as usize];
        b.set.cmd_vel(now, tw(bad), None);
        if i.is_multiple_of(100) {
            b.now = now;
            b.set.tick(now);
            if i.is_multiple_of(500) {
                b.set.cmd_vel(now, tw(2.0), None);
            }
        }
        b.collect();
    }
    b.now = t0 + Duration::from_secs(2);
    assert!(
        (b.speed() - 2.0).abs() < 0.05,
        "the flood moved the machine: {}",
        b.speed()
    );
    assert_eq!(
        b.set.controller.ticks() - ticks,
        200,
        "one answer a period through the flood"
    );
    let refused = b.logged(Node::Controller, LogLevel::Warn, "/cmd_vel refused");
    assert!(
        (1..=3).contains(&refused.len()),
        "{} refusal lines for 20 000 bad setpoints (one a second)",
        refused.len()
    );
    assert!(refused
        .last()
        .is_some_and(|l| l.text.contains("more since the last warning")));
}

#[test]
fn a_run_time_guard_set_holds_at_once_in_both_controllers() {
    let c = config();
    let mut b = cruising(c.clone(), 2.0);
    // A guard set caps the setpoint at 2.4 m/s; then the operator asks for
    // 2.6: both halves refuse it from the first message, so nothing
    // refreshes the deadman and the machine stops.
    let mut tighter = c.clone();
    tighter.cruise.params.guard.setpoint_max_mps = 2.4;
    b.set.controller.on_parameters(b.now, &tighter);
    b.set.optimizer.on_guard(
        Rx::at(b.now),
        "/cruise_controller",
        Ok(tighter.cruise.params.guard.clone()),
    );
    b.operator = Some(2.6);
    b.run_for(Duration::from_secs(10));
    assert!(
        b.speed().abs() < 0.05,
        "2.6 m/s is refused by both: {}",
        b.speed()
    );
    assert!(!b
        .logged(Node::Controller, LogLevel::Warn, "refused")
        .is_empty());
    assert!(!b
        .logged(Node::Optimizer, LogLevel::Warn, "refused")
        .is_empty());
    // Widened again, the same setpoint holds.
    b.set.controller.on_parameters(b.now, &c);
    b.set.optimizer.on_guard(
        Rx::at(b.now),
        "/cruise_controller",
        Ok(c.cruise.params.guard.clone()),
    );
    b.run_for(Duration::from_secs(15));
    assert!(
        (b.speed() - 2.6).abs() < 0.1,
        "2.6 m/s once allowed: {}",
        b.speed()
    );
    // A refused follow is reported, and the guard in force stays.
    let bad: Result<GuardParams, String> = Err("setpoint_max_mps below setpoint_min_mps".into());
    b.set
        .optimizer
        .on_guard(Rx::at(b.now), "/cruise_controller", bad);
    b.set.route(b.now);
    b.collect();
    assert_eq!(b.set.optimizer.guard(), &c.cruise.params.guard);
    assert_eq!(
        b.logged(Node::Optimizer, LogLevel::Warn, "not followed")
            .len(),
        1
    );
}

#[test]
fn the_end_of_a_scenario_is_an_orderly_stop_and_a_real_loss_is_an_error() {
    let c = config();
    let mut scn = scenario("flat_steps");
    scn.duration_s = 3.0;
    let run = scripted_run(&c, &scn, false);
    let mut b = Bench::new(run);
    b.operator = Some(scn.setpoint_mps.at(0.0));
    b.run_for(Duration::from_secs(5));
    assert!(b.set.plant.finished());
    assert!(
        b.worst(LogLevel::Warn).is_empty(),
        "WARN/ERROR at the end: {:?}",
        b.worst(LogLevel::Warn)
    );
    assert_eq!(
        b.logged(Node::Controller, LogLevel::Info, "ended at").len(),
        1
    );
    assert!(b.logged(Node::Plant, LogLevel::Info, "finished at").len() == 1);
    let last = b
        .diags
        .iter()
        .rev()
        .find(|d| d.1 == Node::Plant)
        .expect("plant reports");
    assert_eq!(last.2.value("finished"), Some("true"));

    // The same run with the plant hung at 2 s: state_lost is an ERROR.
    let run = scripted_run(&c, &scn, false);
    let mut b = Bench::new(run);
    b.operator = Some(scn.setpoint_mps.at(0.0));
    b.run_for(Duration::from_secs(2));
    b.set.paused.push(Node::Plant);
    b.run_for(Duration::from_secs(2));
    assert_eq!(
        b.logged(Node::Controller, LogLevel::Error, "state_lost")
            .len(),
        1
    );
}

#[test]
fn lockstep_pairs_by_stamp_and_waits_for_the_answer_to_the_state_out_now() {
    let c = config();
    let scn = scenario("flat_steps");
    let run = scripted_run(&c, &scn, true);
    // A controller alone: commands for states it has not seen wait, an
    // answer goes out only once the state and its pitch are both there.
    let mut ctl = ControllerCore::new(run.clone());
    let mut plant = wl_node_core::plant::PlantCore::new(run);
    plant.on_tick(Duration::ZERO);
    let said: Vec<_> = plant.outbox().drain().collect();
    let Some(Out::Publish(PlantMsg::State { sample, odom, .. })) = said.into_iter().next() else {
        panic!("no first state");
    };
    let cmd = DriveCommand {
        stamp: sample.stamp,
        stroke: 0.3,
        engine_speed_rad_s: 150.0,
        service_brake_nm: 0.0,
    };
    let rx = Rx::at(Duration::ZERO);
    ctl.on_optimizer_command(rx, Some(cmd));
    ctl.on_state(rx, sample);
    let commands = |ctl: &mut ControllerCore| {
        ctl.outbox()
            .drain()
            .filter(|o| matches!(o, Out::Publish(ControllerMsg::Command(_))))
            .count()
    };
    assert_eq!(commands(&mut ctl), 0, "answered without the state's pitch");
    // A pitch one nanosecond off is not this state's.
    ctl.on_odom(rx, Stamp(odom.stamp.0 + 1), odom.speed_mps, odom.grade_rad);
    assert_eq!(commands(&mut ctl), 0, "paired with a stamp 1 ns off");
    ctl.on_odom(rx, odom.stamp, odom.speed_mps, odom.grade_rad);
    assert_eq!(commands(&mut ctl), 1);
    // The plant moves only on the answer to the state out now.
    let stale = DriveCommand {
        stamp: Stamp(sample.stamp.0 - 10_000_000),
        ..cmd
    };
    plant.on_command(rx, Some(stale));
    assert!(
        plant.outbox().drain().next().is_none(),
        "stepped on a stale answer"
    );
    plant.on_command(rx, Some(cmd));
    let next: Vec<_> = plant.outbox().drain().collect();
    assert!(
        matches!(next.first(), Some(Out::Publish(PlantMsg::State { stamp, .. })) if stamp.secs() > 0.009),
        "no next state: {next:?}"
    );
}

/// The DDS test's case whose bound it only prints: the plant hangs 2.5 s,
/// then a new one (t = 0, standstill, engine at idle) takes its place. The
/// controller's first answer starts from the stroke in force within one
/// safe-stroke step; in its first second the droop guard backs the stroke
/// off while the new engine comes up from idle (0.02 a period, plus the
/// PID's own change: the largest step is 0.032), and no step comes near
/// the 0.12-0.41 the loaded DDS runs showed: every one is within 0.05.
/// With the tuned gains: the new plant is already rolling (0.17 m/s, at
/// 0.57 m/s²) when its first state arrives, and the restarted derivative
/// filter, from zero, takes up Kd times that acceleration within a few
/// ticks; with the thesis's Kd (1.15 stroke per m/s² on km/h) that is
/// 0.6 stroke, three times the feedback's authority, and the stroke falls
/// 0.10 in the second tick (printed, not asserted; docs/control.md "Tuned
/// gains").
#[test]
fn a_hung_plant_replaced_by_a_new_one_is_resumed_without_a_jump() {
    let (d0, max_ds) = hung_plant_replaced(config());
    eprintln!("thesis's gains: first step {d0:.4}, largest step in 1 s {max_ds:.4}");
    let c = tuned();
    let g = c.cruise.params.guard.clone();
    let bridge = g.safe_stroke_rate_per_s * c.cruise.period_s;
    let (d0, max_ds) = hung_plant_replaced(c);
    assert!(
        d0 <= bridge + 1e-9,
        "the first stroke after the hang jumps by {d0}"
    );
    assert!(max_ds <= 0.05, "a step of {max_ds} in the first second");
}

/// The first stroke step after the hang, and the largest in the first second.
fn hung_plant_replaced(c: MachineConfig) -> (f64, f64) {
    let mut b = cruising(c.clone(), 2.5);
    let t_back = b.replace_plant(Duration::from_millis(2500), cmd_vel_run(c), 0x52);
    b.run_for(Duration::from_secs(4));
    // The watchdog ran on while the new timeline was refused (0.5 s):
    // the stroke in force is its last command.
    let k = b
        .cmds
        .iter()
        .position(|c| c.0 >= t_back && c.1.stamp.secs() < 10.0)
        .expect("answers to the new plant");
    let end = b.cmds[k - 1].1;
    let after = &b.cmds[k..];
    let first = after[0].1;
    let d0 = (first.stroke - end.stroke).abs();
    let mut prev = end.stroke;
    let mut steps = Vec::new();
    for (_, c) in after
        .iter()
        .take_while(|c| c.1.stamp.secs() < first.stamp.secs() + 1.0)
    {
        steps.push(c.stroke - prev);
        prev = c.stroke;
    }
    let max_ds = steps.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    eprintln!("after the hang: first step {d0:.4}, steps in 1 s {steps:.4?}");
    (d0, max_ds)
}

/// A writer that is not one of the set's (another participant's GUID).
const ROGUE: SourceId = SourceId(Some([0xee; 16]));

fn rogue(now: Duration) -> Rx {
    Rx { now, source: ROGUE }
}

/// The ROGUE GUID as the reports print it.
fn rogue_name() -> String {
    ROGUE.to_string()
}

fn with_policy(mut c: MachineConfig, p: ForeignPublishers) -> MachineConfig {
    for r in &mut c.ros {
        r.foreign_publishers = p;
    }
    c
}

/// The largest |speed − v| over the states published since `t`.
fn worst_speed_error(b: &Bench, t: Duration, v: f64) -> f64 {
    b.states
        .iter()
        .filter(|s| s.0 >= t)
        .fold(0.0f64, |m, s| m.max((s.2 - v).abs()))
}

/// `attack` run for 5 s on a machine cruising at 2 m/s, and the same 5 s
/// without it: the two benches.
fn attacked_and_clean(
    policy: ForeignPublishers,
    attack: impl FnMut(&mut NodeSet, Duration),
) -> (Bench, Bench, Duration) {
    let c = with_policy(config(), policy);
    let mut clean = cruising(c.clone(), 2.0);
    let t0 = clean.now;
    clean.run_for(Duration::from_secs(5));
    let mut b = cruising(c, 2.0);
    b.run_attacked(Duration::from_secs(5), attack);
    (b, clean, t0)
}

/// `node` named the rogue at `level` on `/rosout` (at most once a second
/// for each of its `inputs` the rogue writes) and on `/diagnostics`.
fn foreign_reported(b: &Bench, node: Node, inputs: usize, level: LogLevel, diag: DiagLevel) {
    let named = b.logged(node, level, &format!("writer {}", rogue_name()));
    assert!(
        !named.is_empty(),
        "{node:?} did not name the rogue: {:?}",
        b.lines
    );
    assert!(
        named.len() <= 6 * inputs,
        "{node:?}: {} lines in 5 s, not rate limited",
        named.len()
    );
    assert!(
        b.diags.iter().any(|d| d.1 == node
            && d.2.level == diag
            && d.2.message.contains("foreign publisher")
            && d.2.message.contains(&rogue_name())),
        "{node:?}: no {diag:?} on /diagnostics naming the rogue"
    );
}

#[test]
fn a_second_command_writer_is_refused_and_named_and_a_restarted_controller_takes_over() {
    let rpm2000 = 2000.0 * std::f64::consts::PI / 30.0;
    for stroke in [-1.0, 1.0] {
        let attack = |set: &mut NodeSet, now: Duration| {
            if now.as_millis() % 10 == 5 {
                let stamp = Stamp::from_secs(set.plant.world().time_s());
                let c = DriveCommand {
                    stamp,
                    stroke,
                    engine_speed_rad_s: rpm2000,
                    service_brake_nm: 0.0,
                };
                set.plant.on_command(rogue(now), Some(c));
            }
        };
        let (b, clean, t0) = attacked_and_clean(ForeignPublishers::Refuse, attack);
        let (w, _, _) = attacked_and_clean(ForeignPublishers::Warn, attack);
        let (err, err_warn) = (
            worst_speed_error(&b, t0, 2.0),
            worst_speed_error(&w, t0, 2.0),
        );
        eprintln!(
            "rogue stroke {stroke}: speed off 2.0 m/s by {err:.4} (refuse), {err_warn:.3} (warn), speed at the end {:.3} / {:.3}",
            b.speed(),
            w.speed()
        );
        // Refused: the machine does exactly what it does without the rogue.
        let speeds = |x: &Bench| x.states.iter().map(|s| s.2).collect::<Vec<_>>();
        assert_eq!(speeds(&b), speeds(&clean), "the rogue changed the run");
        foreign_reported(&b, Node::Plant, 1, LogLevel::Error, DiagLevel::Error);
        // Taken (warn): the attack is real, the machine is driven off by
        // more than 5 % (how far depends on how hard the controller fights
        // back; one command of every two is the rogue's).
        assert!(
            err_warn > 0.1,
            "the rogue's commands did nothing: {err_warn}"
        );
        foreign_reported(&w, Node::Plant, 1, LogLevel::Warn, DiagLevel::Warn);
    }

    // A controller killed and restarted (launch --respawn): its commands
    // come from a new writer after the old one fell silent, and drive on.
    let c = config();
    let mut b = cruising(c.clone(), 2.0);
    b.set.paused.push(Node::Controller);
    b.run_for(Duration::from_secs(1));
    b.set.controller = ControllerCore::new(cmd_vel_run(c));
    b.set.sources[Node::Controller as usize] = SourceId(Some([0xc2; 16]));
    b.set.paused.clear();
    b.run_for(Duration::from_secs(10));
    let handed = b.logged(Node::Plant, LogLevel::Warn, "following the new writer");
    assert_eq!(handed.len(), 1, "{:?}", b.lines);
    assert!(b
        .worst(LogLevel::Error)
        .iter()
        .all(|l| !l.text.contains("foreign")));
    assert!(
        (b.speed() - 2.0).abs() < 0.1,
        "the new controller drives: {}",
        b.speed()
    );
}

/// The newest state as the plant published it, with `f` applied.
fn forged_state(set: &NodeSet, f: impl Fn(&mut wl_sim::PlantReading)) -> StateSample {
    let mut s = wl_node_core::plant::state_sample(set.plant.world());
    if let Some(u) = s.input.as_mut() {
        f(u);
    }
    s
}

/// The largest stroke commanded since `t`.
fn max_stroke_since(b: &Bench, t: Duration) -> f64 {
    b.commands_since(t)
        .iter()
        .fold(f64::MIN, |m, c| m.max(c.1.stroke))
}

fn commands_since(b: &Bench, t: Duration) -> Vec<DriveCommand> {
    b.commands_since(t).into_iter().map(|c| c.1).collect()
}

#[test]
fn forged_joint_states_and_imu_from_a_second_writer_are_refused_and_named() {
    // Three forged copies of each state with the wheels standing, and an
    // IMU reading of 15°, right after each real state.
    let attack = |set: &mut NodeSet, now: Duration| {
        if now.as_millis() % 10 == 1 {
            let s = forged_state(set, |u| u.motor_speed_rad_s = [0.0; 4]);
            for _ in 0..3 {
                set.optimizer.on_state(rogue(now), s);
                set.controller.on_state(rogue(now), s);
            }
            set.controller
                .on_imu(rogue(now), s.stamp, Ok(15f64.to_radians()));
        }
    };
    let (b, clean, t0) = attacked_and_clean(ForeignPublishers::Refuse, attack);
    let (w, _, _) = attacked_and_clean(ForeignPublishers::Warn, attack);
    let max_stroke = |x: &Bench| max_stroke_since(x, t0);
    eprintln!(
        "forged states and imu: max stroke {:.3} (refuse) / {:.3} (clean) / {:.3} (warn); speed off 2.0 by {:.4} / {:.3}",
        max_stroke(&b),
        max_stroke(&clean),
        max_stroke(&w),
        worst_speed_error(&b, t0, 2.0),
        worst_speed_error(&w, t0, 2.0)
    );
    assert_eq!(
        commands_since(&b, t0),
        commands_since(&clean, t0),
        "the forgeries changed a command"
    );
    foreign_reported(&b, Node::Optimizer, 1, LogLevel::Error, DiagLevel::Error);
    foreign_reported(&b, Node::Controller, 2, LogLevel::Error, DiagLevel::Error);
    assert!(
        max_stroke(&w) > max_stroke(&clean) + 0.1,
        "taken, the forgeries do not move the stroke: {} vs {}",
        max_stroke(&w),
        max_stroke(&clean)
    );
}

/// A grade that is not a number from the pitch source itself (as the node
/// container hands it over in memory, where no quaternion check runs) is
/// refused at the edge, as the DDS shell refuses an orientation that gives
/// no pitch, and said: on the ramp every command is then the clean run's
/// (the last good grade stands and ages); taken, it was fresh, and the
/// control step read it as level ground, unsaid.
#[test]
fn a_grade_that_is_not_a_number_is_refused_wherever_it_comes_from() {
    let scn = scenario("ramp_10deg");
    let bench = || {
        let mut b = Bench::new(scripted_run(&config(), &scn, false));
        b.operator = Some(scn.setpoint_mps.at(0.0));
        // On the 10° ramp (the machine is on it from about 23 s to 48 s).
        b.run_for(Duration::from_secs(30));
        b
    };
    // terrain_pitch hung in both runs, so the bad grades are the only ones
    // that come (the real ones would overwrite them before each command).
    let mut clean = bench();
    let t0 = clean.now;
    clean.set.paused.push(Node::Pitch);
    clean.run_for(Duration::from_secs(5));
    let mut b = bench();
    b.set.paused.push(Node::Pitch);
    b.run_attacked(Duration::from_secs(5), |set: &mut NodeSet, now| {
        let s = forged_state(set, |_| {});
        let g = if now.as_millis() % 2 == 0 {
            f64::NAN
        } else {
            f64::INFINITY
        };
        set.controller.on_imu(Rx::at(now), s.stamp, Ok(g));
    });
    let commands = commands_since(&b, t0);
    assert!(commands.len() > 400, "{} commands in 5 s", commands.len());
    let clean = commands_since(&clean, t0);
    let first = commands.iter().zip(&clean).find(|(a, c)| a != c);
    assert!(
        first.is_none(),
        "the bad grades changed a command: {first:?}"
    );
    assert_eq!(commands.len(), clean.len());
    let said = b.logged(Node::Controller, LogLevel::Warn, "/imu refused: grade");
    assert!(!said.is_empty(), "not said: {:?}", b.lines);
    assert!(
        said.len() <= 6,
        "{} lines in 5 s, not rate limited",
        said.len()
    );
}

/// A second writer of `/power_optimizer/command` answering every state
/// with full stroke at 2000 rpm (before: a rogue optimiser command took the
/// machine to 5.3 m/s): the controller refuses it, every command is the
/// clean run's, and it names the writer; taken (`warn`), its full stroke
/// reaches the plant.
#[test]
fn a_second_optimizer_command_writer_is_refused_and_named() {
    let rpm2000 = 2000.0 * std::f64::consts::PI / 30.0;
    let attack = |set: &mut NodeSet, now: Duration| {
        if now.as_millis() % 10 == 1 {
            // For the next state, so it is there before the optimiser's answer.
            let next = forged_state(set, |_| {}).stamp.0 + 10_000_000;
            let c = DriveCommand {
                stamp: Stamp(next),
                stroke: 1.0,
                engine_speed_rad_s: rpm2000,
                service_brake_nm: 0.0,
            };
            set.controller.on_optimizer_command(rogue(now), Some(c));
        }
    };
    let (b, clean, t0) = attacked_and_clean(ForeignPublishers::Refuse, attack);
    let (w, _, _) = attacked_and_clean(ForeignPublishers::Warn, attack);
    let max_stroke = |x: &Bench| max_stroke_since(x, t0);
    eprintln!(
        "rogue optimiser commands: max stroke {:.3} (refuse) / {:.3} (clean) / {:.3} (warn)",
        max_stroke(&b),
        max_stroke(&clean),
        max_stroke(&w)
    );
    assert_eq!(
        commands_since(&b, t0),
        commands_since(&clean, t0),
        "the rogue changed a command"
    );
    foreign_reported(&b, Node::Controller, 1, LogLevel::Error, DiagLevel::Error);
    // Taken, every rogue answer makes a command of its own to the plant
    // (here the real one follows it within the period, so the plant's
    // speed hides it; over DDS the order is the network's).
    assert!(
        max_stroke(&w) > max_stroke(&clean) + 0.1,
        "taken, the rogue does not reach the plant: {} vs {}",
        max_stroke(&w),
        max_stroke(&clean)
    );
}

#[test]
fn forged_parameter_events_of_the_followed_controller_are_refused_until_its_writer_is_lost() {
    let mut core = wl_node_core::optimizer::OptimizerCore::new(cmd_vel_run(config()));
    let legit = SourceId(Some([0x11; 16]));
    let at = |ms: u64, source| Rx {
        now: Duration::from_millis(ms),
        source,
    };
    assert!(
        core.admit_guard_event(at(0, legit)),
        "the controller's announce"
    );
    assert!(!core.admit_guard_event(at(60_000, ROGUE)), "a forged event");
    assert!(core.admit_guard_event(at(60_001, legit)));
    let said: Vec<_> = core.outbox().drain().collect();
    let text = format!("{said:?}");
    assert!(
        text.contains("Error") && text.contains(&rogue_name()),
        "{text}"
    );
    // The controller goes (discovery reports its writer disposed) and a
    // new one announces itself.
    core.on_writer_lost(legit);
    let new = SourceId(Some([0x12; 16]));
    assert!(core.admit_guard_event(at(61_000, new)));
    assert!(!core.admit_guard_event(at(61_001, ROGUE)), "still refused");
}

#[test]
fn a_state_stamped_off_the_timeline_is_refused_and_control_carries_on() {
    // One state 9.9 s ahead from the plant's own writer (a bad clock).
    let run = |ahead_s: f64| {
        let mut c = config();
        for r in &mut c.ros {
            r.stamp_ahead_s = ahead_s;
        }
        let mut b = cruising(c, 2.0);
        let t0 = b.now;
        let mut sent = false;
        b.run_attacked(Duration::from_secs(3), |set, now| {
            if !sent && now.as_millis() % 10 == 1 {
                sent = true;
                let mut s = forged_state(set, |_| {});
                s.stamp = Stamp(s.stamp.0 + 9_900_000_000);
                let rx = Rx::at(now);
                set.optimizer.on_state(rx, s);
                set.controller.on_state(rx, s);
            }
        });
        let cmds = b.commands_since(t0);
        let gap = cmds
            .windows(2)
            .map(|p| p[1].0.saturating_sub(p[0].0))
            .max()
            .unwrap_or_default();
        (b, gap)
    };
    let (b, gap) = run(config().ros[2].stamp_ahead_s);
    let (_, gap_wide) = run(10.0);
    eprintln!(
        "9.9 s ahead: longest command gap {gap:?} (stamp_ahead_s 1), {gap_wide:?} (10 s, as before)"
    );
    assert!(gap <= ms(20), "a gap of {gap:?} in the commands");
    assert!(
        gap_wide >= ms(400),
        "the wide margin no longer jumps: {gap_wide:?}"
    );
    for node in [Node::Optimizer, Node::Controller] {
        assert!(
            !b.logged(node, LogLevel::Warn, "from the future").is_empty(),
            "{node:?} did not report it"
        );
    }
    assert!(
        b.worst(LogLevel::Error).is_empty(),
        "{:?}",
        b.worst(LogLevel::Error)
    );
}

#[test]
fn physically_impossible_states_are_refused_and_reported() {
    let l = config().plant.limits;
    let attack = |set: &mut NodeSet, now: Duration| {
        let k = now.as_millis();
        if k % 10 == 1 {
            let s = forged_state(set, |u| match (k / 10) % 3 {
                0 => u.engine_speed_rad_s = 1e9,
                1 => u.dp_pa = 1e15,
                _ => u.motor_speed_rad_s = [1e6; 4],
            });
            let rx = Rx::at(now);
            set.optimizer.on_state(rx, s);
            set.controller.on_state(rx, s);
        }
    };
    let (b, clean, t0) = attacked_and_clean(ForeignPublishers::Refuse, attack);
    assert_eq!(
        commands_since(&b, t0),
        commands_since(&clean, t0),
        "an impossible state was used"
    );
    for node in [Node::Optimizer, Node::Controller] {
        let w = b.logged(node, LogLevel::Warn, "beyond the machine");
        assert!(!w.is_empty() && w.len() <= 6, "{node:?}: {} WARNs", w.len());
    }
    // The shipped states are within the limits with room.
    let top = clean.set.plant.world().state().engine_speed_rad_s;
    assert!(top < l.engine_speed_max_rad_s / 1.2);
}

#[test]
fn the_plant_refuses_a_wild_yaw_rate_and_steers_no_faster_than_the_steering() {
    let c = config();
    let pc = c.plant.clone();
    let mut b = cruising(c.clone(), 2.0);
    let max_yaw = wl_node_core::plant::max_yaw_rate_rad_s(&c);
    // 200 bad yaw rates in 2 s (NaN, ±inf, 1e308) with a valid speed.
    for (i, w) in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e308]
        .iter()
        .cycle()
        .take(200)
        .enumerate()
    {
        let now = b.now;
        b.set.cmd_vel(
            now,
            Twist {
                speed_mps: 2.0,
                yaw_rate_rad_s: *w,
            },
            None,
        );
        b.run_for(ms(10));
        assert_eq!(
            b.set.plant.world().input().articulation_rad,
            0.0,
            "sample {i} steered"
        );
    }
    let warns = b.logged(Node::Plant, LogLevel::Warn, "angular.z");
    assert!(
        (1..=3).contains(&warns.len()),
        "{} WARNs for 200 samples",
        warns.len()
    );
    // The largest valid yaw rate: the articulation follows at the steering's rate.
    let t = b.now;
    b.operator = None;
    let mut max_rate = 0.0f64;
    let mut prev = 0.0;
    while b.now < t + Duration::from_secs(3) {
        let now = b.now;
        b.set.cmd_vel(
            now,
            Twist {
                speed_mps: 2.0,
                yaw_rate_rad_s: max_yaw,
            },
            None,
        );
        b.run_for(ms(10));
        // The plant steps a control period at a time.
        let a = b.set.plant.world().input().articulation_rad;
        max_rate = max_rate.max((a - prev).abs() / c.cruise.period_s);
        prev = a;
    }
    eprintln!(
        "articulation {:.1} deg after 3 s at the largest yaw rate {max_yaw:.3} rad/s; fastest {:.1} deg/s",
        prev.to_degrees(),
        max_rate.to_degrees()
    );
    assert!(max_rate <= pc.max_articulation_rate_rad_s * (1.0 + 1e-9) + 1e-9);
    assert!(prev > 0.0 && prev <= pc.max_articulation_rad + 1e-9);
}

/// The largest stroke step from the stroke in force before `t_kill` through
/// the first second of commands after `t_new`.
fn worst_restart_step(b: &Bench, t_kill: Duration, t_new: Duration) -> (f64, f64) {
    let old = b
        .cmds
        .iter()
        .rfind(|c| c.0 < t_kill)
        .expect("commands before the kill")
        .1
        .stroke;
    let new: Vec<_> = b.commands_since(t_new);
    assert!(new.len() > 90, "the new controller commands: {}", new.len());
    let first = new[0].1.stroke;
    let mut prev = old;
    let mut worst: f64 = 0.0;
    for n in new.iter().take(100) {
        worst = worst.max((n.1.stroke - prev).abs());
        prev = n.1.stroke;
    }
    (first - old, worst)
}

/// A controller killed and started again (`launch --respawn`) while the
/// machine cruises on the thesis's gains commands the stroke in force, and
/// goes on commanding it: the operator's `/cmd_vel` it hears before its
/// first state counts from that state (before: it was timed on no clock,
/// the deadman tripped at once and the new controller braked for its first
/// 50 ms, stroke steps up to 0.0153 and a swing from 0.736 to 0.677 and
/// 0.777 here; on DDS, where the next `/cmd_vel` comes later, steps of
/// 0.026-0.035 in tests/nodes.rs's respawn test); and when the operator's
/// first `/cmd_vel` reaches it only 300 ms after its first state (its
/// reader had not yet discovered the operator's writer), it holds the
/// speed it measured instead of braking towards 0 (before: steps up to
/// 0.031, the size of the DDS test's).
#[test]
fn a_restarted_controller_holds_the_stroke_in_force_until_the_operator_speaks() {
    let c = config();
    for silent_ms in [0, 300] {
        let mut b = cruising(c.clone(), 2.5);
        let t_kill = b.now;
        b.set.paused.push(Node::Controller);
        b.run_for(Duration::from_millis(500));
        b.set.controller = ControllerCore::new(cmd_vel_run(c.clone()));
        b.set.sources[Node::Controller as usize] = SourceId(Some([0xc2; 16]));
        b.set.paused.clear();
        let t_new = b.now;
        if silent_ms > 0 {
            // One /cmd_vel the old controller would have heard, then none
            // for `silent_ms` (the operator sends every 50 ms).
            b.operator = None;
            b.run_for(ms(silent_ms));
            b.operator = Some(2.5);
        }
        b.run_for(Duration::from_secs(3));
        let (first, worst) = worst_restart_step(&b, t_kill, t_new);
        eprintln!("operator silent {silent_ms} ms: first stroke off the one in force by {first:.5}, largest step in 1 s {worst:.5}");
        assert!(
            first.abs() < 1e-9,
            "{silent_ms} ms: first stroke jumps by {first}"
        );
        assert!(
            worst < 0.002,
            "{silent_ms} ms: stroke step {worst} in the first second"
        );
        assert!(
            (b.speed() - 2.5).abs() < 0.05,
            "{silent_ms} ms: {}",
            b.speed()
        );
    }
}

/// A plant restarted (t = 0, standstill) after its operator fell silent:
/// the deadman counts on the new clock and stops the machine there (before:
/// the last `/cmd_vel`, heard at plant time 15 s, held the deadman blind
/// until the new clock passed 15.5 s, and the new plant drove off to 2 m/s
/// with nobody commanding it).
#[test]
fn a_restarted_plant_is_not_driven_on_a_setpoint_from_before_it() {
    let c = config();
    let mut b = cruising(c.clone(), 2.0);
    b.operator = None;
    let t_new = b.replace_plant(Duration::from_secs(1), cmd_vel_run(c.clone()), 0x51);
    b.run_for(Duration::from_secs(5));
    let fastest = b
        .states
        .iter()
        .filter(|s| s.0 >= t_new)
        .fold(0.0f64, |m, s| m.max(s.2.abs()));
    // The controllers take the new timeline (their first command stamped
    // on it) once its stamps pass the refusal's window; until then the
    // controller's lost-state ramp from the old stroke reaches the new plant.
    let taken = b
        .commands_since(t_new)
        .into_iter()
        .find(|c| c.1.stamp.secs() < 5.0)
        .expect("the new timeline answered")
        .0;
    let g = &c.cruise.params.guard;
    let deadman_at = b
        .diags
        .iter()
        .find(|d| {
            d.0 > t_new
                && d.1 == Node::Controller
                && d.2.value("faults").is_some_and(|f| f.contains("deadman"))
        })
        .map(|d| d.0);
    let end = b.speed();
    eprintln!(
        "restarted plant, silent operator: timeline taken after {:?}, deadman reported after {:?}, fastest {fastest:.3} m/s, {end:.3} m/s after 5 s",
        taken - t_new,
        deadman_at.map(|t| t - t_new)
    );
    // Reports come every second: the deadman (0.5 s) on the first after it.
    assert!(
        deadman_at.is_some_and(|t| t <= taken + Duration::from_secs_f64(g.deadman_timeout_s + 1.0)),
        "no deadman on the new clock"
    );
    assert!(end < 0.1, "the new plant is driven on: {end} m/s");
}

/// The operator falls silent for `silent` (the deadman trips: the machine
/// brakes, the feedback saturates), then, if `respawn`, the controller is
/// killed and a new one started 0.5 s later; the operator speaks again as
/// the new one starts. The largest stroke step in the next second.
fn deadman_then(c: &MachineConfig, silent: Duration, respawn: bool) -> f64 {
    let mut b = cruising(c.clone(), 2.5);
    b.operator = None;
    b.run_for(silent);
    let t_kill = b.now;
    if respawn {
        b.set.paused.push(Node::Controller);
        b.run_for(ms(500));
        b.set.controller = ControllerCore::new(cmd_vel_run(c.clone()));
        b.set.sources[Node::Controller as usize] = SourceId(Some([0xc2; 16]));
        b.set.paused.clear();
    }
    let t_new = b.now;
    b.operator = Some(2.5);
    b.run_for(Duration::from_secs(3));
    let (first, worst) = worst_restart_step(&b, t_kill, t_new);
    if respawn {
        assert!(first.abs() < 0.001, "first stroke jumps by {first}");
    }
    worst
}

/// A controller respawned while the machine brakes (its predecessor's
/// deadman had tripped) takes up the machine's acceleration on its second
/// tick: it steps the stroke no more than the running controller does when
/// the operator speaks again (Table 4's gains step it by 0.03-0.05 then).
/// Before, its reference started at rest and the rate of error that left
/// stepped the stroke by 0.08-0.15 in its first 50 ms.
#[test]
fn a_controller_respawned_on_a_braking_machine_takes_up_its_acceleration() {
    let c = config();
    for silent in [ms(700), ms(1500)] {
        let running = deadman_then(&c, silent, false);
        let respawned = deadman_then(&c, silent, true);
        eprintln!(
            "deadman for {silent:?}, then the operator: largest stroke step {running:.4} (running controller), {respawned:.4} (respawned)"
        );
        assert!(
            respawned <= running,
            "{silent:?}: the respawned controller steps by {respawned}, the running one by {running}"
        );
    }
}

/// A message between the cores on its way (the links a loaded host delays).
#[derive(Debug, Clone)]
enum Transit {
    /// `/joint_states` to the optimiser.
    StateToOptimizer(StateSample),
    /// `/joint_states` (and `/odom`) to the controller.
    StateToController(StateSample, wl_node_core::plant::OdomSample),
    /// `/odom` to terrain_pitch.
    OdomToPitch(wl_node_core::plant::OdomSample),
    /// `/imu` to the controller.
    Imu(Stamp, f64),
    /// `/power_optimizer/command`.
    OptimizerCommand(DriveCommand),
    /// `/cruise_controller/command`.
    ControllerCommand(DriveCommand),
    /// `/cmd_vel` to one node.
    CmdVel(Node, Twist),
}

/// Which link a message takes (what a schedule delays).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Link {
    StateToOptimizer,
    StateToController,
    OdomToPitch,
    Imu,
    OptimizerCommand,
    ControllerCommand,
    CmdVel(Node),
}

impl Transit {
    fn link(&self) -> Link {
        match self {
            Transit::StateToOptimizer(_) => Link::StateToOptimizer,
            Transit::StateToController(..) => Link::StateToController,
            Transit::OdomToPitch(_) => Link::OdomToPitch,
            Transit::Imu(..) => Link::Imu,
            Transit::OptimizerCommand(_) => Link::OptimizerCommand,
            Transit::ControllerCommand(_) => Link::ControllerCommand,
            Transit::CmdVel(n, _) => Link::CmdVel(*n),
        }
    }
}

/// The four cores on a loaded host, on virtual time: every message between
/// them waits as long as `delay` says for its link and its number on that
/// link (a seeded schedule: the same every run), the plant's timer fires
/// when `plant_late` lets it (a descheduled process ticks late, then
/// catches up), and the operator's `/cmd_vel` comes every 100 ms (as
/// `ros2 topic pub --rate 10`), its setpoint given by the time.
struct LoadedBench {
    set: NodeSet,
    now: Duration,
    period: Duration,
    queue: Vec<(Duration, u64, Transit)>,
    sent: u64,
    counts: Vec<(Link, u64)>,
    #[allow(clippy::type_complexity)]
    delay: Box<dyn FnMut(Link, u64, Duration) -> Duration>,
    /// Plant timer ticks due and not yet fired.
    plant_due: u64,
    #[allow(clippy::type_complexity)]
    plant_late: Box<dyn FnMut(Duration) -> bool>,
    /// The controller's commands, with the terms of each.
    cmds: Vec<(Duration, DriveCommand, wl_sim::ControlTerms)>,
    terms: Vec<(f64, wl_sim::ControlTerms)>,
    lines: Vec<(Node, LogLevel, String)>,
}

impl LoadedBench {
    fn new(run: RunConfig) -> Self {
        let (set, period) = started(run);
        Self {
            set,
            now: Duration::ZERO,
            period,
            queue: Vec::new(),
            sent: 0,
            counts: Vec::new(),
            delay: Box::new(|_, _, _| Duration::ZERO),
            plant_due: 0,
            plant_late: Box::new(|_| false),
            cmds: Vec::new(),
            terms: Vec::new(),
            lines: Vec::new(),
        }
    }

    fn send(&mut self, m: Transit) {
        let link = m.link();
        let n = match self.counts.iter_mut().find(|c| c.0 == link) {
            Some(c) => {
                c.1 += 1;
                c.1
            }
            None => {
                self.counts.push((link, 0));
                0
            }
        };
        // A link delivers in order, as DDS does from one writer to one
        // reader: never before the message sent on it before.
        let after = self
            .queue
            .iter()
            .filter(|q| q.2.link() == link)
            .map(|q| q.0)
            .max()
            .unwrap_or_default();
        let delay = (self.delay)(link, n, self.now);
        if delay == Duration::MAX {
            return; // lost (a best-effort sample, or one a full queue dropped)
        }
        let at = (self.now + delay).max(after);
        self.sent += 1;
        self.queue.push((at, self.sent, m));
    }

    /// What the cores said, put on their links.
    fn collect(&mut self) {
        let said: Vec<_> = self.set.plant.outbox().drain().collect();
        for o in said {
            if let Out::Publish(PlantMsg::State { sample, odom, .. }) = o {
                self.send(Transit::StateToOptimizer(sample));
                self.send(Transit::OdomToPitch(odom));
                self.send(Transit::StateToController(sample, odom));
            }
        }
        let said: Vec<_> = self.set.pitch.outbox().drain().collect();
        for o in said {
            if let Out::Publish(wl_node_core::pitch::PitchMsg::Imu {
                stamp,
                grade_rad,
                yaw_rad,
                ..
            }) = o
            {
                // /imu's orientation, as the controller reads it.
                let g = wl_attitude::grade_read(grade_rad, yaw_rad);
                self.send(Transit::Imu(stamp, g));
            }
        }
        let said: Vec<_> = self.set.optimizer.outbox().drain().collect();
        for o in said {
            match o {
                Out::Publish(c) => self.send(Transit::OptimizerCommand(c)),
                Out::Log(l, t) => self.lines.push((Node::Optimizer, l, t)),
                Out::Diagnostic(_) => {}
            }
        }
        let said: Vec<_> = self.set.controller.outbox().drain().collect();
        for o in said {
            match o {
                Out::Publish(ControllerMsg::Command(c)) => {
                    let terms = self
                        .terms
                        .iter()
                        .rev()
                        .find(|t| (t.0 - c.stamp.secs()).abs() < 1e-9)
                        .map(|t| t.1)
                        .unwrap_or_default();
                    self.cmds.push((self.now, c, terms));
                    self.send(Transit::ControllerCommand(c));
                }
                Out::Publish(ControllerMsg::Terms(v)) => {
                    if let Some(t) = wl_sim::sample_codec::decode_terms(&v) {
                        self.terms.push(t);
                    }
                }
                Out::Log(l, t) => self.lines.push((Node::Controller, l, t)),
                Out::Diagnostic(_) => {}
            }
        }
    }

    fn deliver(&mut self, m: Transit) {
        let rx = Rx::at(self.now);
        let s = &mut self.set;
        match m {
            Transit::StateToOptimizer(x) => s.optimizer.on_state(rx, x),
            Transit::StateToController(x, odom) => {
                // /odom's orientation, as the nodes read it.
                if s.controller.reads_odom() {
                    let g = wl_attitude::grade_read(odom.grade_rad, odom.yaw_rad);
                    s.controller.on_odom(rx, odom.stamp, odom.speed_mps, g);
                }
                s.controller.on_state(rx, x);
            }
            Transit::OdomToPitch(o) => {
                let yaw = wl_attitude::heading_read(o.grade_rad, o.yaw_rad);
                s.pitch.on_odom(rx, o.stamp, o.speed_mps, yaw)
            }
            Transit::Imu(stamp, g) => s.controller.on_imu(rx, stamp, Ok(g)),
            Transit::OptimizerCommand(c) => s.controller.on_optimizer_command(rx, Some(c)),
            Transit::ControllerCommand(c) => s.plant.on_command(rx, Some(c)),
            Transit::CmdVel(n, tw) => match n {
                Node::Plant => s.plant.on_cmd_vel(rx, tw, None),
                Node::Optimizer => s.optimizer.on_cmd_vel(rx, tw, None),
                Node::Controller => s.controller.on_cmd_vel(rx, tw, None),
                Node::Pitch => {}
            },
        }
        self.collect();
    }

    /// Runs on for `d` with the operator's setpoint `operator(t)` (node time).
    fn run_for(&mut self, d: Duration, operator: &dyn Fn(Duration) -> f64) {
        let end = self.now + d;
        while self.now < end {
            let n = self.now.as_millis() as u64;
            if n.is_multiple_of(100) {
                let tw = tw(operator(self.now));
                for node in [Node::Plant, Node::Optimizer, Node::Controller] {
                    self.send(Transit::CmdVel(node, tw));
                }
            }
            if self.now.as_nanos().is_multiple_of(self.period.as_nanos()) {
                self.plant_due += 1;
                self.set.controller.on_tick(self.now);
                self.collect();
            }
            if self.plant_due > 0 && !(self.plant_late)(self.now) {
                // A late timer fires the ticks it missed at once.
                for _ in 0..std::mem::take(&mut self.plant_due) {
                    self.set.plant.on_tick(self.now);
                    self.collect();
                }
            }
            loop {
                self.queue.sort_by_key(|q| (q.0, q.1));
                match self.queue.first() {
                    Some(q) if q.0 <= self.now => {
                        let (_, _, m) = self.queue.remove(0);
                        self.deliver(m);
                    }
                    _ => break,
                }
            }
            self.now += ms(1);
        }
    }

    /// The largest change of the stroke command from one state's command
    /// to the next's, and where (the two commands and their terms).
    fn largest_stroke_step(&self) -> (f64, String) {
        let mut by_stamp: Vec<_> = self.cmds.clone();
        by_stamp.sort_by_key(|c| c.1.stamp.0);
        by_stamp
            .windows(2)
            .map(|w| {
                let step = (w[1].1.stroke - w[0].1.stroke).abs();
                (step, format!("{:?}\n -> {:?}", w[0], w[1]))
            })
            .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
    }
}

/// A small deterministic generator for the schedules (xorshift).
fn schedule_rng(seed: u64) -> impl FnMut() -> u64 {
    let mut x = seed.max(1);
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    }
}

/// The interop suite's shuttle (+1 m/s for 5 s, then -1 m/s, `/cmd_vel`
/// at 10 Hz; tuned gains) on a loaded host, in the message orders one
/// makes: the plant's state reaching the controller 2-5 ms after the
/// optimiser's answer to it, the plant's timer descheduled for 40 ms and
/// then firing its missed ticks at once (states bunched), `/cmd_vel` late
/// (one in five by 150-350 ms), one state in seven lost, and all together.
/// Each state gets its command, the machine reverses to -1 m/s, and no
/// consecutive commands differ by more than 0.01 over the largest step in
/// order. Before, a command whose state had not come yet was answered at
/// once with the newest state there (in a bunch, five commands from one old
/// state, and the next real state brought five periods of speed change into
/// one tick of the derivative: 0.26), and a lost state's stand-in counted
/// as fresh (0.15); the live runs showed 0.33-0.40 (docs/node-cores.md).
#[test]
fn a_direction_change_on_a_loaded_host_moves_the_stroke_no_faster_than_in_order() {
    let shuttle = |t: Duration| {
        if t < Duration::from_secs(5) {
            1.0
        } else {
            -1.0
        }
    };
    let mut steps = Vec::new();
    for case in [
        "in order",
        "state after the optimiser's answer",
        "states bunched",
        "states bunched and after the answer",
        "cmd_vel late",
        "one state in 7 lost",
        "all",
    ] {
        let mut b = LoadedBench::new(cmd_vel_run(tuned()));
        let mut r = schedule_rng(7);
        let late_state = case.contains("after the answer") || case == "all";
        let late_cmd_vel = case == "cmd_vel late" || case == "all";
        let lost = case.contains("lost") || case == "all";
        b.delay = Box::new(move |link, n, _| match link {
            Link::StateToController if lost && n % 7 == 3 => Duration::MAX,
            Link::StateToController if late_state => ms(2 + r() % 4),
            Link::CmdVel(_) if late_cmd_vel && r().is_multiple_of(5) => ms(150 + r() % 200),
            _ => Duration::ZERO,
        });
        if case.contains("bunched") || case == "all" {
            b.plant_late = Box::new(|now| now.as_millis() % 700 < 40);
        }
        b.run_for(Duration::from_secs(12), &shuttle);
        let (step, at) = b.largest_stroke_step();
        eprintln!("{case}: largest stroke step {step:.3}\n{at}");
        // Every state is answered (a lost one with the newest state there).
        let states = b.set.plant.world().time_s() / b.period.as_secs_f64();
        assert!(
            b.cmds.len() as f64 >= states - 2.0,
            "{case}: {} commands for {states} states",
            b.cmds.len()
        );
        let v = b.set.plant.world().state().speed_mps;
        assert!((v + 1.0).abs() < 0.03, "{case}: {v} m/s at the end");
        let errors: Vec<_> = b.lines.iter().filter(|l| l.1 <= LogLevel::Error).collect();
        assert!(errors.is_empty(), "{case}: {errors:?}");
        steps.push((case, step));
    }
    let in_order = steps[0].1;
    for (case, step) in &steps {
        assert!(
            *step <= in_order + 0.01,
            "{case}: a stroke step of {step:.3} (in order {in_order:.3}): {steps:?}"
        );
    }
}
