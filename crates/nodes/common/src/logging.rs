//! A `log` logger for the nodes: every line to stderr (the launcher
//! prefixes it with the node's name), and the project's own lines (targets
//! `wl_*`) also to `/rosout` once the node exists.
//!
//! Levels: the project's lines from `info`, other crates' from `warn`, and
//! the known noise of RustDDS / ros2-client (docs/dev/ros2-client-notes.md, "Surprises and pitfalls") only
//! from `error`. `--ros-args --log-level debug` (or `WL_LOG=debug`) sets the
//! project's level; `--log-level NAME:=LEVEL` sets the node's logger (NAME =
//! its logger name, e.g. `plant_sim` or `fleet.plant_sim`) or another
//! crate's (`rustdds`, `ros2_client.node`: dots for `::`).
//!
//! Each `/rosout` record is named with the node's logger name, as rclcpp
//! names it: the fully qualified node name with the leading `/` dropped and
//! `/` as `.`. With `use_sim_time` its stamp is simulated time.

use log::{Level, LevelFilter, Log, Metadata, Record};
use ros2_client::ros2::LogLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::sync::Mutex;

/// Targets whose warnings are known noise (docs/dev/ros2-client-notes.md, "Surprises and pitfalls").
const NOISY: [&str; 5] = [
    "rustdds::network::udp_sender",
    // "No multicast joins succeeded": expected where a link has none.
    "rustdds::network::udp_listener",
    "ros2_client::service::wrappers",
    "ros2_client::distributions",
    "rustdds::discovery",
];

/// ros2-client's node logs an ERROR for every match count asked before the
/// first match (docs/dev/ros2-client-notes.md, "Match waiting"), which waiting for the graph does 50 times a second.
const SILENT: &str = "ros2_client::node";

struct NodeLogger {
    own: LevelFilter,
    /// `--log-level target:=level` for other crates (`::` form).
    targets: Vec<(String, LevelFilter)>,
    stderr: bool,
    rosout: Mutex<Option<(NodeLoggingHandle, String)>>,
}

/// Simulated time (ns) for `/rosout` stamps, when the node uses it.
static SIM_NOW_NS: AtomicI64 = AtomicI64::new(0);
static USE_SIM_TIME: AtomicBool = AtomicBool::new(false);

/// From now on `/rosout` stamps are simulated time, `ns` being now.
pub fn set_sim_time(ns: i64) {
    SIM_NOW_NS.store(ns, Ordering::Relaxed);
    USE_SIM_TIME.store(true, Ordering::Relaxed);
}

/// rclcpp's logger name of a node: `/fleet/plant_sim` → `fleet.plant_sim`.
pub fn logger_name(fq_name: &str) -> String {
    fq_name.trim_start_matches('/').replace('/', ".")
}

/// ros2-client's `/rosout` writes also emit a `tracing` span (at ERROR) and
/// event (a copy of the line); the Foxglove server in the same build turns
/// on `tracing`'s `log` output, so both would arrive here as records of
/// their own (docs/dev/ros2-client-notes.md, "Surprises and pitfalls").
fn tracing_echo(r: &Record) -> bool {
    r.target().starts_with("tracing::span")
        || (r.target() == "ros2_client::rosout" && r.args().to_string().starts_with("[rosout]"))
}

/// RustDDS hands each endpoint's removal to its event loop over a channel of
/// 4 with a 20 ms timeout and logs an ERROR `Cannot remove Reader/Writer …`
/// when that loop is late (`dds/pubsub.rs`); a node removes its endpoints
/// only when it exits, all at once, as the participant goes, so under load
/// the exit of every node logged a dozen. Shown from `debug` on only
/// (docs/dev/ros2-client-notes.md, "Surprises and pitfalls").
///
/// Without any multicast interface (static peers over a link without
/// multicast, docs/machines.md) every listener also logs an ERROR
/// `leave_multicast_group` as it closes, for a group it never joined
/// (`network/udp_listener.rs`, unconditional in its `Drop`): also exit noise.
fn removal_at_exit(r: &Record) -> bool {
    let msg = || r.args().to_string();
    r.level() == Level::Error
        && match r.target() {
            "rustdds::dds::pubsub" => msg().starts_with("Cannot remove "),
            "rustdds::network::udp_listener" => msg().starts_with("leave_multicast_group"),
            _ => false,
        }
}

static LOGGER: std::sync::OnceLock<NodeLogger> = std::sync::OnceLock::new();

fn own_target(target: &str) -> bool {
    target.starts_with("wl_")
}

/// The level a record of `target` must reach to be shown.
pub fn threshold(target: &str, own: LevelFilter) -> LevelFilter {
    if own_target(target) {
        own
    } else if target.starts_with(SILENT) {
        LevelFilter::Off
    } else if NOISY.iter().any(|n| target.starts_with(n)) {
        LevelFilter::Error
    } else {
        LevelFilter::Warn
    }
}

impl NodeLogger {
    fn level_for(&self, target: &str) -> LevelFilter {
        self.targets
            .iter()
            .filter(|(t, _)| target.starts_with(t.as_str()))
            .max_by_key(|(t, _)| t.len())
            .map_or_else(|| threshold(target, self.own), |(_, l)| *l)
    }
}

impl Log for NodeLogger {
    fn enabled(&self, m: &Metadata) -> bool {
        m.level() <= self.level_for(m.target())
    }

    fn log(&self, r: &Record) {
        if !self.enabled(r.metadata()) || tracing_echo(r) {
            return;
        }
        if removal_at_exit(r) && self.level_for(r.target()) < LevelFilter::Debug {
            return;
        }
        let own = own_target(r.target());
        let line = if own {
            format!("{:<5} {}", r.level(), r.args())
        } else {
            format!("{:<5} {}: {}", r.level(), r.target(), r.args())
        };
        if self.stderr {
            let _ = writeln!(std::io::stderr().lock(), "{line}");
        }
        if own {
            // try_lock: never block a log call on another thread's rosout write.
            if let Ok(guard) = self.rosout.try_lock() {
                if let Some((h, name)) = guard.as_ref() {
                    let level = match r.level() {
                        Level::Error => LogLevel::Error,
                        Level::Warn => LogLevel::Warn,
                        Level::Info => LogLevel::Info,
                        Level::Debug | Level::Trace => LogLevel::Debug,
                    };
                    let stamp = if USE_SIM_TIME.load(Ordering::Relaxed) {
                        ros2_client::builtin_interfaces::Time::from_nanos(
                            SIM_NOW_NS.load(Ordering::Relaxed),
                        )
                    } else {
                        ros2_client::builtin_interfaces::Time::now()
                    };
                    h.rosout_raw(
                        stamp,
                        level,
                        name,
                        &r.args().to_string(),
                        r.file().unwrap_or("<unknown>"),
                        r.module_path().unwrap_or("<unknown_func>"),
                        r.line().unwrap_or(0),
                    );
                }
            }
        }
    }

    fn flush(&self) {
        let _ = std::io::stderr().flush();
    }
}

/// Installs the logger with the levels of the ROS arguments (once per
/// process; later calls do nothing).
pub fn init(ros: &crate::RosArgs, node: &str) {
    let env = std::env::var("WL_LOG")
        .ok()
        .and_then(|s| s.parse::<LevelFilter>().ok());
    let logger_name = logger_name(&crate::RosArgs::expand(
        ros.node_name.as_deref().unwrap_or(node),
        ros.namespace.as_deref().unwrap_or("/"),
    ));
    let mut own = ros.log_level.or(env).unwrap_or(LevelFilter::Info);
    let mut targets = Vec::new();
    for (name, level) in &ros.logger_levels {
        if *name == logger_name {
            own = *level;
        } else {
            targets.push((name.replace('.', "::"), *level));
        }
    }
    let max = targets
        .iter()
        .map(|t| t.1)
        .fold(own.max(LevelFilter::Warn), |a, b| a.max(b));
    let logger = LOGGER.get_or_init(|| NodeLogger {
        own,
        targets,
        stderr: ros.stdout.unwrap_or(true),
        rosout: Mutex::new(None),
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(max);
    }
}

/// From now on the project's lines also go to `/rosout` through this
/// node, named `logger` (see [`logger_name`]).
pub fn attach_rosout(handle: NodeLoggingHandle, logger: String) {
    if let Some(l) = LOGGER.get() {
        if let Ok(mut g) = l.rosout.lock() {
            *g = Some((handle, logger));
        }
    }
}

/// Stops writing to `/rosout` (before the node goes).
pub fn detach_rosout() {
    if let Some(l) = LOGGER.get() {
        if let Ok(mut g) = l.rosout.lock() {
            *g = None;
        }
    }
}

/// A WARN that may repeat at a high rate (a failing publish, a bad sample
/// of a 100 Hz topic): at most one a second per `key`, with the count held
/// back (the cores' `Throttle`, on the time since the first such warning).
pub fn warn_limited(key: &str, text: &str) {
    use std::collections::BTreeMap;
    use std::sync::OnceLock;
    static START: OnceLock<std::time::Instant> = OnceLock::new();
    static THROTTLES: Mutex<BTreeMap<String, wl_node_core::Throttle>> = Mutex::new(BTreeMap::new());
    let now = START.get_or_init(std::time::Instant::now).elapsed();
    let line = {
        let mut t = THROTTLES.lock().unwrap_or_else(|e| e.into_inner());
        // Keys are a fixed few (topics, services); the map cannot grow with input.
        let th = t
            .entry(key.to_string())
            .or_insert_with(wl_node_core::Throttle::per_second);
        th.admit(now, text)
    };
    if let Some(l) = line {
        log::warn!("{l}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logger_names_follow_rclcpp() {
        assert_eq!(logger_name("/plant_sim"), "plant_sim");
        assert_eq!(logger_name("/fleet/a/plant_sim"), "fleet.a.plant_sim");
    }

    #[test]
    fn own_lines_from_info_noise_only_from_error() {
        assert_eq!(
            threshold("wl_plant_sim", LevelFilter::Info),
            LevelFilter::Info
        );
        assert_eq!(
            threshold("rustdds::network::udp_sender", LevelFilter::Info),
            LevelFilter::Error
        );
        assert_eq!(
            threshold("rustdds::dds", LevelFilter::Debug),
            LevelFilter::Warn
        );
    }

    #[test]
    fn tracing_copies_of_rosout_writes_are_dropped_and_nothing_else() {
        let rec =
            |target: &'static str, msg: std::fmt::Arguments<'_>, f: &dyn Fn(&Record) -> bool| {
                f(&Record::builder()
                    .target(target)
                    .level(Level::Error)
                    .args(msg)
                    .build())
            };
        assert!(rec(
            "tracing::span",
            format_args!("rosout_raw;"),
            &tracing_echo
        ));
        assert!(rec(
            "ros2_client::rosout",
            format_args!("[rosout] (plant_sim) x"),
            &tracing_echo
        ));
        assert!(!rec(
            "ros2_client::rosout",
            format_args!("Failed to publish"),
            &tracing_echo
        ));
        assert!(!rec(
            "wl_plant_sim",
            format_args!("[rosout] x"),
            &tracing_echo
        ));
    }

    #[test]
    fn only_rustdds_endpoint_removals_count_as_exit_noise() {
        let rec = |target: &'static str, level: Level, msg: std::fmt::Arguments<'_>| {
            removal_at_exit(
                &Record::builder()
                    .target(target)
                    .level(level)
                    .args(msg)
                    .build(),
            )
        };
        assert!(rec(
            "rustdds::dds::pubsub",
            Level::Error,
            format_args!("Cannot remove Writer GUID {{…}} : TrySendError::Full(..)")
        ));
        assert!(!rec(
            "rustdds::dds::pubsub",
            Level::Error,
            format_args!("Cannot create reader")
        ));
        assert!(!rec(
            "rustdds::dds::pubsub",
            Level::Warn,
            format_args!("Cannot remove Writer")
        ));
        assert!(!rec(
            "wl_plant_sim",
            Level::Error,
            format_args!("Cannot remove Writer")
        ));
    }
}
