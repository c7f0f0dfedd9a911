//! `cruise_controller`: the gain-scheduled PID with pitch feed-forward as a
//! node. For every optimiser command it runs [`wl_sim::CruiseHalf`] on the
//! `/joint_states` sample that command answers (matched by stamp), the
//! latest `/imu` grade and `/cmd_vel` setpoint, and publishes the stroke
//! and engine speed on `/cruise_controller/command` (stamped with the same
//! state) and its P/I/D/FF terms on `/cruise_controller/terms`.
//!
//! In mode `predictive` (only) it subscribes to the latched
//! `/terrain_ahead` path, the look-ahead's map, and to `/odom`, whose speed
//! it integrates to the path position as `terrain_pitch` does; until both
//! have arrived it runs as `feedback_ff`. The other modes leave both alone:
//! handling 100 Hz `/odom` besides the commands adds jitter to the command
//! stream for nothing.
//!
//! On the wall clock (not in lockstep) a watchdog stands in for a lost
//! plant: when no command has gone out for `guard.state_timeout_s` it ticks every
//! period without a state ([`wl_sim::CruiseHalf::step_without_state`]),
//! which holds the stroke, then ramps it to the guard's safe stroke, and
//! reports `state_lost` (docs/safety.md). It keeps the monotonic wall
//! clock even under `use_sim_time`: the plant's `/clock` stops with it.

use anyhow::Result;
use futures::StreamExt;
use std::collections::VecDeque;
use std::time::Duration;
use wl_control::{Fault, Faults, SetpointGuard};
use wl_msgs::diagnostic_msgs::{DiagnosticArray, KeyValue};
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::sensor_msgs::{Imu, JointState};
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
use wl_node::guard::{fault_report, grade_checked, StampCheck, Throttle};
use wl_node::next_or_pending;
use wl_node::params::ParamServer;
use wl_node::{convert, operator_input, publish, LockstepSetpoint, NodeArgs, Ros, Setup};
use wl_sim::imu::Odometer;
use wl_sim::record::encode_terms;
use wl_sim::{CruiseHalf, FaultInjector, Mode};

/// How many recent `/joint_states` samples are kept to find the one a
/// command answers.
const KEEP: usize = 16;

/// A watchdog tick this many control periods late means this node itself
/// was stalled: what arrived meanwhile is read before any state is taken
/// for lost.
const WATCHDOG_PERIODS: f64 = 5.0;

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = Setup::load(nodes::CRUISE_CONTROLLER, &args)?;
    let c = &setup.config;
    let mut half = CruiseHalf::new(
        setup.mode,
        &c.plant.plant,
        &c.optimizer.params,
        &c.cruise.params,
        c.cruise.period_s,
    );

    let mut ros = Ros::for_setup(&setup)?;
    let cmd_pub = ros.publisher::<JointState>(&topics::CRUISE_COMMAND)?;
    let terms_pub = ros.publisher::<Float64MultiArray>(&topics::CRUISE_TERMS)?;
    let diag_pub = ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?;
    let opt_sub = ros.subscription::<JointState>(&topics::OPTIMIZER_COMMAND)?;
    let js_sub = ros.subscription::<JointState>(&topics::JOINT_STATES)?;
    let imu_sub = ros.subscription::<Imu>(&topics::IMU)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let predictive = half.mode() == Mode::Predictive;
    let lockstep = setup.node_ros().lockstep;
    // In lockstep the pitch is the plant's own (the /odom of the same
    // state), as the batch simulator feeds the true pitch.
    let path_sub = if predictive {
        Some(ros.subscription::<Path>(&topics::TERRAIN_AHEAD)?)
    } else {
        None
    };
    let odom_sub = if predictive || lockstep {
        Some(ros.subscription::<Odometry>(&topics::ODOM)?)
    } else {
        None
    };
    let mut diag = wl_node::clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let mut params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    log::info!(
        "up on domain {}: mode {}, period {} s{}",
        ros.domain,
        half.mode().name(),
        c.cruise.period_s,
        if lockstep { ", lockstep" } else { "" }
    );

    let mut opt_stream = Box::pin(opt_sub.async_stream());
    let mut js_stream = Box::pin(js_sub.async_stream());
    let mut imu_stream = Box::pin(imu_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let mut path_stream = path_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut odom_stream = odom_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut odometer = Odometer::default();
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut states: VecDeque<JointState> = VecDeque::new();
    let mut grades: VecDeque<(f64, f64)> = VecDeque::new();
    let mut pending: VecDeque<(f64, f64, f64)> = VecDeque::new();
    let (mut grade, mut imu_seen) = (0.0, false);
    let (mut ticks, mut unmatched, mut bad) = (0u64, 0u64, 0u64);
    let mut last: Option<(f64, wl_sim::Command)> = None;
    // The guards (docs/safety.md) keep time by the plant's state stamps,
    // as the batch simulator does.
    let mut g = c.cruise.params.guard.clone();
    let mut setpoint = SetpointGuard::default();
    let mut paired = setup.paired_operator();
    let mut injector = FaultInjector::new(&setup.scenario.faults);
    let (mut now, mut imu_at) = (0.0f64, None::<f64>);
    let mut seen = Faults::default();
    let mut js_stamps = StampCheck::new(1.0, 10.0, 50);
    // The wall-clock watchdog (not in lockstep, where the plant waits for
    // this node): no tick for `grace` and the controller runs periods
    // without a state (docs/safety.md, "plant state lost").
    let grace = Duration::from_secs_f64(WATCHDOG_PERIODS * c.cruise.period_s);
    let mut watchdog = tokio::time::interval(Duration::from_secs_f64(c.cruise.period_s));
    watchdog.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut last_tick: Option<(std::time::Instant, f64)> = None;
    let (mut blind, mut blind_ticks, mut report) = (false, 0u64, false);
    let (mut warn_setpoint, mut warn_input) = (
        Throttle::new(Duration::from_secs(1)),
        Throttle::new(Duration::from_secs(1)),
    );

    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            m = vel_stream.next() => match m {
                Some(Ok((tw, info))) => match paired.as_mut() {
                    Some(p) => p.push(tw, info.source_timestamp().map(|t| t.to_nanos())),
                    // In lockstep the scenario is the only operator.
                    None if setup.scenario_operates() => {}
                    None => if let Err(e) = setpoint.receive(&g, tw.linear.x, now) {
                        warn_setpoint.warn(&format!("{} refused: {e}; the last valid setpoint stands", topics::CMD_VEL.name));
                    },
                },
                Some(Err(e)) => warn_input.warn(&format!("bad {} sample: {e}", topics::CMD_VEL.name)),
                None => break,
            },
            m = imu_stream.next() => match m {
                Some(Ok((imu, _))) => {
                    let stamp = convert::secs(&imu.header);
                    let checked = grade_checked(&imu.orientation).and_then(|q| {
                        if !stamp.is_finite() || (ticks > 0 && (stamp - now).abs() > 1.0) {
                            Err(format!("stamp {stamp:.3} s is {:.3} s off the state's", stamp - now))
                        } else {
                            Ok(q)
                        }
                    });
                    match checked {
                        Ok(q) => { grade = q; imu_seen = true; imu_at = Some(now); }
                        Err(e) => { bad += 1; warn_input.warn(&format!("{} refused: {e}", topics::IMU.name)); }
                    }
                }
                Some(Err(e)) => warn_input.warn(&format!("bad {} sample: {e}", topics::IMU.name)),
                None => break,
            },
            m = next_or_pending(odom_stream.as_mut()) => match m {
                Some(Ok((odom, _))) => {
                    odometer.observe(convert::secs(&odom.header), odom.twist.twist.linear.x);
                    if lockstep {
                        grades.push_back((convert::secs(&odom.header), convert::grade(&odom.pose.pose.orientation)));
                        if grades.len() > KEEP { grades.pop_front(); }
                    }
                }
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::ODOM.name),
                None => break,
            },
            m = next_or_pending(path_stream.as_mut()) => match m {
                Some(Ok((path, _))) => {
                    let map = convert::terrain_profile(&path);
                    if map.is_none() {
                        log::warn!("{}: fewer than two increasing poses, map dropped", topics::TERRAIN_AHEAD.name);
                    }
                    half.set_map(map);
                }
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::TERRAIN_AHEAD.name),
                None => break,
            },
            m = js_stream.next() => match m {
                Some(Ok((js, _))) => match js_stamps.check(convert::secs(&js.header)) {
                    Ok(()) => {
                        // A stamp far back is a restarted plant's (the
                        // check took its new timeline): the clock goes with it.
                        // The old timeline's states must not stand in for it.
                        let t = convert::secs(&js.header);
                        if t < now - 1.0 {
                            states.clear();
                            now = t;
                        } else {
                            now = now.max(t);
                        }
                        states.push_back(js);
                        if states.len() > KEEP { states.pop_front(); }
                    }
                    Err(e) => { bad += 1; warn_input.warn(&format!("{} refused: {e}", topics::JOINT_STATES.name)); }
                },
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::JOINT_STATES.name),
                None => break,
            },
            m = opt_stream.next() => match m {
                Some(Ok((oc, _))) => {
                    let Some(cmd) = convert::parse_command(&oc) else {
                        bad += 1;
                        continue;
                    };
                    pending.push_back(cmd);
                    if pending.len() > KEEP { pending.pop_front(); unmatched += 1; }
                }
                Some(Err(e)) => { bad += 1; log::warn!("bad {} sample: {e}", topics::OPTIMIZER_COMMAND.name); }
                None => break,
            },
            req = params.next() => {
                let stamp = last.as_ref().map_or(0.0, |l| l.0);
                if let Some(c) = params.handle(req, convert::stamp(stamp)).await {
                    // At once and bumplessly, guard.* too (docs/safety.md).
                    half.set_params(&c.cruise.params);
                    g = c.cruise.params.guard.clone();
                    setpoint.retune(&g);
                }
            }
            _ = diag.tick() => report = true,
            due = watchdog.tick(), if !lockstep => {
                // This node itself stalled (a loaded host): what arrived
                // meanwhile may not be read yet, so look again next period.
                if due.elapsed() > grace { continue; }
                // No tick for a few periods: a period without a state, on
                // the plant's time as this node last saw it plus the wall
                // time since (the plant's /clock may be gone with it).
                // Only once the state counts as lost: until then the last
                // command stands at the plant as it is, and the command
                // stream stays the answers to states.
                let Some((at, t_tick)) = last_tick else { continue };
                let waited = at.elapsed();
                if waited.as_secs_f64() <= g.state_timeout_s { continue; }
                let t = t_tick + waited.as_secs_f64();
                let Some(cmd) = half.step_without_state(t) else { continue };
                seen = seen.union(half.faults());
                blind_ticks += 1;
                if half.faults().has(Fault::StateLost) && !blind {
                    blind = true;
                    report = true;
                    let missing = match states.back() {
                        Some(j) if convert::secs(&j.header) > t_tick + 1e-9 => topics::OPTIMIZER_COMMAND.name,
                        _ => topics::JOINT_STATES.name,
                    };
                    log::error!(
                        "state_lost: no {missing} for {:.2} s; stroke ramps from {:.3} to the safe stroke {} at {} /s",
                        waited.as_secs_f64(), last.as_ref().map_or(cmd.stroke, |l| l.1.stroke),
                        c.cruise.params.guard.safe_stroke, c.cruise.params.guard.safe_stroke_rate_per_s
                    );
                }
                let terms = convert::array("terms", encode_terms(t, &cmd.terms));
                publish(&terms_pub, terms, &topics::CRUISE_TERMS).await;
                let out = convert::command(t, cmd.stroke, cmd.engine_speed_rad_s);
                publish(&cmd_pub, out, &topics::CRUISE_COMMAND).await;
                last = Some((t, cmd));
            }
        }
        if std::mem::take(&mut report) {
            let extra = if !imu_seen && ticks > 0 {
                Some("no /imu yet: feed-forward on level ground")
            } else if bad > 0 || unmatched > 0 {
                Some("some inputs were missing or unmatched")
            } else {
                None
            };
            let (level, msg) = fault_report(seen, extra);
            let faults: Vec<&str> = seen.iter().map(|f| f.name()).collect();
            seen = Faults::default();
            let mut values = vec![
                KeyValue::new("ticks", ticks),
                KeyValue::new("unmatched_commands", unmatched),
                KeyValue::new("bad_samples", bad),
                KeyValue::new("setpoint_mps", setpoint.tick(&g, now)),
                KeyValue::new("setpoints_rejected", setpoint.rejected()),
                KeyValue::new("faults", faults.join(",")),
                KeyValue::new("grade_rad", grade),
                KeyValue::new("distance_m", odometer.distance_m()),
                KeyValue::new("map", half.map().is_some()),
                KeyValue::new("blind_ticks", blind_ticks),
            ];
            if let Some((_, c)) = &last {
                values.extend([
                    KeyValue::new("stroke", c.stroke),
                    KeyValue::new("reference_mps", c.terms.reference_mps),
                    KeyValue::new("gain_region", c.terms.region),
                ]);
            }
            let d = convert::diagnostics(
                last.as_ref().map_or(0.0, |l| l.0),
                nodes::CRUISE_CONTROLLER,
                level,
                &msg,
                values,
            );
            publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
        }
        // Answer the optimiser's commands in order, each with the state it
        // answers (and, in lockstep, that state's pitch) once they are here.
        while let Some(&(stamp, stroke, engine)) = pending.front() {
            let js = states
                .iter()
                .rev()
                .find(|j| convert::same_stamp(convert::secs(&j.header), stamp));
            let pitch = if lockstep {
                grades
                    .iter()
                    .rev()
                    .find(|g| convert::same_stamp(g.0, stamp))
                    .map(|g| g.1)
            } else {
                Some(grade)
            };
            let (js, pitch) = match (js, pitch) {
                (Some(j), Some(p)) => (j, p),
                // Lockstep waits for the state and its pitch; on the wall
                // clock the newest state stands in for a lost one.
                _ if lockstep => break,
                (None, _) => {
                    unmatched += 1;
                    // Not across timelines (a restarted plant's, or one
                    // this node has not taken yet).
                    match states
                        .back()
                        .filter(|j| (convert::secs(&j.header) - stamp).abs() <= 1.0)
                    {
                        Some(j) => (j, grade),
                        None => {
                            pending.pop_front();
                            continue;
                        }
                    }
                }
                (Some(j), None) => (j, grade),
            };
            let t = convert::secs(&js.header);
            let operator = setup.lockstep_setpoint(paired.as_mut(), t);
            if operator == LockstepSetpoint::Wait {
                break;
            }
            pending.pop_front();
            let Some(mut u) = convert::stack_input(js, f64::NAN, pitch) else {
                bad += 1;
                warn_input.warn_bad_joint_states();
                continue;
            };
            // The plant's own count of its time (the stamp loses the last bits).
            u.t_s = setup.state_time_s(t);
            u.imu_age_s = if lockstep {
                0.0
            } else {
                imu_at.map_or(f64::INFINITY, |a| (t - a).max(0.0))
            };
            if odometer.started() {
                u.distance_m = odometer.distance_m();
            }
            // In lockstep: the operator's setpoint and the scenario's faults,
            // read at the state's time as the batch runner reads them (a lost
            // state is the last one again, marked stale; the answer still
            // carries the fresh stamp, so the plant steps on).
            u = operator_input(
                u,
                operator,
                &mut injector,
                &mut setpoint,
                &g,
                &mut warn_setpoint,
            );
            let opt = wl_control::OptimizerOutput {
                stroke,
                engine_speed_rad_s: engine,
                ..Default::default()
            };
            let mut cmd = half.step(&u, &opt);
            cmd.terms.faults = cmd.terms.faults.union(setpoint.take_faults());
            seen = seen.union(cmd.terms.faults);
            ticks += 1;
            if let Some((at, t_tick)) = last_tick.filter(|_| blind) {
                blind = false;
                log::warn!(
                    "state back after {:.2} s without one: resuming bumpless from the stroke in force ({:.3} -> {:.3})",
                    at.elapsed().as_secs_f64().max(u.t_s - t_tick),
                    last.as_ref().map_or(cmd.stroke, |l| l.1.stroke),
                    cmd.stroke
                );
            }
            last_tick = Some((std::time::Instant::now(), u.t_s));
            let terms = convert::array("terms", encode_terms(stamp, &cmd.terms));
            publish(&terms_pub, terms, &topics::CRUISE_TERMS).await;
            let out = convert::command(stamp, cmd.stroke, cmd.engine_speed_rad_s);
            publish(&cmd_pub, out, &topics::CRUISE_COMMAND).await;
            last = Some((stamp, cmd));
        }
    }
    log::info!("stopping after {ticks} ticks ({unmatched} unmatched, {bad} bad)");
    drop((
        opt_stream,
        js_stream,
        imu_stream,
        vel_stream,
        path_stream,
        odom_stream,
    ));
    drop((opt_sub, js_sub, imu_sub, vel_sub, path_sub, odom_sub));
    drop((cmd_pub, terms_pub, diag_pub, diag));
    params.close();
    ros.shutdown().await;
    Ok(())
}
