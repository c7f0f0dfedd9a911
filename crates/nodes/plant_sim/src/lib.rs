//! `plant_sim`: the world. Steps [`wl_sim::World`] (the plant on the
//! scenario's terrain) in real time and publishes its state.
//!
//! - Every control period (100 Hz, wall clock) it steps the world to the
//!   tick's time and publishes `/joint_states`, `/odom` and the recorded
//!   samples on `/plant_sim/sample`.
//! - When a command arrives on `/cruise_controller/command` it first steps
//!   the world up to *now* with the old command, then puts the new one in
//!   force: the actuation delay is the real latency of the node set,
//!   rounded up to the plant step (1 ms). It measures that latency (from
//!   publishing the state to receiving the command that answers it).
//! - The true pitch comes from the terrain (the world); `terrain_pitch`
//!   publishes what an IMU would measure, which the controller uses.
//! - `/cmd_vel` `angular.z` steers (yaw rate → articulation).
//!
//! With a scenario it ends at the scenario's duration; with
//! `--wait-for-graph` it holds the world at t = 0 until its peers match.
//!
//! On the wall clock, no command for the controller's `guard.state_timeout_s`
//! (a dead or restarting controller) is reported: ERROR on `/diagnostics`
//! and `/rosout` while the last command stays in force, WARN with the gap's
//! length when commands come again (docs/safety.md).
//!
//! It publishes the world's time on `/clock` before each state. With the
//! `lockstep` parameter there is no wall clock: it publishes the state at
//! t_k, waits for the command answering exactly that state, puts it in force
//! and steps one control period, then publishes t_k+1 — the batch
//! simulator's order (observe, command, step), so a run goes as fast as the
//! node set answers and its result does not depend on load.

use anyhow::{Context as _, Result};
use futures::StreamExt;
use std::collections::VecDeque;
use std::time::{Duration, Instant};
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::nav_msgs::Odometry;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
use wl_node::params::ParamServer;
use wl_node::{convert, publish, NodeArgs, Ros, Setup};
use wl_sim::record::encode_sample;
use wl_sim::{Command, ControlTerms, World};

/// Latencies (state published → command received), in microseconds.
#[derive(Debug, Default, Clone)]
pub struct Latencies {
    us: Vec<u64>,
}

impl Latencies {
    /// One more.
    pub fn add(&mut self, d: Duration) {
        self.us.push(d.as_micros().min(u128::from(u64::MAX)) as u64);
    }
    /// How many.
    pub fn len(&self) -> usize {
        self.us.len()
    }
    /// None yet.
    pub fn is_empty(&self) -> bool {
        self.us.is_empty()
    }
    /// The `q` quantile (0..=1), nearest rank, in µs.
    pub fn quantile(&self, q: f64) -> Option<u64> {
        let mut v = self.us.clone();
        v.sort_unstable();
        let n = v.len();
        (n > 0).then(|| v[((q * n as f64).ceil() as usize).clamp(1, n) - 1])
    }
    /// All of them, in arrival order.
    pub fn values(&self) -> &[u64] {
        &self.us
    }
}

/// The state topics, published together.
struct StatePubs {
    clock: ros2_client::Publisher<Clock>,
    odom: ros2_client::Publisher<Odometry>,
    js: ros2_client::Publisher<JointState>,
    sample: ros2_client::Publisher<Float64MultiArray>,
    sim_time: bool,
}

impl StatePubs {
    /// `/clock`, then `/odom` (terrain_pitch turns it into /imu while the
    /// optimiser works on /joint_states), `/joint_states`, and the samples
    /// recorded since the last call.
    async fn publish(&self, world: &mut World) {
        let t = world.time_s();
        if self.sim_time {
            wl_node::logging::set_sim_time((t * 1e9).round() as i64);
        }
        let clock = Clock {
            clock: convert::stamp(t),
        };
        publish(&self.clock, clock, &topics::CLOCK).await;
        publish(&self.odom, convert::odometry(world), &topics::ODOM).await;
        publish(
            &self.js,
            convert::joint_states(world),
            &topics::JOINT_STATES,
        )
        .await;
        for r in world.take_recorded() {
            let v = encode_sample(&r.sample, r.command_stamp_s);
            publish(
                &self.sample,
                convert::array("sample", v),
                &topics::PLANT_SAMPLE,
            )
            .await;
        }
    }
}

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = Setup::load(nodes::PLANT_SIM, &args)?;
    let period = setup.period_s();
    let pc = &setup.config.plant;
    let mut world = World::new(setup.scenario.clone(), pc.plant.clone(), pc.step_s)
        .with_max_articulation(pc.max_articulation_rad);
    let duration = if setup.scripted {
        setup.scenario.duration_s
    } else {
        f64::INFINITY
    };

    let lockstep = setup.node_ros().lockstep;
    let dt = pc.step_s;
    let ctrl_every = ((period / dt).round() as u64).max(1);
    let n_steps = if setup.scripted {
        (duration / dt).round() as u64
    } else {
        u64::MAX
    };

    let mut ros = Ros::for_setup(&setup)?;
    let pubs = StatePubs {
        clock: ros.publisher::<Clock>(&topics::CLOCK)?,
        odom: ros.publisher::<Odometry>(&topics::ODOM)?,
        js: ros.publisher::<JointState>(&topics::JOINT_STATES)?,
        sample: ros.publisher::<Float64MultiArray>(&topics::PLANT_SAMPLE)?,
        sim_time: setup.node_ros().use_sim_time,
    };
    let diag_pub = ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?;
    let cmd_sub = ros.subscription::<JointState>(&topics::CRUISE_COMMAND)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let mut params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    log::info!(
        "up on domain {}: {} model, step {} s, {} Hz{}, {}",
        ros.domain,
        match pc.plant.model {
            wl_model::VehicleModel::Simplified => "simplified",
            wl_model::VehicleModel::Elaborated => "elaborated",
        },
        pc.step_s,
        1.0 / period,
        if lockstep { " in lockstep" } else { "" },
        if setup.scripted {
            format!("scenario {} ({} s)", setup.scenario.name, duration)
        } else {
            "level ground, driven by /cmd_vel".into()
        }
    );

    if args.app.wait_for_graph {
        let node = ros.node()?;
        let (js_pub, odom_pub, sample_pub) = (&pubs.js, &pubs.odom, &pubs.sample);
        let ready = ros
            .wait_until(Duration::from_secs(60), |n| {
                js_pub.get_subscription_count(n) >= 2
                    && odom_pub.get_subscription_count(n) >= 1
                    && sample_pub.get_subscription_count(n) >= 1
                    && cmd_sub.get_publisher_count(n) >= 1
                    && vel_sub.get_publisher_count(n) >= 1
            })
            .await?;
        if !ready {
            anyhow::bail!(
                "the node set did not come up within 60 s (joint_states readers {}, odom readers {}, sample readers {}, command writers {}, cmd_vel writers {})",
                js_pub.get_subscription_count(node),
                odom_pub.get_subscription_count(node),
                sample_pub.get_subscription_count(node),
                cmd_sub.get_publisher_count(node),
                vel_sub.get_publisher_count(node)
            );
        }
        // Let the other nodes finish matching each other.
        tokio::time::sleep(Duration::from_millis(500)).await;
        log::info!("graph ready; starting the clock");
    }

    let mut cmd_stream = Box::pin(cmd_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut tick = tokio::time::interval(Duration::from_secs_f64(period));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    let start = Instant::now();
    let mut k: u64 = 0;
    // When each state was published, to measure the loop's latency.
    let mut sent: VecDeque<(f64, Instant)> = VecDeque::new();
    let mut lat = Latencies::default();
    let (mut late, mut unmatched, mut bad) = (0u64, 0u64, 0u64);
    let mut finished = false;
    let mut lockstep_start: Option<Instant> = None;
    // Lockstep: the command answering the state out now, and in a replay
    // the operator's messages (docs: `lockstep_operator`).
    let mut held: Option<Command> = None;
    let mut paired = setup.paired_operator();
    // Health once a second of the world's time would stall with it; the
    // diagnostics go by the wall clock.
    let mut diag_tick = tokio::time::interval(Duration::from_secs(1));
    let mut link = CommandLink::new(setup.config.cruise.params.guard.state_timeout_s);

    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            m = cmd_stream.next() => match m {
                Some(Ok((js, _))) => {
                    let Some((stamp, stroke, engine)) = convert::parse_command(&js) else {
                        bad += 1;
                        continue;
                    };
                    let now = Instant::now();
                    link.arrived(now);
                    match sent.iter().position(|(s, _)| convert::same_stamp(*s, stamp)) {
                        Some(i) => {
                            lat.add(now - sent[i].1);
                            if i + 1 < sent.len() { late += 1; }
                        }
                        None => unmatched += 1,
                    }
                    if finished { continue; }
                    let cmd = Command { engine_speed_rad_s: engine, stroke, terms: ControlTerms::default() };
                    if lockstep {
                        // Only the answer to the state out now moves the world.
                        if convert::same_stamp(stamp, world.time_s()) { held = Some(cmd); }
                    } else {
                        // Step to now (not beyond the next tick) with the old command.
                        let next_tick = k as f64 * period;
                        let t_now = (now - start).as_secs_f64().min(next_tick).min(duration);
                        world.advance_to(t_now);
                        world.set_command(cmd, stamp);
                    }
                }
                Some(Err(e)) => { bad += 1; log::warn!("bad {} sample: {e}", topics::CRUISE_COMMAND.name); }
                None => break,
            },
            m = vel_stream.next() => match m {
                Some(Ok((tw, info))) => {
                    if let Some(p) = paired.as_mut() {
                        p.push(tw, info.source_timestamp().map(|t| t.to_nanos()));
                    } else if setup.scripted {
                        world.set_yaw_rate(tw.angular.z);
                    } else {
                        world.set_operator(tw.linear.x, tw.angular.z);
                    }
                }
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::CMD_VEL.name),
                None => break,
            },
            req = params.next() => {
                if let Some(c) = params.handle(req, convert::stamp(world.time_s())).await {
                    world = world.clone().with_max_articulation(c.plant.max_articulation_rad);
                }
            }
            _ = diag_tick.tick() => {
                let d = diagnostics(&world, &lat, late, unmatched, bad, link.report());
                publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
            }
            _ = tick.tick(), if !lockstep || k == 0 => {
                if finished { continue; }
                if lockstep {
                    // The first state; each command moves the world on from here.
                    k = 1;
                    lockstep_start = Some(Instant::now());
                    pubs.publish(&mut world).await;
                    sent.push_back((world.time_s(), Instant::now()));
                    continue;
                }
                // Reported at once, not only with the next second's health.
                if link.check(Instant::now()) {
                    let d = diagnostics(&world, &lat, late, unmatched, bad, link.report());
                    publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
                }
                let t = (k as f64 * period).min(duration);
                world.advance_to(t);
                k += 1;
                pubs.publish(&mut world).await;
                sent.push_back((world.time_s(), Instant::now()));
                if sent.len() > 16 { sent.pop_front(); }
                if world.time_s() >= duration - 1e-9 {
                    finished = true;
                    log::info!("scenario {} finished at {:.2} s", setup.scenario.name, world.time_s());
                }
            }
        }
        // Lockstep: the command for the state out now (and, in a replay, the
        // operator's message for it) moves the world one control period.
        if let Some(cmd) = held {
            let t = world.time_s();
            let operator_ready = match paired.as_mut() {
                Some(p) => match p.for_state(t) {
                    Some(tw) => {
                        world.set_operator(tw.linear.x, tw.angular.z);
                        true
                    }
                    None => false,
                },
                None => true,
            };
            if operator_ready {
                held = None;
                world.set_command(cmd, t);
                for _ in 0..ctrl_every {
                    if world.steps() >= n_steps {
                        break;
                    }
                    world.step_once();
                }
                k += 1;
                finished = world.steps() >= n_steps;
                pubs.publish(&mut world).await;
                sent.push_back((world.time_s(), Instant::now()));
                if sent.len() > 16 {
                    sent.pop_front();
                }
                if finished {
                    let wall = lockstep_start.map_or(0.0, |t0: Instant| t0.elapsed().as_secs_f64());
                    log::info!(
                        "scenario {} finished at {:.2} s; lockstep: {} periods in {wall:.3} s wall ({:.3} ms a period)",
                        setup.scenario.name,
                        world.time_s(),
                        k - 1,
                        1e3 * wall / (k - 1).max(1) as f64
                    );
                }
            }
        }
    }

    log::info!(
        "stopping at t = {:.2} s: {} commands, latency p50 {} µs, p99 {} µs, max {} µs; {late} late, {unmatched} unmatched, {bad} bad",
        world.time_s(),
        lat.len(),
        lat.quantile(0.5).unwrap_or(0),
        lat.quantile(0.99).unwrap_or(0),
        lat.quantile(1.0).unwrap_or(0),
    );
    if let Some(path) = &args.app.latency_out {
        let text: String = lat.values().iter().map(|v| format!("{v}\n")).collect();
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    drop((cmd_stream, vel_stream));
    drop((cmd_sub, vel_sub));
    drop((pubs, diag_pub));
    params.close();
    ros.shutdown().await;
    Ok(())
}

/// Whether the controller's commands keep coming (wall clock).
struct CommandLink {
    timeout: Duration,
    last: Option<Instant>,
    /// Since when none has come (flagged).
    lost_since: Option<Instant>,
    /// A gap that ended since the last report: its length.
    ended_gap_s: Option<f64>,
}

impl CommandLink {
    fn new(timeout_s: f64) -> Self {
        Self {
            timeout: Duration::from_secs_f64(timeout_s.max(0.0)),
            last: None,
            lost_since: None,
            ended_gap_s: None,
        }
    }

    /// A command arrived at `now`.
    fn arrived(&mut self, now: Instant) {
        if let Some(since) = self.lost_since.take() {
            let gap = self.last.map_or(now - since, |l| now - l).as_secs_f64();
            log::warn!(
                "commands on {} again after {gap:.2} s without one",
                topics::CRUISE_COMMAND.name
            );
            self.ended_gap_s = Some(gap);
        }
        self.last = Some(now);
    }

    /// Flags the loss once no command came for the timeout (only once one
    /// has: before the controller is up there is nothing to miss); true
    /// when it just did.
    fn check(&mut self, now: Instant) -> bool {
        if let Some(l) = self.last.filter(|_| self.lost_since.is_none()) {
            if now - l > self.timeout {
                self.lost_since = Some(l);
                log::error!(
                    "no command on {} for {:.2} s: the last one stays in force",
                    topics::CRUISE_COMMAND.name,
                    (now - l).as_secs_f64()
                );
                return true;
            }
        }
        false
    }

    /// The link's part of the diagnostics: level and message, if not fine.
    fn report(&mut self) -> Option<(u8, String)> {
        if let (Some(l), Some(_)) = (self.last, self.lost_since) {
            return Some((
                DiagnosticStatus::ERROR,
                format!(
                    "commands stopped: none for {:.1} s, the last one in force",
                    l.elapsed().as_secs_f64()
                ),
            ));
        }
        self.ended_gap_s.take().map(|g| {
            (
                DiagnosticStatus::WARN,
                format!("commands resumed after a {g:.2} s gap"),
            )
        })
    }
}

fn diagnostics(
    w: &World,
    lat: &Latencies,
    late: u64,
    unmatched: u64,
    bad: u64,
    link: Option<(u8, String)>,
) -> DiagnosticArray {
    let o = w.output();
    let x = w.state();
    let (level, msg) = if x.engine_stalled {
        (DiagnosticStatus::ERROR, "engine stalled".to_string())
    } else if let Some(l) = link {
        l
    } else if o.relief_open {
        (DiagnosticStatus::WARN, "relief valve open".into())
    } else {
        (DiagnosticStatus::OK, "running".into())
    };
    convert::diagnostics(
        w.time_s(),
        nodes::PLANT_SIM,
        level,
        msg,
        vec![
            KeyValue::new("t_s", w.time_s()),
            KeyValue::new("speed_mps", x.speed_mps),
            KeyValue::new("distance_m", x.distance_m),
            KeyValue::new("dp_pa", o.dp_pa),
            KeyValue::new("p_a_pa", x.p_a_pa),
            KeyValue::new("p_b_pa", x.p_b_pa),
            KeyValue::new("engine_power_w", o.engine_power_w),
            KeyValue::new("engine_energy_j", w.engine_energy_j()),
            KeyValue::new("relief_open", o.relief_open),
            KeyValue::new("commands", lat.len()),
            KeyValue::new("latency_p50_us", lat.quantile(0.5).unwrap_or(0)),
            KeyValue::new("latency_p99_us", lat.quantile(0.99).unwrap_or(0)),
            KeyValue::new("latency_max_us", lat.quantile(1.0).unwrap_or(0)),
            KeyValue::new("late_commands", late),
            KeyValue::new("unmatched_commands", unmatched),
            KeyValue::new("bad_commands", bad),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut l = Latencies::default();
        assert_eq!(l.quantile(0.5), None);
        for us in 1..=100 {
            l.add(Duration::from_micros(us));
        }
        assert_eq!(l.quantile(0.5), Some(50));
        assert_eq!(l.quantile(0.99), Some(99));
        assert_eq!(l.quantile(1.0), Some(100));
        assert_eq!(l.quantile(0.0), Some(1));
    }
}
