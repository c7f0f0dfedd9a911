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
use wl_node::param_services::{GuardFollower, ParamHandle, ParamServer};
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

/// The container's four nodes, their writers and the inputs from DDS.
struct Container {
    plant: Member,
    opt: Member,
    ctl: Member,
    pitch: Member,
    set: NodeSet,
    out: Writers,
    vel_sub: ros2_client::Subscription<Twist>,
    events_sub: ros2_client::Subscription<ParameterEvent>,
    /// The optimiser's copy of the controller's guard settings.
    follower: GuardFollower,
    period_s: f64,
    lockstep: bool,
}

/// The nodes' parameter services, in [`Node`](wl_node::core::composed::Node) order.
type Params = [ParamHandle; 4];

impl Container {
    /// Loads each node's parameters and makes its DDS node and writers.
    fn open(args: &NodeArgs) -> Result<Self> {
        let mut plant = Member::new(nodes::PLANT_SIM, args)?;
        let mut opt = Member::new(nodes::POWER_OPTIMIZER, args)?;
        let mut ctl = Member::new(nodes::CRUISE_CONTROLLER, args)?;
        let mut pitch = Member::new(nodes::TERRAIN_PITCH, args)?;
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
        let follower = GuardFollower::new(&opt.setup)?;
        Ok(Self {
            plant,
            opt,
            ctl,
            pitch,
            set,
            out,
            vel_sub,
            events_sub,
            follower,
            period_s,
            lockstep,
        })
    }

    /// Spins each node and serves its parameters (announced first).
    async fn serve_parameters(&mut self) -> Result<Params> {
        let mut served = Vec::new();
        for m in [
            &mut self.plant,
            &mut self.opt,
            &mut self.ctl,
            &mut self.pitch,
        ] {
            m.ros.spin()?;
            if let Some(p) = m.params.take() {
                p.announce(convert::stamp(0.0)).await;
                served.push(p.spawn()?);
            }
        }
        served
            .try_into()
            .map_err(|_| anyhow::anyhow!("four nodes, four parameter services"))
    }

    /// Holds the world at t = 0 until the launcher's recorder and operator
    /// have matched (`--wait-for-graph`). The recorder makes its `/cmd_vel`
    /// writer once its readers have matched these writers, so seeing that
    /// writer means both sides are matched: no sleep after.
    async fn wait_for_graph(&self) -> Result<()> {
        let ctl_graph = self.ctl.ros.graph().clone();
        let ready = self
            .plant
            .ros
            .wait_until(Duration::from_secs(60), |g| {
                self.out.plant.sample_readers(g) >= 1
                    && self.out.ctl.terms_readers(&ctl_graph) >= 1
                    && g.publisher_count(&self.vel_sub) >= 1
            })
            .await?;
        if !ready {
            anyhow::bail!("the recorder did not match within 60 s");
        }
        log::info!("graph ready; starting the clock");
        Ok(())
    }

    /// Stops the cores, publishes their last words, writes the latencies
    /// (`--latency-out`) and closes every node in order.
    async fn finish(mut self, args: &NodeArgs, params: Params, now: Duration) -> Result<()> {
        self.set.plant.on_stop();
        self.set.optimizer.on_stop();
        self.set.controller.on_stop();
        self.set.pitch.on_stop();
        self.set.rounds = None;
        self.set.route(now);
        self.out.send(&mut self.set).await;
        if let Some(path) = &args.app.latency_out {
            // As plant_sim writes it; here the commands come in memory.
            let text: String = self
                .set
                .plant
                .latencies()
                .values()
                .iter()
                .map(|v| format!("{v}\n"))
                .collect();
            std::fs::write(path, text)
                .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        }
        let Self {
            plant,
            opt,
            ctl,
            pitch,
            out,
            vel_sub,
            events_sub,
            ..
        } = self;
        drop((vel_sub, events_sub, out));
        for p in params {
            p.close();
        }
        for m in [plant, opt, ctl, pitch] {
            m.ros.shutdown().await;
        }
        Ok(())
    }
}

/// Runs the container until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let mut c = Container::open(&args)?;
    let params = c.serve_parameters().await?;
    log::info!(
        "up on domain {}: plant_sim, power_optimizer, cruise_controller, terrain_pitch in one process{}",
        c.plant.ros.domain,
        if c.lockstep { ", lockstep" } else { "" }
    );
    if args.app.wait_for_graph {
        c.wait_for_graph().await?;
    }
    let [mut plant_params, mut opt_params, mut ctl_params, mut pitch_params] = params;
    let clock = Monotonic::start();
    {
        let (vel_sub, events_sub) = (&c.vel_sub, &c.events_sub);
        let mut vel_stream = Box::pin(vel_sub.async_stream());
        let mut events_stream = Box::pin(events_sub.async_stream());
        let stop = wl_node::shutdown_signal();
        tokio::pin!(stop);
        let mut tick = tokio::time::interval(Duration::from_secs_f64(c.period_s));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
        let mut watchdog = clock::every(c.period_s);
        let mut diag = clock::every(1.0);
        let set = &mut c.set;
        set.start(clock.now());
        loop {
            tokio::select! {
                biased;
                r = &mut stop => { r?; break; }
                // A parameter set before the inputs that follow it.
                p = plant_params.next() => set.plant.on_parameters(&p),
                p = opt_params.next() => set.optimizer.on_parameters(clock.now(), &p),
                p = ctl_params.next() => set.controller.on_parameters(clock.now(), &p),
                p = pitch_params.next() => set.pitch.on_parameters(&p),
                m = vel_stream.next() => match input(m) {
                    Input::Msg(tw, i) => set.cmd_vel(clock.now(), convert::twist(&tw), convert::source_stamp(&i)),
                    Input::Bad(e) => warn_bad(topics::CMD_VEL.name, &e),
                    Input::Closed => break,
                },
                m = events_stream.next() => match input(m) {
                    Input::Msg(e, i) => {
                        c.follower.on_event(&mut set.optimizer, clock.rx(&i), e);
                        set.route(clock.now());
                    }
                    Input::Bad(e) => warn_bad(topics::PARAMETER_EVENTS.name, &e),
                    Input::Closed => break,
                },
                _ = diag.tick() => {
                    let lost = c.opt.ros.graph().take_lost_writers();
                    c.follower.on_lost(&mut set.optimizer, lost, clock.now());
                    set.report(clock.now());
                }
                _ = tick.tick(), if set.plant.wants_ticks() => set.tick_plant(clock.now()),
                _ = watchdog.tick(), if !c.lockstep => set.tick_controller(clock.now()),
                _ = std::future::ready(()), if set.busy() => set.route(clock.now()),
            }
            c.out.send(set).await;
            plant_params.set_stamp(set.plant.world().time_s());
            opt_params.set_stamp(set.optimizer.last_stamp_s());
            ctl_params.set_stamp(set.controller.last_stamp_s());
            pitch_params.set_stamp(set.pitch.last_stamp_s());
        }
    }
    let params = [plant_params, opt_params, ctl_params, pitch_params];
    c.finish(&args, params, clock.now()).await
}

/// An undecodable sample on `topic`, logged at a limited rate.
fn warn_bad(topic: &str, e: &str) {
    wl_node::logging::warn_limited(topic, &format!("bad {topic} sample: {e}"));
}
