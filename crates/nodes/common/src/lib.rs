//! What the four wheel-loader nodes share, so that each node crate is only
//! its own wiring: the command line ([`NodeArgs`]), the domain id
//! ([`domain_id`]), the DDS context, node and entities made from the topic
//! table in `wl_msgs::topics` ([`Ros`]), logging to stderr and `/rosout`
//! ([`logging`]), the loaded parameters and scenario ([`Setup`]), and the
//! conversions between standard messages and the cores' types
//! ([`convert`]). No physics and no gains live here.

#![deny(missing_docs)]

pub mod args;
pub mod clock;
pub mod convert;
pub mod dds_watch;
pub mod guard;
pub mod logging;
pub mod params;
mod ros;

pub use args::{AppArgs, ArgsError, NodeArgs, RosArgs};
pub use ros::{domain_id, parse_domain_id, publish, DomainIdError, Ros, StampedWriter};

use anyhow::{Context as _, Result};
use std::collections::BTreeMap;
use std::future::Future;
use std::path::Path;
use std::process::ExitCode;
use wl_params::{
    Entry, LockstepOperator, MachineConfig, NodeParams, NodeRosConfig, Origin, ParamFile,
    NODE_NAMES,
};
use wl_sim::{Mode, Scenario};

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

impl Setup {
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
            Mode::from_name(&args.app.mode)
                .with_context(|| format!("unknown mode {:?}", args.app.mode))?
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
    pub fn param_store(&self) -> params::ParamStore {
        params::ParamStore::new(self.index(), &self.params, &self.config, &self.files)
    }

    /// The state time of a stamp (seconds), rebuilt exactly as the plant's
    /// world counts it (`steps × step`), so a controller evaluates the
    /// scenario's setpoint at the very time the batch simulator does.
    pub fn state_time_s(&self, stamp_s: f64) -> f64 {
        let dt = self.config.plant.step_s;
        (stamp_s / dt).round() * dt
    }

    /// The operator's setpoint for the state stamped `stamp_s` in lockstep
    /// with a scenario: the scenario's profile, as the batch simulator
    /// reads it; otherwise `None` (the latest `/cmd_vel` counts).
    pub fn scripted_setpoint(&self, stamp_s: f64) -> Option<f64> {
        self.scenario_operates()
            .then(|| self.scenario.setpoint_mps.at(self.state_time_s(stamp_s)))
    }

    /// In lockstep with the scenario as the operator (`lockstep_operator:
    /// scenario`): `/cmd_vel` is then ignored by the controllers, as the
    /// batch runner has no other operator (a stray message would otherwise
    /// count as a fresh setpoint during an injected `setpoint_loss`).
    pub fn scenario_operates(&self) -> bool {
        let r = self.node_ros();
        r.lockstep && self.scripted && r.lockstep_operator == LockstepOperator::Scenario
    }

    /// In lockstep the operator is the scenario, read at the state's time as
    /// the batch simulator reads it, or the replay's message for the state
    /// (`paired`, from [`Self::paired_operator`]).
    pub fn lockstep_setpoint(
        &self,
        paired: Option<&mut PairedOperator>,
        stamp_s: f64,
    ) -> LockstepSetpoint {
        match (paired, self.scripted_setpoint(stamp_s)) {
            (Some(p), _) => p.for_state(stamp_s).map_or(LockstepSetpoint::Wait, |tw| {
                LockstepSetpoint::Value(tw.linear.x)
            }),
            (None, Some(v)) => LockstepSetpoint::Value(v),
            (None, None) => LockstepSetpoint::Free,
        }
    }

    /// In lockstep with `lockstep_operator: cmd_vel`, the `/cmd_vel`
    /// messages are paired with the states by their order; otherwise
    /// `None` (each message counts when it arrives).
    pub fn paired_operator(&self) -> Option<PairedOperator> {
        let r = self.node_ros();
        (r.lockstep && r.lockstep_operator == LockstepOperator::CmdVel)
            .then(|| PairedOperator::new(self.period_s()))
    }
}

/// The stack input a controller node takes for the state `u` (its time
/// already the plant's): in lockstep the operator's setpoint through the
/// scenario's faults ([`lockstep_input`]; a refused setpoint warned through
/// `warn`), otherwise the setpoint guard's standing setpoint.
pub fn operator_input(
    u: wl_sim::StackInput,
    operator: LockstepSetpoint,
    faults: &mut wl_sim::FaultInjector,
    setpoint: &mut wl_control::SetpointGuard,
    g: &wl_control::GuardParams,
    warn: &mut guard::Throttle,
) -> wl_sim::StackInput {
    match operator {
        LockstepSetpoint::Value(sp) => {
            let (u, refused) = lockstep_input(&u, sp, faults, setpoint, g);
            if let Some(e) = refused {
                warn.warn(&format!("lockstep setpoint refused: {e}"));
            }
            u
        }
        _ => wl_sim::StackInput {
            setpoint_mps: setpoint.tick(g, u.t_s),
            ..u
        },
    }
}

/// What a controller node reads in lockstep of the state `u` (its time
/// already the plant's) with the operator's setpoint `setpoint_mps`: the
/// observation passed through the scenario's fault windows by `faults`
/// (built from `Setup::scenario`'s `faults:`), as the batch runner passes
/// its observations, then read through the setpoint guard with
/// `wl_sim::guarded_input`; and why the setpoint was refused, if it was. A
/// lost state is the last one again, marked stale: the node still answers
/// the fresh state's stamp, so the plant's handshake goes on.
pub fn lockstep_input(
    u: &wl_sim::StackInput,
    setpoint_mps: f64,
    faults: &mut wl_sim::FaultInjector,
    setpoint: &mut wl_control::SetpointGuard,
    g: &wl_control::GuardParams,
) -> (
    wl_sim::StackInput,
    Option<wl_control::guard::SetpointRejected>,
) {
    let obs = faults.apply(wl_sim::Observation {
        t_s: u.t_s,
        setpoint_mps,
        motor_speed_rad_s: u.motor_speed_rad_s,
        engine_speed_rad_s: u.engine_speed_rad_s,
        dp_pa: u.dp_pa,
        pitch_rad: u.pitch_rad,
        distance_m: u.distance_m,
        stroke: u.stroke,
        imu_age_s: u.imu_age_s,
        setpoint_received: true,
        state_fresh: u.state_fresh,
    });
    wl_sim::guarded_input(setpoint, g, &obs)
}

/// The operator's setpoint for a state, as [`Setup::lockstep_setpoint`] finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LockstepSetpoint {
    /// Not in lockstep: each `/cmd_vel` counts when it arrives.
    Free,
    /// This one, received at the state's time.
    Value(f64),
    /// The replay's message for the state has not come yet.
    Wait,
}

/// The operator's messages of a lockstep replay, each for the state its DDS
/// source timestamp names (the player sets it to the state's simulated
/// time: a Twist has no stamp). A message sent again (the player repeats
/// while the plant waits, to make up for a lost one) replaces its twin.
#[derive(Debug, Clone)]
pub struct PairedOperator {
    period_s: f64,
    by_tick: BTreeMap<u64, wl_msgs::geometry_msgs::Twist>,
    untagged: u64,
}

impl PairedOperator {
    /// Empty, for states every `period_s`.
    pub fn new(period_s: f64) -> Self {
        Self {
            period_s,
            by_tick: BTreeMap::new(),
            untagged: 0,
        }
    }

    fn tick(&self, t_s: f64) -> u64 {
        (t_s / self.period_s).round().max(0.0) as u64
    }

    /// A message and its source timestamp (ns); one without cannot be
    /// placed and is counted and dropped.
    pub fn push(&mut self, m: wl_msgs::geometry_msgs::Twist, source_ns: Option<i64>) {
        match source_ns {
            Some(ns) => {
                let k = self.tick(ns as f64 * 1e-9);
                self.by_tick.insert(k, m);
            }
            None => self.untagged += 1,
        }
    }

    /// Messages dropped for want of a source timestamp.
    pub fn untagged(&self) -> u64 {
        self.untagged
    }

    /// The message for the state stamped `stamp_s`, once it has arrived;
    /// older ones are dropped (states come in order).
    pub fn for_state(&mut self, stamp_s: f64) -> Option<wl_msgs::geometry_msgs::Twist> {
        let k = self.tick(stamp_s);
        self.by_tick = self.by_tick.split_off(&k);
        self.by_tick.get(&k).copied()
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

/// A node the launcher started ends with it, even when the launcher is
/// killed and cannot stop it (SIGTERM from the kernel on the parent's
/// death): no orphan keeps the graph, its DDS ports and the CPU.
fn end_with_the_launcher(name: &str) -> Result<(), String> {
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

#[cfg(test)]
mod paired_tests {
    use super::PairedOperator;
    use wl_msgs::geometry_msgs::{Twist, Vector3};

    fn tw(v: f64) -> Twist {
        Twist {
            linear: Vector3::new(v, 0.0, 0.0),
            angular: Vector3::default(),
        }
    }

    #[test]
    fn messages_pair_with_the_state_their_source_timestamp_names() {
        let mut p = PairedOperator::new(0.01);
        // Out of order, one sent twice, one a nanosecond short (as RTPS
        // fractions convert), one without a timestamp.
        p.push(tw(2.0), Some(20_000_000));
        p.push(tw(1.0), Some(9_999_999));
        p.push(tw(1.0), Some(10_000_000));
        p.push(tw(9.0), None);
        assert_eq!(p.untagged(), 1);
        assert_eq!(p.for_state(0.0), None, "nothing for tick 0 yet");
        assert_eq!(p.for_state(0.01).map(|t| t.linear.x), Some(1.0));
        assert_eq!(p.for_state(0.02).map(|t| t.linear.x), Some(2.0));
        // Older ones are gone once a later state asked.
        p.push(tw(5.0), Some(30_000_000));
        assert_eq!(p.for_state(0.03).map(|t| t.linear.x), Some(5.0));
        assert_eq!(p.for_state(0.01), None);
    }
}
