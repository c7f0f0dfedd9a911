//! `plant_sim`: the world, a DDS shell over
//! [`wl_node::core::plant::PlantCore`], which steps [`wl_sim::World`] (the
//! plant on the scenario's terrain) and says when a state goes out.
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
use std::time::Duration;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::nav_msgs::Odometry;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
use wl_node::clock::{self, Monotonic};
use wl_node::core::plant::{PlantCore, PlantMsg, PlantSnapshot};
use wl_node::core::report::Out;
use wl_node::param_services::ParamServer;
use wl_node::shell::{input, Input, Reporter};
use wl_node::{convert, NodeArgs, NodeSetup, Ros};
use wl_sim::sample_codec::encode_sample;

/// The plant's writers (also the node container's).
pub struct Pubs {
    clock: wl_node::Writer<Clock>,
    odom: wl_node::Writer<Odometry>,
    js: wl_node::Writer<JointState>,
    sample: wl_node::Recording<Float64MultiArray>,
    report: Reporter,
    sim_time: bool,
    frames: convert::Frames,
}

impl Pubs {
    /// The plant's writers on `ros` (`sim_time`: `/clock` sets the log's
    /// time; `acked`: samples on a writer whose acknowledgements can be
    /// awaited, [`wl_node::Recording`]).
    pub fn new(ros: &mut Ros, sim_time: bool, acked: bool) -> Result<Self> {
        Ok(Self {
            clock: ros.writer(&topics::CLOCK)?,
            odom: ros.writer(&topics::ODOM)?,
            js: ros.writer(&topics::JOINT_STATES)?,
            sample: ros.recording_writer(&topics::PLANT_SAMPLE, acked)?,
            report: Reporter::new(ros, nodes::PLANT_SIM)?,
            sim_time,
            frames: convert::Frames::for_namespace(ros.namespace()),
        })
    }

    /// Readers of the recorded samples matched (the launcher's recorder).
    pub fn sample_readers(&self, graph: &wl_node::Graph) -> usize {
        self.sample.subscription_count(graph)
    }

    /// Waits, at most `max`, until the recorder has every sample.
    pub async fn acknowledged(&self, max: Duration) -> bool {
        self.sample.acknowledged(max).await
    }

    /// One thing the core said, encoded and published (or logged).
    pub async fn send(&self, o: Out<PlantMsg>) {
        if let Some(PlantMsg::State {
            snapshot, recorded, ..
        }) = self.report.say(o).await
        {
            self.state(&snapshot, recorded).await;
        }
    }

    /// Everything the core said since the last call.
    async fn emit(&self, core: &mut PlantCore) {
        let said: Vec<_> = core.outbox().drain().collect();
        for o in said {
            self.send(o).await;
        }
    }

    /// `/clock`, then `/odom` (terrain_pitch turns it into /imu while the
    /// optimiser works on /joint_states), `/joint_states`, and the samples
    /// recorded since the last state.
    async fn state(&self, world: &PlantSnapshot, recorded: Vec<wl_sim::world::Recorded>) {
        let t = world.t_s;
        if self.sim_time {
            wl_node::logging::set_sim_time((t * 1e9).round() as i64);
        }
        let clock = || Clock {
            clock: convert::stamp(t),
        };
        self.clock.publish_with(clock).await;
        self.odom
            .publish_with(|| {
                let mut odom = convert::odometry(world);
                self.frames.header(&mut odom.header);
                odom.child_frame_id = self.frames.name(&odom.child_frame_id);
                odom
            })
            .await;
        self.js
            .publish_with(|| {
                let mut js = convert::joint_states(world);
                self.frames.header(&mut js.header);
                js
            })
            .await;
        for r in recorded {
            let v = encode_sample(&r.sample, r.command_stamp_s);
            let m = convert::array("sample", v);
            self.sample.publish(m, &topics::PLANT_SAMPLE).await;
        }
    }
}

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = NodeSetup::load(nodes::PLANT_SIM, &args)?;
    let mut core = PlantCore::new(setup.run_config());
    let mut ros = Ros::for_setup(&setup)?;
    let pubs = Pubs::new(&mut ros, setup.node_ros().use_sim_time, false)?;
    let cmd_sub = ros.loop_subscription::<JointState>(&topics::CRUISE_COMMAND)?;
    let vel_sub = ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    let mut params = params.spawn()?;
    log::info!("up on domain {}: {}", ros.domain, describe(&setup));
    if args.app.wait_for_graph {
        wait_for_graph(&ros, &pubs, &cmd_sub, &vel_sub).await?;
    }

    let mut cmd_stream = Box::pin(cmd_sub.async_stream());
    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut tick = tokio::time::interval(Duration::from_secs_f64(setup.period_s()));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    // Health once a second of the world's time would stall with it; the
    // diagnostics go by the wall clock.
    let mut diag_tick = clock::every(1.0);
    let clock = Monotonic::start();
    core.on_start(clock.now());
    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            // A parameter set before the inputs that follow it.
            c = params.next() => core.on_parameters(&c),
            m = cmd_stream.next() => match input(m) {
                Input::Msg(c, i) => core.on_command(clock.rx(&i), convert::drive_command(&c)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::CRUISE_COMMAND.name, &e),
                Input::Closed => break,
            },
            m = vel_stream.next() => match input(m) {
                Input::Msg(tw, i) => core.on_cmd_vel(clock.rx(&i), convert::twist(&tw), convert::source_stamp(&i)),
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::CMD_VEL.name, &e),
                Input::Closed => break,
            },
            _ = diag_tick.tick() => {
                for w in ros.graph().take_lost_writers() {
                    core.on_writer_lost(w);
                }
                core.on_report(clock.now());
            }
            _ = tick.tick(), if core.wants_ticks() => core.on_tick(clock.now()),
        }
        pubs.emit(&mut core).await;
        params.set_stamp(core.world().time_s());
    }
    core.on_stop();
    pubs.emit(&mut core).await;
    if let Some(path) = &args.app.latency_out {
        let text: String = core
            .latencies()
            .values()
            .iter()
            .map(|v| format!("{v}\n"))
            .collect();
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    drop((cmd_stream, vel_stream));
    drop((cmd_sub, vel_sub));
    drop(pubs);
    params.close();
    ros.shutdown().await;
    Ok(())
}

/// The start-up line's account of the run.
fn describe(setup: &NodeSetup) -> String {
    let pc = &setup.config.plant;
    format!(
        "{} model, step {} s, {} Hz{}, {}",
        pc.plant.model.name(),
        pc.step_s,
        1.0 / setup.period_s(),
        if setup.node_ros().lockstep {
            " in lockstep"
        } else {
            ""
        },
        if setup.scripted {
            format!(
                "scenario {} ({} s)",
                setup.scenario.name, setup.scenario.duration_s
            )
        } else {
            "level ground, driven by /cmd_vel".into()
        }
    )
}

/// Holds the world at t = 0 until the node set has matched (`--wait-for-graph`).
async fn wait_for_graph(
    ros: &Ros,
    pubs: &Pubs,
    cmd_sub: &ros2_client::Subscription<JointState>,
    vel_sub: &ros2_client::Subscription<Twist>,
) -> Result<()> {
    let node = ros.graph();
    let (js_pub, odom_pub, sample_pub) = (&pubs.js, &pubs.odom, &pubs.sample);
    let ready = ros
        .wait_until(Duration::from_secs(60), |n| {
            js_pub.readers() >= 2
                && odom_pub.readers() >= 1
                && sample_pub.subscription_count(n) >= 1
                && n.publisher_count(cmd_sub) >= 1
                && n.publisher_count(vel_sub) >= 1
        })
        .await?;
    if !ready {
        anyhow::bail!(
            "the node set did not come up within 60 s (joint_states readers {}, odom readers {}, sample readers {}, command writers {}, cmd_vel writers {})",
            js_pub.readers(),
            odom_pub.readers(),
            sample_pub.subscription_count(node),
            node.publisher_count(cmd_sub),
            node.publisher_count(vel_sub)
        );
    }
    // The recorder's side is matched (it makes its /cmd_vel writer only
    // then); the other nodes matching each other (optimiser → controller,
    // terrain_pitch → controller) the plant cannot see: a lockstep run whose
    // first command was lost to an unmatched writer would wait for ever.
    tokio::time::sleep(Duration::from_millis(500)).await;
    log::info!("graph ready; starting the clock");
    Ok(())
}
