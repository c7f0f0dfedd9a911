//! `cruise_controller`: the gain-scheduled PID with pitch feed-forward as a
//! node, a DDS shell over [`wl_node::core::controller::ControllerCore`]. For
//! every optimiser command the core runs [`wl_sim::CruiseHalf`] on the
//! `/joint_states` sample that command answers (equal stamps), the latest
//! `/imu` grade and `/cmd_vel` setpoint, and the shell publishes the stroke
//! and engine speed on `/cruise_controller/command` (stamped with the same
//! state) and its P/I/D/FF terms on `/cruise_controller/terms`.
//!
//! In mode `predictive` (only) it subscribes to the latched
//! `/terrain_ahead` path, the look-ahead's map, and to `/odom`, whose speed
//! it integrates to the path position as `terrain_pitch` does; until both
//! have arrived it runs as `feedback_ff`. The other modes leave both alone:
//! handling 100 Hz `/odom` besides the commands adds jitter to the command
//! stream for nothing. In lockstep it reads `/odom` for the plant's pitch.
//!
//! On the wall clock the core's watchdog (docs/safety.md, "plant state
//! lost") runs every control period on the monotonic clock, even under
//! `use_sim_time`: the plant's `/clock` stops with it.

use anyhow::Result;
use futures::StreamExt;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::sensor_msgs::{Imu, JointState};
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
use wl_node::clock::{self, Monotonic};
use wl_node::convert::grade_checked;
use wl_node::core::controller::{ControllerCore, ControllerMsg};
use wl_node::core::report::Out;
use wl_node::param_services::ParamServer;
use wl_node::shell::{input, Input, Reporter};
use wl_node::{convert, next_or_pending, NodeArgs, NodeSetup, Ros};

/// The controller's writers (also the node container's).
pub struct Pubs {
    cmd: wl_node::Writer<JointState>,
    terms: wl_node::Recording<Float64MultiArray>,
    report: Reporter,
}

impl Pubs {
    /// The controller's writers on `ros` (`acked`: terms on a writer whose
    /// acknowledgements can be awaited, [`wl_node::Recording`]).
    pub fn new(ros: &mut Ros, acked: bool) -> Result<Self> {
        Ok(Self {
            cmd: ros.writer(&topics::CRUISE_COMMAND)?,
            terms: ros.recording_writer(&topics::CRUISE_TERMS, acked)?,
            report: Reporter::new(ros, nodes::CRUISE_CONTROLLER)?,
        })
    }

    /// One thing the core said, encoded and published (or logged).
    pub async fn send(&self, o: Out<ControllerMsg>) {
        match self.report.say(o).await {
            Some(ControllerMsg::Command(c)) => self.cmd.publish_with(|| convert::command(&c)).await,
            Some(ControllerMsg::Terms(v)) => {
                let m = convert::array("terms", v);
                self.terms.publish(m, &topics::CRUISE_TERMS).await
            }
            None => {}
        }
    }

    /// Readers of the terms matched (the launcher's recorder).
    pub fn terms_readers(&self, graph: &wl_node::Graph) -> usize {
        self.terms.subscription_count(graph)
    }

    /// Waits, at most `max`, until the recorder has every terms sample.
    pub async fn acknowledged(&self, max: std::time::Duration) -> bool {
        self.terms.acknowledged(max).await
    }

    /// Everything the core said since the last call.
    async fn emit(&self, core: &mut ControllerCore) {
        let said: Vec<_> = core.outbox().drain().collect();
        for o in said {
            self.send(o).await;
        }
    }
}

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = NodeSetup::load(nodes::CRUISE_CONTROLLER, &args)?;
    let mut core = ControllerCore::new(setup.run_config());
    let (period_s, lockstep) = (setup.period_s(), setup.node_ros().lockstep);
    let mut ros = Ros::for_setup(&setup)?;
    let pubs = Pubs::new(&mut ros, false)?;
    let opt_sub = ros.loop_subscription::<JointState>(&topics::OPTIMIZER_COMMAND)?;
    let js_sub = ros.loop_subscription::<JointState>(&topics::JOINT_STATES)?;
    let imu_sub = ros.loop_subscription::<Imu>(&topics::IMU)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let path_sub = core
        .predictive()
        .then(|| ros.subscription::<Path>(&topics::TERRAIN_AHEAD));
    let path_sub = path_sub.transpose()?;
    let odom_sub = core
        .reads_odom()
        .then(|| ros.loop_subscription::<Odometry>(&topics::ODOM));
    let odom_sub = odom_sub.transpose()?;
    let mut diag = clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    let mut params = params.spawn()?;
    log::info!(
        "up on domain {}: mode {}, period {period_s} s{}",
        ros.domain,
        setup.mode.name(),
        if lockstep { ", lockstep" } else { "" }
    );

    let mut opt_stream = Box::pin(opt_sub.async_stream());
    let mut js_stream = Box::pin(js_sub.async_stream());
    let mut imu_stream = Box::pin(imu_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let mut path_stream = path_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut odom_stream = odom_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let clock = Monotonic::start();
    let mut watchdog = clock::every(period_s);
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
            m = imu_stream.next() => match input(m) {
                Input::Msg(imu, i) => core.on_imu(clock.rx(&i), convert::stamp_of(&imu.header), grade_checked(&imu.orientation)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::IMU.name, &e),
                Input::Closed => break,
            },
            m = next_or_pending(odom_stream.as_mut()) => match input(m) {
                Input::Msg(o, i) => core.on_odom(clock.rx(&i), convert::stamp_of(&o.header), o.twist.twist.linear.x, convert::grade(&o.pose.pose.orientation)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::ODOM.name, &e),
                Input::Closed => break,
            },
            m = next_or_pending(path_stream.as_mut()) => match input(m) {
                Input::Msg(p, i) => core.on_path(clock.rx(&i), convert::terrain_profile(&p)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::TERRAIN_AHEAD.name, &e),
                Input::Closed => break,
            },
            m = js_stream.next() => match input(m) {
                Input::Msg(js, i) => core.on_state(clock.rx(&i), convert::state_sample(&js)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::JOINT_STATES.name, &e),
                Input::Closed => break,
            },
            m = opt_stream.next() => match input(m) {
                Input::Msg(c, i) => core.on_optimizer_command(clock.rx(&i), convert::drive_command(&c)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::OPTIMIZER_COMMAND.name, &e),
                Input::Closed => break,
            },
            _ = diag.tick() => {
                for w in ros.graph().take_lost_writers() {
                    core.on_writer_lost(w);
                }
                core.on_report(clock.now());
            }
            _ = watchdog.tick(), if !lockstep => core.on_tick(clock.now()),
        }
        pubs.emit(&mut core).await;
        params.set_stamp(core.last_stamp_s());
    }
    core.on_stop();
    pubs.emit(&mut core).await;
    drop((opt_stream, js_stream, imu_stream, vel_stream));
    drop((path_stream, odom_stream));
    drop((opt_sub, js_sub, imu_sub, vel_sub, path_sub, odom_sub));
    drop((pubs, diag));
    params.close();
    ros.shutdown().await;
    Ok(())
}
