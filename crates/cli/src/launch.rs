//! `wheel-loader launch`: the four nodes as child processes, like
//! `ros2 launch`. Their log lines come out prefixed with their name; Ctrl-C
//! (or SIGTERM) stops them all, and so does one of them dying, which is
//! reported with its exit status and last words. A killed launcher takes
//! its nodes with it (each asks the kernel for SIGTERM on its parent's
//! death), so none is left orphaned on the graph.
//!
//! With `--respawn` (ros2 launch's `respawn=True`) a node that dies is
//! reported and started again with the same arguments after
//! `--respawn-delay` seconds, at most `--respawn-max` times per node; one
//! more death stops the set as without it. The restarted controllers start
//! bumpless from the measured state (docs/safety.md). With `--scenario`
//! plant_sim is not restarted: it holds the scenario's world, and a new
//! one would start it over.
//!
//! With `--scenario` the launcher also joins the DDS graph: it drives
//! `/cmd_vel` with the scenario's setpoint (one period ahead of the plant's
//! clock, so each tick sees the setpoint the batch simulator would), records
//! `/plant_sim/sample` and `/cruise_controller/terms`, and when the plant
//! reaches the scenario's end writes the same trace.csv, summary.json and
//! plots as `simulate` (through the same code). Without one it runs until
//! stopped, the nodes controlling at 100 Hz on the wall clock and obeying
//! `/cmd_vel`.
//!
//! `--secure KEYSTORE` runs every participant under DDS Security, Enforce,
//! each node in the enclave of its name (`/plant_sim`, …; `--composed`:
//! `/node_container`) and the launcher's own in `/launch`, as the shipped
//! policy (config/security/policy.xml) grants them; the keystore is made by
//! `wheel-loader security generate-artifacts KEYSTORE config/security/policy.xml`.
//!
//! `--isolated` re-runs the launch inside a private network namespace
//! (`scripts/in-netns`: loopback only, multicast on), so no DDS traffic can
//! reach the network.

use anyhow::{anyhow, bail, Context as _, Result};
use futures::StreamExt;
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use wl_msgs::geometry_msgs::{Twist, Vector3};
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics::{self, nodes};
use wl_node::next_or_pending;
use wl_node::security::SecurityEnv;
use wl_node::{publish, Ros};
use wl_sim::record::{decode_sample, decode_terms, Recorder};

/// Arguments of `launch`.
#[derive(clap::Args)]
pub struct Args {
    /// ROS 2 parameter file for every node.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params_file: PathBuf,
    /// Scenario to drive and record (else: run until stopped, obeying /cmd_vel).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Run the node set inside a private network namespace (loopback only).
    #[arg(long)]
    pub isolated: bool,
    /// Output directory for the scenario's trace, summary and plots
    /// (default `out/<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Drive mode of the controller when there is no scenario.
    #[arg(long, default_value = "feedback_ff", value_parser = ["open_loop", "feedback", "feedback_ff", "predictive"])]
    pub mode: String,
    /// Lockstep (`-p lockstep:=true` on every node): the plant advances
    /// `/clock` one control period only once the command for the current
    /// one has arrived, so the run goes as fast as the node set answers and
    /// reproduces `simulate` (needs --scenario).
    #[arg(long, requires = "scenario")]
    pub lockstep: bool,
    /// Replay the `/cmd_vel` of a rosbag2 bag (e.g. from `ros2 bag record
    /// -a`) into the node set in lockstep, as `ros2 bag play` would but paced
    /// by the plant: one message per control period, stamped with its state's
    /// time (`-p lockstep_operator:=cmd_vel`), so the run equals
    /// `simulate --cmd-vel-bag` with the same bag.
    #[arg(long, value_name = "BAG", requires = "lockstep")]
    pub cmd_vel_bag: Option<PathBuf>,
    /// Start every node under SCHED_FIFO at this priority (`chrt -f`, 1-99;
    /// needs root or CAP_SYS_NICE): on a busy machine the control loop's
    /// tail latency is then its own, not the scheduler's (docs/measurements.md).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=99))]
    pub realtime: Option<u8>,
    /// Run the four nodes in one process, `node_container` (as an rclcpp
    /// component container with intra-process communication): messages
    /// between them pass in memory, and every topic is still published on
    /// DDS by its node, with the same node names and parameter services.
    #[arg(long)]
    pub composed: bool,
    /// Restart a node that dies, with the same arguments (ros2 launch's
    /// `respawn=True`); without it one node dying stops them all.
    #[arg(long)]
    pub respawn: bool,
    /// Seconds between a node's death and its restart (`respawn_delay`).
    #[arg(long, default_value_t = 1.0, requires = "respawn", value_parser = parse_delay)]
    pub respawn_delay: f64,
    /// Restarts allowed per node; its next death stops the node set.
    #[arg(long, default_value_t = 5, requires = "respawn")]
    pub respawn_max: u32,
    /// Serve the graph live to Foxglove or Lichtblick on ADDR:PORT (default
    /// 127.0.0.1:8765), as `wheel-loader bridge` does (docs/interop.md).
    #[arg(long, num_args = 0..=1, default_missing_value = crate::bridge::DEFAULT_LISTEN, value_name = "ADDR:PORT")]
    pub foxglove: Option<std::net::SocketAddr>,
    /// Give up on a scenario whose simulated time has not advanced for this
    /// many wall-clock seconds (0: wait for ever), naming what was last
    /// heard: a lockstep run waits on every message, so a node set that
    /// stopped answering (another node set on the domain, a stuck node)
    /// would otherwise hold the launcher for good.
    #[arg(long, default_value_t = 60.0, value_name = "S", value_parser = parse_delay)]
    pub stall_timeout: f64,
    /// Start only these nodes (comma-separated, e.g.
    /// `plant_sim,terrain_pitch`); the others run elsewhere on the same
    /// domain, on another host for instance, started by hand with the same
    /// scenario and parameters (docs/nodes.md, "Across hosts").
    #[arg(long, value_delimiter = ',', value_name = "NODES", conflicts_with = "composed", value_parser = parse_node)]
    pub only: Vec<&'static str>,
    /// Run the machine in this namespace (`/loader1`): every node gets
    /// `-r __ns:=NS`, so its topics (`/loader1/cmd_vel`, `/loader1/odom`,
    /// …), parameter services and tf frames (`loader1/odom`) move with it;
    /// `/rosout`, `/parameter_events` and `/clock` stay global. Several
    /// machines can then share a domain (docs/nodes.md, "Fleets").
    #[arg(long, value_name = "NS", default_value = "/", value_parser = parse_namespace)]
    pub namespace: String,
    /// DDS Security (Enforce) with this SROS2 keystore: each node in its
    /// own enclave, the launcher in `/launch` (docs/safety.md "DDS Security").
    #[arg(long, value_name = "KEYSTORE")]
    pub secure: Option<PathBuf>,
}

/// An absolute ROS namespace (`/`, `/a`, `/a/b`).
pub(crate) fn parse_namespace(s: &str) -> Result<String, String> {
    if wl_node::args::valid_namespace(s) {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "{s:?} is not a namespace (/ or /a/b, tokens [A-Za-z_][A-Za-z0-9_]*)"
        ))
    }
}

/// One of the four node names.
fn parse_node(s: &str) -> Result<&'static str, String> {
    nodes::ALL
        .into_iter()
        .find(|n| *n == s)
        .ok_or_else(|| format!("{s:?} is not a node of the set ({})", nodes::ALL.join(", ")))
}

/// Why a scenario run was given up: no simulated progress for `timeout_s`.
fn stall_message(
    timeout_s: f64,
    t: Option<f64>,
    clock_k: Option<u64>,
    sent_to: Option<u64>,
) -> String {
    let at = t.map_or_else(
        || "before the first sample".to_owned(),
        |t| format!("at t = {t:.3} s"),
    );
    let clock = match (clock_k, sent_to) {
        (Some(k), Some(s)) => format!("; /clock at tick {k}, /cmd_vel sent up to tick {s}"),
        (Some(k), None) => format!("; /clock at tick {k}"),
        _ => String::new(),
    };
    format!(
        "no simulated progress for {timeout_s} s {at}{clock}: a node stopped answering, or another \
         node set shares this ROS_DOMAIN_ID (pick another, e.g. ROS_DOMAIN_ID=42); \
         --stall-timeout 0 waits for ever"
    )
}

/// A delay in seconds: finite and not negative.
fn parse_delay(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a delay in seconds (a number >= 0)")),
    }
}

/// When and how often a dead node is restarted (`--respawn`).
#[derive(Debug, Clone, Copy)]
struct Respawn {
    delay: Duration,
    max: u32,
}

/// The executable of `--composed`: the four nodes in one process.
const CONTAINER: &str = "node_container";

/// Set in the environment of a launch re-run inside the namespace.
const INSIDE_ENV: &str = "WL_LAUNCH_ISOLATED";

/// `wheel-loader launch`.
pub fn run(a: &Args) -> Result<()> {
    if a.isolated && std::env::var_os(INSIDE_ENV).is_none() {
        return run_isolated(a.foxglove);
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(launch(a))
}

/// The script that makes the namespace: beside the working directory's
/// checkout, else the one this binary was built from.
fn in_netns() -> Result<PathBuf> {
    let here = PathBuf::from("scripts/in-netns");
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/in-netns");
    [here, built]
        .into_iter()
        .find(|p| p.is_file())
        .context("scripts/in-netns not found (run from the repository, or without --isolated inside your own namespace)")
}

fn run_isolated(foxglove: Option<std::net::SocketAddr>) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the wheel-loader executable")?;
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--isolated")
        .collect();
    let script = in_netns()?;
    eprintln!(
        "launch: inside a private network namespace ({})",
        script.display()
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    let mut cmd = Command::new(&script);
    cmd.arg(&exe).args(&args).env(INSIDE_ENV, "1");
    // The bridge inside is reached through a Unix socket (bridge::forward).
    let socket = crate::bridge::forward::socket_path(std::process::id());
    if let Some(addr) = foxglove {
        let host = rt.block_on(crate::bridge::forward::host_side(addr, socket.clone()))?;
        rt.spawn(host);
        cmd.env(crate::bridge::forward::SOCKET_ENV, &socket);
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot run {}", script.display()))?;
    // Ctrl-C reaches the whole process group; the launch inside stops the
    // nodes and exits, and this one waits for it instead of dying first.
    let status = rt.block_on(async {
        let _hold_sigint =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt());
        let _hold_sigterm =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate());
        tokio::task::spawn_blocking(move || child.wait()).await
    })??;
    if foxglove.is_some() {
        let _ = std::fs::remove_file(&socket);
    }
    match status.code() {
        Some(0) => Ok(()),
        _ => bail!("the isolated launch ended with {}", describe(status)),
    }
}

/// "exit code 3" or "signal 9 (SIGKILL)".
pub fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => match Signal::try_from(s) {
            Ok(sig) => format!("signal {s} ({})", sig.as_str()),
            Err(_) => format!("signal {s}"),
        },
        (None, None) => "an unknown status".into(),
    }
}

/// A running node, the last lines it wrote, and how to start it again.
struct Proc {
    name: &'static str,
    child: Child,
    tail: Arc<Mutex<VecDeque<String>>>,
    bin_dir: PathBuf,
    args: Vec<String>,
    realtime: Option<u8>,
    /// Environment set for it (DDS Security).
    env: Vec<(&'static str, String)>,
    /// Restarted when it dies (`--respawn`, and not exempt).
    respawn: Option<Respawn>,
    restarts: u32,
    /// Dead, to be started again at this instant.
    restart_at: Option<Instant>,
}

/// Prints each line of `r` as `[name] line` and keeps the last few.
fn relay(
    name: &'static str,
    r: impl std::io::Read + Send + 'static,
    tail: Arc<Mutex<VecDeque<String>>>,
) {
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            let _ = writeln!(std::io::stderr().lock(), "[{name}] {line}");
            if let Ok(mut t) = tail.lock() {
                t.push_back(line);
                if t.len() > 5 {
                    t.pop_front();
                }
            }
        }
    });
}

fn spawn(
    name: &'static str,
    bin_dir: &Path,
    args: &[String],
    realtime: Option<u8>,
    env: &[(&'static str, String)],
) -> Result<Proc> {
    let bin = bin_dir.join(name);
    if !bin.is_file() {
        bail!(
            "node executable {} not found (build the node set with `cargo build --release`)",
            bin.display()
        );
    }
    // chrt execs the node, so the child's PID is the node's.
    let mut cmd = match realtime {
        Some(prio) => {
            let mut c = Command::new("chrt");
            c.arg("-f").arg(prio.to_string()).arg(&bin);
            c
        }
        None => Command::new(&bin),
    };
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if std::env::var_os("ROS_DISTRO").is_none() {
        cmd.env("ROS_DISTRO", "jazzy");
    }
    cmd.env(wl_node::LAUNCHER_PID_ENV, std::process::id().to_string());
    if !env.is_empty() {
        // Each node in its own enclave, not one the launcher's caller named.
        cmd.env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE");
        cmd.envs(env.iter().map(|(k, v)| (k, v)));
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot start {}", bin.display()))?;
    let tail = Arc::new(Mutex::new(VecDeque::new()));
    if let Some(o) = child.stdout.take() {
        relay(name, o, tail.clone());
    }
    if let Some(e) = child.stderr.take() {
        relay(name, e, tail.clone());
    }
    eprintln!("launch: started {name} (pid {})", child.id());
    Ok(Proc {
        name,
        child,
        tail,
        bin_dir: bin_dir.to_path_buf(),
        args: args.to_vec(),
        realtime,
        env: env.to_vec(),
        respawn: None,
        restarts: 0,
        restart_at: None,
    })
}

impl Proc {
    /// Starts the node again with the same arguments.
    fn restart(&mut self) -> Result<()> {
        let new = spawn(
            self.name,
            &self.bin_dir,
            &self.args,
            self.realtime,
            &self.env,
        )?;
        self.child = new.child;
        self.tail = new.tail;
        self.restarts += 1;
        self.restart_at = None;
        Ok(())
    }
}

/// Why `p` has exited, if it has: its status and last lines.
fn death(p: &mut Proc) -> Option<String> {
    let st = p.child.try_wait().ok()??;
    // Let the relay threads print its last lines first.
    std::thread::sleep(Duration::from_millis(100));
    let last = p
        .tail
        .lock()
        .map(|t| t.iter().cloned().collect::<Vec<_>>().join(" | "))
        .unwrap_or_default();
    Some(format!(
        "{} (pid {}) died: {}{}",
        p.name,
        p.child.id(),
        describe(st),
        if last.is_empty() {
            String::new()
        } else {
            format!("; its last lines: {last}")
        }
    ))
}

/// Looks after the nodes: one that has died is restarted when its policy
/// allows (reported on stderr), else the reason to stop them all.
fn find_dead(procs: &mut [Proc]) -> Option<String> {
    for p in procs.iter_mut() {
        if let Some(at) = p.restart_at {
            if Instant::now() >= at {
                if let Err(e) = p.restart() {
                    return Some(format!("cannot restart {}: {e:#}", p.name));
                }
            }
            continue;
        }
        let Some(why) = death(p) else { continue };
        match p.respawn {
            Some(r) if p.restarts < r.max => {
                eprintln!(
                    "launch: {why}; restarting it in {:.1} s (restart {} of {})",
                    r.delay.as_secs_f64(),
                    p.restarts + 1,
                    r.max
                );
                p.restart_at = Some(Instant::now() + r.delay);
            }
            Some(r) => {
                return Some(format!(
                    "{why}; restarted {} times already (--respawn-max {})",
                    p.restarts, r.max
                ))
            }
            None => return Some(why),
        }
    }
    None
}

/// SIGINT to every node still running, then SIGKILL after 5 s.
fn stop_all(procs: &mut [Proc]) {
    for p in procs.iter_mut() {
        if matches!(p.child.try_wait(), Ok(None)) {
            if let Ok(pid) = i32::try_from(p.child.id()) {
                let _ = kill(Pid::from_raw(pid), Signal::SIGINT);
            }
        }
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    for p in procs.iter_mut() {
        loop {
            match p.child.try_wait() {
                Ok(Some(st)) => {
                    eprintln!("launch: {} stopped ({})", p.name, describe(st));
                    break;
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                _ => {
                    eprintln!("launch: {} did not stop in 5 s; killing it", p.name);
                    let _ = p.child.kill();
                    let _ = p.child.wait();
                    break;
                }
            }
        }
    }
}

async fn launch(a: &Args) -> Result<()> {
    let params = std::path::absolute(&a.params_file)
        .with_context(|| format!("bad path {}", a.params_file.display()))?;
    // Check files before starting anything (a bad key is an error here, not a dead node).
    let mut setup = match &a.scenario {
        Some(s) => Some(crate::simulate::setup(s, &params, None, None)?),
        None => {
            wl_params::MachineConfig::load(&params)?;
            None
        }
    };
    let replay = match (&mut setup, &a.cmd_vel_bag) {
        (Some(s), Some(bag)) => Some(s.replay_cmd_vel(bag)?),
        _ => None,
    };
    let domain = wl_node::domain_id()?;
    let security = match &a.secure {
        Some(ks) => Some(secure_keystore(ks, a.composed)?),
        None => None,
    };
    let bin_dir = std::env::current_exe()
        .context("cannot find the wheel-loader executable")?
        .parent()
        .map(Path::to_path_buf)
        .context("the executable has no directory")?;
    // Project options first, then the ROS arguments in rcl form (as
    // `ros2 launch` passes them).
    let mut app = Vec::new();
    if let Some(s) = &a.scenario {
        let abs = std::path::absolute(s).with_context(|| format!("bad path {}", s.display()))?;
        app.extend(["--scenario".into(), abs.display().to_string()]);
    } else {
        app.extend(["--mode".into(), a.mode.clone()]);
    }
    let mut ros_args = vec![
        "--ros-args".to_string(),
        "--params-file".into(),
        params.display().to_string(),
    ];
    if a.namespace != "/" {
        ros_args.extend(["-r".into(), format!("__ns:={}", a.namespace)]);
    }
    if a.lockstep {
        ros_args.extend(["-p".into(), "lockstep:=true".into()]);
    }
    if replay.is_some() {
        ros_args.extend(["-p".into(), "lockstep_operator:=cmd_vel".into()]);
    }
    eprintln!(
        "launch: ROS_DOMAIN_ID {domain}{}; {}",
        if a.namespace == "/" {
            String::new()
        } else {
            format!(", namespace {}", a.namespace)
        },
        match &setup {
            Some(s) => format!(
                "scenario {} ({} s, {})",
                s.scenario.name,
                s.scenario.duration_s,
                s.mode.name()
            ),
            None => "no scenario: running until stopped, obeying /cmd_vel".into(),
        }
    );

    if !a.only.is_empty() {
        let elsewhere: Vec<&str> = nodes::ALL
            .into_iter()
            .filter(|n| !a.only.contains(n))
            .collect();
        eprintln!(
            "launch: starting only {}; expecting {} on the graph",
            a.only.join(", "),
            if elsewhere.is_empty() {
                "nothing else".to_owned()
            } else {
                elsewhere.join(", ")
            }
        );
    }
    let starts_a_plant = a.composed || a.only.is_empty() || a.only.contains(&nodes::PLANT_SIM);
    // The launcher's own security (`--secure`, else the environment's).
    let own_security = security
        .as_ref()
        .map_or_else(SecurityEnv::from_env, |(s, _)| s.clone());
    if starts_a_plant {
        refuse_a_domain_with_a_plant(domain, &a.namespace, &own_security).await?;
    }
    let _bridge = match a.foxglove {
        Some(addr) => Some(crate::bridge::start_background(
            addr,
            std::env::var_os(crate::bridge::forward::SOCKET_ENV).map(PathBuf::from),
        )?),
        None => None,
    };
    // The recorder joins first, so the plant's wait for the graph sees it.
    let recorder = match &setup {
        Some(_) => Some(RecorderNode::new(
            replay.is_some(),
            &a.namespace,
            &own_security,
        )?),
        None => None,
    };
    let respawn = a.respawn.then(|| Respawn {
        delay: Duration::from_secs_f64(a.respawn_delay),
        max: a.respawn_max,
    });
    let mut procs = Vec::new();
    let names: &[&'static str] = if a.composed {
        &[CONTAINER]
    } else if !a.only.is_empty() {
        &a.only
    } else {
        &nodes::ALL
    };
    for &name in names {
        let mut args = app.clone();
        let holds_world = name == nodes::PLANT_SIM || name == CONTAINER;
        if holds_world && setup.is_some() {
            args.push("--wait-for-graph".into());
        }
        args.extend(ros_args.iter().cloned());
        if security.is_some() {
            args.extend(["--enclave".into(), enclave_of(name)]);
        }
        let env = security.as_ref().map_or(&[][..], |(_, e)| &e[..]);
        match spawn(name, &bin_dir, &args, a.realtime, env) {
            Ok(mut p) => {
                // The scenario's world lives in plant_sim: a new one would start it over.
                if !(holds_world && setup.is_some()) {
                    p.respawn = respawn;
                }
                procs.push(p)
            }
            Err(e) => {
                stop_all(&mut procs);
                return Err(e);
            }
        }
    }

    let outcome = match (recorder, &setup) {
        (Some(rec), Some(s)) => rec.drive(s, replay.as_ref(), &mut procs, a).await,
        _ => supervise(&mut procs).await,
    };
    stop_all(&mut procs);
    outcome
}

/// How long the launcher listens for a node set already on the domain
/// before it starts its own: participants announce themselves at once and
/// their endpoints follow within a few hundred milliseconds on one host.
const DISCOVERY_WAIT: Duration = Duration::from_secs(2);

/// The domain already carries a plant's `/joint_states` in the namespace
/// `ns`: a second node set would pair with the first one (its controllers
/// driving the other plant), so the launch is refused and says how to pick
/// another domain (or namespace: machines in other namespaces are a fleet).
/// Under DDS Security it looks as `/launch` (an unsecured participant sees
/// no secured writer), for as long: a handshake that is not done by then
/// hides the other set.
async fn refuse_a_domain_with_a_plant(domain: u16, ns: &str, security: &SecurityEnv) -> Result<()> {
    let args = wl_node::RosArgs {
        enclave: Some(wl_node::policy::LAUNCH.into()),
        ..wl_node::RosArgs::default()
    };
    let ros = Ros::open_with("launch_check", ns, domain, &args, security)?;
    let topic = format!("rt{}", ros.topic_name(topics::JOINT_STATES.name));
    let mine = ros.participant_guid().prefix;
    let deadline = tokio::time::Instant::now() + DISCOVERY_WAIT;
    let mut found = None;
    while found.is_none() && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(100)).await;
        found = ros
            .discovered_writers()
            .into_iter()
            .map(|w| {
                (
                    w.publication_topic_data.topic_name,
                    w.writer_proxy.remote_writer_guid,
                )
            })
            .find(|(t, g)| *t == topic && g.prefix != mine)
            .map(|(_, g)| g);
    }
    ros.shutdown().await;
    if let Some(g) = found {
        let other = if domain >= 232 { 0 } else { domain + 1 };
        bail!(
            "ROS_DOMAIN_ID {domain} already has a node set: a plant_sim publishes {} (writer {}); \
             a second one would pair with it and drive the other machine. Pick another domain, \
             e.g. `ROS_DOMAIN_ID={other} wheel-loader launch ...` (0-232 on one host), or another namespace \
             (`launch --namespace /loader2`), or stop the other node set",
            topic.trim_start_matches("rt"),
            wl_node::core::SourceId(Some(ros2_client::Gid::from(g).to_bytes16()))
        );
    }
    Ok(())
}

/// The enclave a node of the set runs in under `--secure`.
fn enclave_of(name: &str) -> String {
    if name == CONTAINER {
        wl_node::policy::CONTAINER.into()
    } else {
        format!("/{name}")
    }
}

/// `--secure KEYSTORE`: the launcher's settings and the nodes' environment,
/// once every enclave the launch needs is there (Enforce: a missing one is
/// an error here, not a dead node).
fn secure_keystore(
    ks: &Path,
    composed: bool,
) -> Result<(SecurityEnv, Vec<(&'static str, String)>)> {
    let ks = std::path::absolute(ks).with_context(|| format!("bad path {}", ks.display()))?;
    let sec = SecurityEnv::enforce(&ks);
    let mut enclaves: Vec<String> = if composed {
        vec![enclave_of(CONTAINER)]
    } else {
        nodes::ALL.iter().map(|n| enclave_of(n)).collect()
    };
    enclaves.push(wl_node::policy::LAUNCH.into());
    for e in &enclaves {
        sec.plan(Some(e)).with_context(|| {
            format!(
                "launch --secure {}: make the node set's enclaves with `wheel-loader security generate-artifacts {} config/security/policy.xml`",
                ks.display(),
                ks.display()
            )
        })?;
    }
    eprintln!(
        "launch: DDS Security (Enforce) with keystore {}: enclaves {}",
        ks.display(),
        enclaves.join(", ")
    );
    let env = vec![
        ("ROS_SECURITY_ENABLE", "true".to_string()),
        ("ROS_SECURITY_STRATEGY", "Enforce".to_string()),
        ("ROS_SECURITY_KEYSTORE", ks.display().to_string()),
    ];
    Ok((sec, env))
}

/// Waits for Ctrl-C/SIGTERM (Ok) or a node dying (Err).
async fn supervise(procs: &mut [Proc]) -> Result<()> {
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut check = tokio::time::interval(Duration::from_millis(100));
    loop {
        tokio::select! {
            r = &mut stop => { r?; eprintln!("launch: stopping the node set"); return Ok(()); }
            _ = check.tick() => if let Some(why) = find_dead(procs) {
                return Err(anyhow!("{why}; stopping the others"));
            }
        }
    }
}

/// The launcher's own DDS node: drives /cmd_vel and records the run.
struct RecorderNode {
    ros: Ros,
    vel: ros2_client::Publisher<Twist>,
    /// A replay's `/cmd_vel`, each message stamped with its state's time.
    replay_vel: Option<wl_node::StampedWriter<Twist>>,
    samples: ros2_client::Subscription<Float64MultiArray>,
    terms: ros2_client::Subscription<Float64MultiArray>,
    /// The plant's clock, which paces a replay.
    clock: Option<ros2_client::Subscription<Clock>>,
}

/// How many control periods a replay's messages run ahead of the plant's
/// `/clock`: the plant never waits for one, and the writer's history (keep
/// last 10) holds every one not yet taken.
const REPLAY_AHEAD: u64 = 4;

impl RecorderNode {
    fn new(replay: bool, namespace: &str, security: &SecurityEnv) -> Result<Self> {
        let args = wl_node::RosArgs {
            enclave: Some(wl_node::policy::LAUNCH.into()),
            ..wl_node::RosArgs::default()
        };
        let mut ros = Ros::open_with("launch", namespace, wl_node::domain_id()?, &args, security)?;
        let vel = ros.publisher::<Twist>(&topics::CMD_VEL)?;
        let replay_vel = if replay {
            Some(ros.stamped_writer::<Twist>(&topics::CMD_VEL)?)
        } else {
            None
        };
        // Keep-all: a lockstep run outpaces the recorder when the machine is busy.
        let samples = ros.recording_subscription::<Float64MultiArray>(&topics::PLANT_SAMPLE)?;
        let terms = ros.recording_subscription::<Float64MultiArray>(&topics::CRUISE_TERMS)?;
        let clock = if replay {
            // Reliably: a lost tick only delays the replay, but many would stall it.
            Some(ros.reliable_subscription::<Clock>(&topics::CLOCK)?)
        } else {
            None
        };
        ros.spin()?;
        Ok(Self {
            ros,
            vel,
            replay_vel,
            samples,
            terms,
            clock,
        })
    }

    async fn drive(
        self,
        s: &crate::simulate::Setup,
        replay: Option<&crate::replay::Replay>,
        procs: &mut [Proc],
        a: &Args,
    ) -> Result<()> {
        let scn = &s.scenario;
        let period = s.config.cruise.period_s;
        let twist = |t: f64| Twist {
            linear: Vector3::new(scn.setpoint_mps.at(t), 0.0, 0.0),
            angular: Vector3::default(),
        };
        let mut rec = Recorder::new();
        let (mut bad, mut last_t) = (0u64, 0.0f64);
        let mut done = false;
        let mut interrupted = false;
        let mut failure = None;
        // A replay: the last tick sent, the plant's latest /clock tick, and
        // that tick at the last check (the same again: no progress).
        let (mut sent_to, mut clock_k, mut checked_k) = (None::<u64>, None::<u64>, None::<u64>);
        {
            let mut clock_stream = self.clock.as_ref().map(|c| Box::pin(c.async_stream()));
            let mut sample_stream = Box::pin(self.samples.async_stream());
            let mut terms_stream = Box::pin(self.terms.async_stream());
            let stop = wl_node::shutdown_signal();
            tokio::pin!(stop);
            let mut keepalive = tokio::time::interval(Duration::from_millis(50));
            let mut check = tokio::time::interval(Duration::from_millis(100));
            let mut progress = Instant::now();
            let mut reported_t = None;
            // Wall-clock instant and simulated time of the last advance.
            let (mut advanced_at, mut advanced_t) = (Instant::now(), None::<f64>);
            while !done {
                tokio::select! {
                    biased;
                    r = &mut stop => { r?; interrupted = true; break; }
                    m = terms_stream.next() => match m {
                        Some(Ok((v, _))) => match decode_terms(&v.data) {
                            Some((stamp, t)) => rec.add_terms(stamp, t),
                            None => bad += 1,
                        },
                        Some(Err(_)) => bad += 1,
                        None => break,
                    },
                    m = sample_stream.next() => match m {
                        Some(Ok((v, _))) => match decode_sample(&v.data) {
                            Some((sample, stamp)) => {
                                last_t = last_t.max(sample.state.t_s);
                                rec.add_sample(sample, stamp);
                                // The next tick's setpoint, before its state goes out
                                // (in lockstep the controllers read the scenario's).
                                if !a.lockstep {
                                    publish(&self.vel, twist(last_t + period), &topics::CMD_VEL).await;
                                }
                                done = last_t >= scn.duration_s - 0.5 * scn.output_period_s;
                            }
                            None => bad += 1,
                        },
                        Some(Err(_)) => bad += 1,
                        None => break,
                    },
                    m = next_or_pending(clock_stream.as_mut()) => match (m, replay) {
                        (Some(Ok((c, _))), Some(r)) => {
                            let k = (c.clock.as_secs_f64() / period).round().max(0.0) as u64;
                            clock_k = clock_k.max(Some(k));
                            let from = sent_to.map_or(0, |s| s + 1);
                            sent_to = sent_to.max(self.play(r, from, k + REPLAY_AHEAD).await);
                        }
                        (Some(_), _) => {}
                        (None, _) => break,
                    },
                    _ = keepalive.tick(), if replay.is_none() => {
                        let t = if rec.is_empty() { 0.0 } else { last_t + period };
                        publish(&self.vel, twist(t), &topics::CMD_VEL).await;
                    }
                    _ = check.tick() => {
                        if let Some(r) = replay {
                            // No progress since the last check (or none yet): a
                            // message may have been lost, or sent before its
                            // readers matched; send the window again (a node
                            // keeps one message per tick).
                            if clock_k == checked_k {
                                let from = clock_k.unwrap_or(0);
                                let to = sent_to.unwrap_or(0).max(from + REPLAY_AHEAD);
                                sent_to = sent_to.max(self.play(r, from, to).await);
                            }
                            checked_k = clock_k;
                        }
                        if let Some(why) = find_dead(procs) { failure = Some(why); break; }
                        let now_t = (!rec.is_empty()).then_some(last_t);
                        if now_t != advanced_t {
                            (advanced_at, advanced_t) = (Instant::now(), now_t);
                        } else if a.stall_timeout > 0.0 && advanced_at.elapsed().as_secs_f64() > a.stall_timeout {
                            failure = Some(stall_message(a.stall_timeout, now_t, clock_k, sent_to));
                            break;
                        }
                        if progress.elapsed() > Duration::from_secs(10) {
                            progress = Instant::now();
                            let stalled = match (reported_t == Some(last_t), clock_k) {
                                (false, _) => String::new(),
                                (true, _) if replay.is_none() => "; no progress".into(),
                                (true, None) => "; no progress: no /clock from the plant yet".into(),
                                (true, Some(k)) => format!("; no progress: /clock at tick {k}, /cmd_vel sent up to tick {}", sent_to.unwrap_or(0)),
                            };
                            reported_t = Some(last_t);
                            eprintln!("launch: {} at t = {last_t:.1} / {} s{stalled}", scn.name, scn.duration_s);
                        }
                    }
                }
            }
        }
        if let Some(why) = failure {
            self.shutdown().await;
            bail!("{why}; stopping the others");
        }
        // Terms for the last samples may still be in flight, and samples
        // too: a reliable RustDDS reader hands on what arrives, so a sample
        // repaired after a loss can come after the last one (seen under
        // load: 5997 of 6000 recorded). Drain both for 0.3 s, longer (up to
        // 3 s) while samples are missing.
        let expected = (scn.duration_s / scn.output_period_s).round() as usize;
        let started = Instant::now();
        while started.elapsed() < Duration::from_millis(300)
            || (!interrupted && rec.len() < expected && started.elapsed() < Duration::from_secs(3))
        {
            let mut got = false;
            while let Ok(Some((v, _))) = self.samples.take() {
                got = true;
                match decode_sample(&v.data) {
                    Some((sample, stamp)) => rec.add_sample(sample, stamp),
                    None => bad += 1,
                }
            }
            while let Ok(Some((v, _))) = self.terms.take() {
                got = true;
                if let Some((stamp, t)) = decode_terms(&v.data) {
                    rec.add_terms(stamp, t);
                }
            }
            if !got {
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        }
        self.shutdown().await;
        let n = rec.len();
        let (trace, missing) = rec.into_trace(s.config.plant.step_s, period);
        eprintln!(
            "launch: recorded {n} of {expected} samples ({missing} without controller terms, {bad} undecodable messages){}",
            if interrupted { "; interrupted, writing what was recorded" } else { "" }
        );
        if trace.samples.is_empty() {
            bail!("nothing was recorded");
        }
        let summary = crate::simulate::summary(s, &trace);
        let out = a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
        crate::simulate::write_outputs(s, &trace, &summary, &out)?;
        eprintln!(
            "launch: {} through the node set; outputs in {} (trace.csv, summary.json, plots/*.svg)",
            scn.name,
            out.display()
        );
        Ok(())
    }

    /// Publishes the replay's ticks `from..=to`, each stamped with its
    /// state's time; the last one sent.
    async fn play(&self, r: &crate::replay::Replay, from: u64, to: u64) -> Option<u64> {
        let w = self.replay_vel.as_ref()?;
        for k in from..=to {
            w.publish_at(r.at_tick(k), r.tick_time_s(k)).await;
        }
        (to >= from).then_some(to)
    }

    async fn shutdown(self) {
        drop((
            self.vel,
            self.replay_vel,
            self.samples,
            self.terms,
            self.clock,
        ));
        self.ros.shutdown().await;
    }
}
