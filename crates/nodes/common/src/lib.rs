//! What the four wheel-loader nodes share, so that each node crate is only
//! its own wiring: the command line ([`NodeArgs`]), the domain id
//! ([`domain_id`]), the DDS context, node and entities made from the topic
//! table in `wl_msgs::topics` ([`Ros`]), logging to stderr and `/rosout`
//! ([`logging`]), the loaded parameters and scenario ([`NodeSetup`]), and the
//! conversions between standard messages and the cores' types
//! ([`convert`]), and what every shell does with a core's output
//! ([`shell`]). No physics, no gains and no node logic live here: that is
//! `wl_node_core`.

#![deny(missing_docs)]

pub mod args;
pub mod clock;
pub mod convert;
pub mod dds_watch;
pub mod discovery;
pub mod graph;
pub mod logging;
pub mod param_services;
pub mod policy;
mod ros;
pub mod security;
pub mod shell;

pub use args::{AppArgs, ArgsError, NodeArgs, RosArgs};
pub use graph::Graph;
pub use ros::{
    domain_id, parse_domain_id, publish, DomainIdError, Recording, Ros, StampedWriter, Writer,
};
pub use wl_node_core as core;

use anyhow::{Context as _, Result};
use std::collections::BTreeMap;
use std::future::Future;
use std::path::Path;
use std::process::ExitCode;
use wl_params::{Entry, MachineConfig, NodeParams, NodeRosConfig, Origin, ParamFile, NODE_NAMES};
use wl_sim::{Mode, Scenario};

/// Parameters and world, loaded and checked.
#[derive(Debug, Clone)]
pub struct NodeSetup {
    /// Every node's parameters.
    pub config: MachineConfig,
    /// The scenario, or level ground driven by `/cmd_vel`.
    pub scenario: Scenario,
    /// Whether a scenario file was given (the run then ends at its duration).
    pub scripted: bool,
    /// The controller's mode.
    pub mode: Mode,
    /// The node's default name (one of `wl_params::NODE_NAMES`).
    pub default_name: &'static str,
    /// Its name after `-r __node:=`.
    pub name: String,
    /// Its namespace after `-r __ns:=` (`/` by default).
    pub namespace: String,
    /// Its parameters (file sections for its name, `-p` on top) with their specs.
    pub params: NodeParams,
    /// The parameter files read, for the comments that describe each key.
    pub files: Vec<ParamFile>,
    /// The ROS arguments.
    pub ros: RosArgs,
}

impl NodeSetup {
    /// Loads the parameter files (sections matched against the node's fully
    /// qualified name, `-p` overrides on top) and the scenario of `args`
    /// for the node `default_name`.
    pub fn load(default_name: &'static str, args: &NodeArgs) -> Result<Self> {
        let index = NODE_NAMES
            .iter()
            .position(|n| *n == default_name)
            .with_context(|| format!("{default_name} is not a node of the set"))?;
        let name = args
            .ros
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = args.ros.namespace.clone().unwrap_or_else(|| "/".into());
        let files = args
            .params_files()
            .iter()
            .map(|p| ParamFile::load(p))
            .collect::<Result<Vec<_>, _>>()?;
        // The other nodes' settings (the plant's machine, the controller's
        // reference filter) come from their default sections.
        let mut fq_names = NODE_NAMES.map(|n| format!("/{n}"));
        fq_names[index] = RosArgs::expand(&name, &namespace);
        let own: BTreeMap<String, Entry> = args
            .ros
            .params
            .iter()
            .map(|(k, v)| {
                let origin = Origin {
                    file: "<command line>".into(),
                    line: None,
                };
                (
                    k.clone(),
                    Entry {
                        value: v.clone(),
                        origin,
                    },
                )
            })
            .collect();
        let none = BTreeMap::new();
        let mut overrides = [&none, &none, &none, &none];
        overrides[index] = &own;
        let loaded = MachineConfig::from_files(&files, &fq_names, overrides)?;
        let mut config = loaded.config;
        let params = loaded
            .nodes
            .into_iter()
            .nth(index)
            .context("no parameters for the node")?;
        let (mut scenario, scripted) = match &args.app.scenario {
            Some(p) => (load_scenario(p)?, true),
            None => (Scenario::flat("cmd_vel", f64::INFINITY), false),
        };
        if let Some(m) = scenario.model {
            config.plant.plant.model = m;
        }
        if scripted && !config.ros[index].lockstep && !scenario.faults.is_empty() {
            log::warn!(
                "{}: its {} faults are injected in lockstep only (launch --lockstep); ignored on the wall clock",
                scenario.file,
                scenario.faults.len()
            );
            scenario.faults.clear();
        }
        let mode = if scripted {
            scenario.mode
        } else {
            args.app.mode.0
        };
        if mode == Mode::Fixed {
            anyhow::bail!(
                "{}: mode `fixed` (scripted actuator commands) runs in `wheel-loader simulate`, not in the node set",
                scenario.file
            );
        }
        Ok(Self {
            config,
            scenario,
            scripted,
            mode,
            default_name,
            name,
            namespace,
            params,
            files,
            ros: args.ros.clone(),
        })
    }

    /// The control period of the node set (the controller's).
    pub fn period_s(&self) -> f64 {
        self.config.cruise.period_s
    }

    /// Index of the node in `wl_params::NODE_NAMES`.
    pub fn index(&self) -> usize {
        NODE_NAMES
            .iter()
            .position(|n| *n == self.default_name)
            .unwrap_or(0)
    }

    /// The node's ROS-level settings (`use_sim_time`, `lockstep`, mapping).
    pub fn node_ros(&self) -> NodeRosConfig {
        self.config.ros[self.index()]
    }

    /// `/ns/name`.
    pub fn fq_name(&self) -> String {
        RosArgs::expand(&self.name, &self.namespace)
    }

    /// The node's parameters for its parameter services.
    pub fn param_store(&self) -> param_services::ParamStore {
        param_services::ParamStore::new(self.index(), &self.params, &self.config, &self.files)
    }

    /// What the node cores know of the run (`wl_node_core::RunConfig`).
    pub fn run_config(&self) -> wl_node_core::RunConfig {
        let r = self.node_ros();
        wl_node_core::RunConfig {
            config: self.config.clone(),
            scenario: self.scenario.clone(),
            scripted: self.scripted,
            mode: self.mode,
            lockstep: r.lockstep,
            lockstep_operator: r.lockstep_operator,
        }
    }
}

/// Reads and checks a scenario file.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario {}", path.display()))?;
    Ok(Scenario::parse(&text, &path.display().to_string())?)
}

/// `Ok` only in a network namespace that holds just loopback (as
/// `scripts/in-netns` makes): the project's tests and benchmarks call it
/// before opening DDS participants, so that run by hand they cannot put
/// traffic on the host's network. `/proc/net/dev` lists the interfaces of
/// the caller's own namespace. (The nodes themselves do not call it: on a
/// real machine they belong on its network.)
pub fn require_private_network() -> Result<()> {
    let dev = std::fs::read_to_string("/proc/net/dev").context("cannot read /proc/net/dev")?;
    let others: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .filter(|n| *n != "lo")
        .collect();
    if !others.is_empty() {
        anyhow::bail!(
            "this opens DDS participants and must run inside a private network namespace: \
             scripts/in-netns CMD (scripts/test.sh does); interfaces here: {others:?}"
        );
    }
    Ok(())
}

/// The next item of an optional stream; never, when there is none (a
/// subscription a mode does not make).
pub async fn next_or_pending<S: futures::Stream + Unpin>(s: Option<&mut S>) -> Option<S::Item> {
    use futures::StreamExt;
    match s {
        Some(s) => s.next().await,
        None => std::future::pending().await,
    }
}

/// Resolves on Ctrl-C (SIGINT) or SIGTERM.
pub async fn shutdown_signal() -> Result<()> {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("cannot watch SIGTERM")?;
    tokio::select! {
        r = tokio::signal::ctrl_c() => r.context("cannot watch SIGINT")?,
        _ = term.recv() => {}
    }
    Ok(())
}

/// Set by `wheel-loader launch` in each node's environment: its own PID.
pub const LAUNCHER_PID_ENV: &str = "WL_LAUNCHER_PID";

/// A node (or a fleet's machine) the launcher started ends with it, even when the launcher is
/// killed and cannot stop it (SIGTERM from the kernel on the parent's
/// death): no orphan keeps the graph, its DDS ports and the CPU.
pub fn end_with_the_launcher(name: &str) -> Result<(), String> {
    let Some(pid) = std::env::var(LAUNCHER_PID_ENV)
        .ok()
        .and_then(|p| p.parse::<i32>().ok())
    else {
        return Ok(());
    };
    nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGTERM)
        .map_err(|e| format!("{name}: cannot ask to end with the launcher: {e}"))?;
    // The launcher may have died before the request.
    if nix::unistd::getppid().as_raw() != pid {
        return Err(format!("{name}: the launcher (pid {pid}) is gone"));
    }
    Ok(())
}

/// The whole `main` of a node: arguments (a bad one: message, exit code
/// 2; `--help`: usage, 0), logging, a current-thread tokio runtime, `run`,
/// and the exit code (0, or 1 after logging the error).
pub fn main<F, Fut>(name: &'static str, run: F) -> ExitCode
where
    F: FnOnce(NodeArgs) -> Fut,
    Fut: Future<Output = Result<()>>,
{
    let argv: Vec<String> = std::env::args().collect();
    let args = match NodeArgs::parse_from(&argv, name) {
        Ok(a) => a,
        Err(ArgsError::Help(text)) => {
            print!("{text}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    logging::init(&args.ros, name);
    if let Err(e) = end_with_the_launcher(name) {
        log::error!("{e}");
        return ExitCode::from(1);
    }
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            log::error!("cannot start the runtime: {e}");
            return ExitCode::from(1);
        }
    };
    match rt.block_on(run(args)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            log::error!("{e:#}");
            ExitCode::from(1)
        }
    }
}
