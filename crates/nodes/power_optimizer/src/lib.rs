//! `power_optimizer`: the power-management optimiser as a node, a DDS shell
//! over [`wl_node::core::optimizer::OptimizerCore`]. For every
//! `/joint_states` sample the core runs [`wl_sim::OptimizerHalf`] (the
//! thesis's lowest-engine-speed, capped-stroke inverse model with the
//! Appendix C filters) on the latest `/cmd_vel` setpoint, and the shell
//! publishes the open-loop stroke and engine speed on
//! `/power_optimizer/command`, stamped with the state it answers.
//!
//! It validates `/cmd_vel` with the cruise controller's `guard.*` settings
//! and follows their run-time changes on `/parameter_events`, so both
//! halves refuse the same setpoints from the moment of the set.

use anyhow::Result;
use futures::StreamExt;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rcl_interfaces::ParameterEvent;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::topics::{self, nodes};
use wl_node::clock::{self, Monotonic};
use wl_node::core::optimizer::OptimizerCore;
use wl_node::core::report::Out;
use wl_node::core::DriveCommand;
use wl_node::param_services::{GuardFollower, ParamServer};
use wl_node::shell::{input, Input, Reporter};
use wl_node::{convert, NodeArgs, NodeSetup, Ros};

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = NodeSetup::load(nodes::POWER_OPTIMIZER, &args)?;
    let mut core = OptimizerCore::new(setup.run_config());
    let mut ros = Ros::for_setup(&setup)?;
    let pubs = Pubs::new(&mut ros)?;
    let js_sub = ros.loop_subscription::<JointState>(&topics::JOINT_STATES)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let events_sub = ros.subscription::<ParameterEvent>(&topics::PARAMETER_EVENTS)?;
    let mut follower = GuardFollower::new(&setup)?;
    let mut diag = clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    let mut params = params.spawn()?;
    let o = &setup.config.optimizer;
    log::info!(
        "up on domain {}: period {} s, stroke cap {}",
        ros.domain,
        o.period_s,
        o.params.stroke_max
    );

    let mut js_stream = Box::pin(js_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let mut events_stream = Box::pin(events_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let clock = Monotonic::start();
    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            // A parameter set before the inputs that follow it.
            c = params.next() => core.on_parameters(clock.now(), &c),
            m = vel_stream.next() => match input(m) {
                Input::Msg(tw, i) => core.on_cmd_vel(clock.rx(&i), convert::twist(&tw), convert::source_stamp(&i)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::CMD_VEL.name, &e),
                Input::Closed => break,
            },
            m = js_stream.next() => match input(m) {
                Input::Msg(js, i) => core.on_state(clock.rx(&i), convert::state_sample(&js)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::JOINT_STATES.name, &e),
                Input::Closed => break,
            },
            m = events_stream.next() => match input(m) {
                Input::Msg(e, i) => follower.on_event(&mut core, clock.rx(&i), e),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::PARAMETER_EVENTS.name, &e),
                Input::Closed => break,
            },
            _ = diag.tick() => {
                follower.on_lost(&mut core, ros.graph().take_lost_writers(), clock.now());
                core.on_report(clock.now());
            }
        }
        pubs.emit(&mut core).await;
        params.set_stamp(core.last_stamp_s());
    }
    core.on_stop();
    pubs.emit(&mut core).await;
    drop((js_stream, vel_stream, events_stream));
    drop((js_sub, vel_sub, events_sub));
    drop((pubs, diag));
    params.close();
    ros.shutdown().await;
    Ok(())
}

/// The optimiser's writers (also the node container's).
pub struct Pubs {
    cmd: wl_node::Writer<JointState>,
    report: Reporter,
}

impl Pubs {
    /// The optimiser's writers on `ros`.
    pub fn new(ros: &mut Ros) -> Result<Self> {
        Ok(Self {
            cmd: ros.writer(&topics::OPTIMIZER_COMMAND)?,
            report: Reporter::new(ros, nodes::POWER_OPTIMIZER)?,
        })
    }

    /// One thing the core said, encoded and published (or logged).
    pub async fn send(&self, o: Out<DriveCommand>) {
        if let Some(c) = self.report.say(o).await {
            self.cmd.publish_with(|| convert::command(&c)).await;
        }
    }

    /// Everything the core said since the last call.
    async fn emit(&self, core: &mut OptimizerCore) {
        let said: Vec<_> = core.outbox().drain().collect();
        for o in said {
            self.send(o).await;
        }
    }
}
