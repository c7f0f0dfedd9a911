//! `terrain_pitch`: the IMU. For every `/odom` sample it advances
//! [`wl_sim::imu::ImuSim`] (path position from the odometry's speed, the
//! terrain's pitch under the axles, noise, bias and delay from the
//! `terrain_pitch` parameters, noise seeded by `seed`) and publishes the
//! measured grade on `/imu`, stamped like the odometry. Once a second it
//! publishes the terrain ahead of the machine on the latched
//! `/terrain_ahead` path.
//!
//! The terrain is the scenario's (`--scenario`), else level ground; the
//! path is the scenario's map of it (`controller_map`, normally the same).

use anyhow::Result;
use futures::StreamExt;
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::sensor_msgs::Imu;
use wl_msgs::topics::{self, nodes};
use wl_node::params::ParamServer;
use wl_node::{convert, publish, NodeArgs, Ros, Setup};
use wl_sim::imu::ImuSim;

/// Runs the node until SIGINT/SIGTERM.
pub async fn run(args: NodeArgs) -> Result<()> {
    let setup = Setup::load(nodes::TERRAIN_PITCH, &args)?;
    let mut tp = setup.config.terrain_pitch.clone();
    let v = &setup.config.plant.plant.vehicle;
    let mut imu = ImuSim::new(
        tp.imu,
        setup.scenario.terrain.clone(),
        v.cog_to_front_axle_m,
        v.cog_to_rear_axle_m,
    );

    let mut ros = Ros::for_setup(&setup)?;
    let imu_pub = ros.publisher::<Imu>(&topics::IMU)?;
    let path_pub = ros.publisher::<Path>(&topics::TERRAIN_AHEAD)?;
    let diag_pub = ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?;
    let odom_sub = ros.subscription::<Odometry>(&topics::ODOM)?;
    let mut slow = wl_node::clock::Timer::new(&mut ros, 1.0, setup.node_ros().use_sim_time)?;
    let mut params = ParamServer::new(&mut ros, setup.param_store())?;
    ros.spin()?;
    params.announce(convert::stamp(0.0)).await;
    log::info!(
        "up on domain {}: noise {} rad, bias {} rad, delay {} s, seed {}, terrain {} m",
        ros.domain,
        tp.imu.noise_std_rad,
        tp.imu.bias_rad,
        tp.imu.delay_s,
        tp.imu.seed,
        imu.terrain().length_m()
    );

    let mut odom_stream = Box::pin(odom_sub.async_stream());
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let (mut readings, mut last_t) = (0u64, 0.0);
    let mut last = None;

    loop {
        tokio::select! {
            biased;
            r = &mut stop => { r?; break; }
            m = odom_stream.next() => match m {
                Some(Ok((odom, _))) => {
                    let t = convert::secs(&odom.header);
                    let (_, _, yaw) = odom.pose.pose.orientation.to_rpy();
                    let r = imu.observe(t, odom.twist.twist.linear.x);
                    let msg = convert::imu(t, r.measured_pitch_rad, yaw, tp.imu.noise_std_rad);
                    publish(&imu_pub, msg, &topics::IMU).await;
                    readings += 1;
                    last_t = t;
                    last = Some(r);
                }
                Some(Err(e)) => log::warn!("bad {} sample: {e}", topics::ODOM.name),
                None => break,
            },
            req = params.next() => {
                if let Some(c) = params.handle(req, convert::stamp(last_t)).await {
                    tp = c.terrain_pitch;
                    imu.set_params(tp.imu);
                }
            }
            _ = slow.tick() => {
                // The route as the map has it (the scenario's
                // `controller_map` may make it wrong on purpose).
                let path = convert::terrain_path(
                    &setup.scenario.map_terrain,
                    imu.distance_m(),
                    tp.path_horizon_m,
                    tp.path_spacing_m,
                    last_t,
                );
                publish(&path_pub, path, &topics::TERRAIN_AHEAD).await;
                let mut values = vec![
                    KeyValue::new("readings", readings),
                    KeyValue::new("distance_m", imu.distance_m()),
                ];
                if let Some(r) = &last {
                    values.push(KeyValue::new("true_pitch_rad", r.true_pitch_rad));
                    values.push(KeyValue::new("measured_pitch_rad", r.measured_pitch_rad));
                }
                let d = convert::diagnostics(last_t, nodes::TERRAIN_PITCH, DiagnosticStatus::OK, "running", values);
                publish(&diag_pub, d, &topics::DIAGNOSTICS).await;
            }
        }
    }
    log::info!(
        "stopping after {readings} readings at {:.1} m",
        imu.distance_m()
    );
    drop(odom_stream);
    drop(odom_sub);
    drop((imu_pub, path_pub, diag_pub, slow));
    params.close();
    ros.shutdown().await;
    Ok(())
}
