//! The command line of `launch` and its value parsers.

use std::path::PathBuf;
use wl_msgs::topics::nodes;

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
    #[arg(long, default_value = "feedback_ff")]
    pub mode: crate::args::ControllerMode,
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
    /// Run N machines on the domain, each a launch of its own in the
    /// namespace `NS/loaderK` (K = 1…N; NS from --namespace) with the same
    /// options; with --scenario each writes to `OUT/loaderK` (docs/machines.md).
    #[arg(long, value_name = "N", conflicts_with = "cmd_vel_bag")]
    pub fleet: Option<u16>,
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

/// A delay in seconds: finite and not negative.
fn parse_delay(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a delay in seconds (a number >= 0)")),
    }
}
