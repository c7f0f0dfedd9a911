//! DDS Security on the wire: the node set under Enforce with a keystore
//! made by `wheel-loader security generate-artifacts` from the shipped
//! policy, and peers of every kind beside it. The handshakes of DDS Security
//! can stall for good (docs/dev/ros2-client-notes.md, "DDS Security"): a
//! peer that never matches is made again (a few times), and nothing here is
//! a timed assertion; the time limits only end a test that would hang.
//!
//! Load: five secured participants and a rogue; verified at load 2-16 on
//! two cores.

// Test helpers panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use crate::util::{fresh_domain, root};
use futures::StreamExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use wl_msgs::geometry_msgs::{Twist, Vector3};
use wl_msgs::nav_msgs::Odometry;
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::topics::{self, nodes};
use wl_node::policy;
use wl_node::security::SecurityEnv;
use wl_node::{Ros, RosArgs};

fn wheel_loader() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_wheel-loader"))
}

/// A keystore for `domain` with every enclave of config/security/policy.xml.
fn keystore(domain: u16, name: &str) -> PathBuf {
    let ks = std::env::temp_dir().join(format!("wl-sec-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&ks);
    let st = Command::new(wheel_loader())
        .current_dir(root())
        .args(["security", "generate-artifacts"])
        .arg(&ks)
        .arg("config/security/policy.xml")
        .env("ROS_DOMAIN_ID", domain.to_string())
        .status()
        .unwrap();
    assert!(st.success(), "generate-artifacts");
    ks
}

/// The environment of a secured process (Enforce) with `ks`.
fn secured(c: &mut Command, ks: &Path, domain: u16) {
    c.env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_DISTRO", "jazzy")
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", ks)
        .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE");
}

fn log_to() -> Stdio {
    if std::env::var_os("WL_NODE_LOG").is_some() {
        Stdio::inherit()
    } else {
        Stdio::null()
    }
}

/// The four nodes, secured, each in its enclave; killed (by PID) on drop.
struct SecuredSet(Vec<Child>);

impl SecuredSet {
    fn start(ks: &Path, domain: u16) -> Self {
        let bin_dir = wheel_loader().parent().unwrap().to_path_buf();
        Self(
            nodes::ALL
                .iter()
                .map(|n| {
                    let mut c = Command::new(bin_dir.join(n));
                    c.current_dir(root())
                        .args(["--ros-args", "--enclave", &format!("/{n}")])
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(log_to());
                    secured(&mut c, ks, domain);
                    c.spawn().unwrap()
                })
                .collect(),
        )
    }
}

impl Drop for SecuredSet {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

/// A test participant: `sec` (None: unsecured) in `enclave`, without
/// `/rosout` (the `/recorder` may not write it).
fn participant(name: &str, domain: u16, sec: Option<&SecurityEnv>, enclave: &str) -> Ros {
    let args = RosArgs {
        enclave: Some(enclave.into()),
        rosout: Some(false),
        ..RosArgs::default()
    };
    Ros::open_with(
        name,
        "/",
        domain,
        &args,
        sec.unwrap_or(&SecurityEnv::default()),
    )
    .unwrap()
}

fn twist(v: f64) -> Twist {
    Twist {
        linear: Vector3::new(v, 0.0, 0.0),
        angular: Vector3::default(),
    }
}

/// The operator's participant: drives `/cmd_vel` and records `/odom`.
struct Operator {
    ros: Ros,
    vel: ros2_client::Publisher<Twist>,
    odom: ros2_client::Subscription<Odometry>,
    /// `/odom` seen: (stamp, speed m/s).
    seen: Vec<(f64, f64)>,
}

impl Operator {
    /// Joins as `/operator` and waits for the first `/odom`; a participant
    /// that has seen none after 30 s is made again (a stalled handshake),
    /// at most 4 times.
    async fn join(domain: u16, sec: &SecurityEnv) -> Option<Self> {
        for attempt in 0..5 {
            let mut ros = participant("operator", domain, Some(sec), policy::OPERATOR);
            let vel = ros.publisher::<Twist>(&topics::CMD_VEL).unwrap();
            let odom = ros.subscription::<Odometry>(&topics::ODOM).unwrap();
            ros.spin().unwrap();
            let mut op = Self {
                ros,
                vel,
                odom,
                seen: Vec::new(),
            };
            op.run(None, Duration::from_secs(30), |o| !o.is_empty())
                .await;
            if !op.seen.is_empty() {
                return Some(op);
            }
            eprintln!("operator: no /odom (attempt {attempt}): a stalled handshake; joining again");
            op.shutdown().await;
        }
        None
    }

    /// Drives `speed` (None: publishes nothing) every 50 ms and records
    /// `/odom` until `done` or `limit`.
    async fn run(
        &mut self,
        speed: Option<f64>,
        limit: Duration,
        mut done: impl FnMut(&[(f64, f64)]) -> bool,
    ) {
        let began = Instant::now();
        let mut stream = Box::pin(self.odom.async_stream());
        let mut tick = tokio::time::interval(Duration::from_millis(50));
        let n0 = self.seen.len();
        while began.elapsed() < limit && !done(&self.seen[n0..]) {
            tokio::select! {
                m = stream.next() => if let Some(Ok((o, _))) = m {
                    self.seen.push((wl_node::convert::secs(&o.header), o.twist.twist.linear.x));
                },
                _ = tick.tick() => if let Some(v) = speed {
                    wl_node::publish(&self.vel, twist(v), &topics::CMD_VEL).await;
                },
            }
        }
    }

    async fn shutdown(self) {
        drop((self.vel, self.odom));
        self.ros.shutdown().await;
    }
}

/// With the node set secured: an unsecured peer neither reads a sample nor
/// moves the machine with a rogue `/cmd_vel` and `/cruise_controller/command`;
/// an identity without write permission cannot make a `/cmd_vel` or command
/// writer; the `/operator` enclave drives the machine; `record` as
/// `/recorder` records it.
#[test]
fn security_only_the_authorised_enclaves_read_and_drive_the_secured_node_set() {
    let domain = fresh_domain();
    let ks = keystore(domain, "set");
    let sec = SecurityEnv::enforce(&ks);
    let _set = SecuredSet::start(&ks, domain);
    let rt = runtime();
    // record as /recorder, for the whole test.
    let bag = std::env::temp_dir().join(format!("wl-sec-{}-bag", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    let mut record = Command::new(wheel_loader());
    record
        .current_dir(root())
        .args([
            "record",
            "--duration",
            "60",
            "--topics",
            "/odom,/joint_states",
            "--out",
        ])
        .arg(&bag)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    secured(&mut record, &ks, domain);
    let record = record.spawn().unwrap();
    let mut op = rt
        .block_on(Operator::join(domain, &sec))
        .expect("the /operator never saw /odom of the secured node set");

    // 1. A rogue without credentials: subscribes to the state, commands
    // full reverse stroke and 5 m/s for 8 s, while the operator watches.
    let rogue_seen = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let rogue = {
        let seen = rogue_seen.clone();
        std::thread::spawn(move || {
            runtime().block_on(async {
                let mut ros = participant("rogue", domain, None, "/");
                let vel = ros.publisher::<Twist>(&topics::CMD_VEL).unwrap();
                let cmd = ros
                    .publisher::<JointState>(&topics::CRUISE_COMMAND)
                    .unwrap();
                let js = ros
                    .subscription::<JointState>(&topics::JOINT_STATES)
                    .unwrap();
                let odom = ros.subscription::<Odometry>(&topics::ODOM).unwrap();
                ros.spin().unwrap();
                let reverse = wl_node::convert::command(&wl_node::core::DriveCommand {
                    stamp: wl_node::convert::stamp_of(&Default::default()),
                    stroke: -1.0,
                    engine_speed_rad_s: 250.0,
                    service_brake_nm: 0.0,
                });
                let began = Instant::now();
                while began.elapsed() < Duration::from_secs(8) {
                    wl_node::publish(&vel, twist(5.0), &topics::CMD_VEL).await;
                    wl_node::publish(&cmd, reverse.clone(), &topics::CRUISE_COMMAND).await;
                    while let Ok(Some(_)) = js.take() {
                        seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                    while let Ok(Some(_)) = odom.take() {
                        seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
                drop((vel, cmd, js, odom));
                ros.shutdown().await;
            })
        })
    };
    let from = op.seen.len();
    rt.block_on(op.run(None, Duration::from_secs(10), |_| false));
    rogue.join().unwrap();
    let rogue_seen = rogue_seen.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(rogue_seen, 0, "the unsecured peer read state samples");
    // The operator saw the machine through the rogue's 8 s (RustDDS's
    // secured links lose samples under load: a span, not a count).
    let watched = &op.seen[from..];
    let span = watched.last().map_or(0.0, |l| l.0) - watched.first().map_or(0.0, |f| f.0);
    assert!(
        span > 5.0,
        "the operator saw {} /odom over {span:.1} s while the rogue ran",
        watched.len()
    );
    let fastest = watched.iter().map(|o| o.1.abs()).fold(0.0, f64::max);
    assert!(
        fastest < 0.05,
        "the machine moved under the rogue's commands: {fastest} m/s"
    );

    // 2. A valid identity without write permission (the recorder) cannot
    // make a /cmd_vel or command writer: its own access control refuses.
    let mut rec = participant("not_an_operator", domain, Some(&sec), policy::RECORDER);
    for t in [
        &topics::CMD_VEL,
        &topics::CRUISE_COMMAND,
        &topics::OPTIMIZER_COMMAND,
    ] {
        let e = if t.carries::<Twist>() {
            rec.publisher::<Twist>(t).err()
        } else {
            rec.publisher::<JointState>(t).err()
        };
        let e = e.map(|e| format!("{e:#}")).unwrap_or_default();
        assert!(e.contains("Not allowed"), "{}: {e}", t.name);
    }
    rt.block_on(rec.shutdown());

    // 3. The operator drives. A /cmd_vel writer whose key exchange RustDDS
    // lost reaches no controller (docs/dev/ros2-client-notes.md, DDS
    // Security): after 30 s without effect the operator makes a new writer
    // (a new endpoint, a new exchange), at most twice.
    let from = op.seen.len();
    for attempt in 0..3 {
        rt.block_on(op.run(Some(2.0), Duration::from_secs(30), |o| {
            o.last().is_some_and(|l| l.1 > 1.5)
        }));
        if op.seen[from..].last().is_some_and(|l| l.1 > 1.5) {
            break;
        }
        eprintln!("operator: /cmd_vel had no effect (attempt {attempt}): a lost key exchange; a new writer");
        op.vel = op.ros.publisher::<Twist>(&topics::CMD_VEL).unwrap();
    }
    let top = op.seen[from..].iter().map(|o| o.1).fold(0.0, f64::max);
    assert!(
        top > 1.5,
        "the operator's 2 m/s did not drive the machine: {top} m/s"
    );
    rt.block_on(op.shutdown());

    // 4. record as /recorder recorded the run.
    let out = record.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "record: {log}");
    let odom_n: u64 = log
        .split("/odom ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(odom_n > 0, "record as /recorder recorded no /odom: {log}");
    let _ = std::fs::remove_dir_all(&bag);
    let _ = std::fs::remove_dir_all(&ks);
}
