//! The command line of a node, as an rclcpp executable takes it: the
//! project's own options first (like an rclcpp app's), then the ROS
//! arguments between `--ros-args` and `--` (or the end), parsed as rcl does:
//!
//! - `--params-file F` (repeatable; later files override earlier ones),
//! - `-p name:=value` / `--param name:=value` (the value is YAML-typed),
//! - `-r __node:=NAME`, `-r __ns:=/NS`, `-r from:=to` (topics; a
//!   `node:from:=to` rule applies only to that node), also `--remap`,
//! - `--log-level LEVEL` or `--log-level logger:=LEVEL`,
//! - `--enable-rosout-logs` / `--disable-rosout-logs`,
//!   `--enable-stdout-logs` / `--disable-stdout-logs`,
//! - `-e /name` / `--enclave /name`: the DDS Security enclave ([`crate::security`]).
//!
//! Anything else inside `--ros-args` is an error (exit code 2), as rcl
//! refuses unknown ROS arguments.

use log::LevelFilter;
use std::path::PathBuf;
use wl_params::{parse_value, ParamValue};
use wl_sim::Mode;

/// Where the parameters come from when no `--params-file` is given.
pub const DEFAULT_PARAMS_FILE: &str = "config/iha_machine.yaml";

/// The project's own options (before `--ros-args`).
#[derive(Debug, Clone, PartialEq, clap::Parser)]
#[command(
    after_help = "ROS arguments (rcl form) follow --ros-args: --params-file F, -p name:=value, -r __node:=N, -r __ns:=/NS, -r from:=to, --log-level [logger:=]LEVEL, --enable-/--disable-rosout-logs, --enable-/--disable-stdout-logs, -e/--enclave /NAME"
)]
pub struct AppArgs {
    /// Scenario YAML: its terrain is the world (plant_sim, terrain_pitch);
    /// its mode is the controller's; plant_sim ends at its duration.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Drive mode of cruise_controller when there is no scenario.
    #[arg(long, default_value = "feedback_ff")]
    pub mode: ControllerMode,
    /// plant_sim: hold the world at t = 0 until every endpoint of the node
    /// set (and the launcher's recorder) is matched (the launcher sets it).
    #[arg(long)]
    pub wait_for_graph: bool,
    /// plant_sim: write every state-to-command latency (µs, one a line) here on exit.
    #[arg(long)]
    pub latency_out: Option<PathBuf>,
}

/// A drive mode on a command line, by its name in scenarios
/// ([`Mode::name`]): every mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModeArg(pub Mode);

impl clap::ValueEnum for ModeArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [ModeArg; 5] = {
            let m = Mode::ALL;
            [
                ModeArg(m[0]),
                ModeArg(m[1]),
                ModeArg(m[2]),
                ModeArg(m[3]),
                ModeArg(m[4]),
            ]
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

/// A controller's drive mode on a command line: every mode but `fixed`
/// (the scenario's own commands, no controller).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerMode(pub Mode);

impl clap::ValueEnum for ControllerMode {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [ControllerMode; 4] = [
            ControllerMode(Mode::OpenLoop),
            ControllerMode(Mode::Feedback),
            ControllerMode(Mode::FeedbackFf),
            ControllerMode(Mode::Predictive),
        ];
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

/// The ROS arguments.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `--params-file`, in order.
    pub params_files: Vec<PathBuf>,
    /// `-p name:=value`, in order (a later one wins).
    pub params: Vec<(String, ParamValue)>,
    /// `-r __node:=`.
    pub node_name: Option<String>,
    /// `-r __ns:=`.
    pub namespace: Option<String>,
    /// Topic remaps `(from, to)` for this node, as written.
    pub remaps: Vec<(String, String)>,
    /// `--log-level LEVEL`.
    pub log_level: Option<LevelFilter>,
    /// `--log-level logger:=LEVEL`.
    pub logger_levels: Vec<(String, LevelFilter)>,
    /// `--disable-rosout-logs` (last one wins).
    pub rosout: Option<bool>,
    /// `--disable-stdout-logs` (last one wins).
    pub stdout: Option<bool>,
    /// `--enclave /name`: the security enclave (ROS_SECURITY_ENCLAVE_OVERRIDE wins).
    pub enclave: Option<String>,
}

/// The whole command line of a node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeArgs {
    /// The project's options.
    pub app: AppArgs,
    /// The ROS arguments.
    pub ros: RosArgs,
}

impl NodeArgs {
    /// The parameter files to read (the shipped one when none was given).
    pub fn params_files(&self) -> Vec<PathBuf> {
        if self.ros.params_files.is_empty() {
            vec![PathBuf::from(DEFAULT_PARAMS_FILE)]
        } else {
            self.ros.params_files.clone()
        }
    }
}

/// A command line that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArgsError {
    /// A bad ROS argument (rcl would refuse it too).
    #[error("bad ROS argument {arg:?}: {why}")]
    Ros {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        why: String,
    },
    /// A bad project option (clap's message, with usage).
    #[error("{0}")]
    App(String),
    /// `--help` (or `--version`) was asked for: the text to print.
    #[error("{0}")]
    Help(String),
}

fn ros_err(arg: &str, why: impl Into<String>) -> ArgsError {
    ArgsError::Ros {
        arg: arg.into(),
        why: why.into(),
    }
}

/// Is `s` a ROS name token (`[A-Za-z_][A-Za-z0-9_]*`, no `__`)? ros2-client
/// panics later on `__` and on a leading digit (docs/dev/ros2-client-notes.md, first section), so both are refused here.
pub fn valid_token(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.contains("__")
}

/// An absolute namespace (`/`, `/a`, `/a/b`): every segment a token.
pub fn valid_namespace(s: &str) -> bool {
    s == "/" || (s.starts_with('/') && !s.ends_with('/') && s[1..].split('/').all(valid_token))
}

/// A topic name, absolute or relative (`~` not supported): tokens joined by `/`.
fn valid_topic(s: &str) -> bool {
    let body = s.strip_prefix('/').unwrap_or(s);
    !body.is_empty() && body.split('/').all(valid_token)
}

fn level(arg: &str, s: &str) -> Result<LevelFilter, ArgsError> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "debug" => LevelFilter::Debug,
        "info" => LevelFilter::Info,
        "warn" | "warning" => LevelFilter::Warn,
        "error" | "fatal" => LevelFilter::Error,
        "unset" => LevelFilter::Trace,
        _ => {
            return Err(ros_err(
                arg,
                format!("{s:?} is not a log level (debug, info, warn, error, fatal, unset)"),
            ))
        }
    })
}

/// `name:=value` split at the first `:=`.
fn assignment<'a>(arg: &str, s: &'a str) -> Result<(&'a str, &'a str), ArgsError> {
    s.split_once(":=")
        .filter(|(n, _)| !n.is_empty())
        .ok_or_else(|| ros_err(arg, format!("{s:?} is not of the form name:=value")))
}

impl RosArgs {
    /// Parses the arguments of one `--ros-args` block. `node` is the node's
    /// default name, for `node:from:=to` rules.
    fn parse_block(&mut self, args: &[String], node: &str) -> Result<(), ArgsError> {
        let mut it = args.iter();
        while let Some(a) = it.next() {
            let mut value = |what: &str| {
                it.next()
                    .cloned()
                    .ok_or_else(|| ros_err(a, format!("needs {what} after it")))
            };
            match a.as_str() {
                "--params-file" => {
                    let f = value("a file")?;
                    if !std::path::Path::new(&f).is_file() {
                        return Err(ros_err(a, format!("{f}: no such file")));
                    }
                    self.params_files.push(f.into());
                }
                "-p" | "--param" => {
                    let v = value("name:=value")?;
                    let (name, text) = assignment(a, &v)?;
                    if !name.split('.').all(|t| !t.is_empty()) {
                        return Err(ros_err(a, format!("{name:?} is not a parameter name")));
                    }
                    let val = parse_value(text).ok_or_else(|| {
                        ros_err(a, format!("{text:?} is not a parameter value (YAML scalar or list)"))
                    })?;
                    self.params.push((name.to_string(), val));
                }
                "-r" | "--remap" => {
                    let v = value("from:=to")?;
                    self.remap(a, &v, node)?;
                }
                "--log-level" => {
                    let v = value("a level")?;
                    match v.split_once(":=") {
                        Some((logger, l)) if !logger.is_empty() => {
                            self.logger_levels.push((logger.to_string(), level(a, l)?))
                        }
                        Some(_) => return Err(ros_err(a, "empty logger name")),
                        None => self.log_level = Some(level(a, &v)?),
                    }
                }
                "--enable-rosout-logs" => self.rosout = Some(true),
                "--disable-rosout-logs" => self.rosout = Some(false),
                "--enable-stdout-logs" => self.stdout = Some(true),
                "--disable-stdout-logs" => self.stdout = Some(false),
                "-e" | "--enclave" => {
                    let v = value("an enclave name")?;
                    if !valid_namespace(&v) {
                        return Err(ros_err(
                            a,
                            format!("{v:?} is not an enclave (absolute: /a/b, tokens [A-Za-z_][A-Za-z0-9_]*)"),
                        ));
                    }
                    self.enclave = Some(v);
                }
                other => {
                    return Err(ros_err(
                        other,
                        "unknown (supported: --params-file, -p/--param, -r/--remap, --log-level, --enable-/--disable-rosout-logs, --enable-/--disable-stdout-logs, -e/--enclave)",
                    ))
                }
            }
        }
        Ok(())
    }

    fn remap(&mut self, arg: &str, rule: &str, node: &str) -> Result<(), ArgsError> {
        let (from, to) = assignment(arg, rule)?;
        // `node:from:=to` applies to that node only.
        let from = match from.split_once(':') {
            Some((n, f)) if n == node || Some(n) == self.node_name.as_deref() => f,
            Some((n, _)) if valid_token(n) => return Ok(()),
            Some(_) => return Err(ros_err(arg, format!("{rule:?}: bad node prefix"))),
            None => from,
        };
        match from {
            "__node" | "__name" => {
                if !valid_token(to) {
                    return Err(ros_err(
                        arg,
                        format!("{to:?} is not a node name ([A-Za-z_][A-Za-z0-9_]*, no `__`)"),
                    ));
                }
                self.node_name = Some(to.to_string());
            }
            "__ns" => {
                let ns = if to.starts_with('/') {
                    to.to_string()
                } else {
                    format!("/{to}")
                };
                if !valid_namespace(&ns) {
                    return Err(ros_err(
                        arg,
                        format!("{to:?} is not a namespace (/a/b, tokens [A-Za-z_][A-Za-z0-9_]*)"),
                    ));
                }
                self.namespace = Some(ns);
            }
            f if f.starts_with("__") => {
                return Err(ros_err(
                    arg,
                    format!("{f:?}: unknown special name (__node, __ns)"),
                ))
            }
            f => {
                if !valid_topic(f) || !valid_topic(to) {
                    return Err(ros_err(
                        arg,
                        format!("{rule:?}: not a topic remap from:=to"),
                    ));
                }
                self.remaps.push((f.to_string(), to.to_string()));
            }
        }
        Ok(())
    }

    /// The fully qualified name of `name` (absolute or relative to `ns`).
    pub fn expand(name: &str, ns: &str) -> String {
        if name.starts_with('/') {
            name.to_string()
        } else if ns == "/" {
            format!("/{name}")
        } else {
            format!("{ns}/{name}")
        }
    }

    /// The topic `name` after the remap rules (first match wins, as in rcl).
    pub fn remapped(&self, name: &str, ns: &str) -> String {
        let full = Self::expand(name, ns);
        self.remaps
            .iter()
            .find(|(from, _)| Self::expand(from, ns) == full)
            .map_or(full, |(_, to)| Self::expand(to, ns))
    }
}

impl NodeArgs {
    /// Parses `argv` (with the program name first) for the node `node`.
    pub fn parse_from(argv: &[String], node: &str) -> Result<Self, ArgsError> {
        let mut app = Vec::new();
        let mut ros = RosArgs::default();
        let mut i = 0;
        while i < argv.len() {
            if argv[i] == "--ros-args" {
                let end = argv[i + 1..]
                    .iter()
                    .position(|a| a == "--")
                    .map_or(argv.len(), |p| i + 1 + p);
                ros.parse_block(&argv[i + 1..end], node)?;
                i = end + 1;
            } else {
                app.push(argv[i].clone());
                i += 1;
            }
        }
        let app = <AppArgs as clap::Parser>::try_parse_from(&app).map_err(|e| {
            use clap::error::ErrorKind;
            match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    ArgsError::Help(e.render().to_string())
                }
                _ => ArgsError::App(e.render().to_string()),
            }
        })?;
        Ok(Self { app, ros })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<NodeArgs, ArgsError> {
        let argv: Vec<String> = std::iter::once("plant_sim")
            .chain(s.split_whitespace())
            .map(String::from)
            .collect();
        NodeArgs::parse_from(&argv, "plant_sim")
    }

    #[test]
    fn app_args_before_ros_args() {
        let a = parse("--scenario s.yaml --wait-for-graph").unwrap();
        assert_eq!(a.app.scenario, Some("s.yaml".into()));
        assert!(a.app.wait_for_graph);
        assert_eq!(a.ros, RosArgs::default());
        assert_eq!(a.params_files(), vec![PathBuf::from(DEFAULT_PARAMS_FILE)]);
    }

    #[test]
    fn ros_args_in_rcl_form() {
        let a = parse(
            "--mode feedback --ros-args -p lockstep:=true -p regions.low.kp_per_mps:=0.5 --param seed:=3 -p names:=[a,b] \
             -r __node:=plant2 -r __ns:=/fleet -r /cmd_vel:=/op/cmd_vel --remap odom:=odom2 \
             --log-level debug --log-level rustdds:=warn --disable-rosout-logs --enclave /fleet/plant -- --latency-out l.txt",
        )
        .unwrap();
        assert_eq!(a.app.mode, ControllerMode(Mode::Feedback));
        assert_eq!(a.app.latency_out, Some("l.txt".into()));
        let r = &a.ros;
        assert_eq!(
            r.params,
            vec![
                ("lockstep".into(), ParamValue::Bool(true)),
                ("regions.low.kp_per_mps".into(), ParamValue::Double(0.5)),
                ("seed".into(), ParamValue::Integer(3)),
                (
                    "names".into(),
                    ParamValue::StringArray(vec!["a".into(), "b".into()])
                ),
            ]
        );
        assert_eq!(r.node_name.as_deref(), Some("plant2"));
        assert_eq!(r.namespace.as_deref(), Some("/fleet"));
        assert_eq!(r.log_level, Some(LevelFilter::Debug));
        assert_eq!(r.logger_levels, vec![("rustdds".into(), LevelFilter::Warn)]);
        assert_eq!(r.rosout, Some(false));
        assert_eq!(r.enclave.as_deref(), Some("/fleet/plant"));
        assert_eq!(r.remapped("/cmd_vel", "/fleet"), "/op/cmd_vel");
        assert_eq!(r.remapped("odom", "/fleet"), "/fleet/odom2");
        assert_eq!(
            r.remapped("/odom", "/fleet"),
            "/odom",
            "relative rule, other namespace"
        );
        assert_eq!(r.remapped("/imu", "/fleet"), "/imu");
    }

    #[test]
    fn node_prefixed_remaps_apply_to_that_node_only() {
        let a = parse("--ros-args -r plant_sim:/odom:=/o1 -r terrain_pitch:/odom:=/o2").unwrap();
        assert_eq!(a.ros.remaps, vec![("/odom".to_string(), "/o1".to_string())]);
    }

    #[test]
    fn bad_arguments_are_refused_with_a_reason() {
        for (args, needle) in [
            ("--ros-args --bogus", "unknown"),
            ("--ros-args -p", "needs"),
            ("--ros-args -p nothing", "name:=value"),
            ("--ros-args -p a:={x: 1}", "not a parameter value"),
            ("--ros-args -r __node:=a__b", "node name"),
            ("--ros-args -r __node:=1abc", "node name"),
            ("--ros-args -r __ns:=/1ns", "namespace"),
            ("--ros-args -r __foo:=x", "special"),
            ("--ros-args -r a-b:=c", "topic remap"),
            ("--ros-args --log-level loud", "log level"),
            ("--ros-args --params-file /no/such.yaml", "no such file"),
            ("--ros-args --enclave plant", "not an enclave"),
            ("--ros-args -e", "needs"),
        ] {
            let e = parse(args).unwrap_err().to_string();
            assert!(e.contains(needle), "{args}: {e}");
        }
        assert!(matches!(parse("--bogus"), Err(ArgsError::App(_))));
        assert!(
            matches!(parse("-p a:=1"), Err(ArgsError::App(_))),
            "ROS args need --ros-args"
        );
    }

    #[test]
    fn names_are_checked_like_ros2_client_needs() {
        assert!(valid_token("plant_sim") && valid_token("_x") && !valid_token("a__b"));
        assert!(valid_namespace("/") && valid_namespace("/a/b") && !valid_namespace("/a/"));
        assert!(!valid_namespace("a") && !valid_namespace("/a/2b"));
    }
}
