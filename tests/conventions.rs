//! ROS 2 conventions of the nodes (docs/nodes.md), over DDS inside the suite's
//! private network namespace: the rcl argument forms, the parameter
//! services (Cyclone mapping, as rmw_cyclonedds_cpp clients use), /rosout
//! names, simulated time, and lockstep against the batch simulator.

// Helpers below panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use crate::util::lockstep::{
    assert_bit_for_bit, batch_trace, differences, fresh_domain, launch_lockstep,
    launch_lockstep_with, wheel_loader, wheel_loader_bin, Logged, Table,
};
use crate::util::{config, root, run_with, scenario};
use futures::StreamExt;
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use wl_msgs::nav_msgs::Odometry;
use wl_msgs::rcl_interfaces::{parameter_type, Log};
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::topics::{self, nodes, Topic};
use wl_node::convert;
use wl_node::param_services::ParamClient;
use wl_params::ParamValue;
use wl_sim::{CruiseHalf, GuardedSetpoint, StackInput};

fn node_bin(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_BIN_EXE_wheel-loader")).with_file_name(name)
}

/// One node process, killed (by PID) on drop; its stderr kept.
struct Node(Child);

impl Node {
    fn start(name: &str, domain: u16, args: &[&str]) -> Self {
        let c = Command::new(node_bin(name))
            .current_dir(root())
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_DISTRO", "jazzy")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("node starts");
        Self(c)
    }

    /// Stops it (SIGKILL) and returns what it wrote to stderr.
    fn stop(mut self) -> String {
        let _ = self.0.kill();
        let _ = self.0.wait();
        let mut s = String::new();
        if let Some(mut e) = self.0.stderr.take() {
            let _ = e.read_to_string(&mut s);
        }
        s
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

async fn within<T>(what: &str, f: impl std::future::Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(60), f)
        .await
        .unwrap_or_else(|_| panic!("{what}: nothing within 60 s"))
}

#[test]
fn conventions_bad_ros_arguments_exit_with_2_and_say_why() {
    crate::util::require_private_network();
    for n in nodes::ALL {
        for (args, needle) in [
            (&["--ros-args", "--bogus"][..], "--bogus"),
            (&["--ros-args", "-p", "nothing"][..], "name:=value"),
            (&["--ros-args", "-r", "__node:=a__b"][..], "node name"),
            (&["--ros-args", "-p", "nope:=1"][..], "nope: unknown key"),
            (&["--no-such-option"][..], "no-such-option"),
        ] {
            let out = Command::new(node_bin(n))
                .current_dir(root())
                .args(args)
                .output()
                .expect("node runs");
            let err = String::from_utf8_lossy(&out.stderr);
            // An unknown key is found when the parameters load: exit 1.
            let want = if needle.contains("unknown key") { 1 } else { 2 };
            assert_eq!(out.status.code(), Some(want), "{n} {args:?}: {err}");
            assert!(err.contains(needle), "{n} {args:?}: {err}");
        }
    }
}

/// The cruise_controller section of the shipped file under another node key.
fn cruise_section_as(key: &str, kp_low: f64) -> String {
    let text = std::fs::read_to_string(root().join("config/iha_machine.yaml")).unwrap();
    let start = text.find("\n/**/cruise_controller:\n").unwrap() + 1;
    let end = text[start..].find("\n/**/terrain_pitch:").unwrap() + start;
    text[start..end]
        .replacen("/**/cruise_controller:", &format!("{key}:"), 1)
        .replacen("kp_per_mps: 0.7267", &format!("kp_per_mps: {kp_low}"), 1)
}

#[test]
fn conventions_name_namespace_params_files_and_p_reach_the_parameter_services() {
    let dir = std::env::temp_dir().join(format!("wl-conv-args-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let extra = dir.join("fleet.yaml");
    // `/**` and a namespaced node key, in a second file over the shipped one.
    std::fs::write(
        &extra,
        format!(
            "/**:\n  ros__parameters:\n    use_sim_time: true\n{}",
            cruise_section_as("/fleet/cc", 0.5)
        ),
    )
    .unwrap();
    let domain = fresh_domain();
    let node = Node::start(
        nodes::CRUISE_CONTROLLER,
        domain,
        &[
            "--ros-args",
            "--params-file",
            "config/iha_machine.yaml",
            "--params-file",
            extra.to_str().unwrap(),
            "-p",
            "regions.high.kp_per_mps:=1.25",
            "-r",
            "__node:=cc",
            "-r",
            "__ns:=/fleet",
        ],
    );
    let got = rt().block_on(async {
        let mut ros = wl_node::Ros::on_domain("conv_client", domain).unwrap();
        let client =
            ParamClient::new(&mut ros, "/fleet/cc", ros2_client::ServiceMapping::Cyclone).unwrap();
        let rosout = ros.subscription::<Log>(&topics::ROSOUT).unwrap();
        ros.spin().unwrap();
        client.wait(Duration::from_secs(60)).await.unwrap();
        let got = within(
            "get_parameters",
            client.get(&[
                "regions.low.kp_per_mps",
                "regions.high.kp_per_mps",
                "regions.low.ti_s",
                "use_sim_time",
                "lockstep",
            ]),
        )
        .await
        .unwrap();
        let list = client.list(&["regions.low"], 1).await.unwrap();
        assert_eq!(list.names.len(), 7, "{:?}", list.names);
        // The node's /rosout records carry its logger name.
        let mut logs = Box::pin(rosout.async_stream());
        let name = within("a /rosout record", async {
            loop {
                if let Some(Ok((l, _))) = logs.next().await {
                    break l.name;
                }
            }
        })
        .await;
        assert_eq!(name, "fleet.cc");
        drop(logs);
        drop((client, rosout));
        ros.shutdown().await;
        got
    });
    let err = node.stop();
    assert_eq!(
        got,
        vec![
            Some(ParamValue::Double(0.5)),
            Some(ParamValue::Double(1.25)),
            Some(ParamValue::Double(3.0538)),
            Some(ParamValue::Bool(true)),
            Some(ParamValue::Bool(false)),
        ],
        "{err}"
    );
    assert!(err.contains("INFO  up on domain"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn conventions_a_topic_remap_moves_the_topic_and_log_level_quiets_the_node() {
    let domain = fresh_domain();
    let node = Node::start(
        nodes::PLANT_SIM,
        domain,
        &[
            "--ros-args",
            "-r",
            "/joint_states:=/wl/joint_states",
            "--log-level",
            "warn",
        ],
    );
    let moved = Topic {
        name: "/wl/joint_states",
        ..topics::JOINT_STATES
    };
    rt().block_on(async {
        let mut ros = wl_node::Ros::on_domain("conv_remap", domain).unwrap();
        let js = ros.subscription::<JointState>(&moved).unwrap();
        ros.spin().unwrap();
        let (m, _) = within("/wl/joint_states", js.async_take()).await.unwrap();
        assert_eq!(
            m.name.len(),
            9,
            "4 wheels, articulation, engine, swash, hydrostat, service brake"
        );
        drop(js);
        ros.shutdown().await;
    });
    let err = node.stop();
    assert!(!err.contains("INFO"), "--log-level warn: {err}");
}

/// What the test feeds the controller for state `k` (10 ms apart): level
/// ground, 1.35 m/s (just below flat_steps' first setpoint, 5 km/h, so the
/// feedback works unsaturated), and the optimiser's open-loop command.
fn state(k: u64) -> (f64, JointState, Odometry, JointState) {
    let t = k as f64 * 0.01;
    let c = config();
    // About flat_steps' first setpoint (5 km/h), swaying ±1 cm/s once a
    // second: an error the thesis's gains (on km/h) follow without
    // saturating the feedback's authority, so a retune shows in the stroke.
    let v = 5.0 / 3.6 + 0.01 * (std::f64::consts::TAU * t).sin();
    let n = v / c.cruise.params.wheel_radius_m;
    let mut js = JointState {
        header: wl_msgs::std_msgs::Header::new(convert::stamp(t), "base_link"),
        ..JointState::default()
    };
    for (name, v, e) in [
        (topics::joints::WHEELS[0], n, 0.0),
        (topics::joints::WHEELS[1], n, 0.0),
        (topics::joints::WHEELS[2], n, 0.0),
        (topics::joints::WHEELS[3], n, 0.0),
        (topics::joints::ENGINE, 150.0, 0.0),
        (topics::joints::HYDROSTAT, 0.0, 1.0e7),
        (topics::joints::PUMP_SWASH, 0.0, 0.0),
    ] {
        js.name.push(name.into());
        js.position.push(if name == topics::joints::PUMP_SWASH {
            0.4
        } else {
            0.0
        });
        js.velocity.push(v);
        js.effort.push(e);
    }
    let mut odom = Odometry::default();
    odom.header.stamp = convert::stamp(t);
    odom.pose.pose.orientation = convert::orientation(0.0, 0.0);
    let opt = convert::command(&wl_node::core::DriveCommand {
        stamp: convert::stamp_of(&js.header),
        stroke: 0.4,
        engine_speed_rad_s: 150.0,
        service_brake_nm: 0.0,
    });
    (t, js, odom, opt)
}

#[test]
fn conventions_a_parameter_set_changes_the_controller_and_a_bad_one_is_refused() {
    // Kp raised 1.5× (3.5 dB, inside Table 4's least margin on the
    // elaborated model, 4.2 dB in the low region); tripled, rule
    // gain-stability refuses it.
    const KP_SCALE: f64 = 1.5;
    let domain = fresh_domain();
    let scn_path = "config/scenarios/flat_steps.yaml";
    let node = Node::start(
        nodes::CRUISE_CONTROLLER,
        domain,
        &[
            "--scenario",
            scn_path,
            "--ros-args",
            "-p",
            "lockstep:=true",
            "-p",
            "use_sim_time:=true",
        ],
    );
    let c = config();
    let scn = scenario("flat_steps");
    let regions = ["low", "intermediate", "high"];
    let (strokes, refused) = rt().block_on(async {
        let mut ros = wl_node::Ros::on_domain("conv_params", domain).unwrap();
        let client = ParamClient::new(
            &mut ros,
            "/cruise_controller",
            ros2_client::ServiceMapping::Cyclone,
        )
        .unwrap();
        let js_pub = ros.publisher::<JointState>(&topics::JOINT_STATES).unwrap();
        let odom_pub = ros.publisher::<Odometry>(&topics::ODOM).unwrap();
        let opt_pub = ros
            .publisher::<JointState>(&topics::OPTIMIZER_COMMAND)
            .unwrap();
        let clock_pub = ros.publisher::<Clock>(&topics::CLOCK).unwrap();
        let cmd = ros
            .subscription::<JointState>(&topics::CRUISE_COMMAND)
            .unwrap();
        // Keep every record until read (the topic's own depth is 1).
        let rosout_all = Topic {
            qos: wl_msgs::topics::Qos {
                depth: 1000,
                ..topics::ROSOUT.qos
            },
            ..topics::ROSOUT
        };
        let rosout = ros.subscription::<Log>(&rosout_all).unwrap();
        ros.spin().unwrap();
        client.wait(Duration::from_secs(60)).await.unwrap();
        let ok = ros
            .wait_until(Duration::from_secs(60), |n| {
                n.subscription_count(&js_pub) >= 1
                    && n.subscription_count(&odom_pub) >= 1
                    && n.subscription_count(&opt_pub) >= 1
                    && n.subscription_count(&clock_pub) >= 1
                    && n.publisher_count(&cmd) >= 1
            })
            .await
            .unwrap();
        assert!(ok, "the controller's topics did not match");
        tokio::time::sleep(Duration::from_millis(300)).await;

        // Descriptors carry the loader's ranges and the file's comments.
        let d = client
            .describe(&["regions.low.kp_per_mps", "anti_windup", "period_s"])
            .await
            .unwrap();
        assert_eq!(d[0].type_, parameter_type::DOUBLE);
        assert_eq!(
            (
                d[0].floating_point_range[0].from_value,
                d[0].floating_point_range[0].to_value
            ),
            (0.0, 100.0)
        );
        assert!(d[0].description.contains("thesis Table 4"), "{:?}", d[0]);
        assert!(d[1].additional_constraints.contains("back_calculation"));
        assert!(d[2].read_only);

        let mut commands = Box::pin(cmd.async_stream());
        let mut strokes = Vec::new();
        let mut refused = Vec::new();
        for k in 0..300u64 {
            if k == 150 {
                // Simulated time for the node's log stamps.
                wl_node::publish(
                    &clock_pub,
                    Clock {
                        clock: convert::stamp(100.5),
                    },
                    &topics::CLOCK,
                )
                .await;
                tokio::time::sleep(Duration::from_millis(200)).await;
                for bad in [
                    vec![("regions.low.kp_per_mps", ParamValue::Double(-1.0))],
                    vec![("regions.low.motor_speed_max_rpm", ParamValue::Double(30.0))],
                    vec![("regions.low.kp_per_mps", ParamValue::String("x".into()))],
                ] {
                    let r = client.set_atomically(&bad).await.unwrap();
                    assert!(!r.successful, "{bad:?} accepted");
                    refused.push(r.reason);
                    let r = client.set(&bad).await.unwrap();
                    assert!(!r[0].successful);
                }
                let kp = client.get(&["regions.low.kp_per_mps"]).await.unwrap();
                assert_eq!(kp, vec![Some(ParamValue::Double(0.7267))], "old value kept");
                let raised: Vec<(String, f64)> = regions
                    .iter()
                    .zip(&c.cruise.params.regions)
                    .map(|(n, r)| (format!("regions.{n}.kp_per_mps"), r.gains.kp * KP_SCALE))
                    .collect();
                let set: Vec<(&str, ParamValue)> = raised
                    .iter()
                    .map(|(n, v)| (n.as_str(), ParamValue::Double(*v)))
                    .collect();
                let r = client.set_atomically(&set).await.unwrap();
                assert!(r.successful, "{}", r.reason);
            }
            let (t, js, odom, opt) = state(k);
            wl_node::publish(&js_pub, js, &topics::JOINT_STATES).await;
            wl_node::publish(&odom_pub, odom, &topics::ODOM).await;
            wl_node::publish(&opt_pub, opt, &topics::OPTIMIZER_COMMAND).await;
            let stroke = within("the command", async {
                loop {
                    let (m, _) = commands.next().await.unwrap().unwrap();
                    let c = convert::drive_command(&m).unwrap();
                    if c.stamp == wl_node::core::Stamp::from_secs(t) {
                        break c.stroke;
                    }
                }
            })
            .await;
            strokes.push(stroke);
        }
        // The refusals were logged on /rosout, stamped with simulated time.
        let mut logs = Box::pin(rosout.async_stream());
        let stamp = within("the refusal on /rosout", async {
            loop {
                let (l, _) = logs.next().await.unwrap().unwrap();
                if l.msg.contains("refused") {
                    break l.stamp.as_secs_f64();
                }
            }
        })
        .await;
        assert!((stamp - 100.5).abs() < 1e-6, "rosout stamp {stamp}");
        drop((commands, logs));
        drop((client, js_pub, odom_pub, opt_pub, clock_pub, cmd, rosout));
        ros.shutdown().await;
        (strokes, refused)
    });
    let _ = node.stop();
    for (r, why) in refused
        .iter()
        .zip(["must be in", "overlap", "wrong parameter type"])
    {
        assert!(r.contains(why), "{r}");
    }

    // The same controller in-process: old gains throughout, and Kp raised
    // at tick 150 (as the node got them, between two states).
    let local = |retune: bool| -> Vec<f64> {
        let mut half = CruiseHalf::new(
            scn.mode,
            &c.plant.plant,
            &c.optimizer.params,
            &c.cruise.params,
            c.cruise.period_s,
        );
        let mut tuned = c.cruise.params.clone();
        for r in &mut tuned.regions {
            r.gains.kp *= KP_SCALE;
        }
        (0..300u64)
            .map(|k| {
                if retune && k == 150 {
                    half.set_params(&tuned);
                }
                let (t, js, odom, _) = state(k);
                let t_state = (t / c.plant.step_s).round() * c.plant.step_s;
                let u: StackInput =
                    convert::plant_reading(&js, convert::grade(&odom.pose.pose.orientation))
                        .unwrap()
                        .with_setpoint(GuardedSetpoint {
                            mps: scn.setpoint_mps.at(t_state),
                        });
                let opt = wl_control::OptimizerOutput {
                    stroke: 0.4,
                    engine_speed_rad_s: 150.0,
                    ..Default::default()
                };
                half.step(&u, &opt).stroke
            })
            .collect()
    };
    let (old, new) = (local(false), local(true));
    assert_eq!(
        strokes, new,
        "the node runs the controller with the new gains"
    );
    let changed = (150..300).any(|k| (old[k] - new[k]).abs() > 1e-3);
    assert!(
        changed,
        "the gains made no difference: the test proves nothing"
    );
    assert!(
        (strokes[150] - strokes[149]).abs() < 0.01,
        "bumpless: {} → {}",
        strokes[149],
        strokes[150]
    );
}

/// `wheel-loader launch --lockstep` of the shipped `name` into `out`; its trace.
fn lockstep_trace(name: &str, out: &std::path::Path) -> Table {
    let scn = root().join(format!("config/scenarios/{name}.yaml"));
    Table::parse(&launch_lockstep(&wheel_loader_bin(), &scn, out))
}

/// Scenario `name` through the four nodes in lockstep, held to the batch
/// run bit for bit, every column (the pitch travels as an /odom
/// quaternion, and the batch run reads it through the same round trip).
fn lockstep_equals_batch_bit_for_bit(name: &str, out: &std::path::Path) -> Table {
    let started = Instant::now();
    let ls = lockstep_trace(name, out);
    eprintln!(
        "{name}: lockstep run {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let batch = batch_trace(name);
    let diff = differences(&ls, &batch);
    eprintln!("{name}: lockstep vs batch differs in {diff:?}");
    assert_bit_for_bit(name, &diff);
    ls
}

/// Lockstep reproduces the batch simulator bit for bit, every column; twice
/// the same run gives the same trace exactly.
#[test]
fn conventions_lockstep_through_the_four_nodes_reproduces_the_batch_simulator() {
    let base = std::env::temp_dir().join(format!("wl-conv-lockstep-{}", std::process::id()));
    for name in ["ramp_10deg", "flat_steps"] {
        lockstep_equals_batch_bit_for_bit(name, &base.join(name));
    }
    let again = lockstep_trace("ramp_10deg", &base.join("again"));
    let first = Table::parse(&std::fs::read_to_string(base.join("ramp_10deg/trace.csv")).unwrap());
    assert_eq!(
        differences(&first, &again),
        vec![],
        "two lockstep runs differ"
    );
    let _ = std::fs::remove_dir_all(&base);
}

/// The descents through the four nodes in lockstep (issue 14): the 10° one
/// held by hydrostatic braking, the 22° one by the service brake, whose
/// torque travels as the `service_brake` joint's effort in
/// `/cruise_controller/command` to plant_sim and back in `/joint_states`.
/// Each reproduces the batch run bit for bit, as the ramp does.
#[test]
fn conventions_descents_in_lockstep_through_the_four_nodes_equal_the_batch_run() {
    let base = std::env::temp_dir().join(format!("wl-conv-descent-{}", std::process::id()));
    for name in ["descent_10deg", "descent_22deg"] {
        let ls = lockstep_equals_batch_bit_for_bit(name, &base.join(name));
        let heat = ls.rows.last().map_or(0.0, |r| r[ls.col("brake_energy_j")]);
        if name == "descent_22deg" {
            assert!(heat > 1e5, "{name}: the service brake took {heat} J");
        } else {
            assert_eq!(heat, 0.0, "{name}: hydrostatic braking holds it alone");
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// The loading cycle through the four nodes in lockstep (issue 14): three
/// V-cycles, forwards into the pile (its resistance computed by plant_sim
/// from the scenario), reverse out, to the truck, reverse back; the batch
/// run bit for bit, as the ramp's.
#[test]
fn conventions_the_loading_cycle_in_lockstep_through_the_four_nodes_equals_the_batch_run() {
    let base = std::env::temp_dir().join(format!("wl-conv-cycle-{}", std::process::id()));
    let ls = lockstep_equals_batch_bit_for_bit("loading_cycle", &base);
    let column = |c: &str| -> Vec<f64> {
        let i = ls.col(c);
        ls.rows.iter().map(|r| r[i]).collect()
    };
    let pile = column("resistance_n").into_iter().fold(0.0, f64::max);
    let speed = column("speed_mps");
    let back = speed.iter().copied().fold(0.0, f64::min);
    let forth = speed.iter().copied().fold(0.0, f64::max);
    assert!(pile > 5000.0, "the pile resisted with {pile} N at most");
    assert!(back < -2.0 && forth > 2.0, "drove {back} .. {forth} m/s");
    let _ = std::fs::remove_dir_all(&base);
}

/// The shipped controlled scenarios all drive straight (heading 0): this
/// one climbs the ramp in a 12° left turn, so the heading the plant puts in
/// `/odom`'s orientation changes the bits of the grade the controller reads
/// back (in about half of all grade and heading pairs). Through the four
/// nodes and composed, lockstep equals the batch run bit for bit, which
/// reads the grade with the heading too (with a heading of 0 it differed
/// by 1.2e-5 Pa in the pressure and 3.3e-12 rad/s in the engine speed
/// command, measured).
#[test]
fn conventions_a_ramp_in_a_turn_in_lockstep_equals_the_batch_run_bit_for_bit() {
    const TURN_RAMP: &str = "\
name: turn_ramp
duration_s: 40
mode: feedback_ff
articulation_deg: [{t_s: 0, value: 12}]
terrain:
  friction: 0.8
  segments:
    - {length_m: 40, slope_deg: 0}
    - {length_m: 60, slope_deg: 10}
    - {length_m: 150, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 13}
";
    let base = std::env::temp_dir().join(format!("wl-conv-turn-{}", std::process::id()));
    std::fs::create_dir_all(&base).unwrap();
    let path = base.join("turn_ramp.yaml");
    std::fs::write(&path, TURN_RAMP).unwrap();
    let scn = wl_sim::Scenario::parse(TURN_RAMP, "turn_ramp.yaml").unwrap();
    let batch = Table::from_trace(&run_with(&scn, &config(), scn.mode));
    let (yaw, pitch) = (batch.col("yaw_rad"), batch.col("pitch_rad"));
    let turned = batch.rows.iter().map(|r| r[yaw]).fold(0.0, f64::max);
    let climbed = batch.rows.iter().map(|r| r[pitch]).fold(0.0, f64::max);
    assert!(
        turned > 3.0 && climbed > 0.17,
        "heading up to {turned} rad, grade up to {climbed} rad"
    );
    for (how, extra) in [
        ("four processes", &[][..]),
        ("composed", &["--composed"][..]),
    ] {
        let started = Instant::now();
        let out = base.join(how.replace(' ', "_"));
        let text = launch_lockstep_with(&wheel_loader_bin(), &path, &out, extra);
        let diff = differences(&Table::parse(&text), &batch);
        eprintln!(
            "turn_ramp, {how}: lockstep run {:.1} s, differs from the batch in {diff:?}",
            started.elapsed().as_secs_f64()
        );
        assert_bit_for_bit(&format!("turn_ramp, {how}"), &diff);
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// The topic table names the terms' layout as the codec defines it.
/// `launch --composed --lockstep`: the four cores in one process, their
/// messages in memory (the grade read as from the `/odom` quaternion, as
/// the batch run reads it), recorded from DDS by the launcher as with four
/// processes: the batch simulator's trace in every column, bit for bit.
#[test]
fn conventions_lockstep_composed_in_one_process_is_the_batch_simulator_bit_for_bit() {
    let base = std::env::temp_dir().join(format!("wl-conv-composed-{}", std::process::id()));
    for name in ["ramp_10deg", "flat_steps"] {
        let scn = root().join(format!("config/scenarios/{name}.yaml"));
        let started = Instant::now();
        let text =
            launch_lockstep_with(&wheel_loader_bin(), &scn, &base.join(name), &["--composed"]);
        eprintln!(
            "{name}: composed lockstep run {:.1} s",
            started.elapsed().as_secs_f64()
        );
        let diff = differences(&Table::parse(&text), &batch_trace(name));
        assert_eq!(
            diff,
            vec![],
            "{name}: composed lockstep differs from the batch"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn conventions_the_terms_topic_names_the_codec_layout() {
    let layout = format!("[{}]", wl_sim::sample_codec::TERMS_FIELDS.join(", "));
    assert!(
        topics::CRUISE_TERMS.what.starts_with(&layout),
        "{} must start with {layout}",
        topics::CRUISE_TERMS.what
    );
}

/// A rosbag2 bag in sqlite3 storage (the tables `ros2 bag record -s
/// sqlite3` makes, as far as a reader needs them) with `/clock` every 10 ms
/// of simulated time, logged 1 ms apart, and `cmd_vel` (the topic
/// `cmd_vel_topic`) at 10 Hz of the given (from_s, speed) steps, logged just
/// after the clock passed.
fn cmd_vel_bag(dir: &std::path::Path, cmd_vel_topic: &str, steps: &[(f64, f64)], until_s: f64) {
    use wl_msgs::geometry_msgs::{Twist, Vector3};
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let db = rusqlite::Connection::open(dir.join("bag_0.db3")).unwrap();
    db.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, \
         serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, \
         timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         INSERT INTO topics VALUES (1, '/clock', 'rosgraph_msgs/msg/Clock', 'cdr', '');",
    )
    .unwrap();
    db.execute(
        "INSERT INTO topics VALUES (2, ?1, 'geometry_msgs/msg/Twist', 'cdr', '')",
        [cmd_vel_topic],
    )
    .unwrap();
    fn cdr<M: serde::Serialize>(m: &M) -> Vec<u8> {
        let mut v = vec![0, 1, 0, 0];
        v.extend(cdr_encoding::to_vec::<M, byteorder::LittleEndian>(m).unwrap());
        v
    }
    let add = |topic: i64, ns: i64, data: Vec<u8>| {
        db.execute(
            "INSERT INTO messages(topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
            rusqlite::params![topic, ns, data],
        )
        .unwrap();
    };
    let t0 = 1_700_000_000_000_000_000i64;
    for k in 0..=(until_s * 100.0).round() as i64 {
        let sim = k as f64 * 0.01;
        add(
            1,
            t0 + k * 1_000_000,
            cdr(&Clock {
                clock: convert::stamp(sim),
            }),
        );
        if k % 10 == 3 {
            let v = steps.iter().rev().find(|s| s.0 <= sim).map_or(0.0, |s| s.1);
            let tw = Twist {
                linear: Vector3::new(v, 0.0, 0.0),
                angular: Vector3::default(),
            };
            add(2, t0 + k * 1_000_000 + 500_000, cdr(&tw));
        }
    }
}

/// `ros2 bag play` into the node set, in lockstep: `launch --lockstep
/// --cmd-vel-bag` publishes the bag's /cmd_vel one per control period and
/// the nodes pair the k-th with the k-th state, so the run equals
/// `simulate --cmd-vel-bag` of the same bag bit for bit (as the scenario's
/// lockstep equals its batch run),
/// an invalid recorded setpoint included, and the setpoint column is the
/// bag's. The bag is a fleet's: its `/loader1/cmd_vel` is replayed into a
/// machine in `/loader1` (`--namespace`); without it the batch run refuses
/// the bag, saying so.
#[test]
fn conventions_a_recorded_cmd_vel_replayed_in_lockstep_reproduces_the_batch_replay() {
    let base = std::env::temp_dir().join(format!("wl-conv-replay-{}", std::process::id()));
    let bag = base.join("bag");
    // 2.5 m/s, a NaN (refused: the last valid setpoint stands), 4 m/s, 1 m/s.
    let steps = [(0.5, 2.5), (6.0, f64::NAN), (7.0, 4.0), (14.0, 1.0)];
    cmd_vel_bag(&bag, "/loader1/cmd_vel", &steps, 20.0);
    let scn = base.join("ramp.yaml");
    std::fs::write(
        &scn,
        "name: replay_ramp\nduration_s: 20\nmode: feedback_ff\nterrain:\n  segments:\n    - {length_m: 15, slope_deg: 0}\n    - {length_m: 60, slope_deg: 6}\nsetpoint:\n  - {t_s: 0, speed_kmh: 20}\n",
    )
    .unwrap();
    let replay = |args: &[&str], ns: &str, out: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
            .current_dir(root())
            .args(args)
            .arg(&scn)
            .arg("--cmd-vel-bag")
            .arg(&bag)
            .args(["--namespace", ns])
            .arg("--out")
            .arg(out)
            .env("ROS_DOMAIN_ID", fresh_domain().to_string())
            .stdin(Stdio::null())
            .output()
            .expect("wheel-loader runs")
    };
    let root_ns = replay(&["simulate", "--quiet"], "/", &base.join("root"));
    let err = String::from_utf8_lossy(&root_ns.stderr);
    assert!(
        !root_ns.status.success() && err.contains("no /cmd_vel") && err.contains("--namespace"),
        "the root namespace's replay of a fleet's bag:\n{err}"
    );
    let run = |args: &[&str], out: &str| {
        let out = base.join(out);
        let o = replay(args, "/loader1", &out);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "{args:?} failed:\n{err}");
        (
            Table::parse(&std::fs::read_to_string(out.join("trace.csv")).unwrap()),
            err,
        )
    };
    let (batch, _) = run(&["simulate", "--quiet"], "batch");
    let started = Instant::now();
    let (ls, log) = run(&["launch", "--lockstep", "--scenario"], "lockstep");
    eprintln!(
        "replay: lockstep run {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert!(
        log.contains("lockstep setpoint refused"),
        "the NaN was not refused:\n{log}"
    );
    let diff = differences(&ls, &batch);
    eprintln!("replay: lockstep vs batch differs in {diff:?}");
    assert_bit_for_bit("replay", &diff);
    // The operator was the bag, not the scenario's 20 km/h: the setpoint
    // column follows the recorded steps (from the tick after the message).
    let (t, sp, v) = (
        batch.col("t_s"),
        batch.col("setpoint_mps"),
        batch.col("speed_mps"),
    );
    let at = |t_s: f64| {
        let row = batch.rows.iter().find(|r| r[t] >= t_s - 1e-9).unwrap();
        (row[sp], row[v])
    };
    assert_eq!(at(0.2).0, 0.0);
    assert_eq!(at(5.0).0, 2.5);
    assert_eq!(at(10.0).0, 4.0);
    assert_eq!(at(19.0).0, 1.0);
    assert!(
        (at(6.9).1 - 2.5).abs() < 0.1,
        "the NaN moved the machine: {:?}",
        at(6.9)
    );
    assert!(
        (at(13.9).1 - 4.0).abs() < 0.2,
        "4 m/s not reached: {:?}",
        at(13.9)
    );
    let _ = std::fs::remove_dir_all(&base);
}

/// Two `launch --lockstep` on one domain (a second node set, by mistake)
/// pair each other's messages: neither may hang. Each ends on its own, by
/// finishing or by giving up with `--stall-timeout` (or being refused at
/// start), and a failure says why. Before the stall timeout, two such runs
/// held CI for 80 minutes.
#[test]
fn conventions_two_lockstep_node_sets_on_one_domain_never_hang() {
    let base = std::env::temp_dir().join(format!("wl-conv-twice-{}", std::process::id()));
    let scn = root().join("config/scenarios/ramp_10deg.yaml");
    let domain = fresh_domain().to_string();
    let start = |name: &str| {
        Logged::spawn(
            wheel_loader(&domain)
                .args(["launch", "--lockstep", "--stall-timeout", "10"])
                .arg("--scenario")
                .arg(&scn)
                .arg("--out")
                .arg(base.join(name)),
        )
    };
    let mut runs = [start("a"), start("b")];
    // A bound for a hang, not a timing: each run's own stall timeout is 10 s.
    let deadline = Instant::now() + Duration::from_secs(240);
    while runs
        .iter_mut()
        .any(|r| r.child.try_wait().unwrap().is_none())
    {
        if Instant::now() > deadline {
            for r in &mut runs {
                let _ = r.child.kill();
            }
            panic!("a lockstep launch on a shared domain hung");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    for run in runs {
        let (status, err) = run.finish();
        eprintln!("exit {status}:\n{err}");
        if !status.success() {
            assert!(
                err.contains("no simulated progress") || err.contains("ROS_DOMAIN_ID"),
                "failed without saying why:\n{err}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}
