//! What the four wheel-loader nodes share, so that each node crate is only
//! its own wiring: the command line ([`NodeArgs`]), the domain id
//! ([`domain_id`]), the DDS context, node and entities made from the topic
//! table in `wl_msgs::topics` ([`Ros`]), logging to stderr and `/rosout`
//! ([`logging`]), the loaded parameters and scenario ([`Setup`]), and the
//! conversions between standard messages and the cores' types
//! ([`convert`]). No physics and no gains live here.

#![deny(missing_docs)]

pub mod convert;
pub mod guard;
pub mod logging;
mod ros;

pub use ros::{domain_id, parse_domain_id, publish, DomainIdError, Ros};

use anyhow::{Context as _, Result};
use std::future::Future;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wl_params::MachineConfig;
use wl_sim::{Mode, Scenario};

/// The command line every node takes.
#[derive(Debug, Clone, clap::Parser)]
pub struct NodeArgs {
    /// ROS 2 parameter file with the machine and every node's section.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params_file: PathBuf,
    /// Scenario YAML: its terrain is the world (plant_sim, terrain_pitch);
    /// its mode is the controller's; plant_sim ends at its duration.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Drive mode of cruise_controller when there is no scenario.
    #[arg(long, default_value = "feedback_ff", value_parser = ["open_loop", "feedback", "feedback_ff", "predictive"])]
    pub mode: String,
    /// plant_sim: hold the world at t = 0 until every endpoint of the node
    /// set (and the launcher's recorder) is matched (the launcher sets it).
    #[arg(long)]
    pub wait_for_graph: bool,
    /// plant_sim: write every state-to-command latency (µs, one a line) here on exit.
    #[arg(long)]
    pub latency_out: Option<PathBuf>,
}

/// Parameters and world, loaded and checked.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Every node's parameters.
    pub config: MachineConfig,
    /// The scenario, or level ground driven by `/cmd_vel`.
    pub scenario: Scenario,
    /// Whether a scenario file was given (the run then ends at its duration).
    pub scripted: bool,
    /// The controller's mode.
    pub mode: Mode,
}

impl Setup {
    /// Loads the parameter file and the scenario of `args`.
    pub fn load(args: &NodeArgs) -> Result<Self> {
        let mut config = MachineConfig::load(&args.params_file)?;
        let (scenario, scripted) = match &args.scenario {
            Some(p) => (load_scenario(p)?, true),
            None => (Scenario::flat("cmd_vel", f64::INFINITY), false),
        };
        if let Some(m) = scenario.model {
            config.plant.plant.model = m;
        }
        let mode = if scripted {
            scenario.mode
        } else {
            Mode::from_name(&args.mode).with_context(|| format!("unknown mode {:?}", args.mode))?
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
        })
    }

    /// The control period of the node set (the controller's).
    pub fn period_s(&self) -> f64 {
        self.config.cruise.period_s
    }
}

/// Reads and checks a scenario file.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario {}", path.display()))?;
    Ok(Scenario::parse(&text, &path.display().to_string())?)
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

/// The whole `main` of a node: logging, arguments, a current-thread tokio
/// runtime, `run`, and the exit code (0, or 1 after logging the error).
pub fn main<F, Fut>(name: &'static str, run: F) -> ExitCode
where
    F: FnOnce(NodeArgs) -> Fut,
    Fut: Future<Output = Result<()>>,
{
    logging::init(name);
    let args = <NodeArgs as clap::Parser>::parse();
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
