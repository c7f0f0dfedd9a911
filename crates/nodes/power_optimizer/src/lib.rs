//! `power_optimizer`: the power-management optimiser as a node. For every
//! `/joint_states` sample it runs [`wl_sim::OptimizerHalf`] (the thesis's
//! lowest-engine-speed, capped-stroke inverse model with the Appendix C
//! filters) on the latest `/cmd_vel` setpoint and publishes the open-loop
//! stroke and engine speed on `/power_optimizer/command`, stamped with the
//! state it answers.
//!
//! It validates `/cmd_vel` with the cruise controller's `guard.*` settings
//! and follows their run-time changes on `/parameter_events`, so both
//! halves refuse the same setpoints from the moment of the set.

use anyhow::Result;
use futures::StreamExt;
use std::collections::VecDeque;
use std::time::Duration;
use wl_control::{Faults, SetpointGuard};
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rcl_interfaces::ParameterEvent;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::topics::{self, nodes};
use wl_node::guard::{fault_report, StampCheck, Throttle};
use wl_node::params::{GuardFollower, ParamServer};
use wl_node::{convert, operator_input, publish, LockstepSetpoint, NodeArgs, Ros, Setup};
use wl_sim::{FaultInjector, OptimizerHalf};

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = Setup::load(nodes::POWER_OPTIMIZER, &args)?;
    let c = &setup.config;
    let mut half = OptimizerHalf::new(
        &c.plant.plant,
        &c.optimizer.params,
        &c.cruise.params,
        c.optimizer.period_s,
    );

    let mut ros = Ros::for_setup(&setup)?;
    let cmd_pub = ros.publisher::<JointState>(&topics::OPTIMIZER_COMMAND)?;
    let diag_pub = ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?;
    let js_sub = ros.subscription::<JointState>(&topics::JOINT_STATES)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let events_sub = ros.subscription::<ParameterEvent>(&topics::PARAMETER_EVENTS)?;
    let mut follower = GuardFollower::new(&setup)?;
    let mut diag = wl_node::clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let mut params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    log::info!(
        "up on domain {}: period {} s, stroke cap {}",
        ros.domain,
        c.optimizer.period_s,
        c.optimizer.params.stroke_max
    );

    let mut js_stream = Box::pin(js_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let mut events_stream = Box::pin(events_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    // The setpoint guard (docs/safety.md), on the plant's state stamps as
    // in the batch simulator; the controller runs the same one.
    let mut g = c.cruise.params.guard.clone();
    let mut setpoint = SetpointGuard::default();
    let mut seen = Faults::default();
    let mut js_stamps = StampCheck::new(1.0, 10.0, 50);
    let (mut warn_setpoint, mut warn_input) = (
        Throttle::new(Duration::from_secs(1)),
        Throttle::new(Duration::from_secs(1)),
    );
    let (mut ticks, mut bad) = (0u64, 0u64);
    let mut last = wl_control::OptimizerOutput::default();
    let mut last_stamp = 0.0;
    let mut waiting: VecDeque<JointState> = VecDeque::new();
    let mut paired = setup.paired_operator();
    let mut injector = FaultInjector::new(&setup.scenario.faults);

    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            m = vel_stream.next() => match m {
                Some(Ok((tw, info))) => match paired.as_mut() {
                    Some(p) => p.push(tw, info.source_timestamp().map(|t| t.to_nanos())),
                    // In lockstep the scenario is the only operator.
                    None if setup.scenario_operates() => {}
                    None => if let Err(e) = setpoint.receive(&g, tw.linear.x, last_stamp) {
                        warn_setpoint.warn(&format!("{} refused: {e}; the last valid setpoint stands", topics::CMD_VEL.name));
                    },
                },
                Some(Err(e)) => warn_input.warn(&format!("bad {} sample: {e}", topics::CMD_VEL.name)),
                None => break,
            },
            m = js_stream.next() => match m {
                Some(Ok((js, _))) => match js_stamps.check(convert::secs(&js.header)) {
                    Ok(()) => waiting.push_back(js),
                    Err(e) => { bad += 1; warn_input.warn(&format!("{} refused: {e}", topics::JOINT_STATES.name)); }
                },
                Some(Err(e)) => { bad += 1; warn_input.warn(&format!("bad {} sample: {e}", topics::JOINT_STATES.name)); }
                None => break,
            },
            m = events_stream.next() => match m {
                Some(Ok((e, _))) => match follower.apply(&e) {
                    Some(Ok(new)) => {
                        if new != g {
                            log::info!("{}'s guard.* changed: following it", follower.node());
                        }
                        g = new;
                        half.set_guard(&g);
                        setpoint.retune(&g);
                    }
                    Some(Err(why)) => log::warn!("{}'s guard.* change not followed: {why}", follower.node()),
                    None => {}
                },
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::PARAMETER_EVENTS.name),
                None => break,
            },
            req = params.next() => {
                if let Some(c) = params.handle(req, convert::stamp(last_stamp)).await {
                    half.set_params(&c.optimizer.params);
                }
            }
            _ = diag.tick() => {
                let extra = if bad > 0 {
                    Some("some /joint_states were refused")
                } else if last.power_limited {
                    Some("engine speed raised for power")
                } else {
                    None
                };
                let (mut level, msg) = fault_report(seen, extra);
                if seen.is_empty() && bad == 0 {
                    level = DiagnosticStatus::OK;
                }
                let faults: Vec<&str> = seen.iter().map(|f| f.name()).collect();
                seen = Faults::default();
                let d = convert::diagnostics(
                    last_stamp,
                    nodes::POWER_OPTIMIZER,
                    level,
                    msg,
                    vec![
                        KeyValue::new("faults", faults.join(",")),
                        KeyValue::new("setpoints_rejected", setpoint.rejected()),
                        KeyValue::new("ticks", ticks),
                        KeyValue::new("bad_joint_states", bad),
                        KeyValue::new("setpoint_mps", setpoint.tick(&g, last_stamp)),
                        KeyValue::new("open_loop_stroke", last.stroke),
                        KeyValue::new("engine_speed_rad_s", last.engine_speed_rad_s),
                        KeyValue::new("flow_m3_s", last.flow_m3_s),
                        KeyValue::new("power_demand_w", last.power_demand_w),
                    ],
                );
                publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
            }
        }
        // Answer the states in order (in a lockstep replay, each once its
        // /cmd_vel has come).
        while let Some(js) = waiting.front() {
            let t = convert::secs(&js.header);
            // The plant's own count of its time (the stamp loses the last bits).
            let t_state = setup.state_time_s(t);
            let operator = setup.lockstep_setpoint(paired.as_mut(), t);
            if operator == LockstepSetpoint::Wait {
                break;
            }
            let input = convert::stack_input(js, f64::NAN, 0.0);
            waiting.pop_front();
            let Some(mut u) = input else {
                bad += 1;
                warn_input.warn_bad_joint_states();
                continue;
            };
            u.t_s = t_state;
            // In lockstep: the operator's setpoint through the scenario's
            // faults, read at the state's time as the batch runner reads them.
            u = operator_input(
                u,
                operator,
                &mut injector,
                &mut setpoint,
                &g,
                &mut warn_setpoint,
            );
            last = half.step(&u);
            seen = seen.union(setpoint.take_faults());
            last_stamp = t;
            ticks += 1;
            let cmd = convert::command(last_stamp, last.stroke, last.engine_speed_rad_s);
            publish(&cmd_pub, cmd, &topics::OPTIMIZER_COMMAND).await;
        }
    }
    log::info!("stopping after {ticks} ticks ({bad} bad samples)");
    drop((js_stream, vel_stream, events_stream));
    drop((js_sub, vel_sub, events_sub));
    drop((cmd_pub, diag_pub, diag));
    params.close();
    ros.shutdown().await;
    Ok(())
}
