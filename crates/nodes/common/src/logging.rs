//! A `log` logger for the nodes: every line to stderr (the launcher
//! prefixes it with the node's name), and the project's own lines (targets
//! `wl_*`) also to `/rosout` once the node exists.
//!
//! Levels: the project's lines from `info`, other crates' from `warn`, and
//! the known noise of RustDDS / ros2-client (ros2-client notes §10) only
//! from `error`. `WL_LOG=debug` (or `trace`, `warn`, …) sets the project's level.

use log::{Level, LevelFilter, Log, Metadata, Record};
use ros2_client::ros2::LogLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};
use std::io::Write;
use std::sync::Mutex;

/// Targets whose warnings are known noise (ros2-client notes §10).
const NOISY: [&str; 4] = [
    "rustdds::network::udp_sender",
    "ros2_client::service::wrappers",
    "ros2_client::distributions",
    "rustdds::discovery",
];

/// ros2-client's node logs an ERROR for every match count asked before the
/// first match (notes §2), which waiting for the graph does 50 times a second.
const SILENT: &str = "ros2_client::node";

struct NodeLogger {
    own: LevelFilter,
    rosout: Mutex<Option<NodeLoggingHandle>>,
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

impl Log for NodeLogger {
    fn enabled(&self, m: &Metadata) -> bool {
        m.level() <= threshold(m.target(), self.own)
    }

    fn log(&self, r: &Record) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let own = own_target(r.target());
        let line = if own {
            format!("{:<5} {}", r.level(), r.args())
        } else {
            format!("{:<5} {}: {}", r.level(), r.target(), r.args())
        };
        let _ = writeln!(std::io::stderr().lock(), "{line}");
        if own {
            // try_lock: never block a log call on another thread's rosout write.
            if let Ok(guard) = self.rosout.try_lock() {
                if let Some(h) = guard.as_ref() {
                    let level = match r.level() {
                        Level::Error => LogLevel::Error,
                        Level::Warn => LogLevel::Warn,
                        Level::Info => LogLevel::Info,
                        Level::Debug | Level::Trace => LogLevel::Debug,
                    };
                    h.rosout_raw(
                        ros2_client::builtin_interfaces::Time::now(),
                        level,
                        h.base_name(),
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

/// Installs the logger (once per process; later calls do nothing).
pub fn init(_node: &str) {
    let own = std::env::var("WL_LOG")
        .ok()
        .and_then(|s| s.parse::<LevelFilter>().ok())
        .unwrap_or(LevelFilter::Info);
    let logger = LOGGER.get_or_init(|| NodeLogger {
        own,
        rosout: Mutex::new(None),
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(own.max(LevelFilter::Warn));
    }
}

/// From now on the project's lines also go to this node's `/rosout`.
pub fn attach_rosout(handle: NodeLoggingHandle) {
    if let Some(l) = LOGGER.get() {
        if let Ok(mut g) = l.rosout.lock() {
            *g = Some(handle);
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
