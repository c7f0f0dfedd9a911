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
//! `--fleet N` runs N such launches, one machine each, in namespaces of
//! their own (`fleet.rs`).
//!
//! `--isolated` re-runs the launch inside a private network namespace
//! (`scripts/in-netns`: loopback only, multicast on), so no DDS traffic can
//! reach the network.

mod args;
mod domain_check;
mod drive;
mod fleet;
mod isolated;
mod recorder;
mod replay_driver;
mod secure;
mod supervise;

pub(crate) use args::parse_namespace;
pub use args::Args;

use anyhow::{Context as _, Result};
use domain_check::{refuse_a_domain_with_a_plant, refuse_on_own_participant};
use isolated::{run_isolated, INSIDE_ENV};
use recorder::RecorderNode;
use secure::{enclave_of, secure_keystore};
use std::path::{Path, PathBuf};
use std::time::Duration;
use supervise::{spawn, stop_all, supervise, Proc, Respawn};
use wl_msgs::topics::nodes;
use wl_node::security::SecurityEnv;

/// The executable of `--composed`: the four nodes in one process.
const CONTAINER: &str = "node_container";

/// `wheel-loader launch`.
pub fn run(a: &Args) -> Result<()> {
    if a.isolated && std::env::var_os(INSIDE_ENV).is_none() {
        return run_isolated(a.foxglove);
    }
    // A machine of a fleet ends with the fleet's launcher.
    wl_node::end_with_the_launcher("launch").map_err(anyhow::Error::msg)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    if let Some(n) = a.fleet {
        fleet::check(a, n)?;
        let argv: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
        return rt.block_on(fleet::run_fleet(a, n, &argv));
    }
    rt.block_on(launch(a))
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
        (Some(s), Some(bag)) => Some(s.replay_cmd_vel(bag, &a.namespace)?),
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
    let cmdline = CommandLine::new(a, &params, replay.is_some())?;
    announce(a, domain, setup.as_ref());
    let starts_a_plant = a.composed || a.only.is_empty() || a.only.contains(&nodes::PLANT_SIM);
    // The launcher's own security (`--secure`, else the environment's).
    let own_security = security
        .as_ref()
        .map_or_else(SecurityEnv::from_env, |(s, _)| s.clone());
    // The recorder joins first, so the plant's wait for the graph sees it;
    // it is also (without a scenario: a participant of its own) what
    // listens for another node set before anything starts.
    let recorder = match &setup {
        Some(_) => Some(RecorderNode::new(
            replay.is_some(),
            &a.namespace,
            &own_security,
        )?),
        None => None,
    };
    if starts_a_plant {
        let verdict = match &recorder {
            Some(r) => refuse_a_domain_with_a_plant(&r.ros, &own_security).await,
            None => refuse_on_own_participant(domain, &a.namespace, &own_security).await,
        };
        if let Err(e) = verdict {
            if let Some(r) = recorder {
                r.shutdown().await;
            }
            return Err(e);
        }
    }
    let _bridge = match a.foxglove {
        Some(addr) => Some(crate::bridge::start_background(
            addr,
            std::env::var_os(crate::bridge::forward::SOCKET_ENV).map(PathBuf::from),
        )?),
        None => None,
    };
    let env = security.as_ref().map_or(&[][..], |(_, e)| &e[..]);
    let mut procs = start_nodes(a, &cmdline, setup.is_some(), &bin_dir, env)?;
    let outcome = match (recorder, &setup) {
        (Some(rec), Some(s)) => rec.drive(s, replay.as_ref(), &mut procs, a).await,
        _ => supervise(&mut procs).await,
    };
    stop_all(&mut procs);
    outcome
}

/// The arguments every node of the set is started with: project options
/// first, then the ROS arguments in rcl form (as `ros2 launch` passes them).
struct CommandLine {
    app: Vec<String>,
    ros: Vec<String>,
}

impl CommandLine {
    fn new(a: &Args, params: &Path, replay: bool) -> Result<Self> {
        let mut app = Vec::new();
        if let Some(s) = &a.scenario {
            let abs =
                std::path::absolute(s).with_context(|| format!("bad path {}", s.display()))?;
            app.extend(["--scenario".into(), abs.display().to_string()]);
        } else {
            app.extend(["--mode".into(), a.mode.0.name().to_owned()]);
        }
        let mut ros = vec![
            "--ros-args".to_string(),
            "--params-file".into(),
            params.display().to_string(),
        ];
        if a.namespace != "/" {
            ros.extend(["-r".into(), format!("__ns:={}", a.namespace)]);
        }
        if a.lockstep {
            ros.extend(["-p".into(), "lockstep:=true".into()]);
        }
        if replay {
            ros.extend(["-p".into(), "lockstep_operator:=cmd_vel".into()]);
        }
        Ok(Self { app, ros })
    }

    /// Node `name`'s arguments; the node that holds the scenario's world
    /// waits for the graph (the recorder) before it starts it.
    fn of(&self, name: &str, holds_world: bool, secure: bool) -> Vec<String> {
        let mut args = self.app.clone();
        if holds_world {
            args.push("--wait-for-graph".into());
        }
        args.extend(self.ros.iter().cloned());
        if secure {
            args.extend(["--enclave".into(), enclave_of(name)]);
        }
        args
    }
}

/// Says on stderr what is launched where.
fn announce(a: &Args, domain: u16, setup: Option<&crate::simulate::ScenarioSetup>) {
    eprintln!(
        "launch: ROS_DOMAIN_ID {domain}{}; {}",
        if a.namespace == "/" {
            String::new()
        } else {
            format!(", namespace {}", a.namespace)
        },
        match setup {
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
}

/// Starts the node set's processes (`--composed`: the container; `--only`:
/// those named), each with its respawn policy; on a failure the ones
/// started are stopped again.
fn start_nodes(
    a: &Args,
    cmdline: &CommandLine,
    scenario: bool,
    bin_dir: &Path,
    env: &[(&'static str, String)],
) -> Result<Vec<Proc>> {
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
        // The scenario's world lives in plant_sim: a new one would start it over.
        let holds_world = scenario && (name == nodes::PLANT_SIM || name == CONTAINER);
        let args = cmdline.of(name, holds_world, a.secure.is_some());
        match spawn(name, bin_dir, &args, a.realtime, env) {
            Ok(mut p) => {
                if !holds_world {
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
    Ok(procs)
}
