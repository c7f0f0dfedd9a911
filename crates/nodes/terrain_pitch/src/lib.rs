//! `terrain_pitch`: the IMU, a DDS shell over
//! [`wl_node::core::pitch::PitchCore`]. For every `/odom` sample the core
//! advances [`wl_sim::imu::ImuSim`] (path position from the odometry's
//! speed, the terrain's pitch under the axles, noise, bias and delay from
//! the `terrain_pitch` parameters, noise seeded by `seed`) and the shell
//! publishes the measured grade on `/imu`, stamped like the odometry. Once
//! a second it publishes the terrain ahead of the machine on the latched
//! `/terrain_ahead` path.
//!
//! The terrain is the scenario's (`--scenario`), else level ground; the
//! path is the scenario's map of it (`controller_map`, normally the same).

use anyhow::Result;
use futures::StreamExt;
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::sensor_msgs::Imu;
use wl_msgs::topics::{self, nodes};
use wl_node::core::pitch::{PitchCore, PitchMsg};
use wl_node::core::report::Out;
use wl_node::param_services::ParamServer;
use wl_node::shell::{input, Input, Reporter};
use wl_node::{convert, NodeArgs, NodeSetup, Ros};

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = NodeSetup::load(nodes::TERRAIN_PITCH, &args)?;
    let mut core = PitchCore::new(setup.run_config());
    let mut ros = Ros::for_setup(&setup)?;
    let pubs = Pubs::new(&mut ros)?;
    let odom_sub = ros.loop_subscription::<Odometry>(&topics::ODOM)?;
    let mut slow = wl_node::clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    let mut params = params.spawn()?;
    let imu = &setup.config.terrain_pitch.imu;
    log::info!(
        "up on domain {}: noise {} rad, bias {} rad, delay {} s, seed {}, terrain {} m",
        ros.domain,
        imu.noise_std_rad,
        imu.bias_rad,
        imu.delay_s,
        imu.seed,
        core.terrain_length_m()
    );

    let mut odom_stream = Box::pin(odom_sub.async_stream());
    let clock = wl_node::clock::Monotonic::start();
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            // A parameter set before the inputs that follow it.
            c = params.next() => core.on_parameters(&c),
            m = odom_stream.next() => match input(m) {
                Input::Msg(odom, i) => {
                    let (_, _, yaw) = odom.pose.pose.orientation.to_rpy();
                    let stamp = convert::stamp_of(&odom.header);
                    core.on_odom(clock.rx(&i), stamp, odom.twist.twist.linear.x, yaw);
                }
                Input::Bad(e) => core.on_undecodable(clock.rx_now(), topics::ODOM.name, &e),
                Input::Closed => break,
            },
            _ = slow.tick() => {
                for w in ros.graph().take_lost_writers() {
                    core.on_writer_lost(w);
                }
                core.on_report();
            }
        }
        pubs.emit(&mut core).await;
        params.set_stamp(core.last_stamp_s());
    }
    core.on_stop();
    pubs.emit(&mut core).await;
    drop(odom_stream);
    drop(odom_sub);
    drop((pubs, slow));
    params.close();
    ros.shutdown().await;
    Ok(())
}

/// terrain_pitch's writers (also the node container's).
pub struct Pubs {
    imu: wl_node::Writer<Imu>,
    path: wl_node::Writer<Path>,
    report: Reporter,
    frames: convert::Frames,
}

impl Pubs {
    /// terrain_pitch's writers on `ros`.
    pub fn new(ros: &mut Ros) -> Result<Self> {
        Ok(Self {
            imu: ros.writer(&topics::IMU)?,
            path: ros.writer(&topics::TERRAIN_AHEAD)?,
            report: Reporter::new(ros, nodes::TERRAIN_PITCH)?,
            frames: convert::Frames::for_namespace(ros.namespace()),
        })
    }

    /// One thing the core said, encoded and published (or logged); a path
    /// is drawn from the map `map`.
    pub async fn send(&self, o: Out<PitchMsg>, map: &wl_sim::Terrain) {
        match self.report.say(o).await {
            Some(PitchMsg::Imu {
                stamp,
                grade_rad,
                yaw_rad,
                noise_std_rad,
            }) => {
                let imu = || {
                    let t = convert::time(stamp);
                    let mut m = convert::imu(t, grade_rad, yaw_rad, noise_std_rad);
                    self.frames.header(&mut m.header);
                    m
                };
                self.imu.publish_with(imu).await;
            }
            Some(PitchMsg::TerrainAhead {
                stamp_s,
                from_m,
                horizon_m,
                spacing_m,
            }) => {
                let path = || {
                    let mut m = convert::terrain_path(map, from_m, horizon_m, spacing_m, stamp_s);
                    self.frames.header(&mut m.header);
                    for p in &mut m.poses {
                        self.frames.header(&mut p.header);
                    }
                    m
                };
                self.path.publish_with(path).await;
            }
            None => {}
        }
    }

    /// Everything the core said since the last call.
    async fn emit(&self, core: &mut PitchCore) {
        let said: Vec<_> = core.outbox().drain().collect();
        for o in said {
            self.send(o, core.map_terrain()).await;
        }
    }
}
