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

use anyhow::{Context as _, Result};
use futures::StreamExt;
use std::collections::VecDeque;
use std::time::{Duration, Instant};
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::nav_msgs::Odometry;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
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

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = Setup::load(&args)?;
    let period = setup.period_s();
    let pc = &setup.config.plant;
    let mut world = World::new(setup.scenario.clone(), pc.plant.clone(), pc.step_s)
        .with_max_articulation(pc.max_articulation_rad);
    let duration = if setup.scripted {
        setup.scenario.duration_s
    } else {
        f64::INFINITY
    };

    let mut ros = Ros::new(nodes::PLANT_SIM)?;
    let js_pub = ros.publisher::<JointState>(&topics::JOINT_STATES)?;
    let odom_pub = ros.publisher::<Odometry>(&topics::ODOM)?;
    let sample_pub = ros.publisher::<Float64MultiArray>(&topics::PLANT_SAMPLE)?;
    let diag_pub = ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?;
    let cmd_sub = ros.subscription::<JointState>(&topics::CRUISE_COMMAND)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    ros.spin()?;
    log::info!(
        "up on domain {}: {} model, step {} s, {} Hz, {}",
        ros.domain,
        match pc.plant.model {
            wl_model::VehicleModel::Simplified => "simplified",
            wl_model::VehicleModel::Elaborated => "elaborated",
        },
        pc.step_s,
        1.0 / period,
        if setup.scripted {
            format!("scenario {} ({} s)", setup.scenario.name, duration)
        } else {
            "level ground, driven by /cmd_vel".into()
        }
    );

    if args.wait_for_graph {
        let node = ros.node()?;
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
    let diag_every = (1.0 / period).round().max(1.0) as u64;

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
                    match sent.iter().position(|(s, _)| convert::same_stamp(*s, stamp)) {
                        Some(i) => {
                            lat.add(now - sent[i].1);
                            if i + 1 < sent.len() { late += 1; }
                        }
                        None => unmatched += 1,
                    }
                    if finished { continue; }
                    // Step to now (not beyond the next tick) with the old command.
                    let next_tick = k as f64 * period;
                    let t_now = (now - start).as_secs_f64().min(next_tick).min(duration);
                    world.advance_to(t_now);
                    world.set_command(
                        Command { engine_speed_rad_s: engine, stroke, terms: ControlTerms::default() },
                        stamp,
                    );
                }
                Some(Err(e)) => { bad += 1; log::warn!("bad {} sample: {e}", topics::CRUISE_COMMAND.name); }
                None => break,
            },
            m = vel_stream.next() => match m {
                Some(Ok((tw, _))) => {
                    if setup.scripted {
                        world.set_yaw_rate(tw.angular.z);
                    } else {
                        world.set_operator(tw.linear.x, tw.angular.z);
                    }
                }
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::CMD_VEL.name),
                None => break,
            },
            _ = tick.tick() => {
                if finished { continue; }
                let t = (k as f64 * period).min(duration);
                world.advance_to(t);
                k += 1;
                // Odometry first: terrain_pitch turns it into /imu while the
                // optimiser works on /joint_states.
                publish(&odom_pub, convert::odometry(&world), &topics::ODOM).await;
                publish(&js_pub, convert::joint_states(&world), &topics::JOINT_STATES).await;
                sent.push_back((world.time_s(), Instant::now()));
                if sent.len() > 16 { sent.pop_front(); }
                for r in world.take_recorded() {
                    let v = encode_sample(&r.sample, r.command_stamp_s);
                    publish(&sample_pub, convert::array("sample", v), &topics::PLANT_SAMPLE).await;
                }
                if k.is_multiple_of(diag_every) {
                    let d = diagnostics(&world, &lat, late, unmatched, bad);
                    publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
                }
                if world.time_s() >= duration - 1e-9 {
                    finished = true;
                    log::info!("scenario {} finished at {:.2} s", setup.scenario.name, world.time_s());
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
    if let Some(path) = &args.latency_out {
        let text: String = lat.values().iter().map(|v| format!("{v}\n")).collect();
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    drop((cmd_stream, vel_stream));
    drop((cmd_sub, vel_sub));
    drop((js_pub, odom_pub, sample_pub, diag_pub));
    ros.shutdown().await;
    Ok(())
}

fn diagnostics(w: &World, lat: &Latencies, late: u64, unmatched: u64, bad: u64) -> DiagnosticArray {
    let o = w.output();
    let x = w.state();
    let (level, msg) = if x.engine_stalled {
        (DiagnosticStatus::ERROR, "engine stalled")
    } else if o.relief_open {
        (DiagnosticStatus::WARN, "relief valve open")
    } else {
        (DiagnosticStatus::OK, "running")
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
