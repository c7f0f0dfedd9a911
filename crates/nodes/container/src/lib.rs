//! `node_container`: the four node cores in one process, as an rclcpp
//! component container with intra-process communication runs composable
//! nodes (`wheel-loader launch --composed`). The cores pass their messages
//! in memory ([`wl_node::core::composed::NodeSet`]: no serialisation, the
//! plant's values reach the controllers as they are), and every message is
//! still published on DDS by the node that says it, each node with its own
//! name, parameter services and `/diagnostics`, so `ros2 topic echo`,
//! record and the interop suite see the same graph as with four processes.
//! `/cmd_vel` and the controller's `/parameter_events` (which the optimiser
//! follows) come from DDS. Lockstep and wall clock both; in lockstep the
//! set passes one control period's messages per turn of the loop, so the
//! other inputs and Ctrl-C are served while the run goes on.

use anyhow::Result;
use futures::StreamExt;
use std::time::Duration;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rcl_interfaces::ParameterEvent;
use wl_msgs::topics::{self, nodes};
use wl_node::clock::{self, Monotonic};
use wl_node::core::composed::{NodeSet, Said};
use wl_node::core::plant::PlantMsg;
use wl_node::core::report::Out;
use wl_node::param_services::{GuardFollower, ParamServer};
use wl_node::shell::{input, Input};
use wl_node::{convert, NodeArgs, NodeSetup, Ros};

/// One node of the container: its setup, DDS node and parameter services.
struct Member {
    setup: NodeSetup,
    ros: Ros,
    params: Option<ParamServer>,
}

impl Member {
    fn new(name: &'static str, args: &NodeArgs) -> Result<Self> {
        let setup = NodeSetup::load(name, args)?;
        let mut ros = Ros::for_setup(&setup)?;
        let params = Some(ParamServer::new(&mut ros, setup.param_store())?);
        Ok(Self { setup, ros, params })
    }
}

/// Lockstep outpaces the recorder; the recording writers keep all it has
/// not acknowledged, and after this many states the container waits for
/// it to catch up, so the history stays bounded.
const ACK_EVERY: u64 = 1000;

/// Every node's writers: each message goes out from the node that says it.
struct Writers {
    plant: wl_plant_sim::Pubs,
    opt: wl_power_optimizer::Pubs,
    ctl: wl_cruise_controller::Pubs,
    pitch: wl_terrain_pitch::Pubs,
    /// The map terrain_pitch draws `/terrain_ahead` from.
    map: wl_sim::Terrain,
    /// States published (lockstep: since the last wait for the recorder).
    states: std::cell::Cell<u64>,
    lockstep: bool,
}

impl Writers {
    /// What the set said, published.
    async fn send(&self, set: &mut NodeSet) {
        let said: Vec<Said> = set.drain().collect();
        for s in said {
            match s {
                Said::Plant(o) => {
                    let state = matches!(o, Out::Publish(PlantMsg::State { .. }));
                    self.plant.send(o).await;
                    if state {
                        self.states.set(self.states.get() + 1);
                    }
                }
                Said::Optimizer(o) => self.opt.send(o).await,
                Said::Controller(o) => self.ctl.send(o).await,
                Said::Pitch(o) => self.pitch.send(o, &self.map).await,
            }
        }
        if self.lockstep && self.states.get() >= ACK_EVERY {
            self.states.set(0);
            let max = Duration::from_secs(5);
            if !(self.plant.acknowledged(max).await && self.ctl.acknowledged(max).await) {
                log::warn!(
                    "the recorder did not acknowledge the last {ACK_EVERY} periods within 5 s"
                );
            }
        }
    }
}

/// Runs the container until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let mut plant = Member::new(nodes::PLANT_SIM, &args)?;
    let mut opt = Member::new(nodes::POWER_OPTIMIZER, &args)?;
    let mut ctl = Member::new(nodes::CRUISE_CONTROLLER, &args)?;
    let mut pitch = Member::new(nodes::TERRAIN_PITCH, &args)?;
    let mut set = NodeSet::of([
        plant.setup.run_config(),
        opt.setup.run_config(),
        ctl.setup.run_config(),
        pitch.setup.run_config(),
    ]);
    // One control period's messages per turn in lockstep.
    set.rounds = Some(1);
    let sim_time = plant.setup.node_ros().use_sim_time;
    let (period_s, lockstep) = (plant.setup.period_s(), plant.setup.node_ros().lockstep);
    let out = Writers {
        plant: wl_plant_sim::Pubs::new(&mut plant.ros, sim_time, lockstep)?,
        opt: wl_power_optimizer::Pubs::new(&mut opt.ros)?,
        ctl: wl_cruise_controller::Pubs::new(&mut ctl.ros, lockstep)?,
        pitch: wl_terrain_pitch::Pubs::new(&mut pitch.ros)?,
        map: pitch.setup.scenario.map_terrain.clone(),
        states: std::cell::Cell::new(0),
        lockstep,
    };
    let vel_sub = plant.ros.subscription::<Twist>(&topics::CMD_VEL)?;
    let events_sub = opt
        .ros
        .subscription::<ParameterEvent>(&topics::PARAMETER_EVENTS)?;
    let mut follower = GuardFollower::new(&opt.setup)?;
    let mut served = Vec::new();
    for m in [&mut plant, &mut opt, &mut ctl, &mut pitch] {
        m.ros.spin()?;
        if let Some(p) = m.params.take() {
            p.announce(convert::stamp(0.0)).await;
            served.push(p.spawn()?);
        }
    }
    let [mut plant_params, mut opt_params, mut ctl_params, mut pitch_params]: [wl_node::param_services::ParamHandle; 4] =
        served
            .try_into()
            .map_err(|_| anyhow::anyhow!("four nodes, four parameter services"))?;
    log::info!(
        "up on domain {}: plant_sim, power_optimizer, cruise_controller, terrain_pitch in one process{}",
        plant.ros.domain,
        if lockstep { ", lockstep" } else { "" }
    );
    if args.app.wait_for_graph {
        // The launcher's recorder and operator. The recorder makes its
        // `/cmd_vel` writer once its readers have matched these writers, so
        // seeing that writer means both sides are matched: no sleep after.
        let ctl_graph = ctl.ros.graph().clone();
        let ready = plant
            .ros
            .wait_until(Duration::from_secs(60), |g| {
                out.plant.sample_readers(g) >= 1
                    && out.ctl.terms_readers(&ctl_graph) >= 1
                    && g.publisher_count(&vel_sub) >= 1
            })
            .await?;
        if !ready {
            anyhow::bail!("the recorder did not match within 60 s");
        }
        log::info!("graph ready; starting the clock");
    }

    let mut vel_stream = Box::pin(vel_sub.async_stream());
    let mut events_stream = Box::pin(events_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut tick = tokio::time::interval(Duration::from_secs_f64(period_s));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    let mut watchdog = clock::every(period_s);
    let mut diag = clock::every(1.0);
    let clock = Monotonic::start();
    set.start(clock.now());
    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            // A parameter set before the inputs that follow it.
            c = plant_params.next() => set.plant.on_parameters(&c),
            c = opt_params.next() => set.optimizer.on_parameters(clock.now(), &c),
            c = ctl_params.next() => set.controller.on_parameters(clock.now(), &c),
            c = pitch_params.next() => set.pitch.on_parameters(&c),
            m = vel_stream.next() => match input(m) {
                Input::Msg(tw, i) => set.cmd_vel(clock.now(), convert::twist(&tw), convert::source_stamp(&i)),
                Input::Bad(e) => wl_node::logging::warn_limited(topics::CMD_VEL.name, &format!("bad {} sample: {e}", topics::CMD_VEL.name)),
                Input::Closed => break,
            },
            m = events_stream.next() => match input(m) {
                Input::Msg(e, i) => {
                    follower.on_event(&mut set.optimizer, clock.rx(&i), e);
                    set.route(clock.now());
                }
                Input::Bad(e) => wl_node::logging::warn_limited(topics::PARAMETER_EVENTS.name, &format!("bad {} sample: {e}", topics::PARAMETER_EVENTS.name)),
                Input::Closed => break,
            },
            _ = diag.tick() => {
                let lost = opt.ros.graph().take_lost_writers();
                follower.on_lost(&mut set.optimizer, lost, clock.now());
                set.report(clock.now());
            }
            _ = tick.tick(), if set.plant.wants_ticks() => set.tick_plant(clock.now()),
            _ = watchdog.tick(), if !lockstep => set.tick_controller(clock.now()),
            _ = std::future::ready(()), if set.busy() => set.route(clock.now()),
        }
        out.send(&mut set).await;
        plant_params.set_stamp(set.plant.world().time_s());
        opt_params.set_stamp(set.optimizer.last_stamp_s());
        ctl_params.set_stamp(set.controller.last_stamp_s());
        pitch_params.set_stamp(set.pitch.last_stamp_s());
    }
    set.plant.on_stop();
    set.optimizer.on_stop();
    set.controller.on_stop();
    set.pitch.on_stop();
    set.rounds = None;
    set.route(clock.now());
    out.send(&mut set).await;
    if let Some(path) = &args.app.latency_out {
        // As plant_sim writes it; here the commands come in memory.
        let text: String = set
            .plant
            .latencies()
            .values()
            .iter()
            .map(|v| format!("{v}\n"))
            .collect();
        std::fs::write(path, text)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }
    drop((vel_stream, events_stream));
    drop((vel_sub, events_sub));
    drop(out);
    for p in [plant_params, opt_params, ctl_params, pitch_params] {
        p.close();
    }
    for m in [plant, opt, ctl, pitch] {
        m.ros.shutdown().await;
    }
    Ok(())
}
